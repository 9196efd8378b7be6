//! frontier_selector's ROS shell: heading scores, odometry and goals in, `/frontier/values` (V_k) and
//! `/frontier/waypoint` out, one pair per odometry message at most `rate_hz` (with `lockstep`, one per
//! heading-scores message). `frontier_selector replay BAG
//! -o OUT` runs the same core over a bag instead (`src/replay.rs`).

mod replay;

use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use farsight_msgs::HeadingScores;
use farsight_msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus};
use farsight_msgs::geometry_msgs::msg::PoseStamped;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::NavSatFix;
use farsight_node::{Problems, RosArgs, Shell, qos, system_now_ns};
use frontier_selector::{FrontierSelector, SelectorParams};
use futures::StreamExt;

const NAME: &str = "frontier_selector";
const SCORES: &str = "/affordance/heading_scores";
const ODOM: &str = "/odom";
const GOAL_POSE: &str = "/goal_pose";
const GOAL_FIX: &str = "/goal_fix";
const VALUES: &str = "/frontier/values";
const WAYPOINT: &str = "/frontier/waypoint";
/// Odometry comes at 50 Hz; a quarter second without it is a stalled source.
const ODOM_MAX_AGE_NS: i64 = 250_000_000;

fn main() -> ExitCode {
    if let Ok(args) = RosArgs::parse(std::env::args())
        && args.user_args.get(1).is_some_and(|a| a == "replay")
    {
        return replay::main(&args);
    }
    farsight_node::run(NAME, live)
}

fn waiting_status(node: &str) -> DiagnosticStatus {
    DiagnosticStatus {
        level: 1,
        name: format!("{node}: heading"),
        message: "no goal yet: nothing published".into(),
        hardware_id: node.into(),
        values: Vec::new(),
    }
}

async fn live(
    mut shell: Shell<SelectorParams>,
) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
    let mut params = shell.params.clone();
    let initial = params.borrow_and_update().clone();
    let mut core = FrontierSelector::new(&initial);
    let scores = shell.subscription::<HeadingScores>(SCORES, qos::sensor_data())?;
    let odom = shell.subscription::<Odometry>(ODOM, qos::sensor_data())?;
    // Volatile, as Nav2 subscribes goals: a transient-local reader would not match RViz's or `ros2 topic
    // pub`'s volatile writers. Goal sources (viking_sim) repeat their goal for readers that start late.
    let goal_pose = shell.subscription::<PoseStamped>(GOAL_POSE, qos::default())?;
    let goal_fix = shell.subscription::<NavSatFix>(GOAL_FIX, qos::default())?;
    let values = shell.publisher::<HeadingScores>(VALUES, qos::commands())?;
    let waypoint = shell.publisher::<PoseStamped>(WAYPOINT, qos::commands())?;
    let diagnostics = shell.publisher::<DiagnosticArray>("/diagnostics", qos::default())?;
    let [
        scores_topic,
        odom_topic,
        pose_topic,
        fix_topic,
        values_topic,
        waypoint_topic,
    ] = [SCORES, ODOM, GOAL_POSE, GOAL_FIX, VALUES, WAYPOINT].map(|t| shell.resolve(t));
    {
        let mut d = shell.diagnostics.lock().expect("diagnostics");
        d.watch_input(&scores_topic, (initial.scores_timeout_s * 1e9) as i64);
        d.watch_input(&odom_topic, ODOM_MAX_AGE_NS);
    }

    let work = shell.work();
    // The latest decision (frontier or fallback, and why), published once a second.
    let node = shell.node.fully_qualified_name();
    let decision = Arc::new(Mutex::new(waiting_status(&node)));
    let status = decision.clone();
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(Duration::from_secs(1));
        loop {
            tick.tick().await;
            let array = DiagnosticArray {
                header: Default::default(),
                status: vec![status.lock().expect("decision").clone()],
            };
            if let Err(e) = diagnostics.async_publish(array).await {
                tracing::debug!("decision diagnostics not published: {e:?}");
            }
        }
    });
    tracing::info!(
        "listening on {scores_topic}, {odom_topic}, {pose_topic}, {fix_topic}; H = {} m, σ = {} rad{}",
        initial.horizon_m,
        initial.goal_sigma_rad,
        if initial.use_frontiers {
            ""
        } else {
            ", use_frontiers false (NFE)"
        }
    );

    let (scores, odom, goal_pose, goal_fix) = (
        scores.async_stream(),
        odom.async_stream(),
        goal_pose.async_stream(),
        goal_fix.async_stream(),
    );
    futures::pin_mut!(scores, odom, goal_pose, goal_fix);
    let mut problems = Problems::default();
    let mut told_no_goal = false;
    let publish = async |out: frontier_selector::Outputs| {
        *decision.lock().expect("decision") = out.decision.diagnostic(&node);
        if let Err(e) = values.async_publish(out.values).await {
            tracing::warn!("{values_topic} not published: {e:?}");
        }
        if let Err(e) = waypoint.async_publish(out.waypoint).await {
            tracing::warn!("{waypoint_topic} not published: {e:?}");
        }
        let now = system_now_ns();
        let mut d = shell.diagnostics.lock().expect("diagnostics");
        d.on_output(&values_topic, now);
        d.on_output(&waypoint_topic, now);
    };
    loop {
        tokio::select! {
            Some(sample) = scores.next() => {
                if let Some(msg) = farsight_node::received(&shell.diagnostics, &scores_topic, sample) {
                    let outcome = { let _busy = work.busy(); core.on_scores(&msg) };
                    problems.outcome(&scores_topic, outcome);
                }
                if let Some(out) = core.lockstep_output() {
                    publish(out).await;
                }
            }
            Some(sample) = goal_pose.next() => {
                let Some(msg) = farsight_node::received(&shell.diagnostics, &pose_topic, sample) else { continue };
                let before = core.goal_in_odom();
                // Goal sources repeat their goal; only a new one is news.
                if problems.outcome(&pose_topic, core.on_goal_pose(&msg)).is_some() && core.goal_in_odom() != before {
                    tracing::info!("goal from {pose_topic}: {:?} in odom", core.goal_in_odom());
                }
            }
            Some(sample) = goal_fix.next() => {
                let Some(msg) = farsight_node::received(&shell.diagnostics, &fix_topic, sample) else { continue };
                let before = core.goal_in_odom();
                if problems.outcome(&fix_topic, core.on_goal_fix(&msg)).is_some() && core.goal_in_odom() != before {
                    tracing::info!("GPS goal from {fix_topic}: {:?} in odom", core.goal_in_odom());
                }
            }
            Some(sample) = odom.next() => {
                let Some(msg) = farsight_node::received(&shell.diagnostics, &odom_topic, sample) else { continue };
                let now = shell.now_ns();
                let outcome = { let _busy = work.busy(); core.on_odometry(&msg, now) };
                match problems.outcome(&odom_topic, outcome) {
                    Some(Some(out)) => publish(out).await,
                    Some(None) if !core.has_goal() && !told_no_goal => {
                        told_no_goal = true;
                        tracing::info!("no goal yet on {pose_topic} or {fix_topic}: nothing is published until one arrives");
                    }
                    _ => {}
                }
            }
            Ok(()) = params.changed() => {
                let updated = params.borrow_and_update().clone();
                shell
                    .diagnostics
                    .lock()
                    .expect("diagnostics")
                    .watch_input(&scores_topic, (updated.scores_timeout_s * 1e9) as i64);
                core.set_params(&updated);
            }
            else => return Ok(()),
        }
    }
}
