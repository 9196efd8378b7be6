//! The controller closed-loop against an independent simulation of the Viking (1 ms substeps, as
//! `farsight_vehicle` integrates it, where the controller plans with 100 ms steps), and its safety rules:
//! deadlines on ROS and wall time, rejected inputs, repeatable commands.

use farsight_msgs::{
    CostMap,
    builtin_interfaces::msg::Time,
    geometry_msgs::msg::{Pose, PoseStamped, Quaternion},
    nav_msgs::msg::{MapMetaData, Odometry},
    std_msgs::msg::Header,
};
use mppi_controller::{Controller, Input, InputError, MppiParams, Status, StopReason};

const S: i64 = 1_000_000_000;
const TICK_NS: i64 = S / 20;

fn header(frame: &str, ns: i64) -> Header {
    Header {
        stamp: Time {
            sec: (ns / S) as i32,
            nanosec: (ns % S) as u32,
        },
        frame_id: frame.into(),
    }
}

fn yaw_quaternion(yaw: f64) -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: (0.5 * yaw).sin(),
        w: (0.5 * yaw).cos(),
    }
}

fn pose(x: f64, y: f64, yaw: f64) -> Pose {
    let mut p = Pose::default();
    (p.position.x, p.position.y) = (x, y);
    p.orientation = yaw_quaternion(yaw);
    p
}

fn waypoint(x: f64, y: f64, yaw: f64, ns: i64) -> PoseStamped {
    PoseStamped {
        header: header("odom", ns),
        pose: pose(x, y, yaw),
    }
}

/// A 0.5 m grid over [-20, 60] × [-30, 30] in odom, free except where `lethal` says.
fn costmap(ns: i64, lethal: impl Fn(f64, f64) -> bool) -> CostMap {
    let (width, height, res) = (160u32, 120u32, 0.5f32);
    let mut info = MapMetaData {
        // Its evidence is as new as the map.
        map_load_time: header("odom", ns).stamp,
        resolution: res,
        width,
        height,
        ..Default::default()
    };
    info.origin = pose(-20.0, -30.0, 0.0);
    let cost = (0..height)
        .flat_map(|r| (0..width).map(move |c| (r, c)))
        .map(|(r, c)| {
            let (x, y) = (
                -20.0 + (f64::from(c) + 0.5) * 0.5,
                -30.0 + (f64::from(r) + 0.5) * 0.5,
            );
            if lethal(x, y) { 1.0 } else { 0.05 }
        })
        .collect();
    CostMap {
        header: header("odom", ns),
        info,
        cost,
    }
}

/// The Viking as `farsight_vehicle` drives it: rate-limited, lagged steering; lagged, acceleration-limited
/// speed; the exact arc of each 1 ms substep.
#[derive(Debug, Clone, Copy, Default)]
struct Sim {
    x: f64,
    y: f64,
    yaw: f64,
    speed: f64,
    steering: f64,
    setpoint: f64,
    yaw_rate: f64,
}

impl Sim {
    fn drive(&mut self, speed_cmd: f64, steering_cmd: f64, duration_s: f64) {
        let dt = 1e-3;
        let (l, tau_s, tau_v) = (3.0, 0.1, 0.5);
        for _ in 0..(duration_s / dt).round() as usize {
            let target = steering_cmd.clamp(-0.52, 0.52);
            self.setpoint += (target - self.setpoint).clamp(-0.45 * dt, 0.45 * dt);
            self.steering += (1.0 - (-dt / tau_s).exp()) * (self.setpoint - self.steering);
            let dv = (1.0 - (-dt / tau_v).exp()) * (speed_cmd.clamp(-2.0, 6.0) - self.speed);
            let limit = if dv * self.speed < 0.0 { 5.0 } else { 3.0 } * dt;
            self.speed += dv.clamp(-limit, limit);
            let turn = self.speed * dt * self.steering.tan() / l;
            let chord = if turn == 0.0 {
                self.speed * dt
            } else {
                self.speed * dt * (0.5 * turn).sin() / (0.5 * turn)
            };
            self.x += chord * (self.yaw + 0.5 * turn).cos();
            self.y += chord * (self.yaw + 0.5 * turn).sin();
            self.yaw += turn;
            self.yaw_rate = turn / dt;
        }
    }

