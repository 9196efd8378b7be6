//! Registration of costmaps into a satellite pixel grid, against a closed-form world: the odom frame is the
//! ENU frame turned and shifted by a known transform, GPS is exact, and every costmap cell holds an analytic
//! cost field, so the registered map must equal that field wherever the vehicle looked.

use std::f64::consts::PI;

use farsight_bag::{BagWriter, Qos};
use farsight_msgs::CostMap;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::geometry_msgs::msg::{Point, Pose, PoseWithCovariance, Quaternion};
use farsight_msgs::nav_msgs::msg::{MapMetaData, Odometry};
use farsight_msgs::sensor_msgs::msg::{NavSatFix, NavSatStatus};
use farsight_msgs::std_msgs::msg::Header;
use farsight_prior::PriorError;
use farsight_prior::registration::{LogTopics, Registration, Track, read_track, register_bag};
use farsight_vehicle::geodesy::{EnuFrame, Geodetic};

/// The hidden truth: cost at an ENU point.
fn true_cost(e: [f64; 2]) -> f64 {
    0.5 + 0.4 * (e[0] / 7.0).sin() * (e[1] / 11.0).cos()
}
/// |∇ true_cost| never exceeds this [1/m].
const MAX_GRADIENT: f64 = 0.4 / 7.0 + 0.4 / 11.0;

const ODOM_YAW: f64 = 0.6;
const ODOM_SHIFT: [f64; 2] = [100.0, -40.0];
/// Satellite pixels: 0.4 m, the west/north edge in ENU.
const PIXEL_M: f64 = 0.4;
const WEST: f64 = -150.0;
const NORTH: f64 = 150.0;
const SIZE: usize = 750;

fn origin() -> Geodetic {
    Geodetic {
        latitude_deg: 40.44,
        longitude_deg: -79.94,
        altitude_m: 300.0,
    }
}

fn odom_to_enu(p: [f64; 2]) -> [f64; 2] {
    let (s, c) = ODOM_YAW.sin_cos();
    [
        c * p[0] - s * p[1] + ODOM_SHIFT[0],
        s * p[0] + c * p[1] + ODOM_SHIFT[1],
    ]
}

