//! viking_sim's ROS shell: publishes the simulated Viking's sensors on the real drivers' topics and drives it
//! from `/viking/cmd`, in real time, faster than real time, or in lockstep with the graph.

use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use farsight_msgs::{
    CostMap,
    ackermann_msgs::msg::AckermannDriveStamped,
    geometry_msgs::msg::PoseStamped,
    nav_msgs::msg::Odometry,
    rosgraph_msgs::msg::Clock,
    sensor_msgs::msg::{CameraInfo, Image, Imu, NavSatFix, PointCloud2},
};
use farsight_node::{Diagnostics, Shell, qos, system_now_ns};
use farsight_vehicle::EventKind;
use ros2_client::{Publisher, Subscription};
use viking_sim::{Output, Scenario, Sim, SimEvent, SimParams, messages};

struct Publishers {
    clock: Publisher<Clock>,
    imu: Publisher<Imu>,
    odom: Publisher<Odometry>,
    gps: Publisher<NavSatFix>,
    image: Publisher<Image>,
    info: Publisher<CameraInfo>,
    lidar: Publisher<PointCloud2>,
    true_costmap: Publisher<CostMap>,
}

impl Publishers {
    fn new(shell: &mut Shell<SimParams>) -> Result<Self, farsight_node::ShellError> {
        Ok(Self {
            clock: shell.publisher("/clock", qos::sensor_data())?,
            // Faster than real time, a step's ten IMU samples leave within a millisecond: a writer history
            // of five would lose half of them before they are sent.
            imu: shell.publisher("/imu/data", qos::sensor_stream())?,
            odom: shell.publisher("/odom", qos::sensor_stream())?,
            gps: shell.publisher("/gps/fix", qos::sensor_data())?,
            image: shell.publisher("/camera/image_raw", qos::sensor_data())?,
            info: shell.publisher("/camera/camera_info", qos::sensor_data())?,
            lidar: shell.publisher("/lidar/points", qos::sensor_data())?,
            true_costmap: shell.publisher("/oracle/costmap", qos::sensor_data())?,
        })
    }

    /// Publishes one output and returns its topic. A sample the transport refuses (reliable send window full,
    /// which sensor-data QoS never is) is dropped: the next one is due within milliseconds.
    async fn publish(&self, output: Output) -> &'static str {
        let (topic, sent) = match output {
            Output::Clock(m) => ("/clock", self.clock.async_publish(m).await.is_ok()),
            Output::Imu(m) => ("/imu/data", self.imu.async_publish(m).await.is_ok()),
            Output::Odometry(m) => ("/odom", self.odom.async_publish(*m).await.is_ok()),
            Output::Gps(m) => ("/gps/fix", self.gps.async_publish(m).await.is_ok()),
            Output::Camera(image, info) => {
                let info_sent = self.info.async_publish(info).await.is_ok();
                (
                    "/camera/image_raw",
                    self.image.async_publish(image).await.is_ok() && info_sent,
                )
            }
            Output::Lidar(m) => ("/lidar/points", self.lidar.async_publish(m).await.is_ok()),
            Output::TrueCostMap(m) => (
                "/oracle/costmap",
                self.true_costmap.async_publish(*m).await.is_ok(),
            ),
        };
        if !sent {
            tracing::debug!("a sample on {topic} was not sent");
        }
        topic
    }
}

fn log(event: SimEvent) {
    match event {
        SimEvent::Vehicle(e) => match e.kind {
            EventKind::WatchdogTripped => {
                tracing::info!("no command for 0.25 s: braking to a stop")
            }
            EventKind::EnteredLethal(why) => tracing::warn!("entered lethal ground: {why:?}"),
            EventKind::MapEdge => tracing::warn!("stopped at the map edge"),
            _ => {}
        },
        SimEvent::Intervention(i) => tracing::warn!(
            "intervention ({:?}) at ({:.1}, {:.1}); the operator puts the vehicle at ({:.1}, {:.1}), {:.0} s lost",
            i.reason,
            i.position[0],
            i.position[1],
            i.reset_to.x,
            i.reset_to.y,
            i.lost_s
        ),
        SimEvent::EpisodeFinished(outcome, files) => {
            tracing::info!("episode over ({outcome:?}); report {}", files[0].display())
        }
        SimEvent::EpisodeFailed(e) => tracing::error!("{e}"),
    }
}

