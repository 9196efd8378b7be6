//! Vehicle poses in a generated world that show what the sensors are for, shared by the example and the bench.

use farsight_sensors::Pose;
use farsight_world::{GeneratedWorld, World};

/// The vehicle standing on the ground at (x, y) heading `yaw`, pitched and rolled to the terrain
/// (base_link at ground level, wheelbase 3 m, track 1.6 m).
pub fn on_ground(world: &World, x: f64, y: f64, yaw: f64) -> Pose {
    let h = |dx: f64, dy: f64| {
        let (s, c) = yaw.sin_cos();
        world
            .height_at(x + c * dx - s * dy, y + s * dx + c * dy)
            .unwrap_or(0.0)
    };
    let pitch = -(h(1.5, 0.0) - h(-1.5, 0.0)).atan2(3.0);
    let roll = (h(0.0, 0.8) - h(0.0, -0.8)).atan2(1.6);
    Pose::new(x, y, h(0.0, 0.0), roll, pitch, yaw)
}

/// Named views: on a trail inside the forest, on a trail about to enter it, and in a meadow facing a forest edge.
pub fn views(g: &GeneratedWorld) -> Vec<(&'static str, Pose)> {
    let world = &g.world;
    let along = |t: &farsight_world::generate::Trail, s: f64| {
        let (a, b) = (t.point_at(s), t.point_at(s + 6.0));
        on_ground(world, a[0], a[1], (b[1] - a[1]).atan2(b[0] - a[0]))
    };
    // The longest stretch of trail under the canopy.
    let (trail, span) = g
        .trails
        .trails
        .iter()
        .flat_map(|t| t.under_canopy.iter().map(move |s| (t, *s)))
        .max_by(|a, b| (a.1[1] - a.1[0]).total_cmp(&(b.1[1] - b.1[0])))
        .expect("the generated world has a trail under canopy");
    let mut out = vec![
        ("trail_forest", along(trail, span[0] + 8.0)),
        (
            "trail_entering_forest",
            along(trail, (span[0] - 35.0).max(0.0)),
        ),
    ];
    // A meadow point on a trail, no tree within 25 m, facing the direction with the most trees 40–120 m away.
    let mut best: Option<(usize, Pose)> = None;
    for t in &g.trails.trails {
        let mut s = 0.0;
        while s < t.length_m() {
            let [x, y] = t.point_at(s);
            s += 10.0;
            let near = world
                .trees
                .all()
                .iter()
                .any(|tr| (tr.x - x).hypot(tr.y - y) < 25.0);
            if near {
                continue;
            }
            for k in 0..16 {
                let yaw = k as f64 * std::f64::consts::TAU / 16.0;
                let count = world
                    .trees
                    .all()
                    .iter()
                    .filter(|tr| {
                        let (dx, dy) = (tr.x - x, tr.y - y);
                        let d = dx.hypot(dy);
                        let off = (dy.atan2(dx) - yaw + std::f64::consts::PI)
                            .rem_euclid(std::f64::consts::TAU)
                            - std::f64::consts::PI;
                        (40.0..120.0).contains(&d) && off.abs() < 0.35
                    })
                    .count();
                if best.as_ref().is_none_or(|(c, _)| count > *c) {
                    best = Some((count, on_ground(world, x, y, yaw)));
                }
            }
        }
    }
    out.push(("meadow_forest_edge", best.expect("a meadow on a trail").1));
    out
}