fn enu_to_odom(e: [f64; 2]) -> [f64; 2] {
    let (s, c) = ODOM_YAW.sin_cos();
    let d = [e[0] - ODOM_SHIFT[0], e[1] - ODOM_SHIFT[1]];
    [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
}

fn stamp(t: f64) -> Time {
    Time {
        sec: t.floor() as i32,
        nanosec: ((t - t.floor()) * 1e9).round() as u32,
    }
}

fn header(t: f64, frame: &str) -> Header {
    Header {
        stamp: stamp(t),
        frame_id: frame.into(),
    }
}

/// The vehicle's path in ENU: an arc of 60 m radius, 20 s at 4 m/s.
fn enu_position(t: f64) -> [f64; 2] {
    let a = t * 4.0 / 60.0;
    [-60.0 + 60.0 * a.cos(), 60.0 * a.sin() - 30.0]
}

fn odometry(t: f64) -> Odometry {
    let p = enu_to_odom(enu_position(t));
    Odometry {
        header: header(t, "odom"),
        child_frame_id: "base_link".into(),
        pose: PoseWithCovariance {
            pose: Pose {
                position: Point {
                    x: p[0],
                    y: p[1],
                    z: 0.0,
                },
                orientation: Quaternion {
                    w: 1.0,
                    ..Default::default()
                },
            },
            covariance: [0.0; 36],
        },
        ..Default::default()
    }
}

fn fix(t: f64, status: i8) -> NavSatFix {
    let e = enu_position(t);
    let g = EnuFrame::new(origin()).enu_to_geodetic([e[0], e[1], 0.0]);
    NavSatFix {
        header: header(t, "gps"),
        status: NavSatStatus { status, service: 1 },
        latitude: g.latitude_deg,
        longitude: g.longitude_deg,
        altitude: g.altitude_m,
        ..Default::default()
    }
}

/// A 40×40 costmap of 0.5 m cells centred on the vehicle in odom, its grid turned by `yaw`; the first five
/// rows are unknown.
fn costmap(t: f64, yaw: f64) -> CostMap {
    let (n, res) = (40usize, 0.5f64);
    let centre = enu_to_odom(enu_position(t));
    let (s, c) = yaw.sin_cos();
    let half = n as f64 * res / 2.0;
    let origin = [
        centre[0] - (c * half - s * half),
        centre[1] - (s * half + c * half),
    ];
    let mut cost = vec![f32::NAN; n * n];
    for r in 5..n {
        for col in 0..n {
            let g = [(col as f64 + 0.5) * res, (r as f64 + 0.5) * res];
            let o = [
                origin[0] + c * g[0] - s * g[1],
                origin[1] + s * g[0] + c * g[1],
            ];
            cost[r * n + col] = true_cost(odom_to_enu(o)) as f32;
        }
    }
    CostMap {
        header: header(t, "odom"),
        info: MapMetaData {
            map_load_time: stamp(t),
            resolution: res as f32,
            width: n as u32,
            height: n as u32,
            origin: Pose {
                position: Point {
                    x: origin[0],
                    y: origin[1],
                    z: 0.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: (yaw / 2.0).sin(),
                    w: (yaw / 2.0).cos(),
                },
            },
        },
        cost,
    }
}

fn write_log(dir: &std::path::Path, broken_costmap_at: Option<usize>) {
    let mut bag = BagWriter::create(dir).unwrap();
    let qos = [Qos::default()];
    bag.add_topic::<Odometry>("/odom", &qos).unwrap();
    bag.add_topic::<NavSatFix>("/gps/fix", &qos).unwrap();
    bag.add_topic::<CostMap>("/salon/costmap", &qos).unwrap();
    for i in 0..=1000 {
        let t = 100.0 + i as f64 * 0.02;
        let ns = (t * 1e9) as u64;
        bag.write("/odom", ns, &odometry(t)).unwrap();
        if i % 20 == 0 {
            // Every third fix reports no fix (and a position registration must not use).
            let status = if i % 60 == 0 { -1 } else { 0 };
            let mut f = fix(t, status);
            if status < 0 {
                f.latitude += 0.01;
            }
            bag.write("/gps/fix", ns, &f).unwrap();
        }
        if i % 50 == 0 {
            let mut map = costmap(t, if i % 100 == 0 { 0.0 } else { 0.3 });
            if broken_costmap_at == Some(i / 50) {
                map.cost.pop();
            }
            bag.write("/salon/costmap", ns, &map).unwrap();
        }
    }
    bag.finish().unwrap();
}

fn geodetic_to_pixel(g: Geodetic) -> Option<[f64; 2]> {
    let e = EnuFrame::new(origin()).geodetic_to_enu(g);
    Some([(e[0] - WEST) / PIXEL_M, (NORTH - e[1]) / PIXEL_M])
}

fn pixel_centre_enu(col: usize, row: usize) -> [f64; 2] {
    [
        WEST + (col as f64 + 0.5) * PIXEL_M,
        NORTH - (row as f64 + 0.5) * PIXEL_M,
    ]
}

#[test]
fn registered_costmaps_equal_the_field_they_were_cut_from() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("drive");
    write_log(&bag, None);
    let mut registration = Registration::new(SIZE, SIZE);
    let mut calls = 0;
    let result = register_bag(
        &bag,
        &LogTopics::default(),
        &mut registration,
        &geodetic_to_pixel,
        &mut |_, _| calls += 1,
    )
    .unwrap();

    // The alignment finds the odom frame's pose in ENU (the ENU frame here is at the first good fix).
    let a = result.alignment;
    let first_fix = enu_position(100.4);
    let mapped = a.odom_to_enu(enu_to_odom([10.0, 20.0]));
    // Tangent planes 60 m apart differ by about 1e-5 rad, hence the tolerances.
    assert!(
        (a.rotation - ODOM_YAW).abs() < 1e-4,
        "rotation {}",
        a.rotation
    );
    assert!(
        ((mapped[0] - (10.0 - first_fix[0])).abs() < 5e-3)
            && ((mapped[1] - (20.0 - first_fix[1])).abs() < 5e-3),
        "{mapped:?}"
    );
    assert!(a.rms_m < 1e-3, "rms {} m", a.rms_m);
    assert_eq!(a.pairs, 34, "no-fix reports are not paired");
    assert_eq!(result.costmaps, 21);
    assert_eq!(calls, 21);
    assert!(result.skipped.is_empty(), "{:?}", result.skipped);

    // Every labelled pixel equals the field within the costmap's half-cell discretisation.
    let cost = registration.cost();
    let bound = MAX_GRADIENT * 0.5 * 2f64.sqrt() * 0.5 + 1e-6;
    let (mut labelled, mut worst) = (0usize, 0f64);
    for row in 0..SIZE {
        for col in 0..SIZE {
            let c = cost[row * SIZE + col];
            if c.is_nan() {
                continue;
            }
            labelled += 1;
            worst = worst.max((f64::from(c) - true_cost(pixel_centre_enu(col, row))).abs());
        }
    }
    assert!(worst <= bound, "worst error {worst} > {bound}");
    // The swath: 80 m of driving under a 20 m wide map (17.5 m known) covers about 80 × 17.5 m² plus the
    // ends; pixels are 0.16 m².
    let area = labelled as f64 * PIXEL_M * PIXEL_M;
    assert!((1300.0..2400.0).contains(&area), "labelled {area} m²");
    // Far from the track nothing is known.
    assert!(cost[0].is_nan() && cost[SIZE * SIZE - 1].is_nan());
    println!(
        "registered {labelled} pixels ({area:.0} m²), worst error {worst:.4} (bound {bound:.4})"
    );
}

