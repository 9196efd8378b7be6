//! Publishes a FeatureMap pattern on `features` at `rate_hz` (the demo's stand-in for radio_features).

use std::time::Duration;

use farsight_demo::{TalkerParams, demo_features};
use farsight_msgs::FeatureMap;
use farsight_node::{Shell, qos};

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "featuremap_talker",
        |mut shell: Shell<TalkerParams>| async move {
            let publisher = shell.publisher::<FeatureMap>("features", qos::sensor_data())?;
            let topic = shell.resolve("features");
            tracing::info!("publishing on {topic}");
            let mut seq = 0u64;
            loop {
                let params = shell.params.borrow().clone();
                let map = demo_features(&params, shell.header("camera_optical"), seq);
                if let Err(e) = publisher.async_publish(map).await {
                    tracing::warn!("FeatureMap #{seq} not sent: {e:?}");
                }
                shell
                    .diagnostics
                    .lock()
                    .expect("diagnostics")
                    .on_output(&topic, farsight_node::system_now_ns());
                seq += 1;
                tokio::time::sleep(Duration::from_secs_f64(1.0 / params.rate_hz)).await;
            }
        },
    )
}
