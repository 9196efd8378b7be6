//! radio_features' ROS shell: camera images in, FeatureMaps out on `/radio/features`.
//!
//! Latest frame wins: the subscriptions overwrite a one-frame slot and the model takes whatever is newest
//! when it is free, so when inference is slower than the camera stale frames are dropped, never queued.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use farsight_msgs::{
    FeatureMap,
    diagnostic_msgs::msg::DiagnosticArray,
    sensor_msgs::msg::{CameraInfo, CompressedImage, Image},
};
use farsight_node::{Problems, Shell, qos, system_now_ns};
use radio_features::{Input, Latency, RadioFeatures, RadioParams};
use ros2_client::{Publisher, Subscription};
use tokio::sync::Notify;

const IMAGE: &str = "/camera/image_raw";
const COMPRESSED: &str = "/camera/image_raw/compressed";
const INFO: &str = "/camera/camera_info";
const FEATURES: &str = "/radio/features";
/// Problems keys: a frame the model could not take, and features sent without intrinsics.
const FRAMES: &str = "frames";
const INTRINSICS: &str = "intrinsics";

/// The newest frame not yet taken by the model, with when it was received.
#[derive(Default)]
struct Slot {
    frame: Mutex<Option<(Input, Instant)>>,
    ready: Notify,
}

impl Slot {
    fn put(&self, input: Input, latency: &Mutex<Latency>) {
        let stale = self
            .frame
            .lock()
            .expect("slot")
            .replace((input, Instant::now()));
        if stale.is_some() {
            latency.lock().expect("latency").dropped();
        }
        self.ready.notify_one();
    }
}

/// Receives one camera topic into the slot, counting it on /diagnostics.
async fn feed<T: 'static + serde::de::DeserializeOwned>(
    sub: Subscription<T>,
    topic: String,
    slot: Arc<Slot>,
    latency: Arc<Mutex<Latency>>,
    diagnostics: Arc<Mutex<farsight_node::Diagnostics>>,
    wrap: fn(T) -> Input,
) {
    loop {
        if let Some(msg) = farsight_node::received(&diagnostics, &topic, sub.async_take().await) {
            slot.put(wrap(msg), &latency);
        }
    }
}

/// Logs a warning when `message` is new for its kind, else at debug level: one warning per change of
/// problem, not one per frame, and one problem kept per kind however many image sizes come.
fn warn_on_change(problems: &mut Problems, kind: &str, message: String) {
    if problems.report(kind, &message) {
        tracing::warn!("{message}");
    } else {
        tracing::debug!("{message}");
    }
}

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "radio_features",
        |mut shell: Shell<RadioParams>| async move {
            let work = shell.work();
            let params = shell.params.borrow().clone();
            let mut core = tokio::task::block_in_place(|| RadioFeatures::new(params.clone()))?;
            tracing::info!(
                "{} ({}) at {}×{}, {} threads, providers {:?}",
                params.model_id,
                params.model_path,
                params.input_width,
                params.input_height,
                params.threads,
                params.execution_providers
            );
            let publisher: Publisher<FeatureMap> = shell.publisher(FEATURES, qos::sensor_data())?;
            let latency_out: Publisher<DiagnosticArray> =
                shell.publisher("/diagnostics", qos::default())?;
            let images = shell.subscription::<Image>(IMAGE, qos::sensor_data())?;
            let compressed =
                shell.subscription::<CompressedImage>(COMPRESSED, qos::sensor_data())?;
            let infos = shell.subscription::<CameraInfo>(INFO, qos::sensor_data())?;
            let [image_topic, compressed_topic, info_topic, features_topic] =
                [IMAGE, COMPRESSED, INFO, FEATURES].map(|t| shell.resolve(t));
            let diagnostics = shell.diagnostics.clone();
            diagnostics
                .lock()
                .expect("diagnostics")
                .watch_input(&info_topic, 5_000_000_000);

            let slot = Arc::new(Slot::default());
            let latency = Arc::new(Mutex::new(Latency::default()));
            tokio::spawn(feed(
                images,
                image_topic,
                slot.clone(),
                latency.clone(),
                diagnostics.clone(),
                Input::Raw,
            ));
            tokio::spawn(feed(
                compressed,
                compressed_topic,
                slot.clone(),
                latency.clone(),
                diagnostics.clone(),
                Input::Compressed,
            ));
            let node = shell.node.fully_qualified_name();
            let report = latency.clone();
            tokio::spawn(async move {
                let mut tick = tokio::time::interval(Duration::from_secs(1));
                loop {
                    tick.tick().await;
                    let status = vec![report.lock().expect("latency").report(&node)];
                    let now = system_now_ns();
                    let header = farsight_msgs::std_msgs::msg::Header {
                        stamp: farsight_msgs::time_of_ns(now),
                        frame_id: String::new(),
                    };
                    if let Err(e) = latency_out
                        .async_publish(DiagnosticArray { header, status })
                        .await
                    {
                        tracing::debug!("latency not published: {e:?}");
                    }
                }
            });

            let mut problems = Problems::default();
            loop {
                tokio::select! {
                    info = infos.async_take() => {
                        if let Some(info) = farsight_node::received(&diagnostics, &info_topic, info) {
                            core.on_camera_info(info);
                        }
                    }
                    _ = slot.ready.notified() => {
                        let Some((input, received)) = slot.frame.lock().expect("slot").take() else {
                            continue;
                        };
                        // CameraInfos that came while the model was busy belong to this frame or earlier ones.
                        while let Some(sample) = infos.take().transpose() {
                            if let Some(info) = farsight_node::received(&diagnostics, &info_topic, sample) {
                                core.on_camera_info(info);
                            }
                        }
                        match work.blocking(|| core.process(&input)) {
                            Ok(done) => {
                                problems.clear(FRAMES);
                                match done.uncalibrated {
                                    Some(why) => warn_on_change(&mut problems, INTRINSICS, format!("features without intrinsics: {why}")),
                                    None => problems.clear(INTRINSICS),
                                }
                                if let Err(e) = publisher.async_publish(done.map).await {
                                    tracing::warn!("FeatureMap not sent: {e:?}");
                                }
                                diagnostics.lock().expect("diagnostics").on_output(&features_topic, system_now_ns());
                                latency
                                    .lock()
                                    .expect("latency")
                                    .record(done.timing, received.elapsed().as_secs_f64());
                            }
                            Err(e) => warn_on_change(&mut problems, FRAMES, e.to_string()),
                        }
                    }
                }
            }
        },
    )
}
