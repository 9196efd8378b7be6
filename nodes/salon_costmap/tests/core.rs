//! salon_costmap's core against independent references: scikit-learn's GP, scipy's Welch, the pinhole closed
//! form, the simulator's IMU and its LiDAR cloud format; malformed inputs are refused with a named problem.

use std::time::Duration;

use farsight_msgs::{
    FeatureMap,
    builtin_interfaces::msg::Time,
    nav_msgs::msg::Odometry,
    sensor_msgs::msg::{Imu, PointCloud2},
    std_msgs::msg::Header,
};
use farsight_sensors::{HitKind, LidarPoint, point_cloud2};
use rand::rngs::ChaCha8Rng;
use rand::{RngExt, SeedableRng};
use salon_costmap::{Centres, Gp, Kernel, SalonCostmap, SalonParams, welch};

fn peer(mode: &str, request: serde_json::Value) -> serde_json::Value {
    let reply = farsight_testkit::peer_exchange(
        "salon_reference.py",
        &[mode],
        request.to_string().as_bytes(),
    );
    serde_json::from_slice(&reply).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn gp_mean_and_std_equal_scikit_learn() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (n, m, d) = (80, 40, 16);
    let x: Vec<f32> = (0..n * d).map(|_| rng.random::<f32>()).collect();
    let y: Vec<f64> = (0..n).map(|_| rng.random::<f64>()).collect();
    let q: Vec<f32> = (0..m * d).map(|_| rng.random::<f32>()).collect();
    let kernel = Kernel {
        lengthscale: 0.8,
        signal_variance: 0.3,
        noise_variance: 0.01,
    };
    let (mean, std) = Gp::fit(kernel, &x, d, &y).unwrap().predict(&q);
    let rows = |v: &[f32]| -> Vec<Vec<f64>> {
        v.chunks(d)
            .map(|r| r.iter().map(|&a| f64::from(a)).collect())
            .collect()
    };
    let reference = peer(
        "gp",
        serde_json::json!({
            "x_train": rows(&x), "y_train": y, "x_test": rows(&q),
            "lengthscale": 0.8, "signal_variance": 0.3, "noise_variance": 0.01,
        }),
    );
    let (ref_mean, ref_std) = (floats(&reference["mean"]), floats(&reference["std"]));
    for i in 0..m {
        assert!(
            (mean[i] - ref_mean[i]).abs() < 1e-6,
            "mean {i}: {} vs {}",
            mean[i],
            ref_mean[i]
        );
        assert!(
            (std[i] - ref_std[i]).abs() < 1e-6,
            "std {i}: {} vs {}",
            std[i],
            ref_std[i]
        );
    }
    // The test points are not all alike: the comparison covers a spread of answers.
    assert!(
        ref_std.iter().cloned().fold(0.0, f64::max) - ref_std.iter().cloned().fold(1.0, f64::min)
            > 1e-3
    );
}

#[test]
fn band_power_equals_scipy_welch() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let fs = 100.0;
    let x: Vec<f64> = (0..100)
        .map(|i| {
            let t = i as f64 / fs;
            0.3 + (std::f64::consts::TAU * 11.0 * t).sin()
                + 0.5 * (std::f64::consts::TAU * 24.0 * t).cos()
                + 0.2 * (rng.random::<f64>() - 0.5)
        })
        .collect();
    let bands = [[0.0, 22.0], [9.0, 13.0], [2.0, 30.0], [0.0, 50.0]];
    let w = welch::Welch::new(50, fs);
    let reference = floats(
        &peer(
            "welch",
            serde_json::json!({"x": x, "fs": fs, "nperseg": 50, "bands": bands}),
        )["band_power"],
    );
    for (band, expected) in bands.iter().zip(&reference) {
        let got = w.band_power(&x, band[0], band[1]);
        assert!(
            ((got - expected) / expected).abs() < 1e-6,
            "{band:?}: {got} vs {expected}"
        );
    }
}