    fn odometry(&self, ns: i64) -> Odometry {
        let mut o = Odometry {
            header: header("odom", ns),
            child_frame_id: "base_link".into(),
            ..Default::default()
        };
        o.pose.pose = pose(self.x, self.y, self.yaw);
        o.twist.twist.linear.x = self.speed;
        o.twist.twist.angular.z = self.yaw_rate;
        o
    }

    /// Points along the centre line, rear axle to front axle.
    fn body(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        [0.0, 1.0, 2.0, 3.0]
            .into_iter()
            .map(|o| (self.x + o * self.yaw.cos(), self.y + o * self.yaw.sin()))
    }
}

/// Fewer samples than the default keep the unoptimised test build quick; the closed loop does not need more.
fn test_params() -> MppiParams {
    MppiParams {
        samples: 512,
        ..Default::default()
    }
}

/// A closed-loop run: the final vehicle, the final status, every chosen path (odom x, y), the vehicle after
/// every tick.
struct Run {
    sim: Sim,
    status: Status,
    paths: Vec<Vec<(f64, f64)>>,
    trace: Vec<Sim>,
    /// Each tick's status and command (speed, steering).
    ticks: Vec<(Status, f32, f32)>,
}

/// Runs the closed loop for up to `seconds` with fresh inputs every tick, until stopped at the waypoint.
fn closed_loop(
    params: &MppiParams,
    goal: (f64, f64, f64),
    lethal: impl Fn(f64, f64) -> bool + Copy,
    seconds: f64,
) -> Run {
    let mut controller = Controller::new(params);
    let mut sim = Sim::default();
    let mut paths = Vec::new();
    let mut trace = Vec::new();
    let mut ticks = Vec::new();
    let mut now = 100 * S;
    for _ in 0..(seconds * 20.0) as usize {
        controller.on_odometry(&sim.odometry(now), now).unwrap();
        controller.on_costmap(&costmap(now, lethal), now).unwrap();
        controller
            .on_waypoint(&waypoint(goal.0, goal.1, goal.2, now), now)
            .unwrap();
        let out = controller.tick(now, now);
        let drive = &out.command.drive;
        assert!(drive.speed.is_finite() && drive.steering_angle.is_finite());
        ticks.push((
            controller.status().clone(),
            drive.speed,
            drive.steering_angle,
        ));
        assert_eq!(out.command.header.frame_id, "base_link");
        if let Some(path) = &out.path {
            assert_eq!(path.header.frame_id, "odom");
            assert_eq!(path.poses.len(), params.steps as usize);
            paths.push(
                path.poses
                    .iter()
                    .map(|p| (p.pose.position.x, p.pose.position.y))
                    .collect(),
            );
        }
        if matches!(
            controller.status(),
            Status::Stopped(StopReason::WaypointReached { .. })
        ) && sim.speed.abs() < 0.05
        {
            break;
        }
        sim.drive(
            f64::from(drive.speed),
            f64::from(drive.steering_angle),
            0.05,
        );
        trace.push(sim);
        now += TICK_NS;
    }
    Run {
        sim,
        status: controller.status().clone(),
        paths,
        trace,
        ticks,
    }
}

