//! The accelerated ray cast against a brute-force march over `World::height_at`.

mod common;

use common::{flat, tree, world};
use farsight_sensors::{HitKind, Scene};
use farsight_world::Material;
use nalgebra::{Point3, Vector3};

/// First t where the ray is below the ground, by 2 cm steps then bisection, using only the world's API.
fn brute_force(
    w: &farsight_world::World,
    o: &Point3<f64>,
    d: &Vector3<f64>,
    max: f64,
) -> Option<f64> {
    let below = |t: f64| {
        let p = o + d * t;
        w.height_at(p.x, p.y).is_some_and(|h| p.z <= h)
    };
    let mut t = 0.0;
    while t < max {
        let next = (t + 0.02).min(max);
        if below(next) {
            let (mut a, mut b) = (t, next);
            for _ in 0..40 {
                let m = 0.5 * (a + b);
                if below(m) { b = m } else { a = m }
            }
            return Some(b);
        }
        t = next;
    }
    None
}

#[test]
fn pyramid_march_finds_the_same_ground_as_a_brute_force_march() {
    // Rolling, bumpy ground with ridges that grazing rays must not skip.
    let z = |x: f64, y: f64| {
        3.0 * (x / 13.0).sin() * (y / 11.0).cos()
            + 0.4 * (x * 1.3).sin()
            + 0.3 * (y * 0.9 + x * 0.4).cos()
    };
    let w = world(120.0, z, Material::ShortGrass, vec![]);
    let scene = Scene::new(w.clone());
    let mut checked = 0;
    for i in 0..400 {
        let a = i as f64 * 2.399;
        let o = Point3::new(
            5.0 * a.cos(),
            5.0 * (a * 1.7).sin(),
            z(0.0, 0.0) + 2.0 + (i % 5) as f64,
        );
        let elevation = -0.02 - 0.3 * ((i * 7) % 13) as f64 / 13.0;
        let d = Vector3::new(
            elevation.cos() * a.cos(),
            elevation.cos() * a.sin(),
            elevation.sin(),
        );
        let hit = scene.cast(&o, &d, 80.0);
        let expect = brute_force(&w, &o, &d, 80.0);
        match (hit, expect) {
            (Some(h), Some(t)) => {
                assert_eq!(h.kind, HitKind::Ground);
                assert!((h.range - t).abs() < 0.01, "ray {i}: {} vs {t}", h.range);
                checked += 1;
            }
            (None, None) => {}
            (h, t) => panic!("ray {i}: cast {h:?}, brute force {t:?}"),
        }
    }
    assert!(checked > 300, "{checked}");
}

#[test]
fn rays_hit_trunks_and_crowns_where_their_shapes_are() {
    let t = tree(10.0, 0.0);
    let w = flat(60.0, vec![t]);
    let scene = Scene::new(w.clone());
    let o = Point3::new(0.0, 0.0, 1.0);
    let trunk = scene.cast(&o, &Vector3::x(), 100.0).unwrap();
    assert_eq!(trunk.kind, HitKind::Trunk);
    assert!((trunk.range - 9.7).abs() < 1e-9);
    assert!((trunk.normal - -Vector3::x()).norm() < 1e-9);
    // Straight down from above the crown's top (15 m) onto it.
    let crown = scene
        .cast(&Point3::new(10.0, 0.0, 30.0), &-Vector3::z(), 100.0)
        .unwrap();
    assert_eq!(crown.kind, HitKind::Crown);
    assert!((crown.range - 15.0).abs() < 1e-9, "{}", crown.range);
    // Passing just beside the trunk, under the crown, the ray reaches the ground beyond.
    let d = Vector3::new(1.0, 0.0, -0.05).normalize();
    let beside = scene.cast(&Point3::new(0.0, 0.31, 1.0), &d, 100.0).unwrap();
    assert_eq!(beside.kind, HitKind::Ground);
    assert!((beside.point.x - 20.0).abs() < 1e-6, "{}", beside.point);
    // Beyond the map's edge there is nothing.
    let out = Vector3::new(1.0, 0.0, -0.02).normalize();
    assert_eq!(scene.cast(&Point3::new(0.0, 0.31, 1.0), &out, 100.0), None);
    assert!(scene.tree_shadow(&Point3::new(10.0, 0.0, 0.1), &Vector3::z(), None));
    assert!(!scene.tree_shadow(&Point3::new(20.0, 0.0, 0.1), &Vector3::z(), None));
}