fn stamp(ns: i64) -> Time {
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn odometry(ns: i64, x: f64, y: f64, speed: f64) -> Odometry {
    let mut o = Odometry::default();
    o.header.stamp = stamp(ns);
    o.pose.pose.position.x = x;
    o.pose.pose.position.y = y;
    o.pose.pose.orientation.w = 1.0;
    o.twist.twist.linear.x = speed;
    o
}

fn cloud(ns: i64, points: &[[f32; 3]]) -> PointCloud2 {
    let points: Vec<LidarPoint> = points
        .iter()
        .map(|p| LidarPoint {
            x: p[0],
            y: p[1],
            z: p[2],
            intensity: 10.0,
            ring: 0,
            kind: HitKind::Ground,
        })
        .collect();
    point_cloud2(
        &points,
        Header {
            stamp: stamp(ns),
            frame_id: "lidar_link".into(),
        },
    )
}

/// 15×9 cells of 14 px (210×126 px, principal point at the centre): 2 channels, (1, 0) everywhere except
/// (0, 1) in the centre cell (row 4, column 7).
fn feature_map(ns: i64) -> FeatureMap {
    let (w, h) = (15usize, 9usize);
    let mut data = vec![0.0f32; 2 * w * h];
    for p in 0..w * h {
        let centre = p == 4 * w + 7;
        data[p] = if centre { 0.0 } else { 1.0 };
        data[w * h + p] = if centre { 1.0 } else { 0.0 };
    }
    let mut map = FeatureMap {
        channels: 2,
        height: h as u32,
        width: w as u32,
        stride: 14,
        data,
        ..Default::default()
    };
    map.header.stamp = stamp(ns);
    map.camera_info.width = 210;
    map.camera_info.height = 126;
    map.camera_info.k = [100.0, 0.0, 104.5, 0.0, 100.0, 62.5, 0.0, 0.0, 1.0];
    map
}

fn two_centres() -> Centres {
    Centres {
        channels: 2,
        centres: vec![1.0, 0.0, 0.0, 1.0],
    }
}

fn small_map() -> SalonParams {
    SalonParams {
        map_cells: 100,
        clusters: 2,
        kmeans_samples: 2,
        ..Default::default()
    }
}

#[test]
fn a_point_on_the_optical_axis_takes_the_centre_cells_feature() {
    let params = small_map();
    let mut core = SalonCostmap::new(params.clone());
    core.set_centres(two_centres());
    let t = 1_000_000_000;
    core.on_odometry(&odometry(t, 0.0, 0.0, 0.0)).unwrap();
    core.on_features(&feature_map(t)).unwrap();
    // 12 m along the optical axis: camera at (1.5, 0, 1.6) pitched 0.1 rad down, in base_link.
    let (c, m) = (&params.camera_mount, &params.lidar_mount);
    let axis = [c.pitch.cos(), 0.0, -c.pitch.sin()];
    let base = [c.x + 12.0 * axis[0], c.y, c.z + 12.0 * axis[2]];
    let in_lidar = [
        (base[0] - m.x) as f32,
        (base[1] - m.y) as f32,
        (base[2] - m.z) as f32,
    ];
    let report = core.on_points(&cloud(t, &[in_lidar])).unwrap();
    assert_eq!((report.with_features, report.cells_updated), (1, 1));
    let grid = core.grid();
    let cell = grid.index(base[0], base[1]).unwrap();
    // The centre feature (0, 1) is at centre 1: residuals ‖(0,1) − (1,0)‖₁/√2 = √2 and 0.
    let d = grid.descriptor(cell);
    assert!(
        (d[0] - 2f32.sqrt()).abs() < 1e-6 && d[1].abs() < 1e-6,
        "{d:?}"
    );
    // One feature cell to the right (x_optical = z·14/fx) lands in column 8, a (1, 0) feature: centre 0.
    let right = [
        in_lidar[0],
        in_lidar[1] - (12.0 * 14.0 / 100.0) as f32,
        in_lidar[2],
    ];
    core.on_points(&cloud(t, &[right])).unwrap();
    let cell = core.grid().index(base[0], base[1] - 12.0 * 0.14).unwrap();
    assert!(core.grid().descriptor(cell)[0].abs() < 1e-6);
}

#[test]
fn the_map_says_how_old_its_evidence_is_and_odometry_alone_does_not_refresh_it() {
    let s = 1_000_000_000i64;
    let evidence = |core: &SalonCostmap| {
        let t = &core.costmap().info.map_load_time;
        i64::from(t.sec) * s + i64::from(t.nanosec)
    };
    let mut core = SalonCostmap::new(small_map());
    core.on_odometry(&odometry(s, 0.0, 0.0, 0.0)).unwrap();
    // No scan and no features yet: no evidence.
    assert_eq!((core.evidence_ns(), evidence(&core)), (None, 0));
    core.on_points(&cloud(s, &[[4.0, 0.0, -1.95]])).unwrap();
    assert_eq!(core.evidence_ns(), None, "a scan without features");
    core.on_features(&feature_map(s + 50_000_000)).unwrap();
    // The older of the two.
    assert_eq!(evidence(&core), s);
    core.on_odometry(&odometry(s + 80_000_000, 0.0, 0.0, 0.0))
        .unwrap();
    core.on_points(&cloud(s + 80_000_000, &[[4.0, 0.0, -1.95]]))
        .unwrap();
    assert_eq!(evidence(&core), s + 50_000_000);
    // The LiDAR dies: odometry goes on, the map follows the vehicle, its evidence stays where it was.
    for k in 1..=30 {
        core.on_odometry(&odometry(s + k * 100_000_000, 0.1 * k as f64, 0.0, 1.0))
            .unwrap();
    }
    let map = core.costmap();
    assert_eq!(
        i64::from(map.header.stamp.sec),
        4,
        "the map's stamp is the odometry's"
    );
    assert_eq!(evidence(&core), s + 50_000_000);
}

#[test]
fn a_height_step_is_lethal_and_flat_ground_is_not() {
    let mut core = SalonCostmap::new(small_map());
    let t = 1_000_000_000;
    core.on_odometry(&odometry(t, 0.0, 0.0, 0.0)).unwrap();
    // LiDAR 1.95 m up: ground at z = −1.95 in its frame. A 0.8 m block at (5.2, 0.2), 5 cm bumps at (5.2, 3.2).
    let g = -1.95f32;
    let pts = [
        [4.2, 0.2, g],
        [4.3, 0.3, g + 0.8],
        [4.2, 3.2, g],
        [4.3, 3.3, g + 0.05],
    ];
    core.on_points(&cloud(t, &pts)).unwrap();
    let map = core.costmap();
    map.validate().unwrap();
    let grid = core.grid();
    assert_eq!(map.cost[grid.index(5.2, 0.2).unwrap()], 1.0);
    assert!(map.cost[grid.index(5.2, 3.2).unwrap()].is_nan());
    let mirror = salon_costmap::occupancy(&map);
    assert_eq!(mirror.data[grid.index(5.2, 0.2).unwrap()], 100);
    assert_eq!(mirror.data[grid.index(5.2, 3.2).unwrap()], -1);
    assert_eq!(map.header.frame_id, "odom");
    assert_eq!(map.info.origin.position.x, -25.0);
}

#[test]
fn malformed_inputs_are_refused_with_what_is_wrong() {
    let mut core = SalonCostmap::new(small_map());
    let t = 1_000_000_000;
    core.on_odometry(&odometry(t, 0.0, 0.0, 0.0)).unwrap();
    let expect = |r: Result<(), salon_costmap::InputError>, what: &str| {
        let e = r.unwrap_err().to_string();
        assert!(e.contains(what), "`{e}` does not say `{what}`");
    };
    let mut short = feature_map(t);
    short.data.pop();
    expect(core.on_features(&short), "data is 269 values long");
    let mut nan = feature_map(t);
    nan.data[3] = f32::NAN;
    expect(core.on_features(&nan), "value 3 is NaN");
    let mut focal = feature_map(t);
    focal.camera_info.k[0] = 0.0;
    expect(core.on_features(&focal), "focal length");
    core.set_centres(two_centres());
    let mut channels = feature_map(t);
    channels.channels = 1;
    channels.data.truncate(135);
    expect(
        core.on_features(&channels),
        "1 channels, the cluster centres have 2",
    );

    let points = |c: PointCloud2| core_points(&c);
    let good = cloud(t, &[[1.0, 0.0, -1.0], [2.0, 0.0, -1.0]]);
    assert!(points(good.clone()).is_ok());
    let mut no_z = good.clone();
    no_z.fields.retain(|f| f.name != "z");
    assert!(points(no_z).unwrap_err().contains("no field `z`"));
    let mut wrong_type = good.clone();
    wrong_type.fields[1].datatype = 8; // FLOAT64
    assert!(
        points(wrong_type)
            .unwrap_err()
            .contains("field `y` has datatype 8")
    );
    let mut truncated = good.clone();
    truncated.data.pop();
    assert!(points(truncated).unwrap_err().contains("data is 35 bytes"));
    let mut with_nan = cloud(t, &[[1.0, 0.0, -1.0], [f32::NAN, 0.0, -1.0]]);
    assert!(
        points(with_nan.clone())
            .unwrap_err()
            .contains("is_dense is true but point 1")
    );
    with_nan.is_dense = false;
    assert_eq!(points(with_nan).unwrap(), 1);

    let mut imu = Imu::default();
    imu.linear_acceleration.z = f64::INFINITY;
    assert!(
        core.on_imu(&imu)
            .unwrap_err()
            .to_string()
            .contains("not finite")
    );
    let mut odom = odometry(t, 0.0, 0.0, 0.0);
    odom.pose.pose.orientation.w = 0.0;
    expect(core.on_odometry(&odom), "zero quaternion");
    // Without odometry near its stamp, a scan cannot be placed.
    let late = cloud(t + 5_000_000_000, &[[1.0, 0.0, -1.0]]);
    assert!(
        core.on_points(&late)
            .unwrap_err()
            .to_string()
            .contains("no odometry within")
    );
}

fn core_points(c: &PointCloud2) -> Result<usize, String> {
    salon_costmap::inputs::cloud_points(c)
        .map(|p| p.len())
        .map_err(|e| e.to_string())
}

/// Mean vibration cost over 1 s windows of the simulator's IMU, driving at `speed` on `material`.
fn simulated_cost(material: farsight_world::Material, speed: f64) -> f64 {
    use farsight_vehicle::{DriveCommand, Imu as SimImu, ImuParams, Pose2, Vehicle, VehicleParams};
    use farsight_world::{GeoOrigin, Grid, TreeIndex, World};
    let world = World {
        heights: Grid::filled(400, 400, 1.0, [0.0, 0.0], 0.0f32),
        materials: Grid::filled(400, 400, 1.0, [0.0, 0.0], material),
        trees: TreeIndex::new(vec![], [0.0, 0.0], [400.0, 400.0], 10.0),
        origin: GeoOrigin {
            latitude_deg: 45.0,
            longitude_deg: 7.0,
            altitude_m: 300.0,
        },
    };
    let start = Pose2 {
        x: 10.0,
        y: 200.0,
        yaw: 0.0,
    };
    let mut viking = Vehicle::new(VehicleParams::default(), &world, start, Duration::ZERO).unwrap();
    let mut imu = SimImu::new(ImuParams::default(), 3).unwrap();
    let cmd = DriveCommand {
        speed,
        ..Default::default()
    };
    let params = SalonParams::default();
    let w = welch::Welch::new(params.welch_nperseg as usize, params.imu_rate_hz);
    let mut window = Vec::new();
    let mut costs = Vec::new();
    for tick in 1..=1500u32 {
        let now = imu.period() * tick;
        viking.command(cmd, now).unwrap();
        viking.advance_to(&world, now);
        let a = imu.sample(viking.state()).linear_acceleration;
        // After 5 s the vehicle is at speed; then ten 1 s windows.
        if tick > 500 {
            window.push(a);
            if window.len() == 100 {
                costs.push(welch::vibration_cost(&w, &window, params.vibration_scale));
                window.clear();
            }
        }
    }
    costs.iter().sum::<f64>() / costs.len() as f64
}

#[test]
fn the_default_vibration_scale_makes_a_trail_cheap_and_tall_grass_and_brush_costly() {
    use farsight_world::Material;
    let trail = simulated_cost(Material::Trail, 4.0);
    let short = simulated_cost(Material::ShortGrass, 4.0);
    let tall = simulated_cost(Material::TallGrass, 4.0);
    let brush = simulated_cost(Material::Brush, 4.0);
    eprintln!(
        "vibration cost at 4 m/s: trail {trail:.3}, short grass {short:.3}, tall grass {tall:.3}, brush {brush:.3}"
    );
    assert!(trail < 0.15, "trail {trail}");
    assert!(tall > 0.4 && brush > tall && short < tall && trail < short);
}
