//! A fork in a forest: the labels must favour the two branches, as a driver at the junction would.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use farsight_heading::HeadingBins;
use farsight_label::frontier::FrontierRule;
use farsight_label::sample::{LabelParams, PriorView, frontier_scores, label_pose, pixel_pose};

const W: usize = 300;
const PIXEL_M: f64 = 0.5;

/// Distance from p to the segment a–b.
fn to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (d, q) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
    let t = ((q[0] * d[0] + q[1] * d[1]) / (d[0] * d[0] + d[1] * d[1])).clamp(0.0, 1.0);
    (q[0] - t * d[0]).hypot(q[1] - t * d[1])
}

/// Pixel of a point given in metres east/north of the vehicle at the image centre.
fn pixel(east: f64, north: f64) -> [f64; 2] {
    [
        W as f64 / 2.0 + east / PIXEL_M,
        W as f64 / 2.0 - north / PIXEL_M,
    ]
}

/// Traversability of every pixel from its centre's position, metres east and north of the vehicle.
fn field(at: impl Fn([f64; 2]) -> f32) -> Vec<f32> {
    (0..W * W)
        .map(|i| {
            at([
                ((i % W) as f64 + 0.5 - W as f64 / 2.0) * PIXEL_M,
                (W as f64 / 2.0 - (i / W) as f64 - 0.5) * PIXEL_M,
            ])
        })
        .collect()
}

fn params(bins: HeadingBins) -> LabelParams {
    LabelParams {
        radius_m: 60.0,
        cell_m: 1.0,
        goals: 64,
        rule: FrontierRule {
            visible_bins: (0..bins.count)
                .map(|k| bins.centre(k).abs() < FRAC_PI_4 + 0.2)
                .collect(),
            bins,
            min_distance_m: 2.0,
        },
    }
}

#[test]
fn at_a_fork_the_best_headings_are_the_two_branches() {
    // Forest (0.15) everywhere; a 4 m trail north for 20 m, then branches to bearings ±30° on the 60 m
    // circle (as seen from the vehicle).
    let fork = [0.0, 20.0];
    let end = |bearing: f64| [60.0 * bearing.sin(), 60.0 * bearing.cos()];
    let (left, right) = (end(-30f64.to_radians()), end(30f64.to_radians()));
    let trail = [([0.0, 0.0], fork), (fork, left), (fork, right)];
    let traversability = field(|p| {
        let on_trail = trail.iter().any(|&(a, b)| to_segment(p, a, b) < 2.0);
        if on_trail { 1.0 } else { 0.15 }
    });
    let prior = PriorView {
        width: W,
        height: W,
        pixel_m: PIXEL_M,
        traversability: &traversability,
    };
    let bins = HeadingBins {
        count: 64,
        min: -FRAC_PI_2,
        max: FRAC_PI_2,
    };
    let out = label_pose(&prior, pixel(0.0, 0.0), FRAC_PI_2, &[], &params(bins)).unwrap();
    let a = &out.labels.affordance;
    // Headings in base_link: the left branch (west of north) is +30°, the right one −30°.
    let best_left = (0..64)
        .filter(|&k| bins.centre(k) > 0.0 && !a[k].is_nan())
        .max_by(|&i, &j| a[i].total_cmp(&a[j]))
        .unwrap();
    let best_right = (0..64)
        .filter(|&k| bins.centre(k) < 0.0 && !a[k].is_nan())
        .max_by(|&i, &j| a[i].total_cmp(&a[j]))
        .unwrap();
    let deg = |k: usize| bins.centre(k) * 180.0 / PI;
    println!(
        "best left {:.1}° ({}), best right {:.1}° ({})",
        deg(best_left),
        a[best_left],
        deg(best_right),
        a[best_right]
    );
    assert!((deg(best_left) - 30.0).abs() < 6.0, "{}", deg(best_left));
    assert!((deg(best_right) + 30.0).abs() < 6.0, "{}", deg(best_right));
    // Straight ahead the path cuts through forest, which the labels rate lower.
    let ahead = bins.bin_of(0.0).unwrap();
    assert!(
        a[ahead] < 0.8 * a[best_left].min(a[best_right]),
        "ahead {} vs {}",
        a[ahead],
        a[best_left]
    );
    // Every traced path starts at the vehicle and ends on the goal circle.
    assert!(out.paths.len() >= 60, "{} paths", out.paths.len());
    for path in &out.paths {
        let (s, e) = (path[0], path[path.len() - 1]);
        assert!((s[0] - out.pose.position[0]).hypot(s[1] - out.pose.position[1]) < 1.5);
        let r = (e[0] - out.pose.position[0]).hypot(e[1] - out.pose.position[1]);
        assert!((r - 60.0).abs() < 1.5, "path ends {r} cells away");
    }
}

