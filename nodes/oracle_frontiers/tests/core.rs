//! The core on hand-built worlds: a corridor that is the only way out puts the one true frontier at its
//! bearing; the answer is `farsight eval`'s construction for the same pose; the layout is affordance_head's;
//! a frame waits for its pose, is answered once, and bad input is refused by name.

use std::f64::consts::{FRAC_PI_2, PI};

use farsight_heading::HeadingBins;
use farsight_label::frontier::FrontierRule;
use farsight_label::sample::{LabelParams, frontier_scores};
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::Quaternion;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::{CameraInfo, Image};
use farsight_sensors::Intrinsics;
use farsight_vision::Placement;
use farsight_world::{GeoOrigin, Grid, Material, TreeIndex, World};
use oracle_frontiers::{OracleError, OracleFrontiers, OracleParams, TrueMap};

/// The vehicle's yaw in the world, and the corridor's bearing from it in base_link [rad].
const YAW: f64 = 0.7;
const CORRIDOR: f64 = 0.35;
const CORRIDOR_HALF_WIDTH_M: f64 = 2.0;
/// The corridor reaches this far from the vehicle, where an open ring begins; the ring ends at `RING_OUT_M`.
const RING_IN_M: f64 = 40.0;
const RING_OUT_M: f64 = 70.0;

/// 200 m × 200 m of water around the vehicle at (0, 0), but for a trail corridor from the vehicle at
/// `CORRIDOR` from its heading out to an open ring of trail: every goal on the 60 m circle is reachable, and
/// only through the corridor.
fn corridor_world() -> World {
    let (w, res) = (400, 0.5);
    let mut materials = Grid::filled(w, w, res, [-100.0, -100.0], Material::Water);
    let bearing = YAW + CORRIDOR;
    let (s, c) = bearing.sin_cos();
    for row in 0..w {
        for col in 0..w {
            let [x, y] = materials.center(col, row);
            let (along, across) = (x * c + y * s, -x * s + y * c);
            let r = x.hypot(y);
            let corridor =
                (0.0..=RING_IN_M).contains(&along) && across.abs() <= CORRIDOR_HALF_WIDTH_M;
            if corridor || (RING_IN_M..=RING_OUT_M).contains(&r) {
                materials.data[row * w + col] = Material::Trail;
            }
        }
    }
    World {
        heights: Grid::filled(w, w, res, [-100.0, -100.0], 0.0),
        materials,
        trees: TreeIndex::new(Vec::new(), [-100.0, -100.0], [100.0, 100.0], 8.0),
        origin: GeoOrigin {
            latitude_deg: 40.44,
            longitude_deg: -79.94,
            altitude_m: 300.0,
        },
    }
}

fn params() -> OracleParams {
    OracleParams {
        course: "unused: the tests build the world".into(),
        radius_m: 60.0,
        ..Default::default()
    }
}

/// The simulated Viking's camera, 512×272, as viking_sim's CameraInfo gives it.
fn camera_info() -> CameraInfo {
    let camera = Intrinsics::tartan_drive().downscaled(2);
    let mut info = CameraInfo {
        width: camera.width,
        height: camera.height,
        k: camera.k(),
        ..Default::default()
    };
    info.header.frame_id = "camera_optical".into();
    info
}

fn stamp(ms: i64) -> Time {
    Time {
        sec: (ms / 1000) as i32,
        nanosec: (ms % 1000) as u32 * 1_000_000,
    }
}

fn odometry(ms: i64, x: f64, y: f64, yaw: f64) -> Odometry {
    let mut odom = Odometry::default();
    odom.header.stamp = stamp(ms);
    odom.header.frame_id = "odom".into();
    odom.child_frame_id = "base_link".into();
    odom.pose.pose.position.x = x;
    odom.pose.pose.position.y = y;
    let (s, c) = (0.5 * yaw).sin_cos();
    odom.pose.pose.orientation = Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    };
    odom
}

fn image(ms: i64) -> Image {
    let mut image = Image::default();
    image.header.stamp = stamp(ms);
    image.header.frame_id = "camera_optical".into();
    image
}

fn core(truth: TrueMap) -> OracleFrontiers {
    let mut core = OracleFrontiers::new(&params(), truth);
    core.on_camera_info(&camera_info()).unwrap();
    core
}

/// What `farsight eval` computes as the true frontiers of a pose: the field of view of the model's input
/// (the dataset's rule), the labels planned on the true map, P_k in view.
fn eval_true_frontiers(truth: &TrueMap, x: f64, y: f64, yaw: f64) -> Option<Vec<f32>> {
    let p = params();
    let info = camera_info();
    let seen = Placement::new(
        [info.width, info.height],
        [p.input_width as u32, p.input_height as u32],
        p.fit(),
    )
    .camera_info(&info);
    let label = LabelParams {
        radius_m: p.radius_m,
        cell_m: p.cell_m,
        goals: p.goals as usize,
        rule: FrontierRule::for_camera(&seen, &p.mount(), p.bins().unwrap(), p.min_distance_m)
            .unwrap(),
    };
    frontier_scores(&truth.view(), |q| truth.pixel(q), [x, y], yaw, &label)
        .ok()
        .map(|(_, scores)| scores)
}

