//! The selector's core against closed forms: waypoint geometry for a rotated vehicle and goals on every side,
//! the goal within H, stale scores, the NFE switch, NaN bins, malformed input, goals in map and by GPS, and
//! the output rate on odometry stamps.

use std::f64::consts::{FRAC_PI_2, PI};

use farsight_msgs::HeadingScores;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::{Point, Pose, PoseStamped, Quaternion};
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{NavSatFix, NavSatStatus};
use farsight_msgs::std_msgs::msg::Header;
use frontier_selector::{
    Fallback, FrontierSelector, MapToOdom, Outputs, SelectorParams, Source, wrap,
};

const S: i64 = 1_000_000_000;
const T0: i64 = 1_700_000_000 * S;

fn time(ns: i64) -> Time {
    Time {
        sec: (ns / S) as i32,
        nanosec: (ns % S) as u32,
    }
}

fn header(ns: i64, frame: &str) -> Header {
    Header {
        stamp: time(ns),
        frame_id: frame.into(),
    }
}

fn odom(ns: i64, x: f64, y: f64, yaw: f64) -> Odometry {
    let mut msg = Odometry {
        header: header(ns, "odom"),
        child_frame_id: "base_link".into(),
        ..Default::default()
    };
    msg.pose.pose.position = Point { x, y, z: 1.5 };
    msg.pose.pose.orientation = Quaternion {
        x: 0.0,
        y: 0.0,
        z: (yaw / 2.0).sin(),
        w: (yaw / 2.0).cos(),
    };
    msg
}

/// K bins of 0.1 rad centred on −(K−1)/2·0.1 … +(K−1)/2·0.1.
fn scores(ns: i64, values: Vec<f32>) -> HeadingScores {
    HeadingScores {
        header: header(ns, "base_link"),
        angle_min: -0.1 * values.len().saturating_sub(1) as f32 / 2.0,
        angle_increment: 0.1,
        scores: values,
    }
}

fn goal(frame: &str, x: f64, y: f64) -> PoseStamped {
    PoseStamped {
        header: header(T0, frame),
        pose: Pose {
            position: Point { x, y, z: 2.0 },
            orientation: Quaternion {
                w: 1.0,
                ..Default::default()
            },
        },
    }
}

fn yaw_of(q: &Quaternion) -> f64 {
    2.0 * q.z.atan2(q.w)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

/// Asserts the waypoint lies H ahead of (x, y) along odom heading `yaw`, facing it.
fn assert_waypoint_along(out: &Outputs, (x, y): (f64, f64), yaw: f64, h: f64) {
    let p = &out.waypoint.pose.position;
    assert!(
        close(p.x, x + h * yaw.cos(), 1e-6) && close(p.y, y + h * yaw.sin(), 1e-6),
        "waypoint {p:?}, expected {h} m from ({x}, {y}) along {yaw}"
    );
    assert!(close(p.z, 1.5, 1e-12), "at the vehicle's height");
    let facing = wrap(yaw_of(&out.waypoint.pose.orientation) - yaw);
    // Bin centres come from f32 message fields: a few 1e-9 rad from their f64 values.
    assert!(close(facing, 0.0, 1e-7), "orientation off by {facing}");
    assert_eq!(out.waypoint.header.frame_id, "odom");
}

#[test]
fn no_goal_no_output() {
    let mut core = FrontierSelector::new(&SelectorParams::default());
    core.on_scores(&scores(T0, vec![0.5; 9])).unwrap();
    assert_eq!(
        core.on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0).unwrap(),
        None
    );
    assert!(!core.has_goal());
}

/// A vehicle at (10, −5) facing 0.8 rad with goals 60 m away to its left, right and behind: without scores
/// the waypoint is H along the goal heading α, which is α in base_link and 0.8 + α in odom.
#[test]
fn waypoint_geometry_for_a_rotated_vehicle() {
    let (x, y, yaw) = (10.0f64, -5.0f64, 0.8f64);
    for alpha in [FRAC_PI_2, -FRAC_PI_2, 2.5, -2.5, 0.0] {
        let mut core = FrontierSelector::new(&SelectorParams::default());
        let (gx, gy) = (
            x + 60.0 * (yaw + alpha).cos(),
            y + 60.0 * (yaw + alpha).sin(),
        );
        core.on_goal_pose(&goal("odom", gx, gy)).unwrap();
        let out = core.on_odometry(&odom(T0, x, y, yaw), T0).unwrap().unwrap();
        assert_eq!(out.decision.source, Source::Goal(Fallback::NoScores));
        assert!(close(out.decision.goal_heading, alpha, 1e-9), "{alpha}");
        assert!(close(out.decision.goal_distance_m, 60.0, 1e-9));
        assert!(!out.decision.at_goal);
        assert_waypoint_along(&out, (x, y), yaw + alpha, 20.0);
        assert_eq!(out.values.header.frame_id, "base_link");
        assert_eq!(out.values.header.stamp, time(T0));
        assert_eq!(out.waypoint.header.stamp, time(T0));
    }
}

