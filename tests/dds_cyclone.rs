//! DDS proof: a farsight publisher is received by a Cyclone DDS subscriber (the DDS under rmw_cyclonedds_cpp,
//! so what rclpy sees) on the real ROS 2 names, and a Cyclone publisher is received by farsight, for a small
//! message and for a 3 MiB FeatureMap. Every test runs in its own network namespace (tests/netns-run).

use std::io::Write;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use farsight_graph_tests::feature_map;
use farsight_msgs::{HeadingScores, RosMessage, to_cdr};
use farsight_node::{NoParams, RosArgs, Shell, qos};
use sha2::{Digest, Sha256};

const TIMEOUT: Duration = Duration::from_secs(40);

fn small() -> HeadingScores {
    HeadingScores {
        header: farsight_graph_tests::header("base_link", 99),
        angle_min: -1.5585245,
        angle_increment: 0.024543693,
        scores: (0..128)
            .map(|k| {
                if k % 9 == 0 {
                    f32::NAN
                } else {
                    k as f32 * 0.01
                }
            })
            .collect(),
    }
}

fn shell(name: &str) -> Shell<NoParams> {
    farsight_testkit::isolated_dds_domain();
    Shell::start(name, RosArgs::parse([name.to_owned()]).unwrap()).expect("node starts")
}

fn schema_file<T: RosMessage>() -> tempfile::NamedTempFile {
    let mut file = tempfile::NamedTempFile::new().unwrap();
    file.write_all(
        farsight_msgs::schema_text(&T::full_name())
            .unwrap()
            .as_bytes(),
    )
    .unwrap();
    file
}

/// The payload without the trailing alignment padding that the encapsulation options count, so that
/// writers that pad (Cyclone, Fast DDS) and writers that do not compare equal.
fn unpadded(cdr: &[u8]) -> &[u8] {
    let padding = (cdr[3] & 0b11) as usize;
    &cdr[..cdr.len() - padding]
}

fn kill(mut child: Child) -> String {
    let _ = child.kill();
    let output = child.wait_with_output().unwrap();
    String::from_utf8_lossy(&output.stderr).into_owned()
}

async fn rust_to_cyclone<T: RosMessage>(msg: T) {
    let mut shell = shell("rust_talker");
    let publisher = shell
        .publisher::<T>("/proof/topic", qos::default())
        .unwrap();
    let schema = schema_file::<T>();
    let mut child = farsight_testkit::peer("dds_peer.py")
        .args(["sub", &T::full_name(), "/proof/topic"])
        .arg(schema.path())
        .args(["--timeout", &TIMEOUT.as_secs().to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    // Volatile QoS: keep publishing until the Cyclone reader has matched and taken one sample.
    while child.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < TIMEOUT + Duration::from_secs(5),
            "peer hung: {}",
            kill(child)
        );
        publisher.async_publish(msg.clone()).await.unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    let output = child.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "Cyclone peer failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let got: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let ours = to_cdr(&msg).unwrap();
    let theirs_len = got["cdr_len"].as_u64().unwrap() as usize;
    assert!(
        theirs_len >= ours.len() && theirs_len - ours.len() < 4,
        "Cyclone re-serialised {theirs_len} B, we sent {} B",
        ours.len()
    );
    assert_eq!(
        got["cdr_sha256"].as_str().unwrap(),
        hex(&Sha256::digest(padded(&ours, theirs_len))),
        "Cyclone decoded other values: {}",
        got["summary"]
    );
    println!(
        "{} ({} B) received by Cyclone after {:?}",
        T::full_name(),
        ours.len(),
        start.elapsed()
    );
}

/// Our CDR padded the way Cyclone pads (zeros up to a multiple of 4, counted in the options byte).
fn padded(cdr: &[u8], len: usize) -> Vec<u8> {
    let mut out = cdr.to_vec();
    out[3] |= (len - cdr.len()) as u8;
    out.resize(len, 0);
    out
}

async fn cyclone_to_rust<T: RosMessage>(msg: T) {
    let mut shell = shell("rust_listener");
    let subscription = shell
        .subscription::<T>("/proof/topic", qos::default())
        .unwrap();
    let schema = schema_file::<T>();
    let mut cdr = tempfile::NamedTempFile::new().unwrap();
    cdr.write_all(&to_cdr(&msg).unwrap()).unwrap();
    let child = farsight_testkit::peer("dds_peer.py")
        .args(["pub", &T::full_name(), "/proof/topic"])
        .arg(schema.path())
        .arg(cdr.path())
        .args(["--timeout", &TIMEOUT.as_secs().to_string()])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    let received = tokio::time::timeout(TIMEOUT, subscription.async_take()).await;
    let stderr = kill(child);
    let (got, _info) = received
        .unwrap_or_else(|_| panic!("nothing from Cyclone within {TIMEOUT:?}: {stderr}"))
        .unwrap();
    assert_eq!(
        unpadded(&to_cdr(&got).unwrap()),
        unpadded(&to_cdr(&msg).unwrap()),
        "{} arrived changed",
        T::full_name()
    );
    println!(
        "{} received from Cyclone after {:?}",
        T::full_name(),
        start.elapsed()
    );
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// 384 channels × 32 × 64 cells of float32: 3 MiB, a ViT-S feature map of a 448×896 image.
fn three_mib() -> farsight_msgs::FeatureMap {
    let map = feature_map(384, 32, 64);
    assert!(to_cdr(&map).unwrap().len() >= 3 << 20);
    map
}

#[tokio::test(flavor = "multi_thread")]
async fn small_message_rust_to_cyclone() {
    rust_to_cyclone(small()).await;
}

#[tokio::test(flavor = "multi_thread")]
async fn small_message_cyclone_to_rust() {
    cyclone_to_rust(small()).await;
}

#[tokio::test(flavor = "multi_thread")]
async fn three_mib_featuremap_rust_to_cyclone() {
    rust_to_cyclone(three_mib()).await;
}

#[tokio::test(flavor = "multi_thread")]
async fn three_mib_featuremap_cyclone_to_rust() {
    cyclone_to_rust(three_mib()).await;
}
