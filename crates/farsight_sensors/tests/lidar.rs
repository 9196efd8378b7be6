//! The LiDAR against closed-form geometry, and against the camera.

mod common;

use common::{flat, tree, world};
use farsight_msgs::std_msgs::msg::Header;
use farsight_sensors::{
    Camera, HitKind, Intrinsics, Lidar, LidarConfig, POINT_STEP, Pose, Scene, point_cloud2,
};
use farsight_world::{Material, Tree};
use nalgebra::Point3;

#[test]
fn thirty_two_rings_at_their_documented_elevations() {
    let cfg = LidarConfig::vlp32c();
    assert_eq!(cfg.elevations.len(), 32);
    assert!((cfg.elevations[0].to_degrees() + 15.0).abs() < 1e-12);
    assert!((cfg.elevations[31].to_degrees() - 15.0).abs() < 1e-12);
    assert!(
        cfg.elevations
            .windows(2)
            .all(|w| (w[1] - w[0] - 30f64.to_radians() / 31.0).abs() < 1e-12)
    );
    // A ring of trees all round: every beam returns, from the ground (low rings) or a trunk or crown.
    let trees = (0..36)
        .map(|i| {
            let a = i as f64 * 10f64.to_radians();
            tree(30.0 * a.cos(), 30.0 * a.sin())
        })
        .collect();
    let world = flat(200.0, trees);
    let scene = Scene::new(world.clone());
    let lidar = Lidar::default();
    let points = lidar.scan(&scene, &Pose::new(-1.0, 0.0, 0.0, 0.0, 0.0, 0.7));
    let mut rings = [0usize; 32];
    for p in &points {
        rings[p.ring as usize] += 1;
        let elevation = f64::from(p.z).atan2(f64::from(p.x).hypot(f64::from(p.y)));
        assert!(
            (elevation - cfg.elevations[p.ring as usize]).abs() < 1e-5,
            "{p:?}"
        );
    }
    assert!(
        rings.iter().all(|&n| n > 0),
        "every ring returns something: {rings:?}"
    );
    // Low rings reach the flat ground all the way round, at range h / sin(−elevation).
    let ground: Vec<_> = points.iter().filter(|p| p.ring == 0).collect();
    assert_eq!(ground.len(), cfg.columns);
    for p in ground {
        let range = (p.x * p.x + p.y * p.y + p.z * p.z).sqrt();
        let expect = lidar.mount.z / 15f64.to_radians().sin();
        assert!(
            (f64::from(range) - expect).abs() < 0.01,
            "{range} vs {expect}"
        );
        assert_eq!(p.kind, HitKind::Ground);
    }
}

#[test]
fn range_is_cut_at_100_m() {
    // Trunks at 95 m to the east and 105 m to the west of the LiDAR, on flat ground.
    let trees = vec![tree(96.0, 0.0), tree(-104.0, 0.0)];
    let world = flat(400.0, trees);
    let scene = Scene::new(world.clone());
    let lidar = Lidar::default();
    let points = lidar.scan(&scene, &Pose::default());
    let range = |p: &&farsight_sensors::LidarPoint| (p.x * p.x + p.y * p.y + p.z * p.z).sqrt();
    assert!(points.iter().all(|p| range(&p) <= 100.0 + 1e-3));
    let on_trees: Vec<_> = points
        .iter()
        .filter(|p| p.kind != HitKind::Ground)
        .collect();
    assert!(
        on_trees.iter().any(|p| p.x > 90.0),
        "the tree at 95 m returns"
    );
    assert!(
        on_trees.iter().all(|p| p.x > 0.0),
        "the tree at 105 m does not"
    );
    let short = Lidar {
        config: LidarConfig {
            max_range: 50.0,
            ..LidarConfig::vlp32c()
        },
        ..Lidar::default()
    };
    assert!(
        short
            .scan(&scene, &Pose::default())
            .iter()
            .all(|p| p.kind == HitKind::Ground && range(&p) <= 50.0)
    );
}

#[test]
fn trunk_returns_lie_on_the_cylinder_and_the_nearest_is_distance_minus_radius() {
    let (tx, ty, r) = (20.0, 3.0, 0.3);
    let world = flat(
        200.0,
        vec![Tree {
            x: tx,
            y: ty,
            ..tree(0.0, 0.0)
        }],
    );
    let scene = Scene::new(world.clone());
    let lidar = Lidar::default();
    let vehicle = Pose::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.2);
    let to_world = vehicle.isometry() * lidar.mount.isometry();
    let trunk: Vec<_> = lidar
        .scan(&scene, &vehicle)
        .into_iter()
        .filter(|p| p.kind == HitKind::Trunk)
        .collect();
    assert!(trunk.len() > 20, "{} trunk returns", trunk.len());
    let sensor = to_world * Point3::origin();
    let dist = (tx - sensor.x).hypot(ty - sensor.y);
    let mut nearest = f64::INFINITY;
    for p in &trunk {
        let w = to_world * Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z));
        let off_axis = (w.x - tx).hypot(w.y - ty);
        assert!(
            (off_axis - r).abs() < 0.01,
            "return {off_axis} m off the axis"
        );
        nearest = nearest.min(f64::from(p.x).hypot(f64::from(p.y)));
    }
    assert!(
        (nearest - (dist - r)).abs() < 0.03,
        "nearest {nearest} vs {}",
        dist - r
    );
}