/// Fresh scores with a peak: the waypoint follows θ_k* of V_k = A_k·D_k, for a goal to the left and a goal
/// behind the ±0.4 rad view (where D_k favours the edge bin nearest the goal).
#[test]
fn frontier_heading_follows_the_best_bin() {
    let (x, y, yaw) = (-3.0f64, 7.0f64, -2.0f64);
    let sigma = 0.5f64;
    // Bins at −0.4 … 0.4 rad; A peaks at −0.2 rad (bin 2).
    let a = vec![0.2f32, 0.5, 0.9, 0.5, 0.2, 0.1, 0.1, 0.1, 0.15];
    for alpha in [0.3, 2.8] {
        let mut core = FrontierSelector::new(&SelectorParams::default());
        let (gx, gy) = (
            x + 80.0 * (yaw + alpha).cos(),
            y + 80.0 * (yaw + alpha).sin(),
        );
        core.on_goal_pose(&goal("odom", gx, gy)).unwrap();
        core.on_scores(&scores(T0, a.clone())).unwrap();
        let out = core
            .on_odometry(&odom(T0 + S / 10, x, y, yaw), T0 + S / 10)
            .unwrap()
            .unwrap();
        // The closed form, bin by bin.
        let theta = |k: usize| -0.4 + 0.1 * k as f64;
        let v: Vec<f64> = (0..a.len())
            .map(|k| {
                let d = wrap(theta(k) - alpha);
                f64::from(a[k]) * (-d * d / (2.0 * sigma * sigma)).exp()
            })
            .collect();
        for (k, (got, want)) in out.values.scores.iter().zip(&v).enumerate() {
            assert!(
                close(f64::from(*got), *want, 1e-6),
                "bin {k}: {got} vs {want}"
            );
        }
        let best = (0..v.len()).max_by(|&i, &j| v[i].total_cmp(&v[j])).unwrap();
        assert_eq!(
            out.decision.source,
            Source::Frontier { bin: best },
            "α {alpha}"
        );
        assert_eq!(best, if alpha < 1.0 { 2 } else { 8 });
        assert_waypoint_along(&out, (x, y), yaw + theta(best), 20.0);
        assert_eq!(
            (out.values.angle_min, out.values.angle_increment),
            (-0.4, 0.1)
        );
    }
}

#[test]
fn within_h_the_waypoint_is_the_goal() {
    let mut core = FrontierSelector::new(&SelectorParams::default());
    core.on_scores(&scores(T0, vec![0.9, 0.1, 0.1])).unwrap();
    // 15 m away at 40° to the right of a vehicle facing north.
    let (gx, gy) = (
        15.0 * (FRAC_PI_2 - 0.7).cos(),
        15.0 * (FRAC_PI_2 - 0.7).sin(),
    );
    core.on_goal_pose(&goal("odom", gx, gy)).unwrap();
    let out = core
        .on_odometry(&odom(T0, 0.0, 0.0, FRAC_PI_2), T0)
        .unwrap()
        .unwrap();
    assert!(out.decision.at_goal);
    let p = &out.waypoint.pose.position;
    assert_eq!((p.x, p.y, p.z), (gx, gy, 2.0));
    assert!(close(
        yaw_of(&out.waypoint.pose.orientation),
        FRAC_PI_2 - 0.7,
        1e-9
    ));
    assert!(close(out.decision.heading, -0.7, 1e-9));
}

