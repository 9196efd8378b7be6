//! radio_features over real DDS: the six ORFD frames, sent as sensor_msgs/Image (rgb8) with their calibrated
//! CameraInfo, into a running radio_features process give one FeatureMap per frame, with the frame's stamp,
//! the model's shape and the CameraInfo rescaled to what the model saw; a burst of frames faster than the
//! model is answered for the newest frame, the stale ones dropped; the latency is on /diagnostics.

use farsight_graph_tests::{StopOnDrop, bin, orfd_frames};
use std::process::{Command, Stdio};
use std::time::Duration;

use farsight_msgs::{
    FeatureMap,
    diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus},
    sensor_msgs::msg::{CameraInfo, Image},
};
use farsight_node::{NoParams, RosArgs, Shell, qos};
use farsight_testkit::repo_root;
use ros2_client::{Publisher, Subscription};

async fn send(
    images: &Publisher<Image>,
    infos: &Publisher<CameraInfo>,
    frame: &(Image, CameraInfo),
) {
    infos.async_publish(frame.1.clone()).await.unwrap();
    images.async_publish(frame.0.clone()).await.unwrap();
}

/// `frame` at a quarter of its width and height, with its intrinsics scaled to match.
fn quarter_size(frame: &(Image, CameraInfo)) -> (Image, CameraInfo) {
    let (image, info) = frame;
    let rgb = image::RgbImage::from_raw(image.width, image.height, image.data.clone())
        .expect("an rgb8 frame");
    let (width, height) = (image.width / 4, image.height / 4);
    let small = image::imageops::resize(&rgb, width, height, image::imageops::FilterType::Triangle);
    let mut info = info.clone();
    (info.width, info.height) = (width, height);
    for i in [0, 2, 4, 5] {
        info.k[i] *= 0.25;
    }
    for i in [0, 2, 5, 6] {
        info.p[i] *= 0.25;
    }
    let image = Image {
        width,
        height,
        step: width * 3,
        data: small.into_raw(),
        ..image.clone()
    };
    (image, info)
}

/// radio_features' latency status in a /diagnostics message, if it is there.
fn latency_status(array: &DiagnosticArray) -> Option<&DiagnosticStatus> {
    array.status.iter().find(|s| s.name.ends_with(": latency"))
}

/// The number under `key` in a status.
fn value(status: &DiagnosticStatus, key: &str) -> Option<f64> {
    status
        .values
        .iter()
        .find(|v| v.key == key)
        .map(|v| v.value.parse().unwrap())
}

/// The next FeatureMap within `wait`, if any.
async fn next_map(sub: &Subscription<FeatureMap>, wait: Duration) -> Option<FeatureMap> {
    match tokio::time::timeout(wait, sub.async_take()).await {
        Ok(Ok((map, _))) => Some(map),
        Ok(Err(e)) => panic!("undecodable FeatureMap: {e:?}"),
        Err(_) => None,
    }
}

/// Sends `frame` (again every 2 s: best effort may lose it, or the node may still be loading its model)
/// until its FeatureMap comes back; maps of earlier frames are skipped.
async fn answer_to(
    images: &Publisher<Image>,
    infos: &Publisher<CameraInfo>,
    maps: &Subscription<FeatureMap>,
    frame: &(Image, CameraInfo),
) -> FeatureMap {
    for _ in 0..60 {
        send(images, infos, frame).await;
        let deadline = tokio::time::Instant::now() + Duration::from_secs(2);
        while let Some(map) = next_map(maps, deadline - tokio::time::Instant::now()).await {
            if map.header.stamp == frame.0.header.stamp {
                return map;
            }
        }
    }
    panic!("no FeatureMap for the frame at {:?}", frame.0.header.stamp);
}

