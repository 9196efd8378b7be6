//! The camera against closed-form geometry.

mod common;

use common::{flat, tree, world};
use farsight_sensors::{Camera, HitKind, Intrinsics, Lighting, Pose, Scene};
use farsight_world::{Material, Tree};

/// The pixel's world ray worked out by hand (no nalgebra), for a camera with zero roll on a level vehicle:
/// optical (x right, y down, z forward) → body (forward, left, up), pitch about y, then vehicle yaw.
fn hand_ray(cam: &Camera, vehicle: &Pose, u: f64, v: f64) -> ([f64; 3], [f64; 3]) {
    let k = &cam.intrinsics;
    let (xo, yo) = ((u - k.cx) / k.fx, (v - k.cy) / k.fy);
    let (f, l, up) = (1.0, -xo, -yo);
    let (sp, cp) = cam.mount.pitch.sin_cos();
    let (f, up) = (cp * f + sp * up, -sp * f + cp * up);
    let yaw = vehicle.yaw + cam.mount.yaw;
    let (sy, cy) = yaw.sin_cos();
    let d = [cy * f - sy * l, sy * f + cy * l, up];
    let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let (svy, cvy) = vehicle.yaw.sin_cos();
    let m = &cam.mount;
    let o = [
        vehicle.x + cvy * m.x - svy * m.y,
        vehicle.y + svy * m.x + cvy * m.y,
        vehicle.z + m.z,
    ];
    (o, [d[0] / n, d[1] / n, d[2] / n])
}

fn half() -> Camera {
    Camera {
        intrinsics: Intrinsics::tartan_drive().downscaled(2),
        ..Camera::default()
    }
}

#[test]
fn intrinsics_variants() {
    let full = Intrinsics::tartan_drive();
    assert_eq!(
        (full.width, full.height, full.fx, full.cx, full.cy),
        (1024, 544, 477.6, 499.5, 252.0)
    );
    let h = full.downscaled(2);
    assert_eq!(
        (h.width, h.height, h.fx, h.cx, h.cy),
        (512, 272, 238.8, 249.5, 125.75)
    );
    let q = full.downscaled(4);
    assert_eq!((q.width, q.height), (256, 136));
    assert_eq!(
        h.k(),
        [238.8, 0.0, 249.5, 0.0, 238.8, 125.75, 0.0, 0.0, 1.0]
    );
    assert_eq!(h.p()[3], 0.0);
    // The principal ray of the full camera and of the binned one meet the same point.
    let p = nalgebra::Point3::new(1.3, -0.4, 10.0);
    let (a, b) = (full.project(&p).unwrap(), h.project(&p).unwrap());
    assert!(((a[0] + 0.5) / 2.0 - 0.5 - b[0]).abs() < 1e-9);
}

#[test]
fn flat_ground_sky_above_horizon_and_ray_plane_hits() {
    let world = flat(400.0, vec![]);
    let scene = Scene::new(world.clone());
    let cam = half();
    let vehicle = Pose::new(3.0, -2.0, 0.0, 0.0, 0.0, 0.4);
    let frame = cam.render_with_hits(&scene, &vehicle);
    let hits = frame.hits.as_ref().unwrap();
    let k = cam.intrinsics;
    // Zero roll: the horizon is the row where the ray is level.
    let v_horizon = k.cy - k.fy * cam.mount.pitch.tan();
    let mut checked = 0;
    for v in 0..k.height {
        for u in 0..k.width {
            let hit = hits[(v * k.width + u) as usize];
            if (v as f64) < v_horizon - 0.5 {
                assert_eq!(hit.kind, HitKind::Sky, "pixel ({u}, {v}) above the horizon");
                continue;
            }
            let (o, d) = hand_ray(&cam, &vehicle, u as f64, v as f64);
            if d[2] >= 0.0 {
                continue;
            }
            let t = -o[2] / d[2];
            let p = [o[0] + t * d[0], o[1] + t * d[1]];
            let inside = p[0].abs() < 199.7 && p[1].abs() < 199.7;
            if t > cam.max_range || !inside {
                assert_eq!(hit.kind, HitKind::Sky, "({u}, {v}) beyond range or map");
                continue;
            }
            assert_eq!(hit.kind, HitKind::Ground, "pixel ({u}, {v})");
            let err = (f64::from(hit.point[0]) - p[0]).hypot(f64::from(hit.point[1]) - p[1]);
            assert!(
                err < 0.03,
                "pixel ({u}, {v}): {:?} vs {p:?} ({err} m)",
                hit.point
            );
            assert!((f64::from(hit.range) - t).abs() < 0.03);
            checked += 1;
        }
    }
    assert!(checked > 25_000, "{checked} ground pixels checked");
    // Sky is bluer than the ground is.
    let px = |u: u32, v: u32| &frame.rgb[((v * k.width + u) * 3) as usize..][..3];
    assert!(px(100, 5)[2] > px(100, 260)[2]);
}