#[test]
fn stale_scores_fall_back_to_the_goal_heading_and_say_why() {
    let params = SelectorParams::default();
    let mut core = FrontierSelector::new(&params);
    core.on_goal_pose(&goal("odom", 0.0, 100.0)).unwrap();
    core.on_scores(&scores(T0, vec![0.9, 0.1, 0.1])).unwrap();
    let fresh = core
        .on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0 + S / 2)
        .unwrap()
        .unwrap();
    assert!(matches!(fresh.decision.source, Source::Frontier { .. }));
    let late = T0 + 3 * S / 2;
    let out = core
        .on_odometry(&odom(late, 0.0, 0.0, 0.0), late)
        .unwrap()
        .unwrap();
    let Source::Goal(Fallback::Stale { age_s }) = out.decision.source else {
        panic!("{:?}", out.decision.source);
    };
    assert!(close(age_s, 1.5, 1e-9));
    assert_waypoint_along(&out, (0.0, 0.0), FRAC_PI_2, 20.0);
    let status = out.decision.diagnostic("/frontier_selector");
    assert_eq!(status.level, 1);
    assert!(
        status.message.contains("stale (1.50 s old)"),
        "{}",
        status.message
    );
    // V_k = D_k over the full circle in fallback_bins bins: 1 at the bin nearest +π/2.
    assert_eq!(out.values.scores.len(), params.fallback_bins as usize);
    let inc = 2.0 * PI / 72.0;
    assert!(close(
        f64::from(out.values.angle_min),
        -PI + inc / 2.0,
        1e-6
    ));
    for (k, v) in out.values.scores.iter().enumerate() {
        let d = wrap(-PI + inc * (k as f64 + 0.5) - FRAC_PI_2);
        assert!(close(f64::from(*v), (-d * d / 0.5).exp(), 1e-6), "bin {k}");
    }
}

#[test]
fn use_frontiers_false_is_the_nfe_baseline() {
    let params = SelectorParams {
        use_frontiers: false,
        ..Default::default()
    };
    let mut core = FrontierSelector::new(&params);
    core.on_goal_pose(&goal("odom", 100.0, -100.0)).unwrap();
    core.on_scores(&scores(T0, vec![0.1, 0.1, 0.9])).unwrap();
    let out = core
        .on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0)
        .unwrap()
        .unwrap();
    assert_eq!(out.decision.source, Source::Goal(Fallback::Disabled));
    assert_waypoint_along(&out, (0.0, 0.0), -PI / 4.0, 20.0);
    assert_eq!(out.decision.diagnostic("/n").level, 0);
}

#[test]
fn all_nan_bins_fall_back_to_the_goal_heading() {
    let mut core = FrontierSelector::new(&SelectorParams::default());
    core.on_goal_pose(&goal("odom", -100.0, 0.0)).unwrap();
    core.on_scores(&scores(T0, vec![f32::NAN; 5])).unwrap();
    let out = core
        .on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0)
        .unwrap()
        .unwrap();
    assert_eq!(out.decision.source, Source::Goal(Fallback::NoValidBin));
    assert!(out.values.scores.iter().all(|v| v.is_nan()));
    assert_waypoint_along(&out, (0.0, 0.0), PI, 20.0);
}

