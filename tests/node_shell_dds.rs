//! The node shell over real DDS: `use_sim_time` follows `/clock` (from another farsight node and from rclpy on
//! Fast DDS, as `ros2 bag play --clock` publishes it), and a malformed message from a foreign
//! publisher (Cyclone DDS) is reported by the listener with what is wrong while the node keeps running.

use std::io::{BufRead, BufReader, Write};
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use farsight_msgs::{RosMessage, builtin_interfaces::msg::Time, rosgraph_msgs::msg::Clock, to_cdr};
use farsight_node::{NoParams, RosArgs, Shell, qos};

#[tokio::test(flavor = "multi_thread")]
async fn use_sim_time_follows_clock() {
    farsight_testkit::isolated_dds_domain();
    let args =
        RosArgs::parse(["n", "--ros-args", "-p", "use_sim_time:=true"].map(String::from)).unwrap();
    let shell = Shell::<NoParams>::start("sim_timed", args).unwrap();
    let mut clock_shell =
        Shell::<NoParams>::start("clock_source", RosArgs::parse(["c".to_owned()]).unwrap())
            .unwrap();
    let clock = clock_shell
        .publisher::<Clock>("/clock", qos::default())
        .unwrap();
    let sim = Time {
        sec: 1234,
        nanosec: 500_000_000,
    };
    let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
    while shell.header("x").stamp != sim {
        assert!(
            tokio::time::Instant::now() < deadline,
            "node time {:?} never followed /clock",
            shell.header("x").stamp
        );
        clock
            .async_publish(Clock { clock: sim.clone() })
            .await
            .unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert_eq!(shell.now_ns(), 1_234_500_000_000);
}

/// `ros2 bag play --clock` and every simulator publish `rosgraph_msgs/msg/Clock` from rclcpp or rclpy; a Fast DDS
/// writer only delivers to readers of that very type name, so the node must subscribe to `/clock` as that type
/// (ros2-client 0.12's own spinner reads it as `builtin_interfaces/msg/Time`, which Fast DDS never matches).
#[tokio::test(flavor = "multi_thread")]
async fn use_sim_time_follows_a_real_ros2_clock_from_rclpy() {
    farsight_testkit::isolated_dds_domain();
    let args =
        RosArgs::parse(["n", "--ros-args", "-p", "use_sim_time:=true"].map(String::from)).unwrap();
    let shell = Shell::<NoParams>::start("sim_timed", args).unwrap();
    let start_s = 5000.0;
    let mut peer = farsight_testkit::peer("rclpy_clock.py")
        .args(["--start-s", &start_s.to_string(), "--seconds", "8"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut node_times_s = Vec::new();
    while peer.try_wait().unwrap().is_none() {
        node_times_s.push(shell.now_ns() as f64 * 1e-9);
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let output = peer.wait_with_output().unwrap();
    assert!(
        output.status.success(),
        "rclpy_clock.py failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let seen: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let end_s = seen["published_s"][1].as_f64().unwrap();
    let followed: Vec<f64> = node_times_s
        .iter()
        .copied()
        .filter(|t| (start_s..=end_s).contains(t))
        .collect();
    assert!(
        followed.len() >= 20,
        "the node's time followed rclpy's /clock ({start_s}..{end_s} s) at only {} of {} polls; it read {:?}",
        followed.len(),
        node_times_s.len(),
        &node_times_s[node_times_s.len().saturating_sub(5)..]
    );
    assert!(
        followed.windows(2).all(|w| w[0] <= w[1]),
        "sim time went backwards: {followed:?}"
    );
    // And the other way: a ROS 2 subscriber hears the node (its /diagnostics, once a second).
    let heard = seen["diagnostics_heard"].as_u64().unwrap();
    assert!(
        heard >= 3,
        "rclpy heard {heard} /diagnostics from the node in 8 s"
    );
}

#[test]
fn malformed_featuremap_is_reported_and_the_listener_lives_on() {
    farsight_testkit::isolated_dds_domain();
    let exe = std::env::current_exe().unwrap();
    let listener = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("featuremap_listener");
    assert!(
        listener.exists(),
        "{} is not built: run `cargo xtask test`",
        listener.display()
    );
    let mut node = Command::new(listener)
        .args(["--ros-args", "-r", "features:=/radio/features"])
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (tx, lines) = mpsc::channel();
    let stderr = node.stderr.take().unwrap();
    std::thread::spawn(move || {
        BufReader::new(stderr)
            .lines()
            .map_while(Result::ok)
            .for_each(|l| drop(tx.send(l)))
    });

    // A FeatureMap whose payload is one value short of channels*height*width, published by Cyclone DDS.
    let mut bad = farsight_graph_tests::feature_map(2, 3, 4);
    bad.data.pop();
    let mut schema = tempfile::NamedTempFile::new().unwrap();
    schema
        .write_all(
            farsight_msgs::schema_text(&farsight_msgs::FeatureMap::full_name())
                .unwrap()
                .as_bytes(),
        )
        .unwrap();
    let mut cdr = tempfile::NamedTempFile::new().unwrap();
    cdr.write_all(&to_cdr(&bad).unwrap()).unwrap();
    let mut peer = farsight_testkit::peer("dds_peer.py")
        .args(["pub", "farsight_msgs/msg/FeatureMap", "/radio/features"])
        .arg(schema.path())
        .arg(cdr.path())
        .args(["--timeout", "30"])
        .spawn()
        .unwrap();

    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    let found = std::iter::from_fn(|| {
        lines
            .recv_timeout(deadline.saturating_duration_since(std::time::Instant::now()))
            .ok()
    })
    .find(|l| l.contains("dropped a FeatureMap"));
    let _ = peer.kill();
    let _ = peer.wait();
    let line = found.expect("the listener reports the malformed FeatureMap");
    assert!(
        line.contains(
            "FeatureMap: data is 23 values long, expected channels*height*width = 2*3*4 = 24"
        ),
        "{line}"
    );
    assert!(
        node.try_wait().unwrap().is_none(),
        "the listener died on bad input"
    );
    let _ = node.kill();
    let _ = node.wait();
}
