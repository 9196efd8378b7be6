//! Bags this crate writes: read back by this crate, and by two ROS 2 readers no one here wrote (Python
//! `rosbags` with the typestore built from the bag's own schemas, and `mcap-ros2-support`).

use farsight_bag::{BagMessage, BagReader, BagWriter, Qos};
use farsight_graph_tests::{Sample, json_difference};
use farsight_msgs::{
    FeatureMap,
    sensor_msgs::msg::{Image, Imu, NavSatFix},
};
use serde_json::{Value, json};

/// Every sample type farsight uses (standard and farsight messages, NaN, odd-length strings) plus a
/// 3 MiB FeatureMap, each on its own topic and written twice, interleaved.
fn write_samples(writer: &mut BagWriter) -> Vec<(String, Sample, u64)> {
    let mut samples = farsight_graph_tests::all_samples();
    samples.push(farsight_graph_tests::sample(
        &farsight_graph_tests::feature_map(64, 96, 128),
    ));
    assert!(samples.last().unwrap().cdr.len() > 3 << 20);
    let base = 1_700_000_000_000_000_000u64;
    let mut written = Vec::new();
    for round in 0..2u64 {
        for (k, sample) in samples.iter().enumerate() {
            let topic = format!("/sample_{k}");
            let t = base + round * 1_000_000_000 + k as u64 * 1_000;
            writer
                .write_raw(&topic, &sample.type_name, t, &sample.cdr)
                .unwrap();
            let copy = Sample {
                type_name: sample.type_name.clone(),
                schema: sample.schema.clone(),
                cdr: sample.cdr.clone(),
                json: sample.json.clone(),
            };
            written.push((topic, copy, t));
        }
    }
    written
}

fn python_readers(bag: &std::path::Path) -> Value {
    let out = farsight_testkit::run_ok(farsight_testkit::peer("bag_check.py").arg(bag));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn assert_same(reader: &str, got: &[Value], expected: &[(String, Sample, u64)]) {
    assert_eq!(got.len(), expected.len(), "{reader}: message count");
    for (g, (topic, sample, t)) in got.iter().zip(expected) {
        assert_eq!(g["topic"], json!(topic), "{reader}");
        assert_eq!(g["type"], json!(sample.type_name), "{reader} on {topic}");
        assert_eq!(g["log_time"], json!(t), "{reader} on {topic}");
        if let Some(publish_time) = g.get("publish_time") {
            assert_eq!(publish_time, &json!(t), "{reader} on {topic}");
        }
        if let Some(diff) = json_difference(&sample.json, &g["message"], &sample.type_name) {
            panic!("{reader} on {topic} at {t}: decoded differs from what Rust wrote: {diff}");
        }
    }
}

#[test]
fn written_bag_reads_back_in_rust_rosbags_and_mcap_ros2() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sample");
    let mut writer = BagWriter::create(&dir).unwrap();
    writer
        .add_topic::<Image>("/camera/image_raw", &[Qos::sensor_data()])
        .unwrap();
    let mut written = write_samples(&mut writer);
    let image = Image {
        height: 1,
        width: 2,
        encoding: "mono8".into(),
        step: 2,
        data: vec![7, 255],
        ..Default::default()
    };
    writer.write("/camera/image_raw", 1, &image).unwrap();
    writer.finish().unwrap();
    assert!(dir.join("sample_0.mcap").is_file() && dir.join("metadata.yaml").is_file());
    written.insert(
        0,
        (
            "/camera/image_raw".into(),
            farsight_graph_tests::sample(&image),
            1,
        ),
    );

    // Rust: same topics, log-time order, schemas and bytes; typed decoding gives the value back.
    let bag = BagReader::open(&dir).unwrap();
    let camera = bag
        .topics()
        .iter()
        .find(|t| t.topic.name == "/camera/image_raw")
        .unwrap();
    assert_eq!(
        (camera.topic.qos.as_slice(), camera.message_count),
        ([Qos::sensor_data()].as_slice(), 1)
    );
    let read: Vec<BagMessage> = bag.messages().map(Result::unwrap).collect();
    assert_eq!(read.len(), written.len());
    for (msg, (topic, sample, t)) in read.iter().zip(&written) {
        assert_eq!(
            (&msg.topic.name, &msg.topic.type_name, msg.log_time),
            (topic, &sample.type_name, *t)
        );
        assert_eq!(msg.topic.schema, sample.schema, "{topic}");
        assert!(msg.data == sample.cdr, "{topic}: bytes differ");
    }
    let big = read.iter().rev().find(|m| m.data.len() > 3 << 20).unwrap();
    assert_eq!(
        big.decode::<FeatureMap>().unwrap(),
        farsight_graph_tests::feature_map(64, 96, 128)
    );
    assert_eq!(read[0].decode::<Image>().unwrap(), image);

    // Python: both readers decode exactly what Rust wrote.
    let python = python_readers(&dir);
    assert_same("rosbags", python["rosbags"].as_array().unwrap(), &written);
    assert_same(
        "mcap_ros2",
        python["mcap_ros2"].as_array().unwrap(),
        &written,
    );
}