#[test]
fn malformed_input_is_refused_naming_the_field() {
    let mut core = FrontierSelector::new(&SelectorParams::default());
    let field = |r: Result<(), frontier_selector::InputError>| r.unwrap_err().field;
    core.on_scores(&scores(T0, vec![0.5, 0.9, 0.5])).unwrap();

    let mut bad = scores(T0, vec![0.5, f32::INFINITY, 0.5]);
    assert_eq!(field(core.on_scores(&bad)), "scores[1]");
    bad.scores[1] = -0.1;
    assert_eq!(field(core.on_scores(&bad)), "scores[1]");
    bad.scores[1] = 0.1;
    bad.angle_increment = f32::NAN;
    assert_eq!(field(core.on_scores(&bad)), "angle_increment");
    bad.angle_increment = -0.1;
    assert_eq!(field(core.on_scores(&bad)), "angle_increment");
    bad.angle_increment = 0.1;
    bad.angle_min = f32::NAN;
    assert_eq!(field(core.on_scores(&bad)), "angle_min");
    assert_eq!(field(core.on_scores(&scores(T0, Vec::new()))), "scores");
    let mut camera_frame = scores(T0, vec![0.1]);
    camera_frame.header.frame_id = "camera_optical".into();
    let e = core.on_scores(&camera_frame).unwrap_err();
    assert_eq!(e.field, "header.frame_id");
    assert!(
        e.to_string()
            .contains("`camera_optical`, expected `base_link`"),
        "{e}"
    );

    let mut g = goal("base_link", 1.0, 2.0);
    assert_eq!(field(core.on_goal_pose(&g)), "header.frame_id");
    g.header.frame_id = "map".into();
    g.pose.position.y = f64::NAN;
    assert_eq!(field(core.on_goal_pose(&g)), "pose.position.y");
    let mut fix = NavSatFix {
        latitude: 40.0,
        longitude: f64::NAN,
        ..Default::default()
    };
    assert_eq!(field(core.on_goal_fix(&fix)), "longitude");
    fix.longitude = -79.0;
    fix.status.status = NavSatStatus::STATUS_NO_FIX;
    assert_eq!(field(core.on_goal_fix(&fix)), "status.status");
    assert!(!core.has_goal(), "refused goals are not kept");

    core.on_goal_pose(&goal("odom", 100.0, 0.0)).unwrap();
    let mut o = odom(T0, 0.0, 0.0, 0.0);
    o.pose.pose.position.x = f64::NAN;
    assert_eq!(
        core.on_odometry(&o, T0).unwrap_err().field,
        "pose.pose.position.x"
    );
    let mut o = odom(T0, 0.0, 0.0, 0.0);
    o.pose.pose.orientation = Quaternion {
        x: 0.0,
        y: 0.0,
        z: 0.0,
        w: 0.0,
    };
    assert_eq!(
        core.on_odometry(&o, T0).unwrap_err().field,
        "pose.pose.orientation"
    );
    let mut o = odom(T0, 0.0, 0.0, 0.0);
    o.child_frame_id = "imu_link".into();
    assert_eq!(
        core.on_odometry(&o, T0).unwrap_err().field,
        "child_frame_id"
    );
    let mut o = odom(T0, 0.0, 0.0, 0.0);
    o.header.frame_id = "map".into();
    assert_eq!(
        core.on_odometry(&o, T0).unwrap_err().field,
        "header.frame_id"
    );

    // The refused scores did not replace the good ones: bin 1 (0 rad, straight at the goal) wins.
    let out = core
        .on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0)
        .unwrap()
        .unwrap();
    assert_eq!(out.decision.source, Source::Frontier { bin: 1 });
}

/// map → odom: odom's origin at (100, −50) in map, turned by +90°, so odom's x axis is map's +y. The map
/// point (100, −30), 20 m along map's +y from odom's origin, is (20, 0) in odom.
#[test]
fn a_goal_in_map_goes_through_map_to_odom() {
    let params = SelectorParams {
        map_to_odom: MapToOdom {
            x: 100.0,
            y: -50.0,
            yaw: FRAC_PI_2,
        },
        ..Default::default()
    };
    let mut core = FrontierSelector::new(&params);
    core.on_goal_pose(&goal("map", 100.0, -30.0)).unwrap();
    let [x, y, z] = core.goal_in_odom().unwrap();
    assert!(
        close(x, 20.0, 1e-9) && close(y, 0.0, 1e-9) && z == 2.0,
        "{x} {y} {z}"
    );
    // A leading slash names the same frame, as in tf2.
    core.on_goal_pose(&goal("/map", 70.0, -50.0)).unwrap();
    let [x, y, _] = core.goal_in_odom().unwrap();
    assert!(close(x, 0.0, 1e-9) && close(y, 30.0, 1e-9), "{x} {y}");
    let out = core
        .on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0)
        .unwrap()
        .unwrap();
    assert_waypoint_along(&out, (0.0, 0.0), FRAC_PI_2, 20.0);
}

/// A GPS goal 0.001° north and 0.001° east of the ENU origin: to first order (error < 1 mm at 100 m) it lies
/// M·Δφ north and N·cos φ·Δλ east, with WGS84's meridian and prime-vertical radii of curvature.
#[test]
fn a_gps_goal_lands_in_enu_about_the_origin() {
    let params = SelectorParams::default();
    let o = params.enu_origin;
    let mut core = FrontierSelector::new(&params);
    let fix = |lat: f64, lon: f64, alt: f64| NavSatFix {
        header: header(T0, "gps_link"),
        latitude: lat,
        longitude: lon,
        altitude: alt,
        ..Default::default()
    };
    core.on_goal_fix(&fix(o.latitude_deg, o.longitude_deg, o.altitude_m))
        .unwrap();
    let at_origin = core.goal_in_odom().unwrap();
    assert!(at_origin.iter().all(|v| v.abs() < 1e-6), "{at_origin:?}");

    let (a, f) = (6_378_137.0f64, 1.0 / 298.257_223_563);
    let e2 = f * (2.0 - f);
    let phi = o.latitude_deg.to_radians();
    let w = 1.0 - e2 * phi.sin().powi(2);
    let (m, n) = (a * (1.0 - e2) / w.powf(1.5), a / w.sqrt());
    let d = 0.001f64;
    core.on_goal_fix(&fix(o.latitude_deg + d, o.longitude_deg + d, f64::NAN))
        .unwrap();
    let [east, north, up] = core.goal_in_odom().unwrap();
    let (want_east, want_north) = (n * phi.cos() * d.to_radians(), m * d.to_radians());
    assert!(close(east, want_east, 0.01), "east {east} vs {want_east}");
    assert!(
        close(north, want_north, 0.01),
        "north {north} vs {want_north}"
    );
    // A NaN altitude puts the goal on the origin's height: the tangent plane drops by d²/2R.
    assert!(up < 0.0 && up > -0.01, "up {up}");
}

