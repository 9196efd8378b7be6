//! frontier_selector when the heading scores stop (affordance_head or radio_features dead), over real DDS:
//! it does not stop the vehicle but degrades to the paper's NFE baseline — the waypoint along the goal
//! heading, on which mppi_controller still drives around what SALON's map shows — within
//! `scores_timeout_s` (1 s) of the last scores, says so on /diagnostics at WARN, and returns to the
//! frontier when scores come back. (A dead LiDAR or radio_features stops the vehicle through the cost map's
//! evidence: `tests/mppi_safety_dds.rs`.)

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use farsight_graph_tests::{StopOnDrop, bin, header_at, odometry_at_rest};
use farsight_msgs::HeadingScores;
use farsight_msgs::diagnostic_msgs::msg::DiagnosticArray;
use farsight_msgs::geometry_msgs::msg::PoseStamped;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_node::{NoParams, RosArgs, Shell, qos, system_now_ns};
use farsight_testkit::repo_root;

/// The frontier the scores show, left of the goal heading (the goal lies straight ahead, along +x).
const FRONTIER_RAD: f32 = 0.6;
const BINS: usize = 128;

/// One bin lit, at `FRONTIER_RAD`, over [−π/2, π/2).
fn scores(ns: i64) -> HeadingScores {
    let increment = std::f32::consts::PI / BINS as f32;
    let angle_min = -std::f32::consts::FRAC_PI_2 + 0.5 * increment;
    let lit = ((FRONTIER_RAD - angle_min) / increment).round() as usize;
    HeadingScores {
        header: header_at("base_link", ns),
        angle_min,
        angle_increment: increment,
        scores: (0..BINS)
            .map(|k| if k == lit { 1.0 } else { 0.0 })
            .collect(),
    }
}

fn goal(ns: i64) -> PoseStamped {
    let mut goal = PoseStamped {
        header: header_at("odom", ns),
        ..Default::default()
    };
    goal.pose.position.x = 100.0;
    goal.pose.orientation.w = 1.0;
    goal
}

#[derive(Debug, PartialEq, Clone, Copy)]
enum Heading {
    Frontier,
    Goal,
}

#[tokio::test(flavor = "multi_thread")]
async fn without_heading_scores_the_waypoint_falls_back_to_the_goal_heading_and_returns() {
    farsight_testkit::isolated_dds_domain();
    let mut shell =
        Shell::<NoParams>::start("peer", RosArgs::parse(["peer".to_owned()]).unwrap()).unwrap();
    let odom = shell
        .publisher::<Odometry>("/odom", qos::sensor_data())
        .unwrap();
    let goals = shell
        .publisher::<PoseStamped>("/goal_pose", qos::default())
        .unwrap();
    let heading_scores = shell
        .publisher::<HeadingScores>("/affordance/heading_scores", qos::sensor_data())
        .unwrap();
    let waypoints = shell
        .subscription::<PoseStamped>("/frontier/waypoint", qos::commands())
        .unwrap();
    let diagnostics = shell
        .subscription::<DiagnosticArray>("/diagnostics", qos::default())
        .unwrap();
    let _selector = StopOnDrop(
        Command::new(bin("frontier_selector"))
            .current_dir(repo_root())
            .args([
                "--ros-args",
                "--params-file",
                "params/frontier_selector.yaml",
            ])
            .stdout(Stdio::null())
            .spawn()
            .unwrap(),
    );

    // Scores for 4 s, none for 4 s, scores again for 3 s; odometry at 20 Hz and the goal every second.
    let start = Instant::now();
    let scores_on = |t: f64| !(4.0..8.0).contains(&t);
    let mut tick = tokio::time::interval(Duration::from_millis(50));
    let mut seen: Vec<(f64, Heading)> = Vec::new();
    let mut warned_stale = false;
    // When the last scores of the first phase went out.
    let mut stopped_at = 0.0;
    let mut n = 0u64;
    while start.elapsed() < Duration::from_secs(11) {
        tick.tick().await;
        let t = start.elapsed().as_secs_f64();
        let now = system_now_ns();
        odom.async_publish(odometry_at_rest(now)).await.unwrap();
        if n.is_multiple_of(20) {
            goals.async_publish(goal(now)).await.unwrap();
        }
        if n.is_multiple_of(2) && scores_on(t) {
            heading_scores.async_publish(scores(now)).await.unwrap();
            if t < 4.0 {
                stopped_at = t;
            }
        }
        n += 1;
        while let Ok(Some((w, _))) = waypoints.take() {
            let (x, y) = (w.pose.position.x, w.pose.position.y);
            let bearing = y.atan2(x) as f32;
            let heading = if (bearing - FRONTIER_RAD).abs() < 0.05 {
                Heading::Frontier
            } else {
                assert!(
                    bearing.abs() < 0.05,
                    "a waypoint at ({x:.1}, {y:.1}) is neither"
                );
                Heading::Goal
            };
            seen.push((t, heading));
        }
        while let Ok(Some((array, _))) = diagnostics.take() {
            warned_stale |= array.status.iter().any(|s| {
                s.name.ends_with(": heading")
                    && s.level == 1
                    && s.message.contains("heading scores stale")
            });
        }
    }

    let first = |from: f64, heading: Heading| {
        seen.iter()
            .find(|(t, h)| *t >= from && *h == heading)
            .map(|(t, _)| *t - from)
    };
    let to_frontier = first(0.0, Heading::Frontier).expect("the frontier was never chosen");
    let to_goal = first(stopped_at, Heading::Goal).expect("no fallback to the goal heading");
    let back = first(8.0, Heading::Frontier).expect("the frontier was not chosen again");
    println!(
        "frontier after {to_frontier:.2} s; goal heading {to_goal:.2} s after the scores stopped; frontier \
         again {back:.2} s after they resumed; {} waypoints",
        seen.len()
    );
    // Stale after scores_timeout_s (1 s), plus one output period and the last scores' age.
    assert!(
        (1.0..1.5).contains(&to_goal),
        "the goal heading came {to_goal:.2} s after the last scores"
    );
    assert!(
        back < 0.5,
        "the frontier came back {back:.2} s after the scores"
    );
    // The waypoint never stopped: at 10 Hz on odometry, none more than 0.5 s apart.
    let gaps = seen.windows(2).map(|w| w[1].0 - w[0].0).fold(0.0, f64::max);
    assert!(
        seen.first().is_some_and(|(t, _)| *t < 2.0) && gaps < 0.5,
        "waypoints stopped for {gaps:.2} s"
    );
    assert!(warned_stale, "/diagnostics never said the scores are stale");
}
