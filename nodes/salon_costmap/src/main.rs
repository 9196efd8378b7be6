//! salon_costmap's ROS shell: `/radio/features`, `/lidar/points`, `/imu/data` and `/odom` in;
//! `/salon/costmap` (CostMap, odom) and `/salon/occupancy` (OccupancyGrid mirror) out at `publish_hz` on a
//! wall-clock timer (with `lockstep`, once per FeatureMap), stamped with the newest odometry. One task owns
//! the core; inputs reach it through one channel, so the core needs no lock. Without lockstep everything
//! waiting is taken at once and only the newest scan and FeatureMap of it count (`src/latest.rs`); in
//! lockstep every input counts, in stamp order (`src/reorder.rs`).

use std::time::Duration;

use farsight_msgs::{
    CostMap, FeatureMap,
    diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus, KeyValue},
    nav_msgs::msg::{OccupancyGrid, Odometry},
    sensor_msgs::msg::{Imu, PointCloud2},
};
use farsight_node::{Problems, Shell, qos, system_now_ns};
use futures::StreamExt;
use salon_costmap::latest;
use salon_costmap::reorder::StampOrder;
use salon_costmap::{SalonCostmap, SalonParams, occupancy};
use tokio::sync::mpsc;

const FEATURES: &str = "/radio/features";
const POINTS: &str = "/lidar/points";
const IMU: &str = "/imu/data";
const ODOM: &str = "/odom";
const COSTMAP: &str = "/salon/costmap";
const OCCUPANCY: &str = "/salon/occupancy";

/// Boxed: the messages differ in size by hundreds of bytes, and a channel slot holds the largest.
enum Input {
    Features(Box<FeatureMap>),
    Points(Box<PointCloud2>),
    Imu(Box<Imu>),
    Odom(Box<Odometry>),
}

impl Input {
    /// What a newer input of the same kind supersedes when a backlog builds: a scan or a FeatureMap.
    fn superseded_kind(&self) -> Option<u8> {
        match self {
            Input::Points(_) => Some(0),
            Input::Features(_) => Some(1),
            Input::Imu(_) | Input::Odom(_) => None,
        }
    }

    /// Stamp and rank within a stamp, for lockstep's order: odometry, IMU, LiDAR (features come last).
    fn order(&self) -> (i64, u8) {
        let (stamp, rank) = match self {
            Input::Odom(m) => (&m.header.stamp, 0),
            Input::Imu(m) => (&m.header.stamp, 1),
            Input::Points(m) => (&m.header.stamp, 2),
            Input::Features(m) => (&m.header.stamp, 3),
        };
        (salon_costmap::inputs::stamp_ns(stamp), rank)
    }
}

/// One odometry, IMU or LiDAR message into the core (a FeatureMap goes its own way).
fn take(core: &mut SalonCostmap, problems: &mut Problems, input: Input) {
    match input {
        Input::Points(m) => {
            problems.outcome(POINTS, core.on_points(&m).map(drop));
        }
        Input::Imu(m) => {
            problems.outcome(IMU, core.on_imu(&m).map(drop));
        }
        Input::Odom(m) => {
            problems.outcome(ODOM, core.on_odometry(&m));
        }
        Input::Features(m) => {
            problems.outcome(FEATURES, core.on_features(&m));
        }
    }
}

/// Forwards one subscription into the core's channel, recording its arrivals for /diagnostics.
fn forward<T: farsight_msgs::RosMessage>(
    shell: &mut Shell<SalonParams>,
    topic: &str,
    max_age_ns: i64,
    wrap: fn(Box<T>) -> Input,
    tx: mpsc::Sender<Input>,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let qos = if matches!(topic, IMU | ODOM) {
        qos::sensor_stream()
    } else {
        qos::sensor_data()
    };
    let subscription = shell.subscription::<T>(topic, qos)?;
    let resolved = shell.resolve(topic);
    let diagnostics = shell.diagnostics.clone();
    diagnostics
        .lock()
        .expect("diagnostics")
        .watch_input(&resolved, max_age_ns);
    tokio::spawn(async move {
        let stream = subscription.async_stream();
        futures::pin_mut!(stream);
        while let Some(sample) = stream.next().await {
            if let Some(msg) = farsight_node::received(&diagnostics, &resolved, sample)
                && tx.send(wrap(Box::new(msg))).await.is_err()
            {
                break;
            }
        }
    });
    Ok(())
}

fn status(node: &str, core: &SalonCostmap, dropped_stale: u64, now_ns: i64) -> DiagnosticStatus {
    let kv = |key: &str, value: String| KeyValue {
        key: key.into(),
        value,
    };
    let buffer = core.buffer().len();
    let last = core
        .last_update_ns()
        .map_or("never".to_owned(), |t| format!("{:.3}", t as f64 * 1e-9));
    DiagnosticStatus {
        level: 0,
        name: format!("{node}: gp"),
        message: format!("GP buffer {buffer}/{} samples", core.params().buffer_size),
        hardware_id: node.into(),
        values: vec![
            kv("gp_buffer_size", buffer.to_string()),
            kv("last_update_s", last),
            kv("clusters_fitted", core.centres().is_some().to_string()),
            kv(
                "age_of_last_update_s",
                core.last_update_ns()
                    .map_or("-".into(), |t| format!("{:.3}", (now_ns - t) as f64 * 1e-9)),
            ),
            // How old the map's newest LiDAR and features are: a node falling behind its inputs shows here.
            kv(
                "evidence_age_s",
                core.evidence_ns()
                    .map_or("-".into(), |t| format!("{:.3}", (now_ns - t) as f64 * 1e-9)),
            ),
            kv("dropped_stale", dropped_stale.to_string()),
        ],
    }
}