/// 50 Hz odometry for 2 s at rate_hz 10 gives 20 outputs, each stamped with its odometry; time going back
/// (a simulator reset) restarts the schedule at once.
#[test]
fn outputs_follow_odometry_stamps_at_most_at_rate_hz() {
    let mut core = FrontierSelector::new(&SelectorParams::default());
    core.on_goal_pose(&goal("odom", 100.0, 0.0)).unwrap();
    let mut stamps = Vec::new();
    for i in 0..100 {
        // ±3 ms of jitter does not lose outputs.
        let t = T0 + i * 20_000_000 + [0, 3_000_000, -3_000_000][i as usize % 3];
        if let Some(out) = core.on_odometry(&odom(t, 0.0, 0.0, 0.0), t).unwrap() {
            assert_eq!(out.values.header.stamp, time(t));
            stamps.push(t);
        }
    }
    assert_eq!(stamps.len(), 20, "{stamps:?}");
    // The schedule keeps its phase: one output in each 100 ms slot from the first.
    let slots: std::collections::BTreeSet<i64> =
        stamps.iter().map(|t| (t - T0) / 100_000_000).collect();
    assert_eq!(slots.len(), 20, "{stamps:?}");
    let reset = T0 + S / 10;
    assert!(
        core.on_odometry(&odom(reset, 0.0, 0.0, 0.0), reset)
            .unwrap()
            .is_some()
    );
}

/// Lockstep: odometry only moves the vehicle; each new heading-scores message is answered once, from the
/// newest pose, stamped with the scores (the camera frame's stamp), and a frame sent again is not answered
/// twice.
#[test]
fn in_lockstep_each_scores_message_is_answered_once_with_its_stamp() {
    let mut core = FrontierSelector::new(&SelectorParams {
        lockstep: true,
        ..SelectorParams::default()
    });
    core.on_goal_pose(&goal("odom", 100.0, 0.0)).unwrap();
    assert_eq!(core.lockstep_output(), None, "no scores, no odometry yet");
    assert_eq!(
        core.on_odometry(&odom(T0, 0.0, 0.0, 0.0), T0).unwrap(),
        None,
        "odometry alone answers nothing in lockstep"
    );
    let frame = T0 + S / 10;
    core.on_scores(&scores(frame, vec![0.5; 9])).unwrap();
    // Odometry newer than the frame moves the vehicle but still answers nothing.
    assert_eq!(
        core.on_odometry(&odom(frame + S / 50, 2.0, 1.0, 0.0), frame + S / 50)
            .unwrap(),
        None
    );
    let out = core.lockstep_output().expect("the frame is answered");
    assert_eq!(out.values.header.stamp, time(frame));
    assert_eq!(out.waypoint.header.stamp, time(frame));
    // The goal 98 m ahead and 1 m to the right of (2, 1): flat scores put the waypoint on the goal heading.
    let alpha = (-1.0f64).atan2(98.0);
    assert!(close(out.decision.goal_heading, alpha, 1e-9));
    assert_eq!(core.lockstep_output(), None, "answered once");
    core.on_scores(&scores(frame, vec![0.5; 9])).unwrap();
    assert_eq!(core.lockstep_output(), None, "the same frame again");
    core.on_scores(&scores(frame + S / 10, vec![0.5; 9]))
        .unwrap();
    let next = core.lockstep_output().expect("the next frame is answered");
    assert_eq!(next.values.header.stamp, time(frame + S / 10));
}
