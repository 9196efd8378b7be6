//! Subscribes to `features` and logs one line per FeatureMap; malformed ones are logged and skipped.

use farsight_demo::{ListenerParams, describe};
use farsight_msgs::FeatureMap;
use farsight_node::{Shell, qos};
use futures::StreamExt;

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "featuremap_listener",
        |mut shell: Shell<ListenerParams>| async move {
            let hang_after = shell.params.borrow().hang_after;
            let work = shell.work();
            let mut received_maps = 0;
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
                        received_maps += 1;
                        if received_maps == hang_after {
                            tracing::warn!("hanging after {hang_after} FeatureMaps (hang_after)");
                            work.blocking(|| {
                                loop {
                                    std::thread::sleep(std::time::Duration::from_secs(1));
                                }
                            });
                        }
                        match work.blocking(|| describe(&map)) {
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
