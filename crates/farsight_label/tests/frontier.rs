//! Frontiers on hand-made grids whose answer is known by construction.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};

use farsight_heading::HeadingBins;
use farsight_label::frontier::{
    Frontier, FrontierRule, GridPose, TraversabilityGrid, heading_labels, mean_traversability,
};

fn open_grid(n: usize, value: f32) -> TraversabilityGrid {
    TraversabilityGrid {
        width: n,
        height: n,
        cell_m: 1.0,
        data: vec![value; n * n],
    }
}

/// 16 bins over [−π/2, π/2); the camera sees ±45°.
fn rule() -> FrontierRule {
    let bins = HeadingBins {
        count: 16,
        min: -FRAC_PI_2,
        max: FRAC_PI_2,
    };
    let visible_bins = (0..16).map(|k| bins.centre(k).abs() < FRAC_PI_4).collect();
    FrontierRule {
        bins,
        visible_bins,
        min_distance_m: 2.0,
    }
}

/// The vehicle at the grid centre facing north (rows grow southwards).
fn facing_north(n: usize) -> GridPose {
    GridPose {
        position: [n as f64 / 2.0, n as f64 / 2.0],
        yaw: FRAC_PI_2,
    }
}

fn straight(from: [f64; 2], to: [f64; 2], steps: usize) -> Vec<[f64; 2]> {
    (0..=steps)
        .map(|i| {
            let f = i as f64 / steps as f64;
            [
                from[0] + f * (to[0] - from[0]),
                from[1] + f * (to[1] - from[1]),
            ]
        })
        .collect()
}

#[test]
fn headings_follow_rep_103_on_a_north_up_grid() {
    let pose = facing_north(100);
    let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
    assert!(close(pose.heading_to([50.0, 40.0]), 0.0), "ahead is north");
    assert!(
        close(pose.heading_to([40.0, 50.0]), FRAC_PI_2),
        "left is west"
    );
    assert!(
        close(pose.heading_to([60.0, 50.0]), -FRAC_PI_2),
        "right is east"
    );
}

#[test]
fn an_open_straight_path_has_its_frontier_at_its_end() {
    let grid = open_grid(100, 0.8);
    let pose = facing_north(100);
    let path = straight(pose.position, [60.0, 10.0], 80);
    let f = rule().frontier(&grid, &pose, &path).unwrap();
    assert_eq!(f.point, [60.0, 10.0]);
    let expected = (-10.0f64).atan2(40.0);
    assert!((f.heading - expected).abs() < 1e-12, "{}", f.heading);
    assert_eq!(f.bin, rule().bins.bin_of(expected).unwrap());
    assert!((f.traversability - 0.8).abs() < 1e-6);
}

#[test]
fn a_wall_hides_the_path_behind_it_and_the_frontier_stops_before_it() {
    // A lethal wall in row 30 over columns 40..49; the path goes north to row 35, west past the wall's end,
    // then north behind it.
    let mut grid = open_grid(100, 1.0);
    for c in 40..50 {
        grid.data[30 * 100 + c] = 0.0;
    }
    let pose = GridPose {
        position: [45.5, 50.5],
        yaw: FRAC_PI_2,
    };
    let mut path = straight(pose.position, [45.5, 35.5], 30);
    path.extend(straight([45.5, 35.5], [35.5, 35.5], 20).into_iter().skip(1));
    path.extend(straight([35.5, 35.5], [35.5, 10.5], 50).into_iter().skip(1));
    let f = rule().frontier(&grid, &pose, &path).unwrap();
    // Every point on the last leg that the wall hides from (45.5, 50.5) is skipped; the furthest visible one
    // is the first whose line of sight passes west of column 40.
    let visible = |p: [f64; 2]| grid.line_of_sight(pose.position, p);
    assert!(visible(f.point));
    let after = path
        .iter()
        .position(|p| *p == f.point)
        .map(|i| &path[i + 1..])
        .unwrap();
    assert!(
        after.iter().all(|&p| !visible(p)
            || rule()
                .bins
                .bin_of(pose.heading_to(p))
                .is_none_or(|k| !rule().visible_bins[k])),
        "a later point was visible and in view"
    );
    // The straight line from the vehicle to (35.5, 10.5) crosses the wall, so the frontier is nearer.
    assert!(!visible([35.5, 10.5]));
    assert!(f.point[1] > 10.5);
}

#[test]
fn a_one_cell_wall_is_never_seen_through_diagonally() {
    let mut grid = open_grid(20, 1.0);
    // A diagonal wall: cells (c, c) for every c.
    for c in 0..20 {
        grid.data[c * 20 + c] = 0.0;
    }
    assert!(!grid.line_of_sight([2.5, 12.5], [12.5, 2.5]));
    assert!(grid.line_of_sight([2.5, 12.5], [7.5, 17.5]));
}

#[test]
fn paths_that_leave_the_field_of_view_keep_their_last_visible_point() {
    let grid = open_grid(100, 1.0);
    let pose = facing_north(100);
    // North 20 cells, then due east (heading −90°, outside ±45°) for 40.
    let mut path = straight(pose.position, [50.0, 30.0], 20);
    path.extend(straight([50.0, 30.0], [90.0, 30.0], 40).into_iter().skip(1));
    let f = rule().frontier(&grid, &pose, &path).unwrap();
    // The last point inside ±45° is where the eastward leg crosses the 45° line: x − 50 ≤ 20.
    assert!((f.point[0] - 70.0).abs() <= 1.0, "{:?}", f.point);
    // A path straight behind the vehicle has none.
    let behind = straight(pose.position, [50.0, 95.0], 45);
    assert!(rule().frontier(&grid, &pose, &behind).is_none());
}

#[test]
fn the_most_traversable_path_wins_a_shared_bin_and_hidden_bins_are_nan() {
    let rule = rule();
    let f = |bin, traversability| Frontier {
        point: [0.0, 0.0],
        heading: rule.bins.centre(bin),
        bin,
        traversability,
    };
    let labels = heading_labels(
        &rule,
        vec![f(8, 0.3), f(8, 0.7), f(6, 0.5)],
        Some(f(9, 0.9)),
    );
    assert_eq!(labels.frontier[8], 1.0);
    assert!((labels.traversability[8] - 0.7).abs() < 1e-6);
    assert!((labels.affordance[6] - 0.5).abs() < 1e-6);
    assert!(
        (labels.affordance[9] - 0.9).abs() < 1e-6,
        "the demonstration counts"
    );
    assert_eq!(labels.affordance[7], 0.0, "visible, no frontier");
    assert!(labels.affordance[0].is_nan() && labels.affordance[15].is_nan());
}

#[test]
fn path_traversability_is_the_mean_along_its_length() {
    // Left half 1.0, right half 0.2: a path spending half its length on each side has mean 0.6.
    let mut grid = open_grid(40, 1.0);
    for r in 0..40 {
        for c in 20..40 {
            grid.data[r * 40 + c] = 0.2;
        }
    }
    let path = vec![[5.25, 10.25], [35.25, 10.25]];
    let mean = mean_traversability(&grid, &path);
    let expected = (15.0 * 1.0 + 15.0 * 0.2) / 30.0;
    assert!((mean - expected).abs() < 0.03, "{mean} vs {expected}");
}
