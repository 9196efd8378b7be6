//! oracle_frontiers' ROS shell (evaluation only): `/odom`, `/camera/camera_info` and `/camera/image_raw` in,
//! the true frontiers of each frame out on `/oracle/heading_scores`, the layout affordance_head publishes on
//! `/affordance/heading_scores`, so frontier_selector can be remapped onto it. The course's world is built
//! once, before anything is subscribed.

use std::path::Path;
use std::time::Instant;

use farsight_msgs::HeadingScores;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_node::{Problems, Shell, qos, system_now_ns};
use futures::StreamExt;
use oracle_frontiers::{OracleFrontiers, OracleParams, TrueMap};

const ODOM: &str = "/odom";
const CAMERA_INFO: &str = "/camera/camera_info";
const IMAGE: &str = "/camera/image_raw";
const SCORES: &str = "/oracle/heading_scores";
/// The problems key of frames that got no answer (their pose, or no true labels there).
const FRAMES: &str = "frames";
/// Odometry comes at 50 Hz, frames at 10 Hz; a second without either is a stalled source.
const INPUT_MAX_AGE_NS: i64 = 1_000_000_000;

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "oracle_frontiers",
        |mut shell: Shell<OracleParams>| async move {
            let work = shell.work();
            let params = shell.params.borrow().clone();
            let started = Instant::now();
            let truth =
                tokio::task::block_in_place(|| TrueMap::of_course(Path::new(&params.course)))?;
            tracing::info!(
                "true map of {} ready in {:.1} s",
                params.course,
                started.elapsed().as_secs_f64()
            );
            let mut core = OracleFrontiers::new(&params, truth);
            let odom = shell.subscription::<Odometry>(ODOM, qos::sensor_data())?;
            let info = shell.subscription::<CameraInfo>(CAMERA_INFO, qos::sensor_data())?;
            let image = shell.subscription::<Image>(IMAGE, qos::sensor_data())?;
            let scores = shell.publisher::<HeadingScores>(SCORES, qos::default())?;
            let [odom_topic, info_topic, image_topic, scores_topic] =
                [ODOM, CAMERA_INFO, IMAGE, SCORES].map(|t| shell.resolve(t));
            {
                let mut d = shell.diagnostics.lock().expect("diagnostics");
                for topic in [&odom_topic, &info_topic, &image_topic] {
                    d.watch_input(topic, INPUT_MAX_AGE_NS);
                }
            }
            tracing::info!("listening on {odom_topic}, {info_topic}, {image_topic}");

            let (odom, info, image) = (
                odom.async_stream(),
                info.async_stream(),
                image.async_stream(),
            );
            futures::pin_mut!(odom, info, image);
            let mut problems = Problems::default();
            loop {
                tokio::select! {
                    Some(sample) = odom.next() => {
                        let Some(msg) = farsight_node::received(&shell.diagnostics, &odom_topic, sample) else { continue };
                        problems.outcome(&odom_topic, core.on_odometry(&msg));
                    }
                    Some(sample) = info.next() => {
                        let Some(msg) = farsight_node::received(&shell.diagnostics, &info_topic, sample) else { continue };
                        problems.outcome(&info_topic, core.on_camera_info(&msg));
                    }
                    Some(sample) = image.next() => {
                        let Some(msg) = farsight_node::received(&shell.diagnostics, &image_topic, sample) else { continue };
                        problems.outcome(&image_topic, core.on_image(&msg));
                    }
                    else => return Ok(()),
                }
                // A frame is answered on its image or on the odometry that completes its pose.
                let started = Instant::now();
                match work.blocking(|| core.answer()) {
                    Some(Ok(out)) => {
                        problems.clear(FRAMES);
                        tracing::debug!(
                            "true frontiers in {:.1} ms",
                            started.elapsed().as_secs_f64() * 1e3
                        );
                        if let Err(e) = scores.async_publish(out).await {
                            tracing::warn!("{scores_topic} not published: {e:?}");
                        }
                        shell
                            .diagnostics
                            .lock()
                            .expect("diagnostics")
                            .on_output(&scores_topic, system_now_ns());
                    }
                    Some(Err(e)) => {
                        let problem = e.to_string();
                        if problems.report(FRAMES, &problem) {
                            tracing::warn!("a frame on {image_topic} got no scores: {problem}");
                        } else {
                            tracing::debug!("a frame on {image_topic} got no scores: {problem}");
                        }
                    }
                    None => {}
                }
            }
        },
    )
}
