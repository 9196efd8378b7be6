//! Arrival times and traced paths against geometry: under constant speed, times are distances over speed
//! and paths are straight; around a wall, the path takes the gap and is as long as the taut string.

use farsight_fmm::{Grid, Point, TravelTime, travel_time_from_point};

fn distance(a: Point, b: Point) -> f64 {
    (a.x - b.x).hypot(a.y - b.y)
}

fn length(path: &[Point]) -> f64 {
    path.windows(2).map(|w| distance(w[0], w[1])).sum()
}

/// Distance from `p` to the segment a–b.
fn off_segment(p: Point, a: Point, b: Point) -> f64 {
    let (ux, uy) = (b.x - a.x, b.y - a.y);
    let f = (((p.x - a.x) * ux + (p.y - a.y) * uy) / (ux * ux + uy * uy)).clamp(0.0, 1.0);
    distance(
        p,
        Point {
            x: a.x + f * ux,
            y: a.y + f * uy,
        },
    )
}

/// Whether the straight segment a–b passes only through passable cells (sampled at 1/20 cell).
fn segment_passable(field: &TravelTime, speed: &[f64], a: Point, b: Point) -> bool {
    let grid = field.grid();
    let steps = (distance(a, b) / grid.cell_size() * 20.0).ceil().max(1.0) as usize;
    (0..=steps).all(|k| {
        let f = k as f64 / steps as f64;
        let col = ((a.x + f * (b.x - a.x)) / grid.cell_size()).round() as usize;
        let row = ((a.y + f * (b.y - a.y)) / grid.cell_size()).round() as usize;
        speed[row * grid.width() + col] > 0.0
    })
}

/// The first-order scheme is exact for plane waves; its error comes from the source's curvature and grows
/// only like log(distance), so the relative error falls with distance.
#[test]
fn constant_speed_times_are_distance_over_speed() {
    let grid = Grid::new(401, 301, 0.5).unwrap();
    let (speed, source) = (2.0, Point { x: 100.3, y: 70.8 });
    let field = travel_time_from_point(&grid, &vec![speed; grid.cells()], source).unwrap();
    let (mut near, mut far): (f64, f64) = (0.0, 0.0);
    for (i, &t) in field.times().iter().enumerate() {
        let cell = Point {
            x: (i % grid.width()) as f64 * 0.5,
            y: (i / grid.width()) as f64 * 0.5,
        };
        let d = distance(cell, source);
        // Times count from the one-cell disc around the source.
        let error = ((t + 0.5 / speed) * speed - d).abs() / d;
        if d > 50.0 {
            far = far.max(error);
        } else if d > 10.0 {
            near = near.max(error);
        }
    }
    println!(
        "constant speed: max relative error of T·F {near:.4} at 10-50 m, {far:.4} beyond 50 m"
    );
    assert!(near < 0.05, "first-order error {near} at 20-100 cells");
    assert!(far < 0.02, "first-order error {far} beyond 100 cells");
}

/// Steepest descent follows the first-order field, whose error depends on direction (see above), so its
/// characteristics bend a little: up to 1.6 cells off the radius over R = 160 cells here (second order would
/// straighten them). The bound is therefore 2 cells, 1.25 % of R, rather than half a cell.
#[test]
fn constant_speed_paths_are_straight_radii() {
    let grid = Grid::new(401, 401, 0.5).unwrap();
    let source = Point { x: 100.3, y: 99.8 };
    let field = travel_time_from_point(&grid, &vec![1.0; grid.cells()], source).unwrap();
    let radius = 80.0;
    let goals = field.circle_goals(source, radius, 64, 0.0);
    assert_eq!(goals.len(), 64, "the circle lies inside the grid");
    let (mut worst_off, mut worst_length): (f64, f64) = (0.0, 0.0);
    for goal in goals {
        let path = field.trace(goal.point).unwrap();
        assert_eq!(path[0], source);
        assert_eq!(*path.last().unwrap(), goal.point);
        let off = path
            .iter()
            .map(|&p| off_segment(p, source, goal.point))
            .fold(0.0, f64::max);
        worst_off = worst_off.max(off / grid.cell_size());
        worst_length = worst_length.max((length(&path) - radius).abs() / radius);
    }
    println!(
        "straight paths: max deviation {worst_off:.3} cells, max length error {worst_length:.4}"
    );
    assert!(
        worst_off < 2.0,
        "a path strays {worst_off} cells from the radius"
    );
    assert!(
        worst_length < 0.01,
        "a path's length is off by {worst_length}"
    );
}

#[test]
fn path_around_a_wall_takes_the_gap_and_the_shortest_way() {
    // A wall along column 100, rows 0..=139; the gap is rows 140..=159; below it the wall goes on.
    let grid = Grid::new(200, 200, 1.0).unwrap();
    let mut speed = vec![1.0; grid.cells()];
    for row in (0..200).filter(|r| !(140..160).contains(r)) {
        speed[row * 200 + 100] = 0.0;
    }
    let (source, goal) = (Point { x: 50.0, y: 50.0 }, Point { x: 150.0, y: 60.0 });
    let field = travel_time_from_point(&grid, &speed, source).unwrap();
    let path = field.trace(goal).unwrap();
    assert_eq!(path[0], source);
    assert_eq!(*path.last().unwrap(), goal);
    for w in path.windows(2) {
        assert!(
            segment_passable(&field, &speed, w[0], w[1]),
            "segment {:?} -> {:?} crosses the wall",
            w[0],
            w[1]
        );
    }
    let crossing = path
        .windows(2)
        .find(|w| w[0].x < 100.0 && w[1].x >= 100.0)
        .expect("the path crosses column 100");
    assert!(
        (139.5..159.5).contains(&crossing[1].y),
        "crosses at y = {}",
        crossing[1].y
    );
    // The taut string bends round the wall's last cell, whose corners are at (99.5, 139.5) and (100.5, 139.5).
    let (a, b) = (Point { x: 99.5, y: 139.5 }, Point { x: 100.5, y: 139.5 });
    let geodesic = distance(source, a) + 1.0 + distance(b, goal);
    let error = (length(&path) - geodesic) / geodesic;
    println!(
        "around the wall: length {:.2} m, geodesic {geodesic:.2} m ({:+.2} %)",
        length(&path),
        error * 100.0
    );
    assert!(
        error.abs() < 0.03,
        "path length off the geodesic by {error}"
    );
}

/// The first goal lies at the given heading and the rest follow counter-clockwise (towards +y) at 2π/count.
#[test]
fn circle_goals_start_at_the_given_heading() {
    let grid = Grid::new(101, 101, 1.0).unwrap();
    let source = Point { x: 50.0, y: 50.0 };
    let field = travel_time_from_point(&grid, &vec![1.0; grid.cells()], source).unwrap();
    let first = 0.3;
    let goals = field.circle_goals(source, 40.0, 8, first);
    assert_eq!(goals.len(), 8);
    for (k, goal) in goals.iter().enumerate() {
        let heading = (goal.point.y - source.y).atan2(goal.point.x - source.x);
        let expected = first + std::f64::consts::TAU * k as f64 / 8.0;
        let off = (heading - expected).rem_euclid(std::f64::consts::TAU);
        assert!(
            off.min(std::f64::consts::TAU - off) < 0.03,
            "goal {k} at {heading} rad, expected {expected}"
        );
    }
}