fn main() -> std::process::ExitCode {
    farsight_node::run(
        "salon_costmap",
        |mut shell: Shell<SalonParams>| async move {
            let work = shell.work();
            let params = shell.params.borrow().clone();
            let mut core = SalonCostmap::new(params.clone());
            let (tx, mut rx) = mpsc::channel::<Input>(256);
            const S: i64 = 1_000_000_000;
            forward(&mut shell, FEATURES, S, Input::Features, tx.clone())?;
            forward(&mut shell, POINTS, S / 2, Input::Points, tx.clone())?;
            forward(&mut shell, IMU, S / 5, Input::Imu, tx.clone())?;
            forward(&mut shell, ODOM, S / 5, Input::Odom, tx)?;
            let costmap = shell.publisher::<CostMap>(COSTMAP, qos::sensor_data())?;
            let grid = shell.publisher::<OccupancyGrid>(OCCUPANCY, qos::sensor_data())?;
            let diagnostics = shell.publisher::<DiagnosticArray>("/diagnostics", qos::default())?;
            let [costmap_topic, grid_topic] = [COSTMAP, OCCUPANCY].map(|t| shell.resolve(t));
            let node = shell.node.fully_qualified_name();
            tracing::info!(
                "publishing {costmap_topic} and {grid_topic} {}",
                if params.lockstep {
                    "once per FeatureMap (lockstep)".to_owned()
                } else {
                    format!("at {} Hz", params.publish_hz)
                }
            );

            let mut timer = tokio::time::interval(Duration::from_secs_f64(1.0 / params.publish_hz));
            // An update slower than the period must not be followed by a burst of catch-up updates.
            timer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            // Scans and FeatureMaps superseded in a backlog (src/latest.rs), for /diagnostics.
            let mut dropped_stale = 0u64;
            let mut report = tokio::time::interval(Duration::from_secs(1));
            let mut problems = Problems::default();
            // Lockstep: the newest FeatureMap stamp published for (a re-sent frame is published once).
            let mut published_frame_ns = i64::MIN;
            let publish = async |core: &mut SalonCostmap| {
                if core.latest_odom_ns().is_none() {
                    return; // no pose yet: the map has no place in odom
                }
                let now = shell.now_ns();
                let map = work.blocking(|| {
                    core.update(now);
                    core.costmap()
                });
                let mirror = occupancy(&map);
                if let Err(e) = costmap.async_publish(map).await {
                    tracing::warn!("{costmap_topic} not published: {e:?}");
                }
                if let Err(e) = grid.async_publish(mirror).await {
                    tracing::warn!("{grid_topic} not published: {e:?}");
                }
                let wall = system_now_ns();
                let mut d = shell.diagnostics.lock().expect("diagnostics");
                d.on_output(&costmap_topic, wall);
                d.on_output(&grid_topic, wall);
            };
            // Lockstep: the step's odometry, IMU and LiDAR wait for the frame's FeatureMap (src/reorder.rs);
            // ten seconds of them at most.
            let mut held = StampOrder::new(2000);
            loop {
                tokio::select! {
                    Some(input) = rx.recv() => {
                        if !params.lockstep {
                            let mut batch = vec![input];
                            while let Ok(more) = rx.try_recv() {
                                batch.push(more);
                            }
                            dropped_stale += latest::keep_newest(&mut batch, Input::superseded_kind) as u64;
                            for input in batch {
                                take(&mut core, &mut problems, input);
                            }
                            continue;
                        }
                        let Input::Features(m) = input else {
                            let (stamp, rank) = input.order();
                            for early in held.push(stamp, rank, input) {
                                take(&mut core, &mut problems, early);
                            }
                            continue;
                        };
                        let stamp = salon_costmap::inputs::stamp_ns(&m.header.stamp);
                        if stamp > published_frame_ns {
                            for input in held.through(stamp) {
                                take(&mut core, &mut problems, input);
                            }
                            // Once per frame: viking_sim re-sends a frame it waits long for, and the same
                            // features twice would weigh twice in the k-means sample.
                            if problems.outcome(FEATURES, core.on_features(&m)).is_some() {
                                published_frame_ns = stamp;
                                publish(&mut core).await;
                            }
                        }
                    }
                    _ = timer.tick(), if !params.lockstep => publish(&mut core).await,
                    _ = report.tick() => {
                        let array = DiagnosticArray {
                            header: Default::default(),
                            status: vec![status(&node, &core, dropped_stale, shell.now_ns())],
                        };
                        if let Err(e) = diagnostics.async_publish(array).await {
                            tracing::debug!("GP diagnostics not published: {e:?}");
                        }
                    }
                }
            }
        },
    )
}