/// The nearest hit on flat ground (z = 0), a trunk or a crown, testing every tree: the shapes as documented
/// (trunk from below the ground up to the crown's centre, crown an ellipsoid under the tree's top).
fn brute_force_trees(
    trees: &[farsight_world::Tree],
    o: &Point3<f64>,
    d: &Vector3<f64>,
    max: f64,
) -> Option<(f64, HitKind)> {
    let mut best: Option<(f64, HitKind)> = (d.z < 0.0)
        .then(|| (-o.z / d.z, HitKind::Ground))
        .filter(|(t, _)| *t <= max);
    for t in trees {
        let c = farsight_sensors::crown_half_height(t);
        let (qx, qy) = (o.x - t.x, o.y - t.y);
        let a = d.x * d.x + d.y * d.y;
        let b = qx * d.x + qy * d.y;
        let cc = qx * qx + qy * qy - t.trunk_radius * t.trunk_radius;
        let disc = b * b - a * cc;
        if disc >= 0.0 && a > 0.0 {
            let s = (-b - disc.sqrt()) / a;
            let z = o.z + d.z * s;
            if s >= 0.0 && z >= -0.3 && z <= t.height - c && best.is_none_or(|(bt, _)| s < bt) {
                best = Some((s, HitKind::Trunk));
            }
        }
        let k = t.canopy_radius / c;
        let qz = (o.z - (t.height - c)) * k;
        let (a, b) = (a + (d.z * k).powi(2), b + qz * d.z * k);
        let cc = qx * qx + qy * qy + qz * qz - t.canopy_radius.powi(2);
        let disc = b * b - a * cc;
        if disc >= 0.0 {
            let s = (-b - disc.sqrt()) / a;
            if s >= 0.0 && best.is_none_or(|(bt, _)| s < bt) {
                best = Some((s, HitKind::Crown));
            }
        }
    }
    best
}

#[test]
fn tree_walk_finds_the_same_hits_as_testing_every_tree() {
    // A forest with clearings: clumps of trees of all sizes, so rays cross empty coarse blocks and dense ones.
    let trees: Vec<_> = (0..600)
        .filter_map(|i| {
            let (x, y) = (
                ((i * 37) % 160) as f64 - 80.0 + 0.3 * (i as f64).sin(),
                ((i * 91) % 150) as f64 - 75.0,
            );
            ((x / 30.0).sin() * (y / 25.0).cos() > -0.2).then(|| farsight_world::Tree {
                x,
                y,
                trunk_radius: 0.15 + 0.25 * ((i * 13) % 7) as f64 / 7.0,
                height: 6.0 + ((i * 7) % 19) as f64,
                canopy_radius: 1.5 + ((i * 5) % 9) as f64 * 0.4,
            })
        })
        .collect();
    let w = flat(200.0, trees.clone());
    let scene = Scene::new(w.clone());
    let (mut trunks, mut crowns) = (0, 0);
    for i in 0..4000 {
        let a = i as f64 * 0.7;
        let o = Point3::new(
            60.0 * (i as f64 * 0.37).sin(),
            60.0 * (i as f64 * 0.23).cos(),
            0.5 + (i % 7) as f64 * 3.0,
        );
        let e = -0.4 + 0.8 * ((i * 11) % 17) as f64 / 17.0;
        let d = Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin());
        // Origins inside a trunk or crown see out of it; brute force does not model that, so skip them.
        let inside = trees.iter().any(|t| {
            let c = farsight_sensors::crown_half_height(t);
            let r2 = (o.x - t.x).powi(2) + (o.y - t.y).powi(2);
            r2 <= t.trunk_radius.powi(2)
                || r2 / t.canopy_radius.powi(2) + ((o.z - t.height + c) / c).powi(2) <= 1.0
        });
        if inside {
            continue;
        }
        let got = scene.cast(&o, &d, 150.0).map(|h| (h.range, h.kind));
        let want = brute_force_trees(&trees, &o, &d, 150.0).filter(|(t, _)| {
            let p = o + d * *t;
            p.x.abs() < 99.75 && p.y.abs() < 99.75
        });
        match (got, want) {
            (Some((tg, kg)), Some((tw, kw))) => {
                assert_eq!(kg, kw, "ray {i}: {tg} vs {tw}");
                assert!((tg - tw).abs() < 1e-6, "ray {i}: {tg} vs {tw}");
                trunks += usize::from(kg == HitKind::Trunk);
                crowns += usize::from(kg == HitKind::Crown);
            }
            (None, None) => {}
            (g, w) => panic!("ray {i}: cast {g:?}, brute force {w:?}"),
        }
    }
    assert!(
        trunks > 200 && crowns > 200,
        "{trunks} trunk and {crowns} crown hits"
    );
}