fn same(a: &[f32], b: &[f32]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

#[test]
fn the_only_corridor_out_is_the_one_true_frontier() {
    let mut core = core(TrueMap::new(&corridor_world(), 0.44));
    core.on_odometry(&odometry(1000, 0.0, 0.0, YAW)).unwrap();
    core.on_image(&image(1000)).unwrap();
    let out = core.answer().unwrap().unwrap();
    let bins = params().bins().unwrap();
    let a = &out.scores;
    let frontiers: Vec<usize> = (0..bins.count).filter(|&k| a[k] == 1.0).collect();
    let deg = |k: usize| bins.centre(k).to_degrees();
    println!(
        "frontier bins at {:?}°",
        frontiers.iter().map(|&k| deg(k)).collect::<Vec<_>>()
    );
    // The corridor is seen over ±atan(2/40) ≈ ±2.9° from its axis; a bin is 1.4° wide.
    let reach = (CORRIDOR_HALF_WIDTH_M / RING_IN_M).atan() + bins.increment();
    assert!(!frontiers.is_empty());
    for &k in &frontiers {
        assert!(
            (bins.centre(k) - CORRIDOR).abs() <= reach,
            "a frontier at {:.1}°, the corridor is at {:.1}°",
            deg(k),
            CORRIDOR.to_degrees()
        );
    }
    let axis = bins.bin_of(CORRIDOR).unwrap();
    assert!(frontiers.iter().any(|&k| k.abs_diff(axis) <= 1));
    // Every other bin in view is 0; the view is the cropped 94° lens, so ±60° is outside it.
    assert!(a.iter().all(|&v| v.is_nan() || v == 0.0 || v == 1.0));
    assert_eq!(a[bins.bin_of(0.0).unwrap()], 0.0);
    assert!(a[bins.bin_of(-60f64.to_radians()).unwrap()].is_nan());
    assert!(a[bins.bin_of(60f64.to_radians()).unwrap()].is_nan());
}

#[test]
fn the_scores_are_evals_true_frontiers_in_affordance_heads_layout() {
    let truth = TrueMap::new(&corridor_world(), 0.44);
    let mut core = core(truth.clone());
    // On the corridor, looking along it and away from it (no frontier in view), and in the ring along it.
    for (i, &(x, y, yaw, seen)) in [
        (0.0, 0.0, YAW, true),
        (
            5.0 * (YAW + CORRIDOR).cos(),
            5.0 * (YAW + CORRIDOR).sin(),
            YAW + CORRIDOR,
            true,
        ),
        (0.0, 0.0, YAW - 1.2, false),
        (-50.0, 20.0, 1.2, true),
    ]
    .iter()
    .enumerate()
    {
        let ms = 100 * i as i64;
        core.on_odometry(&odometry(ms, x, y, yaw)).unwrap();
        core.on_image(&image(ms)).unwrap();
        let out = core.answer().unwrap().unwrap();
        let expected = eval_true_frontiers(&truth, x, y, yaw).unwrap();
        assert!(
            same(&out.scores, &expected),
            "at ({x}, {y}, {yaw}): {:?} vs {expected:?}",
            out.scores
        );
        assert_eq!(
            out.scores.contains(&1.0),
            seen,
            "a frontier in view at ({x}, {y}, {yaw})"
        );
        // affordance_head's defaults: 128 bins over [−π/2, π/2), centres, base_link, the image's stamp.
        let bins = HeadingBins {
            count: 128,
            min: -FRAC_PI_2,
            max: FRAC_PI_2,
        };
        assert_eq!(out.scores.len(), 128);
        assert_eq!(out.angle_min, bins.centre(0) as f32);
        assert_eq!(out.angle_increment, (PI / 128.0) as f32);
        assert_eq!(out.header.frame_id, "base_link");
        assert_eq!(out.header.stamp, stamp(ms));
    }
}

#[test]
fn a_frame_waits_for_its_pose_takes_the_newest_odometry_before_it_and_is_answered_once() {
    let truth = TrueMap::new(&corridor_world(), 0.44);
    let mut core = core(truth.clone());
    let along = |d: f64| [d * (YAW + CORRIDOR).cos(), d * (YAW + CORRIDOR).sin()];
    let [x0, y0] = along(3.0);
    core.on_odometry(&odometry(980, x0, y0, YAW)).unwrap();
    // The frame at 1.000 s came before its odometry: it waits.
    core.on_image(&image(1000)).unwrap();
    assert!(core.answer().is_none());
    // Odometry after it decides its pose: the newest at or before 1.000 s, i.e. 0.980 s.
    let [x1, y1] = along(8.0);
    core.on_odometry(&odometry(1020, x1, y1, YAW)).unwrap();
    let out = core.answer().unwrap().unwrap();
    assert_eq!(out.header.stamp, stamp(1000));
    assert!(same(
        &out.scores,
        &eval_true_frontiers(&truth, x0, y0, YAW).unwrap()
    ));
    assert!(!same(
        &out.scores,
        &eval_true_frontiers(&truth, x1, y1, YAW).unwrap()
    ));
    // The same frame sent again (lockstep resends it) is not answered again.
    core.on_image(&image(1000)).unwrap();
    assert!(core.answer().is_none());
    core.on_odometry(&odometry(1040, x1, y1, YAW)).unwrap();
    assert!(core.answer().is_none());
    // A new frame with odometry at its very stamp is answered at once.
    core.on_image(&image(1040)).unwrap();
    let out = core.answer().unwrap().unwrap();
    assert_eq!(out.header.stamp, stamp(1040));
}

#[test]
fn bad_input_is_refused_with_what_is_wrong() {
    let mut core = OracleFrontiers::new(&params(), TrueMap::new(&corridor_world(), 0.44));
    let message = |e: OracleError| e.to_string();
    // No camera yet.
    let e = message(core.on_image(&image(0)).unwrap_err());
    assert!(e.contains("no CameraInfo"), "{e}");
    let mut bad = camera_info();
    bad.k[0] = f64::NAN;
    let e = message(core.on_camera_info(&bad).unwrap_err());
    assert!(e.contains("camera_info") && e.contains("fx"), "{e}");
    core.on_camera_info(&camera_info()).unwrap();
    let mut other = image(0);
    other.header.frame_id = "lidar_link".into();
    let e = message(core.on_image(&other).unwrap_err());
    assert!(
        e.contains("lidar_link") && e.contains("camera_optical"),
        "{e}"
    );

    let mut odom = odometry(0, 0.0, 0.0, 0.0);
    odom.header.frame_id = "map_of_elsewhere".into();
    let e = message(core.on_odometry(&odom).unwrap_err());
    assert!(
        e.contains("header.frame_id") && e.contains("map_of_elsewhere"),
        "{e}"
    );
    let mut odom = odometry(0, 0.0, 0.0, 0.0);
    odom.child_frame_id = "camera_optical".into();
    let e = message(core.on_odometry(&odom).unwrap_err());
    assert!(e.contains("child_frame_id"), "{e}");
    let e = message(
        core.on_odometry(&odometry(0, f64::NAN, 0.0, 0.0))
            .unwrap_err(),
    );
    assert!(
        e.contains("pose.pose.position.x") && e.contains("NaN"),
        "{e}"
    );
    let mut odom = odometry(0, 0.0, 0.0, 0.0);
    odom.pose.pose.orientation.w = 2.0;
    let e = message(core.on_odometry(&odom).unwrap_err());
    assert!(e.contains("unit quaternion"), "{e}");

    // Odometry that stopped long before the frame gives no pose.
    core.on_odometry(&odometry(0, 0.0, 0.0, YAW)).unwrap();
    core.on_image(&image(1000)).unwrap();
    core.on_odometry(&odometry(1500, 0.0, 0.0, YAW)).unwrap();
    let e = message(core.answer().unwrap().unwrap_err());
    assert!(
        e.contains("1.000 s older") && e.contains("odom_max_age_s"),
        "{e}"
    );

    let e = message(
        TrueMap::of_course(std::path::Path::new("courses/no_such_course.yaml"))
            .err()
            .unwrap(),
    );
    assert!(e.contains("no_such_course.yaml"), "{e}");
}

/// A clock that jumps back (a simulator started again, a bag played again) starts the odometry over, so
/// the new run's frames get their poses at once. Found by farsight_fuzz replaying its drive in a loop: the
/// poses kept from before the jump, newer than every new one, had each new pose dropped on arrival (older
/// than the newest by more than the 2 s kept), so no frame was answered until the clock caught up, and every
/// loop added two seconds of poses that were never dropped.
#[test]
fn a_clock_that_jumps_back_starts_the_odometry_over() {
    let truth = TrueMap::new(&corridor_world(), 0.44);
    let mut core = core(truth.clone());
    let (x, y) = (3.0 * (YAW + CORRIDOR).cos(), 3.0 * (YAW + CORRIDOR).sin());
    for ms in (0..=10_000).step_by(20) {
        core.on_odometry(&odometry(ms, x, y, YAW)).unwrap();
    }
    core.on_odometry(&odometry(980, x, y, YAW)).unwrap();
    core.on_odometry(&odometry(1000, x, y, YAW)).unwrap();
    core.on_image(&image(990)).unwrap();
    let out = core.answer().unwrap().unwrap();
    assert_eq!(out.header.stamp, stamp(990));
    assert!(same(
        &out.scores,
        &eval_true_frontiers(&truth, x, y, YAW).unwrap()
    ));
}