/// `/viking/cmd` as the bridge reads it: each command is counted on /diagnostics, an undecodable one is
/// reported there and skipped.
struct Commands {
    subscription: Subscription<AckermannDriveStamped>,
    topic: String,
    diagnostics: Arc<Mutex<Diagnostics>>,
}

impl Commands {
    fn decoded<Info, E: std::fmt::Debug>(
        &self,
        sample: Result<(AckermannDriveStamped, Info), E>,
    ) -> Option<AckermannDriveStamped> {
        farsight_node::received(&self.diagnostics, &self.topic, sample)
    }
}

fn apply(sim: &mut Sim, cmd: &AckermannDriveStamped) {
    if let Err(e) = sim.command(cmd) {
        tracing::warn!("{e}");
    }
}

/// How often a lockstep frame is sent again while its answer is missing (the frame or the answer may have
/// been lost, or the graph is still starting).
const RESEND: Duration = Duration::from_millis(500);

/// Lockstep: waits (wall time) for the graph's answer to `frame`: a command stamped at or after it, applied
/// at the frame's time. Older commands (answers to frames sent again) are dropped, so what the vehicle does
/// depends only on the answers, never on when they arrived. Without an answer within `timeout` the world
/// goes on (and the watchdog stops the vehicle). The frame is sent again now and then, and so is the goal
/// (`goal`): a node that starts while the world waits has not seen it. Whether it was answered.
async fn await_answer(
    sim: &mut Sim,
    publishers: &Publishers,
    commands: &Commands,
    frame: &Output,
    goal: Option<(&Publisher<PoseStamped>, PoseStamped)>,
    timeout: Duration,
) -> bool {
    let Output::Camera(image, _) = frame else {
        return false;
    };
    let frame_ns = farsight_msgs::ns_of_time(&image.header.stamp);
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let resend = (tokio::time::Instant::now() + RESEND).min(deadline);
        match tokio::time::timeout_at(resend, commands.subscription.async_take()).await {
            Ok(sample) => {
                if let Some(cmd) = commands.decoded(sample)
                    && i64::from(cmd.header.stamp.sec) * 1_000_000_000
                        + i64::from(cmd.header.stamp.nanosec)
                        >= frame_ns
                {
                    apply(sim, &cmd);
                    return true;
                }
            }
            Err(_) if tokio::time::Instant::now() >= deadline => {
                tracing::warn!(
                    "lockstep: no answer to the frame at {:.2} s within {timeout:?}; advancing without one",
                    frame_ns as f64 * 1e-9
                );
                return false;
            }
            Err(_) => {
                publishers.publish(frame.clone()).await;
                if let Some((publisher, pose)) = &goal
                    && let Err(e) = publisher.async_publish(pose.clone()).await
                {
                    tracing::warn!("/goal_pose not published: {e:?}");
                }
            }
        }
    }
}

/// Lockstep: the world starts once the graph is there, so that no node misses the first step's messages
/// (they are not sent again) and every drive starts alike: when `/viking/cmd` has a publisher and the
/// subscribers of every sensor topic have not changed for `SETTLED`, or after `timeout` in any case.
async fn await_graph(
    publishers: &Publishers,
    commands: &Commands,
    node: &ros2_client::Node,
    timeout: Duration,
) {
    const SETTLED: Duration = Duration::from_secs(2);
    let p = publishers;
    let counts = || {
        [
            p.clock.get_subscription_count(node),
            p.imu.get_subscription_count(node),
            p.odom.get_subscription_count(node),
            p.image.get_subscription_count(node),
            p.info.get_subscription_count(node),
            p.lidar.get_subscription_count(node),
            commands.subscription.get_publisher_count(node),
        ]
    };
    let started = Instant::now();
    // Counted only after a first sleep: the node learns of its own reader a moment after creating it.
    let (mut last, mut since) = (None, Instant::now());
    loop {
        tokio::time::sleep(Duration::from_millis(100)).await;
        let now = counts();
        if last != Some(now) {
            (last, since) = (Some(now), Instant::now());
        }
        if now[6] > 0 && since.elapsed() >= SETTLED {
            tracing::info!(
                "lockstep: the graph is up (subscribers of /clock, /imu/data, /odom, /camera/image_raw, \
                 /camera/camera_info, /lidar/points: {:?}); the world starts",
                &now[..6]
            );
            return;
        }
        if started.elapsed() >= timeout {
            tracing::warn!(
                "lockstep: no settled graph within {timeout:?} (/viking/cmd publishers {}); starting anyway",
                now[6]
            );
            return;
        }
    }
}

