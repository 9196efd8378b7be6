//! The real Husky log (converted to rosbag2 MCAP by the Python `rosbags` package) reads with plausible values.

use farsight_bag::BagReader;
use farsight_msgs::{nav_msgs::msg::Odometry, sensor_msgs::msg::Imu, sensor_msgs::msg::NavSatFix};

#[test]
fn husky_log_reads_with_plausible_values() {
    let Some(dir) = farsight_testkit::shared_data("rosbag/husky_test1/ros2_mcap") else {
        return;
    };
    let bag = BagReader::open(&dir).unwrap();
    let topics: Vec<(&str, &str, u64)> = bag
        .topics()
        .iter()
        .map(|t| {
            (
                t.topic.name.as_str(),
                t.topic.type_name.as_str(),
                t.message_count,
            )
        })
        .collect();
    assert_eq!(
        topics,
        [
            ("/imu/data", "sensor_msgs/msg/Imu", 11865),
            (
                "/husky_velocity_controller/odom",
                "nav_msgs/msg/Odometry",
                3952
            ),
            ("/fix", "sensor_msgs/msg/NavSatFix", 989),
        ]
    );

    let (mut imu, mut odom, mut fix) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = 0;
    for msg in bag.messages() {
        let msg = msg.unwrap();
        assert!(
            msg.log_time >= last,
            "log times go back at {}",
            msg.log_time
        );
        last = msg.log_time;
        match msg.topic.name.as_str() {
            "/imu/data" => imu.push(msg.decode::<Imu>().unwrap()),
            "/husky_velocity_controller/odom" => odom.push(msg.decode::<Odometry>().unwrap()),
            "/fix" => fix.push(msg.decode::<NavSatFix>().unwrap()),
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!((imu.len(), odom.len(), fix.len()), (11865, 3952, 989));
    // The log spans 395.3 s (metadata.yaml: duration 395307116140 ns).
    let first = bag.messages().next().unwrap().unwrap().log_time;
    assert_eq!(last - first, 395_307_116_140);

    // At rest the accelerometer reads gravity alone; the median over the log is robust to driving.
    let mut g: Vec<f64> = imu
        .iter()
        .map(|m| {
            let a = &m.linear_acceleration;
            (a.x * a.x + a.y * a.y + a.z * a.z).sqrt()
        })
        .collect();
    g.sort_by(f64::total_cmp);
    let median = g[g.len() / 2];
    assert!((median - 9.81).abs() < 0.3, "median |a| = {median} m/s²");
    for m in &imu {
        let q = &m.orientation;
        let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        assert!((norm - 1.0).abs() < 1e-3, "IMU quaternion norm {norm}");
        assert!(!m.header.frame_id.is_empty());
    }
    for m in &odom {
        let q = &m.pose.pose.orientation;
        let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        assert!((norm - 1.0).abs() < 1e-3, "odometry quaternion norm {norm}");
        assert!(
            m.twist.twist.linear.x.abs() < 3.0,
            "a Husky drives at most ~1 m/s"
        );
    }
    let good: Vec<&NavSatFix> = fix.iter().filter(|f| f.status.status >= 0).collect();
    assert!(!good.is_empty());
    for f in &good {
        assert!(f.latitude.is_finite() && f.longitude.is_finite());
        assert!((-90.0..=90.0).contains(&f.latitude) && (-180.0..=180.0).contains(&f.longitude));
    }
    // A Husky covers well under a kilometre in 395 s: every fix lies within ~0.01° of the first.
    let (lat0, lon0) = (good[0].latitude, good[0].longitude);
    assert!(
        lat0.abs() > 1.0 && lon0.abs() > 1.0,
        "({lat0}, {lon0}) is not a real place"
    );
    for f in &good {
        assert!((f.latitude - lat0).abs() < 0.01 && (f.longitude - lon0).abs() < 0.01);
    }
}

#[test]
fn topic_filter_yields_only_those_topics_and_rejects_unknown_names() {
    let Some(dir) = farsight_testkit::shared_data("rosbag/husky_test1/ros2_mcap") else {
        return;
    };
    let bag = BagReader::open(&dir).unwrap();
    let fixes: Vec<_> = bag
        .messages_on(&["/fix"])
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(fixes.len(), 989);
    assert!(fixes.iter().all(|m| m.topic.name == "/fix"));
    let err = bag.messages_on(&["/gps/fix"]).err().unwrap().to_string();
    assert!(
        err.contains("/gps/fix") && err.contains("metadata.yaml"),
        "{err}"
    );
    // Decoding as the wrong type names topic, the bag's type and the requested one.
    let err = fixes[0].decode::<Imu>().unwrap_err().to_string();
    assert!(
        err.contains("/fix")
            && err.contains("sensor_msgs/msg/NavSatFix")
            && err.contains("sensor_msgs/msg/Imu"),
        "{err}"
    );
}

#[test]
fn single_mcap_file_opens_with_topics_from_its_summary() {
    let Some(dir) = farsight_testkit::shared_data("rosbag/husky_test1/ros2_mcap") else {
        return;
    };
    let bag = BagReader::open(dir.join("husky_test1_ros2_mcap_zstd.mcap")).unwrap();
    assert_eq!(bag.message_count(), 16806);
    assert_eq!(bag.messages().filter(|m| m.is_ok()).count(), 16806);
}