#[test]
fn a_malformed_costmap_is_skipped_by_name_and_the_rest_still_register() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("drive");
    write_log(&bag, Some(3));
    let mut registration = Registration::new(SIZE, SIZE);
    let result = register_bag(
        &bag,
        &LogTopics::default(),
        &mut registration,
        &geodetic_to_pixel,
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(result.costmaps, 20);
    assert_eq!(result.skipped.len(), 1);
    assert!(
        result.skipped[0].contains("costmap at 103000000000 ns"),
        "{}",
        result.skipped[0]
    );
}

#[test]
fn a_log_without_gps_positions_is_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("drive");
    let mut writer = BagWriter::create(&bag).unwrap();
    writer.add_topic::<Odometry>("/odom", &[]).unwrap();
    writer.add_topic::<NavSatFix>("/gps/fix", &[]).unwrap();
    for i in 0..10 {
        let t = i as f64;
        writer
            .write("/odom", (t * 1e9) as u64, &odometry(t))
            .unwrap();
        writer
            .write("/gps/fix", (t * 1e9) as u64, &fix(t, -1))
            .unwrap();
    }
    writer.finish().unwrap();
    let mut registration = Registration::new(10, 10);
    let err = register_bag(
        &bag,
        &LogTopics::default(),
        &mut registration,
        &geodetic_to_pixel,
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(matches!(err, PriorError::NoFixes), "{err}");

    let other = LogTopics {
        gps: "/fix".into(),
        ..LogTopics::default()
    };
    let err = register_bag(
        &bag,
        &other,
        &mut registration,
        &geodetic_to_pixel,
        &mut |_, _| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("topic /fix is not in"), "{err}");
}

/// A real outdoor log (Clearpath Husky, 395 s, wheel odometry and a consumer GPS): the odom track aligns to
/// GPS with metre-level residuals, as wheel odometry drifting against a GPS of a few metres' error should.
#[test]
fn the_real_husky_log_aligns_odometry_to_gps() {
    let Some(bag) = farsight_testkit::shared_data("rosbag/husky_test1/ros2_mcap") else {
        return;
    };
    let reader = farsight_bag::BagReader::open(&bag).unwrap();
    let topics = LogTopics {
        odometry: "/husky_velocity_controller/odom".into(),
        gps: "/fix".into(),
        costmap: String::new(),
    };
    let (track, fixes) = read_track(&reader, &topics).unwrap();
    let alignment = farsight_prior::registration::Alignment::fit(&track, &fixes).unwrap();
    let span = track_span(&track);
    println!(
        "husky: {} fixes paired, track {span:.0} m, rotation {:.1}°, rms {:.2} m",
        alignment.pairs,
        alignment.rotation * 180.0 / PI,
        alignment.rms_m
    );
    assert!(alignment.pairs > 500, "{} pairs", alignment.pairs);
    assert!(span > 50.0, "the Husky drove {span} m");
    assert!(alignment.rms_m < 10.0, "rms {} m", alignment.rms_m);
}

fn track_span(track: &Track) -> f64 {
    let s = track.samples();
    s.iter()
        .flat_map(|a| {
            s.iter()
                .step_by(50)
                .map(move |b| (a.x - b.x).hypot(a.y - b.y))
        })
        .fold(0.0, f64::max)
}

/// A lethal cell (a LiDAR step) seen once among nine passable observations stays lethal evidence, and the
/// passable mean leaves it out (averaging would have made it cost 0.28, passable).
#[test]
fn lethal_observations_are_kept_apart_from_the_mean() {
    let mut registration = Registration::new(4, 4);
    let map = |cost_of_cell_0: f32| CostMap {
        header: header(0.0, "odom"),
        info: MapMetaData {
            map_load_time: stamp(0.0),
            resolution: 1.0,
            width: 2,
            height: 1,
            origin: Pose {
                position: Point {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
            },
        },
        cost: vec![cost_of_cell_0, 0.2],
    };
    // odom (x, y) in metres = pixel (col, row).
    for k in 0..10 {
        let cost = if k == 4 { 1.0 } else { 0.2 };
        registration.add(&map(cost), Some).unwrap();
    }
    let (cost, lethal) = (registration.cost(), registration.lethal());
    assert!((cost[0] - 0.2).abs() < 1e-6, "passable mean {}", cost[0]);
    assert_eq!(lethal[0], 1.0);
    assert_eq!(lethal[1], 0.0, "never lethal");
    assert!(lethal[2].is_nan() && cost[2].is_nan(), "never observed");
    assert_eq!(registration.counts()[0], 10);
}
