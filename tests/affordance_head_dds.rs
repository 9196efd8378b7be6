//! affordance_head over real DDS: each FeatureMap published on `/radio/features` to the running node yields
//! exactly one HeadingScores and one heatmap, both with the FeatureMap's (the image's) stamp.

use farsight_graph_tests::{StopOnDrop, bin, ns};
use std::collections::BTreeMap;
use std::process::Command;
use std::time::Duration;

use farsight_msgs::{FeatureMap, HeadingScores, sensor_msgs::msg::Image};
use farsight_node::{NoParams, RosArgs, Shell, qos};

#[tokio::test(flavor = "multi_thread")]
async fn each_feature_map_gives_one_heading_scores_and_one_heatmap_with_its_stamp() {
    farsight_testkit::isolated_dds_domain();
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("decoder.onnx");
    std::fs::write(&model, farsight_decoder::Decoder::untrained(8, 0).to_onnx()).unwrap();
    let _node = StopOnDrop(
        Command::new(bin("affordance_head"))
            .args(["--ros-args", "-p"])
            .arg(format!("decoder_path:={}", model.display()))
            .args([
                "-p",
                &format!(
                    "onnxruntime_library:={}",
                    farsight_testkit::onnxruntime_library().display()
                ),
            ])
            .spawn()
            .unwrap(),
    );

    let mut probe =
        Shell::<NoParams>::start("head_probe", RosArgs::parse(["p".to_owned()]).unwrap()).unwrap();
    let features = probe
        .publisher::<FeatureMap>("/radio/features", qos::sensor_data())
        .unwrap();
    let scores = probe
        .subscription::<HeadingScores>("/affordance/heading_scores", qos::default())
        .unwrap();
    let heatmaps = probe
        .subscription::<Image>("/affordance/heatmap", qos::sensor_data())
        .unwrap();

    // One FeatureMap a second, each with its own stamp, until the node answers (discovery takes a moment);
    // then two more seconds for any duplicate answer.
    let mut answers: BTreeMap<i64, (Vec<HeadingScores>, Vec<Image>)> = BTreeMap::new();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
    let mut sent = Vec::new();
    let mut quiet_until = None;
    while quiet_until.is_none_or(|t| tokio::time::Instant::now() < t) {
        assert!(
            tokio::time::Instant::now() < deadline,
            "no answer from affordance_head to {} FeatureMaps",
            sent.len()
        );
        if quiet_until.is_none() {
            let mut map = farsight_graph_tests::feature_map(8, 8, 16);
            map.header.stamp.sec += sent.len() as i32;
            sent.push(ns(&map.header.stamp));
            features.async_publish(map).await.unwrap();
        }
        let until = tokio::time::Instant::now() + Duration::from_secs(1);
        while tokio::time::Instant::now() < until {
            while let Ok(Some((s, _))) = scores.take() {
                answers.entry(ns(&s.header.stamp)).or_default().0.push(s);
            }
            while let Ok(Some((h, _))) = heatmaps.take() {
                answers.entry(ns(&h.header.stamp)).or_default().1.push(h);
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        let complete = answers
            .values()
            .any(|(s, h)| !s.is_empty() && !h.is_empty());
        if complete && quiet_until.is_none() {
            quiet_until = Some(tokio::time::Instant::now() + Duration::from_secs(2));
        }
    }

    assert!(
        answers.keys().all(|stamp| sent.contains(stamp)),
        "answers {:?} to FeatureMaps {sent:?}",
        answers.keys()
    );
    let (stamp, (s, h)) = answers
        .iter()
        .find(|(_, (s, h))| !s.is_empty() && !h.is_empty())
        .unwrap();
    assert_eq!(
        (s.len(), h.len()),
        (1, 1),
        "one FeatureMap at {stamp} ns, one answer on each topic"
    );
    for (s, h) in answers.values() {
        assert!(
            s.len() <= 1 && h.len() <= 1,
            "a FeatureMap was answered twice"
        );
    }
    let (s, h) = (&s[0], &h[0]);
    assert_eq!(
        (s.header.frame_id.as_str(), s.scores.len()),
        ("base_link", 128)
    );
    assert_eq!(
        (
            h.header.frame_id.as_str(),
            h.encoding.as_str(),
            h.width,
            h.height
        ),
        ("camera_optical", "32FC1", 64, 32)
    );
    assert_eq!(s.header.stamp, h.header.stamp);
    s.validate().unwrap();
}