#[test]
fn on_a_free_map_it_drives_onto_a_waypoint_ahead_and_to_the_side() {
    let goal = (18.0, 8.0, 0.0);
    let Run {
        sim,
        status,
        paths,
        trace,
        ..
    } = closed_loop(&test_params(), goal, |_, _| false, 30.0);
    let distance = (sim.x - goal.0).hypot(sim.y - goal.1);
    assert!(
        matches!(status, Status::Stopped(StopReason::WaypointReached { .. })),
        "{status:?} at ({:.2}, {:.2}), {distance:.2} m away",
        sim.x,
        sim.y
    );
    assert!(distance < 1.0, "{distance}");
    assert!(!paths.is_empty());
    // It got there at a useful pace (target 4 m/s), and turned toward the waypoint's heading.
    let top = trace.iter().map(|s| s.speed).fold(0.0, f64::max);
    assert!(top > 2.5, "top speed {top}");
    assert!(sim.yaw.abs() < 0.5, "yaw {}", sim.yaw);
}

#[test]
fn with_a_lethal_wall_between_it_drives_around_and_no_chosen_path_crosses_it() {
    // A wall 1 m thick and 8 m wide straight between the start and the waypoint.
    let wall = |x: f64, y: f64| (12.0..13.0).contains(&x) && y.abs() < 4.0;
    let goal = (26.0, 0.0, 0.0);
    let Run {
        sim,
        status,
        paths,
        trace,
        ..
    } = closed_loop(&test_params(), goal, wall, 40.0);
    assert!(
        matches!(status, Status::Stopped(StopReason::WaypointReached { .. })),
        "{status:?} at ({:.2}, {:.2})",
        sim.x,
        sim.y
    );
    for (t, s) in trace.iter().enumerate() {
        for (x, y) in s.body() {
            assert!(
                !wall(x, y),
                "tick {t}: the body is on the wall at ({x:.2}, {y:.2})"
            );
        }
    }
    // Every chosen trajectory keeps its rear axle (and, stepping 1.5 m and 3 m ahead, its body) off the wall.
    for (i, path) in paths.iter().enumerate() {
        for w in path.windows(2) {
            let ((x0, y0), (x1, y1)) = (w[0], w[1]);
            let yaw = (y1 - y0).atan2(x1 - x0);
            for o in [0.0, 1.5, 3.0] {
                let (x, y) = (x1 + o * yaw.cos(), y1 + o * yaw.sin());
                assert!(!wall(x, y), "path {i} crosses the wall at ({x:.2}, {y:.2})");
            }
        }
    }
    // It went round: passing the wall's x, the vehicle was beyond its end.
    let passing = trace
        .iter()
        .find(|s| s.x > 12.5)
        .expect("the vehicle passed the wall");
    assert!(
        passing.y.abs() > 4.0,
        "passed the wall at y = {}",
        passing.y
    );
}

/// A trunk 1 m deep and 2.4 m wide under the vehicle's nose (the front body point, 3 m ahead of the rear
/// axle, is on it), as after an operator reset next to a tree: every trajectory tried, standing still
/// included, crosses lethal ground.
fn trunk_ahead(x: f64, y: f64) -> bool {
    (2.5..3.5).contains(&x) && y.abs() < 1.2
}

