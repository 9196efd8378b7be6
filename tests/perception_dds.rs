//! The perception chain over real DDS, from the launch spec: the six real ORFD frames, sent as
//! sensor_msgs/Image with their calibrated CameraInfo, go through radio_features → affordance_head and give one
//! HeadingScores per frame, stamped with the frame, whose valid bins span the camera's field of view.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};
use std::time::Duration;

use farsight_graph_tests::{StopOnDrop, bin, ns, orfd_frames};
use farsight_msgs::{
    HeadingScores,
    sensor_msgs::msg::{CameraInfo, Image},
};
use farsight_node::{NoParams, RosArgs, Shell, qos};
use farsight_testkit::repo_root;

#[tokio::test(flavor = "multi_thread")]
async fn orfd_frames_give_one_heading_scores_each() {
    farsight_testkit::isolated_dds_domain();
    let Some(frames) = orfd_frames() else {
        return;
    };

    let mut shell =
        Shell::<NoParams>::start("camera", RosArgs::parse(["camera".to_owned()]).unwrap()).unwrap();
    let images = shell
        .publisher::<Image>("/camera/image_raw", qos::sensor_data())
        .unwrap();
    let infos = shell
        .publisher::<CameraInfo>("/camera/camera_info", qos::sensor_data())
        .unwrap();
    let scores = shell
        .subscription::<HeadingScores>("/affordance/heading_scores", qos::default())
        .unwrap();
    let _graph = StopOnDrop(
        Command::new(bin("farsight"))
            .current_dir(repo_root())
            .args(["launch", "launch_specs/perception.launch.yaml", "--bin-dir"])
            .arg(bin("farsight").parent().unwrap())
            .env("ORT_DYLIB_PATH", farsight_testkit::onnxruntime_library())
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );

    // One frame at a time, sent again every 3 s until its answer comes (the models load first).
    let mut answers: BTreeMap<i64, Vec<HeadingScores>> = BTreeMap::new();
    for (image, info) in &frames {
        let stamp = ns(&image.header.stamp);
        let mut tries = 0;
        while !answers.contains_key(&stamp) {
            assert!(tries < 40, "no HeadingScores for the frame at {stamp} ns");
            tries += 1;
            infos.async_publish(info.clone()).await.unwrap();
            images.async_publish(image.clone()).await.unwrap();
            let deadline = tokio::time::Instant::now() + Duration::from_secs(3);
            while let Ok(Ok((s, _))) = tokio::time::timeout_at(deadline, scores.async_take()).await
            {
                answers.entry(ns(&s.header.stamp)).or_default().push(s);
                if answers.contains_key(&stamp) {
                    break;
                }
            }
        }
    }
    // Anything still in flight.
    while let Ok(Ok((s, _))) =
        tokio::time::timeout(Duration::from_secs(2), scores.async_take()).await
    {
        answers.entry(ns(&s.header.stamp)).or_default().push(s);
    }
    let stamps: Vec<i64> = frames
        .iter()
        .map(|(image, _)| ns(&image.header.stamp))
        .collect();
    assert_eq!(
        answers.keys().copied().collect::<Vec<_>>(),
        stamps,
        "answers only for the frames sent"
    );
    for (stamp, list) in &answers {
        let s = &list[0];
        assert!(
            list.iter()
                .all(|other| other.scores.len() == s.scores.len()),
            "{stamp}"
        );
        s.validate().unwrap();
        assert_eq!(
            (s.header.frame_id.as_str(), s.scores.len()),
            ("base_link", 128)
        );
        // ORFD's fx = 1487.75 over 1280 px: a horizontal field of view of ±23.3°, so 33 or so of the 128
        // bins over 180° hold pixels and the rest are NaN.
        let valid: Vec<usize> = (0..128).filter(|&k| !s.scores[k].is_nan()).collect();
        assert!(
            (28..=38).contains(&valid.len()),
            "{} valid bins",
            valid.len()
        );
        let (left, right) = (
            s.bin_heading(*valid.last().unwrap()),
            s.bin_heading(valid[0]),
        );
        assert!(
            (left - 0.41).abs() < 0.05 && (right + 0.41).abs() < 0.05,
            "valid bins span {right:.3}..{left:.3} rad"
        );
        assert!(
            valid.iter().all(|&k| (0.0..=1.0).contains(&s.scores[k])),
            "scores are probabilities"
        );
    }
    let resent = frames.len() < answers.values().map(Vec::len).sum();
    println!(
        "6 frames, {} HeadingScores (re-sends answered again: {resent})",
        answers.values().map(Vec::len).sum::<usize>()
    );
}
