//! Subscribes to `features` and logs one line per FeatureMap; malformed ones are logged and skipped.

use farsight_demo::describe;
use farsight_msgs::FeatureMap;
use farsight_node::{NoParams, Shell, qos};
use futures::StreamExt;

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "featuremap_listener",
        |mut shell: Shell<NoParams>| async move {
            let subscription = shell.subscription::<FeatureMap>("features", qos::sensor_data())?;
            let topic = shell.resolve("features");
            shell
                .diagnostics
                .lock()
                .expect("diagnostics")
                .watch_input(&topic, 1_000_000_000);
            tracing::info!("listening on {topic}");
            let stream = subscription.async_stream();
            futures::pin_mut!(stream);
            while let Some(received) = stream.next().await {
                match received {
                    Ok((map, _)) => {
                        shell
                            .diagnostics
                            .lock()
                            .expect("diagnostics")
                            .on_input(&topic, farsight_node::system_now_ns());
                        match describe(&map) {
                            Ok(line) => tracing::info!("{line}"),
                            Err(why) => tracing::warn!("dropped a FeatureMap on {topic}: {why}"),
                        }
                    }
                    Err(e) => tracing::warn!("undecodable message on {topic}: {e:?}"),
                }
            }
            Ok(())
        },
    )
}
