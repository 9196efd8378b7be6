//! mppi_controller's ROS shell: `/odom`, `/salon/costmap` and `/frontier/waypoint` in; `/viking/cmd` at
//! `control_hz` (wall-clock timer, stamped with ROS time) — or, with `lockstep`, once per camera frame,
//! stamped with it — and `/mppi/path` out; the controller's state on `/diagnostics` once a second.

use std::sync::atomic::{AtomicI64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use farsight_msgs::{
    CostMap,
    ackermann_msgs::msg::AckermannDriveStamped,
    diagnostic_msgs::msg::DiagnosticArray,
    geometry_msgs::msg::PoseStamped,
    nav_msgs::msg::{Odometry, Path},
};
use farsight_node::{Shell, qos, system_now_ns};
use futures::StreamExt;
use mppi_controller::{
    Controller, Input, InputError, MppiParams, Status, StopReason, stop_command,
};
use ros2_client::Subscription;
use tokio::sync::Notify;

const ODOM: &str = "/odom";
const COSTMAP: &str = "/salon/costmap";
const WAYPOINT: &str = "/frontier/waypoint";
const CMD: &str = "/viking/cmd";
const PATH: &str = "/mppi/path";

/// Forwards every message of `subscription` into the controller; a rejected message is one warning per
/// kind of problem (not one per message of a stream that keeps it), never a panic.
fn spawn_reader<T: farsight_msgs::RosMessage>(
    subscription: Subscription<T>,
    topic: String,
    controller: Arc<Mutex<Controller>>,
    diagnostics: Arc<Mutex<farsight_node::Diagnostics>>,
    accept: fn(&mut Controller, &T, i64) -> Result<(), InputError>,
    arrived: Arc<Notify>,
) {
    tokio::spawn(async move {
        let stream = subscription.async_stream();
        futures::pin_mut!(stream);
        let mut last_problem = String::new();
        while let Some(sample) = stream.next().await {
            let Some(msg) = farsight_node::received(&diagnostics, &topic, sample) else {
                continue;
            };
            let outcome = accept(
                &mut controller.lock().expect("controller"),
                &msg,
                system_now_ns(),
            )
            .map_err(|e| e.to_string());
            arrived.notify_one();
            match outcome {
                Ok(()) => last_problem.clear(),
                Err(problem) if problem != last_problem => {
                    tracing::warn!("rejected a message on {topic}: {problem}");
                    last_problem = problem;
                }
                Err(problem) => tracing::debug!("rejected a message on {topic}: {problem}"),
            }
        }
    });
}

fn main() -> std::process::ExitCode {
    farsight_node::run_with_shutdown(
        "mppi_controller",
        |mut shell: Shell<MppiParams>, mut shutdown| async move {
            let work = shell.work();
            let params = shell.params.borrow().clone();
            let controller = Arc::new(Mutex::new(Controller::new(&params)));
            let odom = shell.subscription::<Odometry>(ODOM, qos::sensor_data())?;
            // Best effort takes a reliable publisher's samples as well.
            let costmap = shell.subscription::<CostMap>(COSTMAP, qos::sensor_data())?;
            let waypoint = shell.subscription::<PoseStamped>(WAYPOINT, qos::commands())?;
            let cmd = shell.publisher::<AckermannDriveStamped>(CMD, qos::commands())?;
            // A panic must not leave the vehicle to the bridge's watchdog alone either: the last words are
            // a stop, on a writer of their own (the main one may be mid-send), stamped with the newest ROS
            // time the loop saw, built without the controller's lock (the panic may hold it).
            let last_words = shell.publisher::<AckermannDriveStamped>(CMD, qos::commands())?;
            let latest_now = Arc::new(AtomicI64::new(0));
            let (seen_now, stop_params) = (latest_now.clone(), params.clone());
            farsight_node::on_panic(move || {
                let stop = stop_command(&stop_params, seen_now.load(Ordering::SeqCst));
                if last_words.publish(stop).is_ok() {
                    // The DDS writer sends from its own thread.
                    std::thread::sleep(Duration::from_millis(200));
                }
            });
            let path = shell.publisher::<Path>(PATH, qos::default())?;
            let status_out = shell.publisher::<DiagnosticArray>("/diagnostics", qos::default())?;
            let [
                odom_topic,
                costmap_topic,
                waypoint_topic,
                cmd_topic,
                path_topic,
            ] = [ODOM, COSTMAP, WAYPOINT, CMD, PATH].map(|t| shell.resolve(t));
            {
                let mut d = shell.diagnostics.lock().expect("diagnostics");
                let ns = |s: f64| (s * 1e9) as i64;
                d.watch_input(&odom_topic, ns(params.odom_timeout_s));
                d.watch_input(&costmap_topic, ns(params.costmap_timeout_s));
                d.watch_input(&waypoint_topic, ns(params.waypoint_timeout_s));
            }
            let d = &shell.diagnostics;
            let c = &controller;
            let arrived = Arc::new(Notify::new());
            spawn_reader(
                odom,
                odom_topic.clone(),
                c.clone(),
                d.clone(),
                Controller::on_odometry,
                arrived.clone(),
            );
            spawn_reader(
                costmap,
                costmap_topic.clone(),
                c.clone(),
                d.clone(),
                Controller::on_costmap,
                arrived.clone(),
            );
            spawn_reader(
                waypoint,
                waypoint_topic.clone(),
                c.clone(),
                d.clone(),
                Controller::on_waypoint,
                arrived.clone(),
            );

            let node = shell.node.fully_qualified_name();
            let topic_of = |input: Input| match input {
                Input::Odometry => odom_topic.clone(),
                Input::CostMap => costmap_topic.clone(),
                Input::Waypoint => waypoint_topic.clone(),
            };
            tracing::info!(
                "MPPI {} samples × {} steps on {} thread(s); commanding {cmd_topic} {}",
                params.samples,
                params.steps,
                params.threads,
                if params.lockstep {
                    "once per camera frame (lockstep)".to_owned()
                } else {
                    format!("at {} Hz", params.control_hz)
                }
            );
            let mut timer = tokio::time::interval(Duration::from_secs_f64(1.0 / params.control_hz));
            // A late tick is not worth two commands in a row.
            timer.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            let mut last_state = None;
            let mut next_status_ns = 0;
            // In lockstep the wall-clock wait for late inputs needs a look now and then without arrivals.
            const LOCKSTEP_POLL: Duration = Duration::from_millis(20);
            loop {
                tokio::select! {
                    _ = timer.tick(), if !params.lockstep => {}
                    _ = arrived.notified(), if params.lockstep => {}
                    _ = tokio::time::sleep(LOCKSTEP_POLL), if params.lockstep => {}
                    _ = &mut shutdown => {
                        // The vehicle is not left to the bridge's watchdog: the last command is a stop.
                        let stop = controller.lock().expect("controller").final_stop(shell.now_ns());
                        if let Err(e) = cmd.async_publish(stop.command).await {
                            tracing::warn!("{cmd_topic}: the final stop was not published: {e:?}");
                        }
                        // The DDS writer sends from its own thread: give it the time to, before exiting.
                        tokio::time::sleep(Duration::from_millis(200)).await;
                        return Ok(());
                    }
                }
                let (now, wall) = (shell.now_ns(), system_now_ns());
                latest_now.store(now, Ordering::SeqCst);
                let (out, status) = work.blocking(|| {
                    let mut c = controller.lock().expect("controller");
                    let out = if params.lockstep {
                        c.answer(wall)
                    } else {
                        Some(c.tick(now, wall))
                    };
                    let state = state_of(c.status());
                    // Logged when the state changes, published once a second.
                    if last_state != Some(state) {
                        tracing::info!("{}", c.diagnostic(&node, now, topic_of).message);
                        last_state = Some(state);
                    }
                    let status =
                        (wall >= next_status_ns).then(|| c.diagnostic(&node, now, topic_of));
                    (out, status)
                });
                if let Some(status) = status {
                    next_status_ns = wall + 1_000_000_000;
                    let array = DiagnosticArray {
                        header: shell.header(""),
                        status: vec![status],
                    };
                    if let Err(e) = status_out.async_publish(array).await {
                        tracing::debug!("controller diagnostics not published: {e:?}");
                    }
                }
                let Some(out) = out else { continue };
                if let Err(e) = cmd.async_publish(out.command).await {
                    tracing::warn!("{cmd_topic} not published: {e:?}");
                }
                shell
                    .diagnostics
                    .lock()
                    .expect("diagnostics")
                    .on_output(&cmd_topic, wall);
                if let Some(p) = out.path {
                    if let Err(e) = path.async_publish(p).await {
                        tracing::debug!("{path_topic} not published: {e:?}");
                    }
                    shell
                        .diagnostics
                        .lock()
                        .expect("diagnostics")
                        .on_output(&path_topic, wall);
                }
            }
        },
    )
}

/// What a status is, without its numbers: driving, backing up, or stopped for which reason and input.
type State = (
    std::mem::Discriminant<Status>,
    Option<std::mem::Discriminant<StopReason>>,
    Option<Input>,
);

fn state_of(status: &Status) -> State {
    let kind = std::mem::discriminant(status);
    match status {
        Status::Driving { .. } | Status::Recovering { .. } => (kind, None, None),
        Status::Stopped(reason) => (kind, Some(std::mem::discriminant(reason)), reason.input()),
    }
}