#[test]
fn with_its_nose_on_lethal_ground_it_backs_up_straight_then_drives_round_to_the_waypoint() {
    let goal = (16.0, 6.0, 0.0);
    let Run {
        sim,
        status,
        trace,
        ticks,
        ..
    } = closed_loop(&test_params(), goal, trunk_ahead, 60.0);
    // First it stops, for recovery.after_s (1 s = 20 ticks)...
    for (t, (status, speed, _)) in ticks.iter().take(20).enumerate() {
        assert!(
            matches!(status, Status::Stopped(StopReason::NoSafePath { .. })),
            "tick {t}: {status:?}"
        );
        assert_eq!(*speed, 0.0, "tick {t}");
    }
    // ... then backs up straight at the recovery speed ...
    let backing: Vec<usize> = (0..ticks.len())
        .filter(|&t| matches!(ticks[t].0, Status::Recovering { .. }))
        .collect();
    assert_eq!(backing.first(), Some(&20), "{:?}", &ticks[..25]);
    for &t in &backing {
        assert_eq!((ticks[t].1, ticks[t].2), (-1.0, 0.0), "tick {t}");
    }
    let furthest_back = trace.iter().map(|s| s.x).fold(f64::MAX, f64::min);
    assert!(
        (-3.6..=-2.5).contains(&furthest_back),
        "backed up to x = {furthest_back:.2}"
    );
    // ... and once it has, plans again, drives round the trunk and reaches the waypoint.
    assert!(
        matches!(status, Status::Stopped(StopReason::WaypointReached { .. })),
        "{status:?} at ({:.2}, {:.2})",
        sim.x,
        sim.y
    );
    // The body stays off the trunk. The critic reads three points (0, 1.5, 3 m) at the end of each 0.1 s
    // step, up to 0.4 m apart at 4 m/s, so a point may cut the trunk's corner by a few centimetres between
    // them: the trunk's core, 0.2 m in from its edges, is what must never be touched.
    let core = |x: f64, y: f64| (2.7..3.3).contains(&x) && y.abs() < 1.0;
    let resumed = backing.last().unwrap() + 1;
    for (t, s) in trace.iter().enumerate().skip(resumed) {
        for (x, y) in s.body() {
            assert!(
                !core(x, y),
                "tick {t}: the body is on the trunk at ({x:.2}, {y:.2})"
            );
        }
    }
}

#[test]
fn boxed_in_behind_too_or_with_recovery_off_it_stays_stopped() {
    let boxed = |x: f64, y: f64| trunk_ahead(x, y) || ((-2.5..-2.0).contains(&x) && y.abs() < 3.0);
    let off = MppiParams {
        recovery: mppi_controller::RecoveryParams {
            after_s: 0.0,
            ..Default::default()
        },
        ..test_params()
    };
    for (params, lethal) in [
        (test_params(), &boxed as &dyn Fn(f64, f64) -> bool),
        (off, &trunk_ahead),
    ] {
        let Run { ticks, trace, .. } = closed_loop(&params, (16.0, 6.0, 0.0), lethal, 3.0);
        for (t, (status, speed, _)) in ticks.iter().enumerate() {
            assert!(
                matches!(status, Status::Stopped(StopReason::NoSafePath { .. })),
                "tick {t}: {status:?}"
            );
            assert_eq!(*speed, 0.0, "tick {t}");
        }
        assert!(trace.iter().all(|s| s.x.abs() < 1e-9));
    }
}

/// Wheels spinning in mud: commanded forward on a free map, the vehicle does not move. After
/// `recovery.stall_s` it backs up (Nav2's progress checker), and while the clock runs before that, or with
/// the stall check off, it keeps driving.
#[test]
fn a_vehicle_that_does_not_move_for_stall_s_backs_up() {
    let stuck = Sim::default();
    let run = |stall_s: f64| {
        let mut c = Controller::new(&MppiParams {
            recovery: mppi_controller::RecoveryParams {
                stall_s,
                ..Default::default()
            },
            ..test_params()
        });
        let mut statuses = Vec::new();
        // From 1 s: a cost map's evidence at 0 counts as none.
        for tick in 0..=(12 * S / TICK_NS) {
            let now = S + tick * TICK_NS;
            c.on_odometry(&stuck.odometry(now), now).unwrap();
            c.on_costmap(&costmap(now, |_, _| false), now).unwrap();
            c.on_waypoint(&waypoint(20.0, 0.0, 0.0, now), now).unwrap();
            let out = c.tick(now, now);
            statuses.push((now, c.status().clone(), out.command.drive.speed));
        }
        statuses
    };
    let first_recovery = |statuses: &[(i64, Status, f32)]| {
        statuses
            .iter()
            .find(|(_, status, _)| matches!(status, Status::Recovering { stalled: true, .. }))
            .map(|(now, _, speed)| (*now, *speed))
    };
    let (at, speed) = first_recovery(&run(10.0)).expect("it backs up");
    assert_eq!(at, S + 10 * S, "after stall_s of driving without moving");
    assert!(speed < 0.0, "backing up: {speed}");
    let off = run(0.0);
    assert_eq!(first_recovery(&off), None);
    assert!(
        off.iter()
            .all(|(_, status, speed)| matches!(status, Status::Driving { .. }) && *speed > 0.0),
        "with the check off it keeps commanding forward"
    );
}