#[test]
fn trunk_spans_the_columns_its_edges_project_to() {
    // Trunk 20 m ahead; the row just above the horizon looks at it 1.6..3 m up, under the crown.
    let (tx, ty, r) = (21.5, 0.7, 0.3);
    let world = flat(
        200.0,
        vec![Tree {
            x: tx,
            y: ty,
            ..tree(0.0, 0.0)
        }],
    );
    let scene = Scene::new(world.clone());
    let cam = half();
    let vehicle = Pose::default();
    let frame = cam.render_with_hits(&scene, &vehicle);
    let hits = frame.hits.as_ref().unwrap();
    let k = cam.intrinsics;
    let world_to_optical = cam.optical_in_world(&vehicle).inverse();
    let mut rows = 0;
    for v in 100..118u32 {
        let row: Vec<_> = (0..k.width)
            .map(|u| hits[(v * k.width + u) as usize])
            .collect();
        let trunk: Vec<u32> = (0..k.width)
            .filter(|&u| row[u as usize].kind == HitKind::Trunk)
            .collect();
        assert!(!trunk.is_empty(), "row {v} sees the trunk");
        let z = f64::from(row[trunk[0] as usize].point[2]);
        // The silhouette's edges: where the tangents from the camera touch the trunk.
        let (o, _) = hand_ray(&cam, &vehicle, 0.0, 0.0);
        let (dx, dy) = (tx - o[0], ty - o[1]);
        let dist = dx.hypot(dy);
        let (bearing, half_angle) = (dy.atan2(dx), (r / dist).asin());
        let tangent = (dist * dist - r * r).sqrt();
        let edge_u = |s: f64| {
            let a = bearing + s * half_angle;
            let p = nalgebra::Point3::new(o[0] + tangent * a.cos(), o[1] + tangent * a.sin(), z);
            k.project(&(world_to_optical * p)).unwrap()[0]
        };
        let (u_a, u_b) = (edge_u(1.0), edge_u(-1.0));
        let (lo, hi) = (u_a.min(u_b), u_a.max(u_b));
        for &u in &trunk {
            assert!(
                u as f64 >= lo - 1.0 && u as f64 <= hi + 1.0,
                "row {v}: column {u} outside {lo}..{hi}"
            );
        }
        for u in (lo.ceil() as u32 + 1)..(hi.floor() as u32) {
            assert!(
                trunk.contains(&u),
                "row {v}: column {u} inside {lo}..{hi} is not trunk"
            );
        }
        rows += 1;
    }
    assert_eq!(rows, 18);
}

/// A 6 m hill 40 m ahead hides a 9 m tree 80 m ahead (the sight line over the top is 10 m up there).
#[test]
fn a_hill_hides_the_tree_behind_it() {
    let short = Tree {
        height: 9.0,
        canopy_radius: 2.5,
        ..tree(80.0, 0.0)
    };
    let hill =
        |x: f64, y: f64| 6.0 * (-((x - 40.0).powi(2) + y * y) / (2.0 * 8.0f64.powi(2))).exp();
    let cam = half();
    let vehicle = Pose::default();
    let seen = |w: &farsight_world::World| {
        let scene = Scene::new(w.clone());
        let frame = cam.render_with_hits(&scene, &vehicle);
        frame
            .hits
            .unwrap()
            .iter()
            .filter(|h| matches!(h.kind, HitKind::Trunk | HitKind::Crown))
            .count()
    };
    let without_hill = world(300.0, |_, _| 0.0, Material::ShortGrass, vec![short]);
    let with_hill = world(300.0, hill, Material::ShortGrass, vec![short]);
    assert!(seen(&without_hill) > 100, "the tree shows on flat ground");
    assert_eq!(seen(&with_hill), 0, "the hill hides the tree");
}

