//! The heading-space local planner on hand-made maps: straight paths on an open map, the nearest reachable
//! heading behind a wall, and the crop (a fast corridor outside the disc is not taken, though the uncropped
//! map's optimal path takes it).

use std::f64::consts::PI;

use farsight_eval::{
    LocalPlanner, PlanError, TargetChoice, heading_error, modified_hausdorff, truncate_to_radius,
};
use farsight_fmm::{Grid, Point, travel_time_from_point};

const DX: f64 = 0.5;
const N: usize = 121;
/// The map's centre cell, (60, 60), at (30, 30) m.
const START: [f64; 2] = [30.0, 30.0];
const H: f64 = 20.0;

fn grid() -> Grid {
    Grid::new(N, N, DX).unwrap()
}

/// A map of `value` except where `lethal(x, y)` (metres) holds.
fn map(value: f32, lethal: impl Fn(f64, f64) -> bool) -> Vec<f32> {
    (0..N * N)
        .map(|i| {
            let (x, y) = ((i % N) as f64 * DX, (i / N) as f64 * DX);
            if lethal(x, y) { 0.0 } else { value }
        })
        .collect()
}

fn distance(p: [f64; 2], q: [f64; 2]) -> f64 {
    (p[0] - q[0]).hypot(p[1] - q[1])
}

fn on_circle(heading: f64) -> [f64; 2] {
    [START[0] + H * heading.cos(), START[1] + H * heading.sin()]
}

#[test]
fn open_map_paths_are_straight_to_the_heading() {
    let planner = LocalPlanner::new(&grid(), &map(0.8, |_, _| false), START, H).unwrap();
    let mut worst: f64 = 0.0;
    let mut worst_off: f64 = 0.0;
    for k in 0..48 {
        let heading = -PI + 2.0 * PI * k as f64 / 48.0 + 0.01;
        let plan = planner.plan(heading).unwrap();
        assert_eq!(plan.choice, TargetChoice::Requested, "heading {heading}");
        assert_eq!(plan.target, on_circle(heading));
        assert_eq!(plan.path.first(), Some(&START));
        assert_eq!(plan.path.last(), Some(&plan.target));
        // The path reaches H only at its end, in the requested direction.
        let cut = truncate_to_radius(&plan.path, START, H).unwrap();
        assert_eq!(cut.path.len(), plan.path.len());
        assert!(heading_error(&plan.path, &[START, on_circle(heading)], START, H).unwrap() < 1e-9);
        // Near-straight: first-order Fast Marching's arrival times are not exactly radial on a grid, so paths
        // bow a little (0.36 m MHD and 0.61 m at most off the ray here).
        let (s, c) = heading.sin_cos();
        for p in &plan.path {
            let off = ((p[0] - START[0]) * s - (p[1] - START[1]) * c).abs();
            worst_off = worst_off.max(off);
        }
        let ray: Vec<[f64; 2]> = (0..=80)
            .map(|i| {
                let r = H * f64::from(i) / 80.0;
                [START[0] + r * c, START[1] + r * s]
            })
            .collect();
        worst = worst.max(modified_hausdorff(&plan.path, &ray).unwrap());
    }
    println!(
        "open map: largest MHD to the straight ray {worst:.3} m, largest offset {worst_off:.3} m (cell {DX} m)"
    );
    assert!(worst < DX, "MHD {worst}");
    assert!(worst_off < 1.5 * DX, "{worst_off} m off the ray");
}