/// A controller that has had one good tick at `now` with fresh inputs.
fn driving(now: i64) -> Controller {
    let mut c = Controller::new(&MppiParams {
        samples: 128,
        ..Default::default()
    });
    c.on_odometry(&Sim::default().odometry(now), now).unwrap();
    c.on_costmap(&costmap(now, |_, _| false), now).unwrap();
    c.on_waypoint(&waypoint(20.0, 5.0, 0.0, now), now).unwrap();
    let out = c.tick(now, now);
    assert!(
        matches!(c.status(), Status::Driving { .. }),
        "{:?}",
        c.status()
    );
    assert!(out.command.drive.speed > 0.0);
    c
}

fn topic(input: Input) -> String {
    format!("/topic/{input}")
}

#[test]
fn with_no_inputs_it_stops_and_says_which_is_missing() {
    let mut c = Controller::new(&MppiParams::default());
    let out = c.tick(5 * S, 5 * S);
    assert_eq!(out.command.drive.speed, 0.0);
    assert!(out.path.is_none());
    assert_eq!(
        c.status(),
        &Status::Stopped(StopReason::Missing(Input::Odometry))
    );
    c.on_odometry(&Sim::default().odometry(5 * S), 5 * S)
        .unwrap();
    c.tick(5 * S, 5 * S);
    assert_eq!(
        c.status(),
        &Status::Stopped(StopReason::Missing(Input::CostMap))
    );
    let d = c.diagnostic("/mppi_controller", 5 * S, topic);
    assert_eq!(d.level, 1);
    assert_eq!(
        d.message,
        "stopped: no costmap received yet on /topic/costmap"
    );
}

#[test]
fn stale_inputs_stop_the_vehicle_with_the_input_and_its_age() {
    let now = 50 * S;
    // Odometry 0.4 s old (deadline 0.3 s): stop, steering kept.
    let mut c = driving(now);
    let steering = c.tick(now, now).command.drive.steering_angle;
    let later = now + 4 * S / 10;
    let out = c.tick(later, later);
    assert_eq!(out.command.drive.speed, 0.0);
    assert_eq!(out.command.drive.steering_angle, steering);
    assert_eq!(out.command.header.stamp.sec, 50);
    assert_eq!(out.command.header.stamp.nanosec, 400_000_000);
    match c.status() {
        Status::Stopped(StopReason::Stale {
            input: Input::Odometry,
            age_s,
            limit_s,
        }) => assert!((age_s - 0.4).abs() < 1e-9 && *limit_s == 0.3),
        other => panic!("{other:?}"),
    }
    let d = c.diagnostic("/mppi_controller", later, topic);
    assert_eq!(
        d.message,
        "stopped: odometry is 0.40 s old (deadline 0.30 s) on /topic/odometry"
    );

    // Fresh odometry and waypoint, a cost map 0.6 s old (deadline 0.5 s).
    let mut c = driving(now);
    let later = now + 6 * S / 10;
    c.on_odometry(&Sim::default().odometry(later), later)
        .unwrap();
    c.on_waypoint(&waypoint(20.0, 5.0, 0.0, later), later)
        .unwrap();
    c.tick(later, later);
    assert!(matches!(
        c.status(),
        Status::Stopped(StopReason::Stale {
            input: Input::CostMap,
            ..
        })
    ));
    // ... and a waypoint 1.1 s old (deadline 1 s) once the cost map is fresh again.
    let later = now + 17 * S / 10;
    c.on_odometry(&Sim::default().odometry(later), later)
        .unwrap();
    c.on_costmap(&costmap(later, |_, _| false), later).unwrap();
    c.tick(later, later);
    assert!(matches!(
        c.status(),
        Status::Stopped(StopReason::Stale {
            input: Input::Waypoint,
            ..
        })
    ));
    // Everything fresh again: it drives.
    c.on_waypoint(&waypoint(20.0, 5.0, 0.0, later), later)
        .unwrap();
    assert!(c.tick(later, later).command.drive.speed > 0.0);
}

