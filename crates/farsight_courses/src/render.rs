//! Top-down pictures of episodes: the world's satellite image with the truly lethal ground tinted, the optimal
//! path, the driven tracks, the interventions, the start and the goal.

use std::path::Path as FsPath;

use farsight_world::products::{SatelliteParams, satellite_image};
use farsight_world::{Grid, World};
use image::{Rgb, RgbImage};

use crate::planner::is_lethal;
use crate::protocol::{EpisodeReport, Referee};

pub const OPTIMAL: [u8; 3] = [0, 230, 255];
pub const INTERVENTION: [u8; 3] = [255, 30, 30];
pub const START: [u8; 3] = [40, 255, 60];
pub const GOAL: [u8; 3] = [255, 230, 0];
/// Driven tracks, one colour per report in order.
pub const TRACKS: [[u8; 3]; 7] = [
    [255, 140, 0],
    [255, 0, 200],
    [255, 255, 255],
    [150, 90, 255],
    [0, 110, 255],
    [120, 60, 20],
    [150, 150, 150],
];

/// A north-up picture of an ENU rectangle.
#[derive(Debug, Clone)]
pub struct TopDown {
    pub image: RgbImage,
    /// ENU of the picture's south-west corner.
    origin: [f64; 2],
    m_per_px: f64,
}

impl TopDown {
    /// The world's satellite image (`farsight_world::products`) between `bounds` (`[min, max]` ENU corners,
    /// snapped to its pixels) at `m_per_px`, with the cells lethal in `cost` tinted red.
    pub fn new(world: &World, cost: &Grid<f32>, bounds: [[f64; 2]; 2], m_per_px: f64) -> Self {
        let params = SatelliteParams {
            resolution_m: m_per_px,
            ..SatelliteParams::default()
        };
        let full = satellite_image(world, &params);
        let (west, north) = (
            world.heights.origin[0],
            world.heights.origin[1] + world.heights.size_m()[1],
        );
        let [[x0, y0], [x1, y1]] = bounds;
        let px = |v: f64, limit: u32| (v / m_per_px).floor().clamp(0.0, f64::from(limit)) as u32;
        let (c0, c1) = (px(x0 - west, full.width()), px(x1 - west, full.width()));
        let (r0, r1) = (px(north - y1, full.height()), px(north - y0, full.height()));
        let mut image = image::imageops::crop_imm(&full, c0, r0, c1 - c0, r1 - r0).to_image();
        let origin = [
            west + f64::from(c0) * m_per_px,
            north - f64::from(r1) * m_per_px,
        ];
        for (x, y, pixel) in image.enumerate_pixels_mut() {
            let e = origin[0] + (f64::from(x) + 0.5) * m_per_px;
            let n = origin[1] + (f64::from(r1 - r0 - y) - 0.5) * m_per_px;
            if cost.at(e, n).is_some_and(|&v| is_lethal(v)) {
                let c = mix(pixel.0.map(f64::from), [200.0, 40.0, 40.0], 0.45);
                *pixel = Rgb(c.map(|v| v.round() as u8));
            }
        }
        Self {
            image,
            origin,
            m_per_px,
        }
    }

    fn to_px(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.origin[0]) / self.m_per_px,
            f64::from(self.image.height()) - (p[1] - self.origin[1]) / self.m_per_px,
        ]
    }

    fn dot(&mut self, q: [f64; 2], radius_px: f64, colour: [u8; 3]) {
        let r = radius_px.ceil() as i64;
        let (cx, cy) = (q[0].floor() as i64, q[1].floor() as i64);
        for dy in -r..=r {
            for dx in -r..=r {
                let (x, y) = (cx + dx, cy + dy);
                let inside = ((dx * dx + dy * dy) as f64) <= radius_px * radius_px;
                if inside
                    && x >= 0
                    && y >= 0
                    && (x as u32) < self.image.width()
                    && (y as u32) < self.image.height()
                {
                    self.image.put_pixel(x as u32, y as u32, Rgb(colour));
                }
            }
        }
    }

    /// A polyline `width_px` wide.
    pub fn polyline(&mut self, points: &[[f64; 2]], colour: [u8; 3], width_px: f64) {
        for pair in points.windows(2) {
            let (a, b) = (self.to_px(pair[0]), self.to_px(pair[1]));
            let n = (b[0] - a[0]).hypot(b[1] - a[1]).ceil().max(1.0) as usize;
            for i in 0..=n {
                let f = i as f64 / n as f64;
                self.dot(
                    [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])],
                    0.5 * width_px,
                    colour,
                );
            }
        }
    }

    /// A filled disc of `radius_px`.
    pub fn disc(&mut self, p: [f64; 2], radius_px: f64, colour: [u8; 3]) {
        self.dot(self.to_px(p), radius_px, colour);
    }

    /// A circle of `radius_m` drawn 2 px wide.
    pub fn circle(&mut self, p: [f64; 2], radius_m: f64, colour: [u8; 3]) {
        let ring: Vec<[f64; 2]> = (0..=72)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::TAU / 72.0;
                [p[0] + radius_m * a.cos(), p[1] + radius_m * a.sin()]
            })
            .collect();
        self.polyline(&ring, colour, 2.0);
    }

    /// An X of `size_px` outlined in black.
    pub fn cross(&mut self, p: [f64; 2], size_px: f64, colour: [u8; 3]) {
        let d = 0.5 * size_px * self.m_per_px;
        for (width, c) in [(5.0, [0, 0, 0]), (3.0, colour)] {
            self.polyline(&[[p[0] - d, p[1] - d], [p[0] + d, p[1] + d]], c, width);
            self.polyline(&[[p[0] - d, p[1] + d], [p[0] + d, p[1] - d]], c, width);
        }
    }

    pub fn save(&self, path: &FsPath) -> image::ImageResult<()> {
        self.image.save(path)
    }
}