#[test]
fn a_walled_heading_goes_to_the_nearest_reachable_angle() {
    // Lethal sectors over the rim: a thick one from heading 0.3 to 0.9 rad (cells beyond 17 m from the start)
    // and a thin one from 2.0 to 2.6 rad (only cells beyond 19.4 m: the disc's outer ring).
    let walls = [(0.3, 0.9, 17.0), (2.0, 2.6, H - 0.6)];
    let blocked = |x: f64, y: f64| {
        let (dx, dy) = (x - START[0], y - START[1]);
        let a = dy.atan2(dx);
        walls
            .iter()
            .any(|&(lo, hi, from)| dx.hypot(dy) > from && (lo..=hi).contains(&a))
    };
    let traversability = map(1.0, blocked);
    let planner = LocalPlanner::new(&grid(), &traversability, START, H).unwrap();
    let cell_angle = DX / H;
    for (heading, nearest) in [
        (0.4, 0.3),
        (0.55, 0.3),
        (0.65, 0.9),
        (0.85, 0.9),
        (2.2, 2.0),
        (2.45, 2.6),
    ] {
        let plan = planner.plan(heading).unwrap();
        assert_eq!(
            plan.choice,
            TargetChoice::NearestReachable,
            "heading {heading}"
        );
        assert!(
            (plan.heading - nearest).abs() < 2.0 * cell_angle,
            "heading {heading}: went to {} instead of about {nearest}",
            plan.heading
        );
        assert!(
            walls
                .iter()
                .all(|&(lo, hi, _)| !(lo..=hi).contains(&plan.heading))
        );
        assert!((distance(plan.target, START) - H).abs() < 1e-9);
        // No point of the path, sampled every 5 cm, in a lethal cell.
        for pair in plan.path.windows(2) {
            let pieces = (distance(pair[0], pair[1]) / 0.05).ceil() as usize;
            for k in 0..=pieces {
                let t = k as f64 / pieces.max(1) as f64;
                let p = [
                    pair[0][0] + t * (pair[1][0] - pair[0][0]),
                    pair[0][1] + t * (pair[1][1] - pair[0][1]),
                ];
                let cell = (p[1] / DX).round() as usize * N + (p[0] / DX).round() as usize;
                assert!(
                    traversability[cell] > 0.0,
                    "heading {heading}: {p:?} is lethal"
                );
            }
        }
    }
    // Outside the walls' sectors the requested point is reachable.
    for heading in [0.1, 1.1, 1.8, 2.8] {
        assert_eq!(
            planner.plan(heading).unwrap().choice,
            TargetChoice::Requested,
            "heading {heading}"
        );
    }
}

#[test]
fn nothing_outside_the_disc_is_used() {
    // Slow ground (0.05) with a fast (1.0) corridor round three sides of the square (30..48 m)²: down (+y) from
    // the start, along, and back up to 2 m short of the target on the circle at heading 0. Its corner at
    // (48, 48) is 25.5 m from the start: outside the disc, though inside the disc's bounding box.
    let corridor = |x: f64, y: f64| {
        let (lo, hi) = (START[0], 48.0);
        let side = |a: f64, b: f64| (a - hi).abs() <= 1.0 && (lo..=hi + 1.0).contains(&b);
        (x - lo).abs() <= 1.0 && (lo..=hi + 1.0).contains(&y) || side(y, x) || side(x, y)
    };
    let traversability: Vec<f32> = (0..N * N)
        .map(|i| {
            let (x, y) = ((i % N) as f64 * DX, (i / N) as f64 * DX);
            if corridor(x, y) { 1.0 } else { 0.05 }
        })
        .collect();
    let target = on_circle(0.0);
    // Control: on the whole map the optimal path to the target runs round the corridor, outside the disc.
    let speed: Vec<f64> = traversability.iter().map(|&t| f64::from(t)).collect();
    let whole = travel_time_from_point(
        &grid(),
        &speed,
        Point {
            x: START[0],
            y: START[1],
        },
    )
    .unwrap()
    .trace(Point {
        x: target[0],
        y: target[1],
    })
    .unwrap();
    let farthest = whole
        .iter()
        .map(|p| distance([p.x, p.y], START))
        .fold(0.0, f64::max);
    assert!(
        farthest > H + 3.0,
        "the control path stays within {farthest} m"
    );

    let plan = LocalPlanner::new(&grid(), &traversability, START, H)
        .unwrap()
        .plan(0.0)
        .unwrap();
    assert_eq!(plan.choice, TargetChoice::Requested);
    let farthest = plan
        .path
        .iter()
        .map(|&p| distance(p, START))
        .fold(0.0, f64::max);
    assert!(
        farthest <= H * (1.0 + 1e-12),
        "the local path reaches {farthest} m"
    );
    assert_eq!(plan.path.last(), Some(&target));
}

#[test]
fn a_disc_over_the_map_edge_has_no_rim_there() {
    // 5 m from the left edge: headings towards it (π) can only go to where the circle is on the map.
    let start = [5.0, 30.0];
    let planner = LocalPlanner::new(&grid(), &map(1.0, |_, _| false), start, H).unwrap();
    let plan = planner.plan(PI).unwrap();
    assert_eq!(plan.choice, TargetChoice::NearestReachable);
    let edge = (5.0f64 / H).acos(); // where the circle meets x = 0
    assert!(
        (plan.heading.abs() - (PI - edge)).abs() < 0.1,
        "{}",
        plan.heading
    );
    assert_eq!(planner.plan(0.0).unwrap().choice, TargetChoice::Requested);
    assert!(matches!(
        LocalPlanner::new(&grid(), &map(1.0, |_, _| false), [-1.0, 3.0], H),
        Err(PlanError::Fmm(_))
    ));
    assert!(matches!(
        LocalPlanner::new(&grid(), &map(1.5, |_, _| false), start, H),
        Err(PlanError::Traversability { index: 0, .. })
    ));
}