#[test]
fn husky_log_rewritten_reads_back_byte_identical() {
    let Some(source) = farsight_testkit::shared_data("rosbag/husky_test1/ros2_mcap") else {
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("husky_copy");
    let original = BagReader::open(&source).unwrap();
    let mut writer = BagWriter::create(&dir).unwrap();
    for msg in original.messages() {
        writer.copy(&msg.unwrap()).unwrap();
    }
    writer.finish().unwrap();

    let copy = BagReader::open(&dir).unwrap();
    let strip = |b: &BagReader| -> Vec<_> {
        b.topics()
            .iter()
            .map(|t| {
                (
                    t.topic.name.clone(),
                    t.topic.type_name.clone(),
                    t.topic.type_description_hash.clone(),
                    t.message_count,
                )
            })
            .collect()
    };
    assert_eq!(strip(&copy), strip(&original));
    let mut n = 0;
    for (a, b) in original.messages().zip(copy.messages()) {
        let (a, b) = (a.unwrap(), b.unwrap());
        assert_eq!(a, b, "message {n} differs after the copy");
        n += 1;
    }
    assert_eq!(n, 16806);

    // rosbags checks the RIHS01 hashes the copy carries against the schemas it carries.
    let python = python_readers(&dir);
    let (rosbags, mcap_ros2) = (
        python["rosbags"].as_array().unwrap(),
        python["mcap_ros2"].as_array().unwrap(),
    );
    assert_eq!((rosbags.len(), mcap_ros2.len()), (16806, 16806));
    for (r, m) in rosbags.iter().zip(mcap_ros2) {
        assert_eq!(r["message"], m["message"]);
    }
}

#[test]
fn dropping_an_unfinished_writer_still_leaves_a_complete_bag() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("dropped");
    {
        let mut writer = BagWriter::create(&dir).unwrap();
        writer.write("/imu/data", 5, &Imu::default()).unwrap();
        writer.write("/imu/data", 9, &Imu::default()).unwrap();
    }
    let bag = BagReader::open(&dir).unwrap();
    assert_eq!(bag.message_count(), 2);
    assert_eq!(bag.messages().filter(Result::is_ok).count(), 2);
    let err = BagWriter::create(&dir).err().unwrap().to_string();
    assert!(
        err.contains("dropped") && err.contains("already exists"),
        "{err}"
    );
}

#[test]
fn writing_a_topic_as_another_type_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let mut writer = BagWriter::create(tmp.path().join("b")).unwrap();
    writer.write("/x", 1, &Imu::default()).unwrap();
    let err = writer
        .write("/x", 2, &NavSatFix::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("/x") && err.contains("sensor_msgs/msg/Imu") && err.contains("NavSatFix"),
        "{err}"
    );
}