#[test]
fn a_lake_ahead_hides_what_lies_beyond_it_and_the_demonstration_is_labelled() {
    // Open grass (0.7) with a lethal lake 15–25 m ahead, 16 m wide.
    let traversability = field(|[e, n]| {
        if (15.0..25.0).contains(&n) && e.abs() < 8.0 {
            0.0
        } else {
            0.7
        }
    });
    let prior = PriorView {
        width: W,
        height: W,
        pixel_m: PIXEL_M,
        traversability: &traversability,
    };
    let bins = HeadingBins {
        count: 64,
        min: -FRAC_PI_2,
        max: FRAC_PI_2,
    };
    // The logged drive went 40 m to the north-east.
    let future: Vec<[f64; 2]> = (1..=40)
        .map(|d| pixel(d as f64 * 0.6, d as f64 * 0.8))
        .collect();
    let out = label_pose(&prior, pixel(0.0, 0.0), FRAC_PI_2, &future, &params(bins)).unwrap();
    // No frontier sits behind the lake: every frontier's line of sight is clear by construction.
    for f in &out.labels.frontiers {
        assert!(out.crop.line_of_sight(out.pose.position, f.point), "{f:?}");
    }
    // A path to the goal straight ahead bends round the lake, so its frontier is not on the far side.
    let ahead = out
        .labels
        .frontiers
        .iter()
        .filter(|f| f.heading.abs() < 0.05)
        .count();
    assert_eq!(
        ahead, 0,
        "nothing straight ahead is visible beyond 15 m, so no frontier has heading 0"
    );
    let d = out
        .labels
        .demonstrated
        .expect("the demonstration has a frontier");
    let expected = (0.8f64).atan2(0.6) - FRAC_PI_2;
    assert!(
        (d.heading - expected).abs() < 0.03,
        "{} vs {expected}",
        d.heading
    );
    assert_eq!(out.labels.frontier[d.bin], 1.0);
}

#[test]
fn the_only_corridor_out_holds_the_true_frontiers_and_the_scores_are_nan_outside_the_view() {
    // Lethal everywhere but a 4 m corridor at 20° left of the vehicle's heading (north) out to 40 m, where an
    // open ring (40–70 m) begins: every goal on the 60 m circle is reached through the corridor, and only
    // points inside it are seen, so every frontier lies within its ±atan(2/40) ≈ ±2.9°.
    let bearing = 20f64.to_radians();
    let (s, c) = bearing.sin_cos();
    let traversability = field(|[e, n]| {
        // Along and across the corridor, which points north-west (heading north plus 20° to the left).
        let (along, across) = (n * c - e * s, e * c + n * s);
        let r = e.hypot(n);
        let corridor = (0.0..=40.0).contains(&along) && across.abs() <= 2.0;
        if corridor || (40.0..=70.0).contains(&r) {
            0.8
        } else {
            0.0
        }
    });
    let prior = PriorView {
        width: W,
        height: W,
        pixel_m: PIXEL_M,
        traversability: &traversability,
    };
    let bins = HeadingBins {
        count: 128,
        min: -FRAC_PI_2,
        max: FRAC_PI_2,
    };
    let params = LabelParams {
        goals: 256,
        ..params(bins)
    };
    let to_pixel = |[e, n]: [f64; 2]| pixel(e, n);
    // Facing north on a north-up raster is a pixel yaw of π/2 too.
    let (here, yaw) = pixel_pose(to_pixel, [0.0, 0.0], FRAC_PI_2);
    assert_eq!(here, pixel(0.0, 0.0));
    assert!((yaw - FRAC_PI_2).abs() < 1e-12, "{yaw}");
    let (labels, scores) =
        frontier_scores(&prior, to_pixel, [0.0, 0.0], FRAC_PI_2, &params).unwrap();
    let frontiers: Vec<usize> = (0..bins.count).filter(|&k| scores[k] == 1.0).collect();
    assert!(!frontiers.is_empty());
    let reach = (2.0f64 / 40.0).atan() + bins.increment();
    for &k in &frontiers {
        assert!(
            (bins.centre(k) - bearing).abs() <= reach,
            "frontier at {:.1}°",
            bins.centre(k).to_degrees()
        );
    }
    let visible = &params.rule.visible_bins;
    for ((&score, &p), &seen) in scores.iter().zip(&labels.labels.frontier).zip(visible) {
        if seen {
            assert_eq!(score, p);
        } else {
            assert!(score.is_nan());
        }
    }
}