#[tokio::test(flavor = "multi_thread")]
async fn orfd_frames_give_one_feature_map_each() {
    farsight_testkit::isolated_dds_domain();
    let Some(frames) = orfd_frames() else {
        return;
    };

    let mut shell: Shell<NoParams> = Shell::start(
        "camera_probe",
        RosArgs::parse(["camera_probe".to_owned()]).unwrap(),
    )
    .unwrap();
    let images = shell
        .publisher::<Image>("/camera/image_raw", qos::sensor_data())
        .unwrap();
    let infos = shell
        .publisher::<CameraInfo>("/camera/camera_info", qos::sensor_data())
        .unwrap();
    let maps = shell
        .subscription::<FeatureMap>("/radio/features", qos::sensor_data())
        .unwrap();
    let diagnostics = shell
        .subscription::<DiagnosticArray>("/diagnostics", qos::default())
        .unwrap();
    let root = repo_root();
    let mut node = Command::new(bin("radio_features"));
    node.current_dir(&root)
        .args(["--ros-args", "--params-file", "params/radio_features.yaml"])
        .stdout(Stdio::null());
    node.env("ORT_DYLIB_PATH", farsight_testkit::onnxruntime_library());
    let _node = StopOnDrop(node.spawn().unwrap());

    // One frame at a time: each gets its own FeatureMap.
    for frame in &frames {
        let map = answer_to(&images, &infos, &maps, frame).await;
        map.validate().unwrap();
        assert_eq!(map.header, frame.0.header);
        assert_eq!(
            (
                map.channels,
                map.height,
                map.width,
                map.stride,
                map.model_id.as_str()
            ),
            (384, 18, 32, 14, "dinov2_vits14")
        );
        // 1280×720 and 448×252 are both 16:9: nothing is cropped, every pixel edge scales by 0.35, so a
        // pixel centre u goes to (u + ½)·0.35 − ½.
        let info = &map.camera_info;
        let k = &frame.1.k;
        let s = 0.35;
        let want = [
            k[0] * s,
            0.0,
            (k[2] + 0.5) * s - 0.5,
            0.0,
            k[4] * s,
            (k[5] + 0.5) * s - 0.5,
            0.0,
            0.0,
            1.0,
        ];
        for (got, want) in info.k.iter().zip(want) {
            assert!(
                (got - want).abs() < 1e-9,
                "K {:?}, expected {want:?}",
                info.k
            );
        }
        for (got, want) in [info.p[0], info.p[2], info.p[5], info.p[6]]
            .into_iter()
            .zip([want[0], want[2], want[4], want[5]])
        {
            assert!((got - want).abs() < 1e-9, "P {:?}", info.p);
        }
        assert_eq!((info.width, info.height), (448, 252));
        assert_eq!(info.header, frame.0.header);
        assert_eq!(
            (info.d.clone(), info.distortion_model.as_str()),
            (frame.1.d.clone(), "plumb_bob")
        );
    }

    // What /diagnostics counts as dropped so far (resends of a frame the model had not taken yet count).
    let dropped_before = {
        let mut newest = None;
        let window = tokio::time::Instant::now() + Duration::from_millis(1500);
        while let Ok(Ok((array, _))) =
            tokio::time::timeout_at(window, diagnostics.async_take()).await
        {
            newest = latency_status(&array)
                .and_then(|s| value(s, "dropped_stale"))
                .or(newest);
        }
        newest.expect("no latency status on /diagnostics after the frames")
    };

    // A burst far faster than the model: the newest frame is answered, stale ones are dropped. The burst's
    // frames are quarter-size copies, so that sending one (a debug-built DDS fragments every byte) takes far
    // less than inferring one (the model input is 448×252 whatever the frame's size).
    for frame in frames.iter().map(quarter_size) {
        send(&images, &infos, &frame).await;
    }
    let newest = frames.last().unwrap().0.header.stamp.clone();
    let mut answered = Vec::new();
    while let Some(map) = next_map(&maps, Duration::from_secs(5)).await {
        answered.push(map.header.stamp);
    }
    assert!(
        answered.len() < frames.len(),
        "a burst of {} frames was queued, not dropped: {answered:?}",
        frames.len()
    );
    if answered.last() != Some(&newest) {
        // Best effort lost the newest frame of the burst; one resend must be answered.
        answer_to(&images, &infos, &maps, frames.last().unwrap()).await;
    }

    // The per-frame latency on /diagnostics, and the burst's stale frames counted there as dropped: frames
    // that arrived while the model was busy were overwritten, whatever the transport lost.
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        let (array, _) = tokio::time::timeout_at(deadline, diagnostics.async_take())
            .await
            .expect("no latency status on /diagnostics counting the burst's dropped frames")
            .unwrap();
        if let Some(status) = latency_status(&array)
            && let Some(ms) = value(status, "latency_ms")
            && value(status, "dropped_stale").is_some_and(|n| n > dropped_before)
        {
            assert!(ms > 0.0 && ms < 60_000.0, "{status:?}");
            break;
        }
    }
}