fn main() -> std::process::ExitCode {
    farsight_node::run("viking_sim", |mut shell: Shell<SimParams>| async move {
        let params = shell.params.borrow().clone();
        let scenario = tokio::task::block_in_place(|| {
            if params.course.is_empty() {
                Scenario::procedural(params.world_seed as u64)
            } else {
                Scenario::course(Path::new(&params.course))
            }
        })?;
        let mut sim = Sim::new(&params, &scenario)?;
        let publishers = Publishers::new(&mut shell)?;
        // A course's goal, as the operator would give it: latched, and repeated every second for volatile
        // readers (as Nav2's) that start later.
        let goal_publisher = shell.publisher::<PoseStamped>("/goal_pose", qos::latched())?;
        let mut goal_due = Instant::now();
        let commands = Commands {
            subscription: shell
                .subscription::<AckermannDriveStamped>("/viking/cmd", qos::commands())?,
            topic: shell.resolve("/viking/cmd"),
            diagnostics: shell.diagnostics.clone(),
        };
        // Evaluation only: the cost map's agreement with the true cost goes into the episode report.
        let costmaps = shell.subscription::<CostMap>("/salon/costmap", qos::sensor_data())?;
        let costmap_topic = shell.resolve("/salon/costmap");
        let lockstep = params.time_mode == "lockstep";
        let pace = match params.time_mode.as_str() {
            "realtime" => Some(1.0),
            "fast" if params.speed_factor > 0.0 => Some(params.speed_factor),
            _ => None,
        };
        tracing::info!(
            "{} ({:.0}×{:.0} m), start ({:.1}, {:.1}), {}, {} mode",
            scenario
                .course
                .as_ref()
                .map_or(format!("world {}", params.world_seed), |c| format!(
                    "course {}",
                    c.name
                )),
            scenario.world.heights.size_m()[0],
            scenario.world.heights.size_m()[1],
            scenario.start.x,
            scenario.start.y,
            scenario.goal.map_or("no goal".to_owned(), |[x, y]| format!(
                "goal ({x:.1}, {y:.1})"
            )),
            params.time_mode
        );
        if lockstep {
            let timeout = Duration::from_secs_f64(params.lockstep_timeout_s);
            await_graph(&publishers, &commands, &shell.node, timeout).await;
        }
        let started = Instant::now();
        loop {
            let outputs = tokio::task::block_in_place(|| sim.outputs());
            let sent = Instant::now();
            let frame = outputs
                .iter()
                .find(|o| matches!(o, Output::Camera(..)))
                .filter(|_| lockstep)
                .cloned();
            for output in outputs {
                let topic = publishers.publish(output).await;
                shell
                    .diagnostics
                    .lock()
                    .expect("diagnostics")
                    .on_output(topic, system_now_ns());
            }
            if let Some(goal) = scenario.goal.filter(|_| Instant::now() >= goal_due) {
                goal_due = Instant::now() + Duration::from_secs(1);
                if let Err(e) = goal_publisher
                    .async_publish(messages::goal_pose(goal, sim.time()))
                    .await
                {
                    tracing::warn!("/goal_pose not published: {e:?}");
                }
            }
            while let Some(sample) = costmaps.take().transpose() {
                if let Some(map) =
                    farsight_node::received(&shell.diagnostics, &costmap_topic, sample)
                {
                    sim.observe_costmap(&map);
                }
            }
            // In lockstep, commands count only as answers to frames (below).
            while !lockstep && let Some(sample) = commands.subscription.take().transpose() {
                if let Some(cmd) = commands.decoded(sample) {
                    apply(&mut sim, &cmd);
                }
            }
            if let Some(frame) = frame {
                let timeout = Duration::from_secs_f64(params.lockstep_timeout_s);
                let goal = scenario
                    .goal
                    .map(|goal| (&goal_publisher, messages::goal_pose(goal, sim.time())));
                if await_answer(&mut sim, &publishers, &commands, &frame, goal, timeout).await {
                    sim.observe_answer(sent.elapsed());
                }
            }
            for event in sim.advance() {
                let over = matches!(event, SimEvent::EpisodeFinished(..));
                log(event);
                if over && params.exit_after_episode {
                    return Ok(());
                }
            }
            match pace.map(|factor| started + sim.time().div_f64(factor)) {
                Some(due) if Instant::now() < due => tokio::time::sleep_until(due.into()).await,
                // Unpaced, or behind its pace: nothing to wait for, so it yields, or this task would never
                // give SIGINT a turn.
                _ => tokio::task::yield_now().await,
            }
        }
    })
}