fn mix(a: [f64; 3], b: [f64; 3], t: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i] * (1.0 - t) + b[i] * t)
}

/// The course's picture: the optimal path, each report's driven legs in [`TRACKS`] order with its
/// interventions, the start and the goal with its tolerance, over the area they cover plus a margin.
pub fn episode_figure(
    world: &World,
    true_cost: &Grid<f32>,
    referee: &Referee,
    reports: &[&EpisodeReport],
    m_per_px: f64,
) -> TopDown {
    let course = &referee.course;
    let goal = [course.goal.x, course.goal.y];
    let mut points = vec![course.start.xy(), goal];
    points.extend(&referee.optimal.points);
    for r in reports {
        points.extend(r.legs.iter().flatten().map(|&[_, x, y]| [x, y]));
    }
    let margin = 25.0;
    let size = world.materials.size_m();
    let o = world.materials.origin;
    let lo = |i: usize| points.iter().map(|p| p[i]).fold(f64::MAX, f64::min) - margin;
    let hi = |i: usize| points.iter().map(|p| p[i]).fold(f64::MIN, f64::max) + margin;
    let bounds = [
        [lo(0).max(o[0]), lo(1).max(o[1])],
        [hi(0).min(o[0] + size[0]), hi(1).min(o[1] + size[1])],
    ];
    let mut fig = TopDown::new(world, true_cost, bounds, m_per_px);
    fig.polyline(&referee.optimal.points, OPTIMAL, 4.0);
    for (r, colour) in reports.iter().zip(TRACKS.iter().cycle()) {
        for leg in &r.legs {
            let xy: Vec<[f64; 2]> = leg.iter().map(|&[_, x, y]| [x, y]).collect();
            fig.polyline(&xy, *colour, 2.0);
        }
    }
    for r in reports {
        for i in &r.interventions {
            fig.cross(i.position, 14.0, INTERVENTION);
        }
    }
    fig.disc(course.start.xy(), 6.0, START);
    fig.circle(goal, course.goal_tolerance_m, GOAL);
    fig.disc(goal, 4.0, GOAL);
    fig
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::drivers::{DriveParams, NearestTrail, Straight, run_episode};
    use crate::fixtures;
    use farsight_world::truth::{DEFAULT_LETHAL_SLOPE_RAD, true_cost};

    #[test]
    fn the_figure_shows_paths_markers_start_and_goal() {
        let world = fixtures::world();
        let cost = true_cost(&world, DEFAULT_LETHAL_SLOPE_RAD);
        let referee = fixtures::referee();
        let params = DriveParams::default();
        let straight = run_episode(
            &referee,
            &mut Straight {
                goal: fixtures::GOAL,
            },
            &params,
        );
        let trail = run_episode(
            &referee,
            &mut NearestTrail::new(&world.materials, fixtures::GOAL),
            &params,
        );
        let fig = episode_figure(&world, &cost, &referee, &[&straight, &trail], 0.5);
        // 2 px/m over the paths plus 25 m, clipped to the 160 m × 100 m map: nothing north of y ≈ 51 is driven.
        let (w, h) = fig.image.dimensions();
        assert!(w == 320 && (150..160).contains(&h), "{w} × {h}");
        let at = |p: [f64; 2]| {
            let q = fig.to_px(p);
            fig.image.get_pixel(q[0] as u32, q[1] as u32).0
        };
        assert_eq!(at(fixtures::START), START);
        assert_eq!(at(fixtures::GOAL), GOAL);
        assert_eq!(at(straight.interventions[0].position), INTERVENTION);
        assert_eq!(
            at([120.0, 16.25]),
            OPTIMAL,
            "the optimal path on the southern trail"
        );
        // Water far from every path is tinted red: more red than blue, unlike open water's colour.
        let [r, _, b] = at([85.0, 70.0]);
        assert!(r > b, "{r} {b}");
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("fig.png");
        fig.save(&file).unwrap();
        assert_eq!(image::open(&file).unwrap().to_rgb8(), fig.image);
    }
}