/// The acceptance test: LiDAR returns on trunks project, through both mounts and the intrinsics, onto
/// pixels whose ray hit a trunk.
#[test]
fn lidar_trunk_returns_project_onto_trunk_pixels() {
    let trees: Vec<Tree> = (0..12)
        .map(|i| {
            let a = -0.6 + 0.1 * i as f64;
            let d = 8.0 + 2.5 * i as f64;
            Tree {
                trunk_radius: 0.2 + 0.02 * i as f64,
                ..tree(d * a.cos(), d * a.sin())
            }
        })
        .collect();
    let world = world(
        200.0,
        |x, y| 0.3 * (x / 7.0).sin() * (y / 9.0).cos(),
        Material::ForestFloor,
        trees,
    );
    let scene = Scene::new(world.clone());
    let camera = Camera::default();
    let lidar = Lidar::default();
    let vehicle = Pose::new(0.0, 0.0, 0.3, 0.01, 0.02, 0.05);
    let frame = camera.render_with_hits(&scene, &vehicle);
    let hits = frame.hits.unwrap();
    let k: Intrinsics = camera.intrinsics;
    let lidar_to_optical = camera.optical_in_base().inverse() * lidar.mount.isometry();
    let (mut seen, mut agree) = (0, 0);
    for p in lidar
        .scan(&scene, &vehicle)
        .iter()
        .filter(|p| p.kind == HitKind::Trunk)
    {
        let q = lidar_to_optical * Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z));
        let Some([u, v]) = k.project(&q) else {
            continue;
        };
        let (u, v) = (u.round(), v.round());
        if u < 0.0 || v < 0.0 || u >= f64::from(k.width) || v >= f64::from(k.height) {
            continue;
        }
        seen += 1;
        let hit = hits[v as usize * k.width as usize + u as usize];
        agree += usize::from(hit.kind == HitKind::Trunk);
    }
    assert!(seen > 200, "{seen} trunk returns in view");
    assert!(
        agree as f64 >= 0.97 * seen as f64,
        "{agree} of {seen} land on trunk pixels"
    );
}

#[test]
fn a_hill_hides_the_tree_behind_it() {
    let short = Tree {
        height: 9.0,
        canopy_radius: 2.5,
        ..tree(80.0, 0.0)
    };
    let hill =
        |x: f64, y: f64| 6.0 * (-((x - 40.0).powi(2) + y * y) / (2.0 * 8.0f64.powi(2))).exp();
    let trees_hit = |w: &farsight_world::World| {
        let scene = Scene::new(w.clone());
        let points = Lidar::default().scan(&scene, &Pose::default());
        let behind = points
            .iter()
            .filter(|p| p.kind == HitKind::Ground && p.x > 44.0 && p.x < 50.0 && p.y.abs() < 1.0)
            .count();
        (
            points.iter().filter(|p| p.kind != HitKind::Ground).count(),
            behind,
        )
    };
    let (flat_trees, flat_behind) =
        trees_hit(&world(300.0, |_, _| 0.0, Material::ShortGrass, vec![short]));
    assert!(
        flat_trees > 20 && flat_behind > 0,
        "on flat ground both are seen"
    );
    let (hill_trees, hill_behind) =
        trees_hit(&world(300.0, hill, Material::ShortGrass, vec![short]));
    assert_eq!(hill_trees, 0, "the hill hides the tree");
    assert_eq!(hill_behind, 0, "and the ground just behind its top");
}

#[test]
fn point_cloud2_layout() {
    let world = flat(100.0, vec![tree(10.0, 0.0)]);
    let scene = Scene::new(world.clone());
    let points = Lidar::default().scan(&scene, &Pose::default());
    let header = Header {
        frame_id: "lidar".into(),
        ..Header::default()
    };
    let msg = point_cloud2(&points, header);
    assert_eq!((msg.height, msg.width as usize), (1, points.len()));
    assert_eq!(msg.point_step, POINT_STEP);
    assert_eq!(msg.row_step as usize, msg.data.len());
    assert_eq!(msg.data.len(), points.len() * 18);
    let names: Vec<_> = msg
        .fields
        .iter()
        .map(|f| (f.name.as_str(), f.offset, f.datatype))
        .collect();
    assert_eq!(
        names,
        [
            ("x", 0, 7),
            ("y", 4, 7),
            ("z", 8, 7),
            ("intensity", 12, 7),
            ("ring", 16, 4)
        ]
    );
    let i = points.len() / 2;
    let rec = &msg.data[i * 18..(i + 1) * 18];
    let f = |o: usize| f32::from_le_bytes(rec[o..o + 4].try_into().unwrap());
    assert_eq!(
        [f(0), f(4), f(8), f(12)],
        [points[i].x, points[i].y, points[i].z, points[i].intensity]
    );
    assert_eq!(u16::from_le_bytes([rec[16], rec[17]]), points[i].ring);
    // Intensity follows the material: the trunk returns brighter than the grass.
    let mean = |k: HitKind| {
        let v: Vec<f32> = points
            .iter()
            .filter(|p| p.kind == k)
            .map(|p| p.intensity)
            .collect();
        v.iter().sum::<f32>() / v.len() as f32
    };
    assert!(mean(HitKind::Trunk) > mean(HitKind::Ground));
    assert!(points.iter().all(|p| (0.0..=255.0).contains(&p.intensity)));
}

#[test]
fn same_scan_on_any_thread_count() {
    let trees = (0..40)
        .map(|i| tree(5.0 + 2.0 * i as f64, (i as f64 * 1.3).sin() * 10.0))
        .collect();
    let world = world(
        200.0,
        |x, y| 0.4 * (x / 8.0).sin() + 0.2 * (y / 3.0).cos(),
        Material::Trail,
        trees,
    );
    let scene = Scene::new(world);
    let vehicle = Pose::new(0.0, 0.0, 0.5, 0.03, -0.02, 1.0);
    let many = Lidar::default().scan(&scene, &vehicle);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    assert_eq!(
        many,
        one.install(|| Lidar::default().scan(&scene, &vehicle))
    );
    assert!(many.len() > 20_000);
}
