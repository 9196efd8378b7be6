//! affordance_head's ROS shell: FeatureMaps from `/radio/features` in, `/affordance/heading_scores` and
//! `/affordance/heatmap` out. The newest FeatureMap wins: one waiting slot, overwritten by each arrival, so a
//! decoder slower than the features drops stale frames instead of queueing them.

use std::collections::VecDeque;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use affordance_head::{AffordanceHead, HeadParams, OrtDecoder};
use farsight_msgs::{
    FeatureMap, HeadingScores,
    diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus, KeyValue},
    sensor_msgs::msg::Image,
};
use farsight_node::{Shell, qos, system_now_ns};
use futures::StreamExt;
use tokio::sync::Notify;

const FEATURES: &str = "/radio/features";
const SCORES: &str = "/affordance/heading_scores";
const HEATMAP: &str = "/affordance/heatmap";

/// Per-frame latency (FeatureMap taken → both outputs published) and frame counts, for `/diagnostics`.
#[derive(Default)]
struct Latency {
    recent_ms: VecDeque<f64>,
    published: u64,
    skipped: u64,
    dropped: u64,
}

impl Latency {
    const WINDOW: usize = 50;

    fn record(&mut self, ms: f64) {
        if self.recent_ms.len() == Self::WINDOW {
            self.recent_ms.pop_front();
        }
        self.recent_ms.push_back(ms);
        self.published += 1;
    }

    fn status(&self, node: &str) -> DiagnosticStatus {
        let n = self.recent_ms.len().max(1) as f64;
        let mean = self.recent_ms.iter().sum::<f64>() / n;
        let max = self.recent_ms.iter().copied().fold(0.0, f64::max);
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        DiagnosticStatus {
            level: 0,
            name: format!("{node}: latency"),
            message: format!(
                "{mean:.1} ms per frame (mean of the last {})",
                self.recent_ms.len()
            ),
            hardware_id: node.into(),
            values: vec![
                kv("latency_mean_ms", format!("{mean:.2}")),
                kv("latency_max_ms", format!("{max:.2}")),
                kv(
                    "latency_last_ms",
                    format!("{:.2}", self.recent_ms.back().unwrap_or(&0.0)),
                ),
                kv("frames_published", self.published.to_string()),
                kv("frames_skipped_bad_input", self.skipped.to_string()),
                kv("frames_dropped_stale", self.dropped.to_string()),
            ],
        }
    }
}

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "affordance_head",
        |mut shell: Shell<HeadParams>| async move {
            let work = shell.work();
            let params = shell.params.borrow().clone();
            let decoder = tokio::task::block_in_place(|| {
                OrtDecoder::load(
                    Path::new(&params.decoder_path),
                    params.threads as usize,
                    &params.onnxruntime_library,
                )
            })?;
            if decoder.is_untrained() {
                tracing::warn!(
                    "decoder {} is the UNTRAINED placeholder: its heading scores carry no affordance",
                    params.decoder_path
                );
            }
            let mut head = AffordanceHead::new(&params, decoder);
            let features = shell.subscription::<FeatureMap>(FEATURES, qos::sensor_data())?;
            let scores = shell.publisher::<HeadingScores>(SCORES, qos::default())?;
            let heatmap = shell.publisher::<Image>(HEATMAP, qos::sensor_data())?;
            let diagnostics = shell.publisher::<DiagnosticArray>("/diagnostics", qos::default())?;
            let [features_topic, scores_topic, heatmap_topic] =
                [FEATURES, SCORES, HEATMAP].map(|t| shell.resolve(t));
            shell
                .diagnostics
                .lock()
                .expect("diagnostics")
                .watch_input(&features_topic, 1_000_000_000);
            tracing::info!(
                "decoder {} loaded; listening on {features_topic}",
                params.decoder_path
            );

            let latency = Arc::new(Mutex::new(Latency::default()));
            let node = shell.node.fully_qualified_name();
            let status = latency.clone();
            tokio::spawn(async move {
                let mut tick = tokio::time::interval(Duration::from_secs(1));
                loop {
                    tick.tick().await;
                    let array = DiagnosticArray {
                        header: Default::default(),
                        status: vec![status.lock().expect("latency").status(&node)],
                    };
                    if let Err(e) = diagnostics.async_publish(array).await {
                        tracing::debug!("latency diagnostics not published: {e:?}");
                    }
                }
            });

            let slot: Arc<Mutex<Option<FeatureMap>>> = Arc::default();
            let arrived = Arc::new(Notify::new());
            let (reader_slot, reader_arrived, reader_latency) =
                (slot.clone(), arrived.clone(), latency.clone());
            let reader_diagnostics = shell.diagnostics.clone();
            let reader_topic = features_topic.clone();
            tokio::spawn(async move {
                let stream = features.async_stream();
                futures::pin_mut!(stream);
                while let Some(sample) = stream.next().await {
                    let Some(map) =
                        farsight_node::received(&reader_diagnostics, &reader_topic, sample)
                    else {
                        continue;
                    };
                    if reader_slot.lock().expect("slot").replace(map).is_some() {
                        reader_latency.lock().expect("latency").dropped += 1;
                    }
                    reader_arrived.notify_one();
                }
            });

            let mut last_problem = String::new();
            loop {
                arrived.notified().await;
                let Some(map) = slot.lock().expect("slot").take() else {
                    continue;
                };
                let started = Instant::now();
                match work.blocking(|| head.on_features(&map)) {
                    Ok(out) => {
                        last_problem.clear();
                        if let Err(e) = scores.async_publish(out.scores).await {
                            tracing::warn!("{scores_topic} not published: {e:?}");
                        }
                        if let Err(e) = heatmap.async_publish(out.heatmap).await {
                            tracing::warn!("{heatmap_topic} not published: {e:?}");
                        }
                        let now = system_now_ns();
                        let mut d = shell.diagnostics.lock().expect("diagnostics");
                        d.on_output(&scores_topic, now);
                        d.on_output(&heatmap_topic, now);
                        latency
                            .lock()
                            .expect("latency")
                            .record(started.elapsed().as_secs_f64() * 1e3);
                    }
                    Err(e) => {
                        latency.lock().expect("latency").skipped += 1;
                        // One warning per kind of problem, not one per frame of a stream that keeps it.
                        let problem = e.to_string();
                        if problem != last_problem {
                            tracing::warn!("skipped a FeatureMap on {features_topic}: {problem}");
                            last_problem = problem;
                        } else {
                            tracing::debug!("skipped a FeatureMap on {features_topic}: {problem}");
                        }
                    }
                }
            }
        },
    )
}