#[test]
fn a_cost_map_whose_evidence_stopped_stops_the_vehicle() {
    let now = 50 * S;
    // Re-published around the newest odometry, but its LiDAR and features 1.2 s old (deadline 1.0 s): a
    // salon_costmap whose LiDAR died.
    let mut c = driving(now);
    let later = now + 12 * S / 10;
    c.on_odometry(&Sim::default().odometry(later), later)
        .unwrap();
    c.on_waypoint(&waypoint(20.0, 5.0, 0.0, later), later)
        .unwrap();
    let mut map = costmap(later, |_, _| false);
    map.info.map_load_time = header("odom", now).stamp;
    c.on_costmap(&map, later).unwrap();
    let out = c.tick(later, later);
    assert_eq!(out.command.drive.speed, 0.0);
    assert!(
        matches!(c.status(), Status::Stopped(StopReason::StaleEvidence { age_s: Some(a), .. }) if (a - 1.2).abs() < 1e-9),
        "{:?}",
        c.status()
    );
    let d = c.diagnostic("/mppi_controller", later, topic);
    assert_eq!(
        d.message,
        "stopped: costmap evidence (LiDAR and features) is 1.20 s old (deadline 1.00 s) on /topic/costmap"
    );
    // 0.9 s old is within the deadline: it drives again.
    map.info.map_load_time = header("odom", later - 9 * S / 10).stamp;
    c.on_costmap(&map, later).unwrap();
    assert!(c.tick(later, later).command.drive.speed > 0.0);
    // A map with no evidence at all (a salon that has seen no scan yet, or was just respawned): stop.
    map.info.map_load_time = Default::default();
    c.on_costmap(&map, later).unwrap();
    assert_eq!(c.tick(later, later).command.drive.speed, 0.0);
    assert_eq!(
        c.status(),
        &Status::Stopped(StopReason::StaleEvidence {
            age_s: None,
            limit_s: 1.0
        })
    );
}