#[test]
fn same_inputs_same_pixels_on_any_thread_count() {
    let trees = (0..30)
        .map(|i| tree(10.0 + 3.0 * i as f64, (i as f64 * 1.7).sin() * 12.0))
        .collect();
    let world = world(
        200.0,
        |x, y| 0.5 * (x / 9.0).sin() + 0.3 * (y / 5.0).cos(),
        Material::Brush,
        trees,
    );
    let scene = Scene::new(world.clone());
    let cam = Camera {
        intrinsics: Intrinsics::tartan_drive().downscaled(4),
        ..Camera::default()
    };
    let vehicle = Pose::new(0.0, 0.0, 0.4, 0.02, -0.03, 0.1);
    let a = cam.render(&scene, &vehicle);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let b = one.install(|| cam.render(&scene, &vehicle));
    assert_eq!(a, b);
    assert_eq!(a.rgb.len(), 256 * 136 * 3);
    // And the look is configurable: no sun, no shadows gives a different, darker image.
    let dim = Camera {
        lighting: Lighting {
            sun: 0.0,
            ..Lighting::default()
        },
        ..cam
    };
    let c = dim.render(&scene, &vehicle);
    let sum = |f: &farsight_sensors::Frame| f.rgb.iter().map(|&x| u64::from(x)).sum::<u64>();
    assert!(sum(&c) < sum(&a));
}

#[test]
fn optical_frame_looks_forward_and_down() {
    let cam = Camera::default();
    let iso = cam.optical_in_base();
    let z = iso.rotation * nalgebra::Vector3::z();
    assert!(
        z.x > 0.99 && z.z < -0.09,
        "optical z is base x pitched down: {z}"
    );
    let x = iso.rotation * nalgebra::Vector3::x();
    assert!(
        (x - nalgebra::Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-9,
        "optical x is base -y: {x}"
    );
}

/// Pixels reuse the ground clearance of the pixel below them; on steep, bumpy ground with trees every pixel
/// must still see exactly what its own ray cast sees.
#[test]
fn every_pixel_sees_what_its_own_ray_sees() {
    let trees = (0..40)
        .map(|i| tree(6.0 + 2.5 * i as f64, (i as f64 * 2.3).sin() * 15.0))
        .collect();
    let crags = |x: f64, y: f64| {
        2.0 * (x / 6.0).sin() * (y / 4.0).cos() + if (x / 10.0).sin() > 0.8 { 3.0 } else { 0.0 }
    };
    let world = world(240.0, crags, Material::Rock, trees);
    let scene = Scene::new(world.clone());
    let cam = Camera {
        intrinsics: Intrinsics::tartan_drive().downscaled(4),
        ..Camera::default()
    };
    for vehicle in [
        Pose::new(0.0, 0.0, 2.5, 0.05, -0.08, 0.3),
        Pose::new(-20.0, 5.0, 4.0, -0.1, 0.15, -0.4),
    ] {
        let frame = cam.render_with_hits(&scene, &vehicle);
        let hits = frame.hits.unwrap();
        let pose = cam.optical_in_world(&vehicle);
        let origin = nalgebra::Point3::from(pose.translation.vector);
        for v in 0..136u32 {
            for u in 0..256u32 {
                let dir = pose.rotation * cam.intrinsics.ray(f64::from(u), f64::from(v));
                let own = scene.cast(&origin, &dir, cam.max_range);
                let got = hits[(v * 256 + u) as usize];
                assert_eq!(
                    got.kind,
                    own.map_or(HitKind::Sky, |h| h.kind),
                    "pixel ({u}, {v})"
                );
                if let Some(h) = own {
                    assert!(
                        (f64::from(got.range) - h.range).abs() < 1e-3,
                        "pixel ({u}, {v})"
                    );
                }
            }
        }
    }
}