#[test]
fn a_frozen_ros_clock_stops_the_vehicle_once_inputs_stop_arriving_on_the_wall_clock() {
    let now = 50 * S;
    let mut c = driving(now);
    // ROS time stands still (dead /clock): every stamp still looks new, but nothing came for 2.5 s.
    let out = c.tick(now, now + 25 * S / 10);
    assert_eq!(out.command.drive.speed, 0.0);
    match c.status() {
        Status::Stopped(StopReason::Silent {
            input: Input::Odometry,
            since_s,
            ..
        }) => assert!((since_s - 2.5).abs() < 1e-9),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_stamp_from_the_future_is_stale_too() {
    let now = 50 * S;
    let mut c = driving(now);
    c.on_odometry(&Sim::default().odometry(now + S), now)
        .unwrap();
    c.tick(now, now);
    assert!(matches!(
        c.status(),
        Status::Stopped(StopReason::Stale {
            input: Input::Odometry,
            ..
        })
    ));
}

#[test]
fn nan_inputs_are_rejected_naming_the_field_and_the_kept_input_stays() {
    let now = 50 * S;
    let mut c = driving(now);
    let mut odom = Sim::default().odometry(now);
    odom.pose.pose.position.x = f64::NAN;
    let e = c.on_odometry(&odom, now).unwrap_err();
    assert!(matches!(
        e,
        InputError::NonFinite {
            field: "pose.pose.position.x",
            ..
        }
    ));
    assert_eq!(
        e.to_string(),
        "Odometry: pose.pose.position.x is NaN, expected a finite number"
    );
    let mut odom = Sim::default().odometry(now);
    odom.twist.twist.linear.x = f64::INFINITY;
    assert!(matches!(
        c.on_odometry(&odom, now).unwrap_err(),
        InputError::NonFinite {
            field: "twist.twist.linear.x",
            ..
        }
    ));
    let mut goal = waypoint(20.0, 5.0, 0.0, now);
    goal.pose.orientation.w = f64::NAN;
    assert!(matches!(
        c.on_waypoint(&goal, now).unwrap_err(),
        InputError::NonFinite {
            field: "pose.orientation.w",
            ..
        }
    ));
    let mut map = costmap(now, |_, _| false);
    map.info.origin.position.y = f64::NAN;
    assert!(matches!(
        c.on_costmap(&map, now).unwrap_err(),
        InputError::NonFinite {
            field: "info.origin.position.y",
            ..
        }
    ));
    let mut map = costmap(now, |_, _| false);
    map.info.resolution = f32::NAN;
    assert!(
        c.on_costmap(&map, now)
            .unwrap_err()
            .to_string()
            .contains("info.resolution")
    );
    // Unknown cells (NaN cost) are fine.
    let mut map = costmap(now, |_, _| false);
    map.cost[7] = f32::NAN;
    c.on_costmap(&map, now).unwrap();
    // The good inputs kept: it still drives, and nothing it sends is NaN.
    let out = c.tick(now, now);
    assert!(matches!(c.status(), Status::Driving { .. }));
    let d = &out.command.drive;
    assert!(
        d.speed.is_finite()
            && d.steering_angle.is_finite()
            && d.steering_angle_velocity.is_finite()
    );
    assert!(
        out.path
            .unwrap()
            .poses
            .iter()
            .all(|p| p.pose.position.x.is_finite())
    );
}

#[test]
fn inputs_outside_odom_and_malformed_cost_maps_are_rejected_with_one_clear_error() {
    let now = 50 * S;
    let mut c = driving(now);
    let mut goal = waypoint(20.0, 5.0, 0.0, now);
    goal.header.frame_id = "map".into();
    assert_eq!(
        c.on_waypoint(&goal, now).unwrap_err().to_string(),
        "waypoint PoseStamped: header.frame_id is \"map\", expected \"odom\""
    );
    let mut goal = waypoint(20.0, 5.0, 0.0, now);
    goal.pose.orientation = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 0.0,
    };
    assert_eq!(
        c.on_waypoint(&goal, now).unwrap_err(),
        InputError::NoRotation {
            msg: "waypoint PoseStamped",
            field: "pose.orientation"
        }
    );
    let mut map = costmap(now, |_, _| false);
    map.header.frame_id = "base_link".into();
    assert!(matches!(
        c.on_costmap(&map, now).unwrap_err(),
        InputError::Frame { msg: "CostMap", .. }
    ));
    let mut map = costmap(now, |_, _| false);
    map.cost.pop();
    assert_eq!(
        c.on_costmap(&map, now).unwrap_err().to_string(),
        "CostMap: cost is 19199 values long, expected info.width*info.height = 160*120 = 19200 (> 0)"
    );
    let mut map = costmap(now, |_, _| false);
    map.cost[3] = 1.5;
    assert!(
        c.on_costmap(&map, now)
            .unwrap_err()
            .to_string()
            .contains("holding 1.5")
    );
    let mut odom = Sim::default().odometry(now);
    odom.header.frame_id = "map".into();
    assert!(matches!(
        c.on_odometry(&odom, now).unwrap_err(),
        InputError::Frame {
            msg: "Odometry",
            ..
        }
    ));
}

#[test]
fn the_same_seed_gives_the_same_commands_on_one_thread_or_two() {
    let run = |threads| {
        let params = MppiParams {
            samples: 300,
            threads,
            ..Default::default()
        };
        let mut c = Controller::new(&params);
        let mut sim = Sim::default();
        let mut commands = Vec::new();
        for k in 0..10 {
            let now = 10 * S + k * TICK_NS;
            c.on_odometry(&sim.odometry(now), now).unwrap();
            c.on_costmap(&costmap(now, |_, _| false), now).unwrap();
            c.on_waypoint(&waypoint(15.0, -6.0, 0.0, now), now).unwrap();
            let d = c.tick(now, now).command.drive;
            sim.drive(f64::from(d.speed), f64::from(d.steering_angle), 0.05);
            commands.push((d.speed.to_bits(), d.steering_angle.to_bits()));
        }
        commands
    };
    let one = run(1);
    assert_eq!(one, run(1));
    assert_eq!(one, run(2));
    // And it does drive.
    assert!(one.iter().any(|&(v, _)| f32::from_bits(v) > 0.0));
}

/// Lockstep: one command per frame stamp, computed only once odometry, cost map and waypoint of that stamp
/// are all in (whatever order they arrive in), stamped with it; a re-sent stamp gets no second answer; an
/// input that never comes stops the vehicle after the wall-clock wait instead of leaving the world waiting.
#[test]
fn in_lockstep_each_frame_is_answered_once_from_that_frames_inputs() {
    let params = MppiParams {
        lockstep: true,
        ..test_params()
    };
    let mut c = Controller::new(&params);
    let sim = Sim::default();
    let free = |_: f64, _: f64| false;
    let frame = 100 * S;
    assert!(c.answer(frame).is_none(), "nothing asked yet");
    c.on_odometry(&sim.odometry(frame - S / 10), frame).unwrap();
    c.on_costmap(&costmap(frame, free), frame).unwrap();
    assert!(
        c.answer(frame).is_none(),
        "odometry and waypoint are behind"
    );
    c.on_waypoint(&waypoint(20.0, 0.0, 0.0, frame), frame)
        .unwrap();
    assert!(c.answer(frame).is_none(), "odometry is behind");
    c.on_odometry(&sim.odometry(frame), frame).unwrap();
    let out = c.answer(frame).expect("all three at the frame's stamp");
    assert_eq!(out.command.header.stamp.sec, 100);
    assert_eq!(out.command.header.stamp.nanosec, 0);
    assert!(out.command.drive.speed > 0.0, "{:?}", c.status());
    // The same frame again (viking_sim re-sends an unanswered frame): no second command.
    c.on_waypoint(&waypoint(20.0, 0.0, 0.0, frame), frame)
        .unwrap();
    assert!(c.answer(frame + S).is_none());

    // The next frame's waypoint never comes: within the wait nothing, after it a command from what there is.
    let next = frame + S / 10;
    c.on_odometry(&sim.odometry(next), frame).unwrap();
    c.on_costmap(&costmap(next, free), frame).unwrap();
    let wait_ns = (params.lockstep_wait_s * 1e9) as i64;
    assert!(c.answer(frame + wait_ns - 1).is_none());
    let late = c.answer(frame + wait_ns).expect("the wait is over");
    assert_eq!(late.command.header.stamp.nanosec, 100_000_000);
    // With the costmap dead too, the answer after the wait is a stop naming the stale input.
    let third = next + S;
    let arrived = frame + wait_ns;
    c.on_waypoint(&waypoint(20.0, 0.0, 0.0, third), arrived)
        .unwrap();
    c.on_odometry(&sim.odometry(third), arrived).unwrap();
    let stop = c
        .answer(arrived + wait_ns)
        .expect("answered after the wait");
    assert_eq!(stop.command.drive.speed, 0.0);
    assert!(
        matches!(
            c.status(),
            Status::Stopped(StopReason::Stale {
                input: Input::CostMap,
                ..
            })
        ),
        "{:?}",
        c.status()
    );
}
