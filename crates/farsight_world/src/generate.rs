//! Procedural off-road worlds, fully determined by a seed: rolling hills with rock outcrops, meadows, forest
//! stands, ponds and a stream with muddy banks, and a graded trail network laid out so that the paper's decisions
//! occur in every world: a fork whose two branches both go on (loops), dead ends and a cul-de-sac, a spur that
//! must be taken off the main trail to reach a far clearing, and a stretch that runs under closed canopy.
//!
//! The layout is drawn in the main trail's frame (u along it, v across it, in units of the map size) and then
//! rotated, mirrored and jittered by the seed, so the topology is guaranteed while every world looks different.

use serde::{Deserialize, Serialize};

use crate::cover::{self, CLEARANCE_M, CoverInput};
use crate::noise::{Rng, fbm, smoothstep};
use crate::truth::DEFAULT_LETHAL_SLOPE_RAD;
use crate::{GeoOrigin, Grid, Material, Tree, TreeIndex, World};

/// Everything a procedural world is made from; a course YAML file can hold it (every key is optional).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct WorldParams {
    pub seed: u64,
    /// East-west and north-south extent [m]; the ENU origin is at the centre.
    pub size_m: [f64; 2],
    /// Cell size [m].
    pub resolution_m: f64,
    pub origin: GeoOrigin,
    /// Fraction of the land in forest stands, 0..1.
    pub forest_density: f64,
    /// 0 (dry) .. 1: how many ponds, and a stream from 0.15 on.
    pub water: f64,
    /// Height of the rolling hills [m].
    pub hills_amplitude_m: f64,
    /// How much of the steep ground carries rock outcrops, 0..1.
    pub rock_outcrops: f64,
    /// Slopes above this are lethal; outcrops are built steeper, trails are kept well below it.
    pub lethal_slope_rad: f64,
    pub trail_width_m: f64,
}

impl Default for WorldParams {
    fn default() -> Self {
        Self {
            seed: 1,
            size_m: [512.0, 512.0],
            resolution_m: 0.5,
            // Gascola, the paper's test site near Pittsburgh.
            origin: GeoOrigin {
                latitude_deg: 40.4650,
                longitude_deg: -79.7870,
                altitude_m: 300.0,
            },
            forest_density: 0.4,
            water: 0.5,
            hills_amplitude_m: 9.0,
            rock_outcrops: 0.5,
            lethal_slope_rad: DEFAULT_LETHAL_SLOPE_RAD,
            trail_width_m: 3.0,
        }
    }
}

/// Why a [`WorldParams`] cannot make a world.
#[derive(Debug, thiserror::Error)]
#[error("invalid world parameters: {0}")]
pub struct ParamsError(String);

impl WorldParams {
    pub fn validate(&self) -> Result<(), ParamsError> {
        let err = |m: String| Err(ParamsError(m));
        if !(self.resolution_m > 0.01 && self.resolution_m <= 5.0) {
            return err(format!(
                "resolution_m {} is not in (0.01, 5]",
                self.resolution_m
            ));
        }
        if self.size_m.iter().any(|&s| !(128.0..=4096.0).contains(&s)) {
            return err(format!(
                "size_m {:?} must be 128..4096 m each way",
                self.size_m
            ));
        }
        for (name, v) in [
            ("forest_density", self.forest_density),
            ("water", self.water),
            ("rock_outcrops", self.rock_outcrops),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return err(format!("{name} {v} is not in [0, 1]"));
            }
        }
        if !(0.0..=60.0).contains(&self.hills_amplitude_m) {
            return err(format!(
                "hills_amplitude_m {} is not in [0, 60]",
                self.hills_amplitude_m
            ));
        }
        if !(0.1..=1.2).contains(&self.lethal_slope_rad) {
            return err(format!(
                "lethal_slope_rad {} is not in [0.1, 1.2]",
                self.lethal_slope_rad
            ));
        }
        if !(1.5..=8.0).contains(&self.trail_width_m) {
            return err(format!(
                "trail_width_m {} is not in [1.5, 8]",
                self.trail_width_m
            ));
        }
        Ok(())
    }
}

/// What the network is for, so that courses can pick their decisions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrailKind {
    /// Crosses the whole map.
    Main,
    /// Leaves a trail and rejoins it: at its first junction both branches go on.
    Loop,
    /// Leads off a trail to a destination (a clearing) and ends there.
    Spur,
    /// Leads off and stops in the terrain.
    DeadEnd,
    /// Leads off and ends in a turning loop.
    CulDeSac,
}

/// How a trail ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum TrailEnd {
    /// Meets the trail listed in that junction.
    Junction(u32),
    /// Leaves the map.
    MapEdge,
    /// Stops; driving on means going off-trail or turning back.
    DeadEnd,
    /// Ends in a turning loop (the polyline runs round it back to its entry).
    CulDeSac,
}

/// One trail: a centreline polyline at about 2 m spacing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trail {
    pub id: u32,
    pub kind: TrailKind,
    /// ENU centreline [m].
    pub points: Vec<[f64; 2]>,
    pub width_m: f64,
    pub start: TrailEnd,
    pub end: TrailEnd,
    /// Arc-length intervals [from, to] [m] whose centreline is under a tree crown (hidden from the sky).
    pub under_canopy: Vec<[f64; 2]>,
}

impl Trail {
    pub fn length_m(&self) -> f64 {
        self.points.windows(2).map(|w| dist(w[0], w[1])).sum()
    }

    /// True when the trail leads nowhere: it ends in a dead end, at a clearing or in a cul-de-sac.
    pub fn is_dead_end(&self) -> bool {
        matches!(self.end, TrailEnd::DeadEnd | TrailEnd::CulDeSac)
    }

    /// The point `station_m` metres along the trail (clamped to its ends).
    pub fn point_at(&self, station_m: f64) -> [f64; 2] {
        let mut left = station_m.max(0.0);
        for w in self.points.windows(2) {
            let l = dist(w[0], w[1]);
            if left <= l && l > 0.0 {
                let t = left / l;
                return [
                    w[0][0] + t * (w[1][0] - w[0][0]),
                    w[0][1] + t * (w[1][1] - w[0][1]),
                ];
            }
            left -= l;
        }
        *self.points.last().expect("a trail has points")
    }
}

/// Where trails meet.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Junction {
    pub id: u32,
    pub position: [f64; 2],
    /// The trails that meet here (the through trail first).
    pub trails: Vec<u32>,
}

/// The closest trail point to a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrailPoint {
    pub trail: u32,
    pub point: [f64; 2],
    pub station_m: f64,
    pub distance_m: f64,
}

/// The trails of a world with how they connect, for placing starts and goals and judging decisions.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrailNetwork {
    pub trails: Vec<Trail>,
    pub junctions: Vec<Junction>,
}

impl TrailNetwork {
    pub fn trail(&self, id: u32) -> Option<&Trail> {
        self.trails.iter().find(|t| t.id == id)
    }

    pub fn dead_ends(&self) -> impl Iterator<Item = &Trail> {
        self.trails.iter().filter(|t| t.is_dead_end())
    }

    /// The nearest centreline point over all trails; `None` for an empty network.
    pub fn nearest(&self, x: f64, y: f64) -> Option<TrailPoint> {
        let mut best: Option<TrailPoint> = None;
        for t in &self.trails {
            let mut station = 0.0;
            for w in t.points.windows(2) {
                let (p, s) = project([x, y], w[0], w[1]);
                let d = dist(p, [x, y]);
                if best.is_none_or(|b| d < b.distance_m) {
                    best = Some(TrailPoint {
                        trail: t.id,
                        point: p,
                        station_m: station + s,
                        distance_m: d,
                    });
                }
                station += dist(w[0], w[1]);
            }
        }
        best
    }

    /// Trails grouped by connection through junctions (one group for a connected network).
    pub fn components(&self) -> Vec<Vec<u32>> {
        let mut groups: Vec<Vec<u32>> = Vec::new();
        let mut seen = std::collections::HashSet::new();
        for t in &self.trails {
            if !seen.insert(t.id) {
                continue;
            }
            let (mut group, mut stack) = (vec![t.id], vec![t.id]);
            while let Some(id) = stack.pop() {
                for j in self.junctions.iter().filter(|j| j.trails.contains(&id)) {
                    for &other in &j.trails {
                        if seen.insert(other) {
                            group.push(other);
                            stack.push(other);
                        }
                    }
                }
            }
            group.sort_unstable();
            groups.push(group);
        }
        groups
    }
}

/// A procedural world with the trail network it was built around.
#[derive(Debug, Clone)]
pub struct GeneratedWorld {
    pub world: World,
    pub trails: TrailNetwork,
    pub params: WorldParams,
}

/// Builds the world for `params`; the same parameters always give the same world, bit for bit.
pub fn generate(params: &WorldParams) -> Result<GeneratedWorld, ParamsError> {
    params.validate()?;
    let p = params;
    let seed = p.seed;
    let res = p.resolution_m;
    let (w, h) = (
        (p.size_m[0] / res).round() as usize,
        (p.size_m[1] / res).round() as usize,
    );
    let origin = [-0.5 * w as f64 * res, -0.5 * h as f64 * res];
    let mut heights = Grid::filled(w, h, res, origin, 0f32);
    let half_width = 0.5 * p.trail_width_m;

    // 1. The trail layout (2-D only) and the stream, so the terrain can be shaped around them.
    let layout = Layout::new(p, origin);
    let mut trails = layout.trails;
    let lines: Vec<&[[f64; 2]]> = trails.iter().map(|t| t.points.as_slice()).collect();
    let near = nearest_polyline(&heights, &lines, 24.0);
    let stream_near = nearest_polyline(&heights, &[layout.stream.as_slice()], 12.0);
    let tunnel_near = nearest_polyline(&heights, &[layout.tunnel.as_slice()], 30.0);

    // 2. Hills, outcrops kept away from trails, the stream bed.
    let amp = p.hills_amplitude_m;
    let mut outcrop = vec![0f32; w * h];
    for row in 0..h {
        for col in 0..w {
            let i = row * w + col;
            let [x, y] = heights.center(col, row);
            let mut z = amp
                * (0.8 * fbm(seed ^ 0x11, x, y, 260.0, 3) + 0.2 * fbm(seed ^ 0x12, x, y, 80.0, 3))
                + 0.12 * fbm(seed ^ 0x13, x, y, 5.0, 2);
            // Ridged noise makes crags: steep walls where |noise| is near 0 inside outcrop zones.
            let zone = smoothstep(
                0.15,
                0.35,
                fbm(seed ^ 0x14, x, y, 220.0, 2) + p.rock_outcrops - 0.5,
            );
            if zone > 0.0 {
                let ridge = 1.0 - fbm(seed ^ 0x15, x, y, 60.0, 3).abs();
                let keep_off = smoothstep(14.0, 24.0, f64::from(near.dist[i]));
                let o = zone * keep_off * smoothstep(0.82, 0.9, ridge);
                if o > 0.0 {
                    z += o * (5.0 + 2.0 * fbm(seed ^ 0x16, x, y, 6.0, 2));
                    outcrop[i] = o as f32;
                }
            }
            let sd = f64::from(stream_near.dist[i]);
            if sd < layout.stream_half_width + 2.0 {
                z -= 0.9
                    * (1.0
                        - smoothstep(
                            layout.stream_half_width - 0.5,
                            layout.stream_half_width + 2.0,
                            sd,
                        ));
            }
            heights.data[i] = z as f32;
        }
    }

    // 3. Ponds in hollows away from the trails.
    let mut fixed: Vec<Option<Material>> = vec![None; w * h];
    let mut rng = Rng::stream(seed, 0x90D5);
    let area_factor = p.size_m[0] * p.size_m[1] / (512.0 * 512.0);
    let ponds = (p.water * 5.0 * area_factor).round() as usize;
    let mut placed = 0;
    for _ in 0..ponds * 30 {
        if placed == ponds {
            break;
        }
        let r = rng.range(9.0, 22.0);
        let c = [
            rng.range(origin[0] + r + 20.0, -origin[0] - r - 20.0),
            rng.range(origin[1] + r + 20.0, -origin[1] - r - 20.0),
        ];
        let clear = heights
            .cell_of(c[0], c[1])
            .is_some_and(|(cc, rr)| f64::from(near.dist[rr * w + cc]) > r * 1.6 + 12.0);
        let clear = clear
            && trails
                .iter()
                .all(|t| t.points.iter().all(|&q| dist(q, c) > r * 1.6 + 12.0));
        if clear {
            dig_pond(&mut heights, &mut fixed, c, r, seed ^ placed as u64);
            placed += 1;
        }
    }

    // 4. Water and mud of the stream, rock of the outcrops.
    for i in 0..w * h {
        let sd = f64::from(stream_near.dist[i]);
        if sd <= layout.stream_half_width {
            fixed[i] = Some(Material::Water);
        } else if sd <= layout.stream_half_width + 2.5 && fixed[i].is_none() {
            fixed[i] = Some(Material::Mud);
        }
        if outcrop[i] > 0.25 && fixed[i].is_none() {
            fixed[i] = Some(Material::Rock);
        }
    }

    // 5. Grade the trails: each follows a smoothed profile of the ground and is flat across its width; where it
    //    meets water it crosses on a culvert (trail wins).
    let profiles = trail_profiles(&trails, &heights, &layout.parents);
    for row in 0..h {
        for col in 0..w {
            let i = row * w + col;
            let d = f64::from(near.dist[i]);
            let blend = 1.0 - smoothstep(half_width + 0.3, half_width + 4.0, d);
            if blend > 0.0 {
                let target =
                    sample_profile(&profiles[near.line[i] as usize], f64::from(near.station[i]));
                let z = f64::from(heights.data[i]);
                heights.data[i] = (z + blend * (target - z)) as f32;
            }
            let [x, y] = heights.center(col, row);
            if d <= half_width + 0.25 * fbm(seed ^ 0x21, x, y, 3.0, 2) {
                fixed[i] = Some(Material::Trail);
            } else if d <= half_width + 2.0 && fixed[i] == Some(Material::Water) {
                // Culvert fill beside a crossing.
                fixed[i] = Some(Material::Mud);
            }
        }
    }

    // 6. Cover and trees: a closed stand over the tunnel stretch, an open clearing at the spur's end.
    let mut bias = vec![0f32; w * h];
    for row in 0..h {
        for col in 0..w {
            let i = row * w + col;
            let [x, y] = heights.center(col, row);
            let tunnel = 1.0 - smoothstep(12.0, 30.0, f64::from(tunnel_near.dist[i]));
            let clearing = 1.0 - smoothstep(28.0, 45.0, dist([x, y], layout.clearing));
            bias[i] = (1.5 * tunnel - 2.0 * clearing) as f32;
        }
    }
    let input = CoverInput {
        heights: &heights,
        fixed: &fixed,
        trail_distance: &near.dist,
        trail_half_width: half_width,
        forest_bias: &bias,
        forest_density: p.forest_density,
        lethal_slope_rad: p.lethal_slope_rad,
        seed,
    };
    let (materials, forest) = cover::paint(&input);
    let mut tree_list = cover::place_trees(&materials, &forest, &near.dist, half_width, seed);
    tree_list.extend(tunnel_trees(
        &layout.tunnel,
        &materials,
        &near,
        half_width,
        seed,
    ));
    let trees = TreeIndex::new(tree_list, origin, heights.size_m(), 8.0);
    for t in &mut trails {
        t.under_canopy = canopy_intervals(t, &trees);
    }
    let junctions = layout.junctions;
    Ok(GeneratedWorld {
        world: World {
            heights,
            materials,
            trees,
            origin: p.origin,
        },
        trails: TrailNetwork { trails, junctions },
        params: p.clone(),
    })
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The point of segment a-b nearest to p, and its distance from a along the segment.
fn project(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> ([f64; 2], f64) {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ([a[0] + t * dx, a[1] + t * dy], t * l2.sqrt())
}

/// Per cell: distance to the nearest of `lines` (within `radius`, else infinity), which line, and the
/// arc length along it.
struct Nearest {
    dist: Vec<f32>,
    line: Vec<u32>,
    station: Vec<f32>,
}

fn nearest_polyline<T>(grid: &Grid<T>, lines: &[&[[f64; 2]]], radius: f64) -> Nearest {
    let n = grid.width * grid.height;
    let mut out = Nearest {
        dist: vec![f32::INFINITY; n],
        line: vec![0; n],
        station: vec![0.0; n],
    };
    let res = grid.resolution;
    let cell =
        |v: f64, o: f64, max: usize| (((v - o) / res).floor().max(0.0) as usize).min(max - 1);
    for (li, line) in lines.iter().enumerate() {
        let mut station = 0.0;
        for seg in line.windows(2) {
            let (a, b) = (seg[0], seg[1]);
            let c0 = cell(a[0].min(b[0]) - radius, grid.origin[0], grid.width);
            let c1 = cell(a[0].max(b[0]) + radius, grid.origin[0], grid.width);
            let r0 = cell(a[1].min(b[1]) - radius, grid.origin[1], grid.height);
            let r1 = cell(a[1].max(b[1]) + radius, grid.origin[1], grid.height);
            for row in r0..=r1 {
                for col in c0..=c1 {
                    let p = grid.center(col, row);
                    let (q, s) = project(p, a, b);
                    let d = dist(p, q);
                    let i = row * grid.width + col;
                    if d <= radius && (d as f32) < out.dist[i] {
                        out.dist[i] = d as f32;
                        out.line[i] = li as u32;
                        out.station[i] = (station + s) as f32;
                    }
                }
            }
            station += dist(a, b);
        }
    }
    out
}

/// Centripetal-free Catmull-Rom through `ctrl`, resampled every `step` metres.
fn smooth_path(ctrl: &[[f64; 2]], step: f64) -> Vec<[f64; 2]> {
    let n = ctrl.len();
    let at = |i: isize| ctrl[i.clamp(0, n as isize - 1) as usize];
    let mut dense = Vec::new();
    for i in 0..n as isize - 1 {
        let (p0, p1, p2, p3) = (at(i - 1), at(i), at(i + 1), at(i + 2));
        for k in 0..24 {
            let t = k as f64 / 24.0;
            let (t2, t3) = (t * t, t * t * t);
            let f = |a: f64, b: f64, c: f64, d: f64| {
                0.5 * (2.0 * b
                    + (-a + c) * t
                    + (2.0 * a - 5.0 * b + 4.0 * c - d) * t2
                    + (-a + 3.0 * b - 3.0 * c + d) * t3)
            };
            dense.push([f(p0[0], p1[0], p2[0], p3[0]), f(p0[1], p1[1], p2[1], p3[1])]);
        }
    }
    dense.push(ctrl[n - 1]);
    resample(&dense, step)
}

/// Points every `step` metres along a dense polyline, ends included.
fn resample(dense: &[[f64; 2]], step: f64) -> Vec<[f64; 2]> {
    let mut out = vec![dense[0]];
    let mut carry = 0.0;
    for w in dense.windows(2) {
        let l = dist(w[0], w[1]);
        let mut s = step - carry;
        while s <= l {
            let t = s / l;
            out.push([
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ]);
            s += step;
        }
        carry = l - (s - step);
    }
    let last = dense[dense.len() - 1];
    if dist(*out.last().expect("non-empty"), last) > 0.3 * step {
        out.push(last);
    } else {
        *out.last_mut().expect("non-empty") = last;
    }
    out
}

const STEP_M: f64 = 2.0;

/// The 2-D plan of a world: trails, junctions, the stream, the tunnel stretch and the clearing.
struct Layout {
    trails: Vec<Trail>,
    junctions: Vec<Junction>,
    /// For each trail, the (trail index, station) it starts from, so its profile joins the parent's.
    parents: Vec<Option<(usize, f64)>>,
    stream: Vec<[f64; 2]>,
    stream_half_width: f64,
    tunnel: Vec<[f64; 2]>,
    clearing: [f64; 2],
}

impl Layout {
    fn new(p: &WorldParams, origin: [f64; 2]) -> Self {
        let mut rng = Rng::stream(p.seed, 0x7A11);
        let l = p.size_m[0].min(p.size_m[1]);
        // Main trail direction: within ±25° of an axis, any of the four.
        let theta =
            rng.range(-0.44, 0.44) + std::f64::consts::FRAC_PI_2 * (rng.next_u64() % 4) as f64;
        let side = if rng.chance(0.5) { 1.0 } else { -1.0 };
        let (ct, st) = (theta.cos(), theta.sin());
        let v0 = rng.range(-0.06, 0.06);
        let (ph1, ph2) = (rng.range(0.0, 6.3), rng.range(0.0, 6.3));
        let vmain = move |u: f64| {
            v0 + 0.035 * (u / 0.6 * std::f64::consts::TAU + ph1).sin()
                + 0.012 * (u / 0.17 * std::f64::consts::TAU + ph2).sin()
        };
        // (u, v) in map units, v relative to the main trail at u, to ENU.
        let to_enu = move |u: f64, v: f64| {
            let (a, b) = (u * l, (vmain(u) + side * v) * l);
            [a * ct - b * st, a * st + b * ct]
        };
        let inside = |q: [f64; 2], m: f64| {
            q[0] > origin[0] + m
                && q[0] < -origin[0] - m
                && q[1] > origin[1] + m
                && q[1] < -origin[1] - m
        };
        let mut jitter =
            |u: f64, v: f64| (u + rng.range(-0.015, 0.015), v + rng.range(-0.015, 0.015));

        // Main: dense along u, clipped to the map.
        let dense: Vec<[f64; 2]> = (-1000..=1000)
            .map(|k| to_enu(k as f64 * 0.00075, 0.0))
            .filter(|&q| inside(q, 0.5))
            .collect();
        let main = resample(&dense, STEP_M);
        let mut trails = vec![Trail {
            id: 0,
            kind: TrailKind::Main,
            points: main,
            width_m: p.trail_width_m,
            start: TrailEnd::MapEdge,
            end: TrailEnd::MapEdge,
            under_canopy: Vec::new(),
        }];
        let mut junctions: Vec<Junction> = Vec::new();
        let mut parents = vec![None];

        // Branches: (kind, parent, start (u, v), control points, end).
        enum End {
            Join(usize, f64, f64),
            Stop,
            Turn,
        }
        type Spec = (TrailKind, usize, (f64, f64), Vec<(f64, f64)>, End);
        let specs: Vec<Spec> = vec![
            // 1: a loop north of the main: at its fork both ways go on.
            (
                TrailKind::Loop,
                0,
                (-0.33, 0.0),
                vec![(-0.30, 0.05), (-0.24, 0.11), (-0.16, 0.12), (-0.09, 0.06)],
                End::Join(0, -0.06, 0.0),
            ),
            // 2: the spur to the far clearing, through the closed stand.
            (
                TrailKind::Spur,
                0,
                (0.04, 0.0),
                vec![(0.07, 0.07), (0.05, 0.15), (0.09, 0.25), (0.12, 0.36)],
                End::Stop,
            ),
            // 3: the cul-de-sac.
            (
                TrailKind::CulDeSac,
                0,
                (0.28, 0.0),
                vec![(0.31, 0.06), (0.33, 0.14), (0.31, 0.21)],
                End::Turn,
            ),
            // 4: the long southern loop.
            (
                TrailKind::Loop,
                0,
                (-0.22, 0.0),
                vec![
                    (-0.20, -0.07),
                    (-0.14, -0.19),
                    (-0.02, -0.27),
                    (0.14, -0.29),
                    (0.29, -0.23),
                    (0.37, -0.12),
                ],
                End::Join(0, 0.42, 0.0),
            ),
            // 5: a dead end between the main and the southern loop.
            (
                TrailKind::DeadEnd,
                0,
                (0.07, 0.0),
                vec![(0.09, -0.06), (0.12, -0.11), (0.11, -0.16)],
                End::Stop,
            ),
            // 6: a dead end off the southern loop, further south.
            (
                TrailKind::DeadEnd,
                4,
                (0.0, -0.27),
                vec![(0.01, -0.34), (0.05, -0.42)],
                End::Stop,
            ),
            // 7: a short dead end at the west end of the main.
            (
                TrailKind::DeadEnd,
                0,
                (-0.42, 0.0),
                vec![(-0.44, 0.08), (-0.41, 0.16)],
                End::Stop,
            ),
        ];
        let mut tunnel = Vec::new();
        let mut clearing = [0.0, 0.0];
        for (kind, parent, (u0, v0b), ctrl, end) in specs {
            let id = trails.len() as u32;
            let (jpos, jstation) = attach(&trails[parent], to_enu(u0, v0b));
            let mut pts = vec![jpos];
            // Leave the parent at an angle, not along it.
            pts.extend(ctrl.iter().map(|&(u, v)| {
                let (u, v) = jitter(u, v);
                clamp_into(to_enu(u, v), origin, 8.0)
            }));
            let end_kind = match end {
                End::Join(target, u, v) => {
                    let (q, _) = attach(&trails[target], to_enu(u, v));
                    pts.push(q);
                    let jid = junctions.len() as u32;
                    junctions.push(Junction {
                        id: jid,
                        position: q,
                        trails: vec![target as u32, id],
                    });
                    TrailEnd::Junction(jid)
                }
                End::Stop => TrailEnd::DeadEnd,
                End::Turn => TrailEnd::CulDeSac,
            };
            let mut points = smooth_path(&pts, STEP_M);
            if matches!(end_kind, TrailEnd::CulDeSac) {
                points.extend(turning_loop(&points, 9.0));
            }
            if kind == TrailKind::Spur {
                let n = points.len();
                tunnel = points[n * 3 / 10..n * 7 / 10].to_vec();
                clearing = points[n - 1];
            }
            let jid = junctions.len() as u32;
            junctions.push(Junction {
                id: jid,
                position: jpos,
                trails: vec![parent as u32, id],
            });
            parents.push(Some((parent, jstation)));
            trails.push(Trail {
                id,
                kind,
                points,
                width_m: p.trail_width_m,
                start: TrailEnd::Junction(jid),
                end: end_kind,
                under_canopy: Vec::new(),
            });
        }

        // The stream: from edge to edge across the main and the southern loop, between the spur and the
        // cul-de-sac, so the trails' culverts are the only dry crossings.
        let mut srng = Rng::stream(p.seed, 0x57E4);
        let us = srng.range(0.2, 0.23);
        let dense: Vec<[f64; 2]> = (-100..=100)
            .map(|k| {
                let v = k as f64 * 0.007;
                let u =
                    us + 0.02 * (v * 9.0 + srng.range(-0.2, 0.2)).sin() + 0.008 * (v * 31.0).sin();
                to_enu(u, v)
            })
            .filter(|&q| inside(q, 0.5))
            .collect();
        let stream = if p.water >= 0.15 {
            smooth_path(&resample(&dense, 8.0), STEP_M)
        } else {
            Vec::new()
        };
        Self {
            trails,
            junctions,
            parents,
            stream,
            stream_half_width: 1.0 + 1.2 * p.water,
            tunnel,
            clearing,
        }
    }
}

/// The vertex of `trail` nearest to `q`, and its station.
fn attach(trail: &Trail, q: [f64; 2]) -> ([f64; 2], f64) {
    let k = (0..trail.points.len())
        .min_by(|&a, &b| dist(trail.points[a], q).total_cmp(&dist(trail.points[b], q)))
        .expect("a trail has points");
    (trail.points[k], k as f64 * STEP_M)
}

fn clamp_into(q: [f64; 2], origin: [f64; 2], margin: f64) -> [f64; 2] {
    [
        q[0].clamp(origin[0] + margin, -origin[0] - margin),
        q[1].clamp(origin[1] + margin, -origin[1] - margin),
    ]
}

/// A circle of `radius` m entered from the trail's last point, run round and closed back at the entry.
fn turning_loop(points: &[[f64; 2]], radius: f64) -> Vec<[f64; 2]> {
    let n = points.len();
    let (a, b) = (points[n - 2], points[n - 1]);
    let heading = (b[1] - a[1]).atan2(b[0] - a[0]);
    let c = [b[0] + radius * heading.cos(), b[1] + radius * heading.sin()];
    let start = heading + std::f64::consts::PI;
    let steps = (std::f64::consts::TAU * radius / STEP_M).ceil() as usize;
    (1..=steps)
        .map(|k| {
            let a = start + std::f64::consts::TAU * k as f64 / steps as f64;
            [c[0] + radius * a.cos(), c[1] + radius * a.sin()]
        })
        .collect()
}

/// Lowers a hollow for a pond of radius `r` with a ragged shore, and marks water and its mud ring.
fn dig_pond(
    heights: &mut Grid<f32>,
    fixed: &mut [Option<Material>],
    c: [f64; 2],
    r: f64,
    seed: u64,
) {
    let level = heights.bilinear(c[0], c[1]).unwrap_or(0.0) - 0.3;
    let reach = r * 1.6;
    let (c0, r0) = heights
        .cell_of(c[0] - reach, c[1] - reach)
        .unwrap_or((0, 0));
    let (c1, r1) = heights
        .cell_of(c[0] + reach, c[1] + reach)
        .unwrap_or((heights.width - 1, heights.height - 1));
    for row in r0..=r1 {
        for col in c0..=c1 {
            let [x, y] = heights.center(col, row);
            let d = dist([x, y], c) / r + 0.25 * fbm(seed ^ 0x9D, x, y, 14.0, 2);
            let i = row * heights.width + col;
            let z = f64::from(heights.data[i]);
            let bowl = level - 1.2 * (1.0 - d * d).max(0.0);
            let t = 1.0 - smoothstep(0.8, 1.5, d);
            heights.data[i] = (z + t * (bowl.min(z) - z)) as f32;
            if d < 1.0 {
                fixed[i] = Some(Material::Water);
            } else if d < 1.0 + 3.5 / r && fixed[i].is_none() {
                fixed[i] = Some(Material::Mud);
            }
        }
    }
}

/// Smoothed ground profile along each trail (one value per point); a branch's profile is bent to meet its
/// parent's at the junction so the two surfaces join without a step.
fn trail_profiles(
    trails: &[Trail],
    heights: &Grid<f32>,
    parents: &[Option<(usize, f64)>],
) -> Vec<Vec<f64>> {
    let mut profiles: Vec<Vec<f64>> = trails
        .iter()
        .map(|t| {
            let mut z: Vec<f64> = t
                .points
                .iter()
                .map(|q| heights.bilinear(q[0], q[1]).unwrap_or(0.0))
                .collect();
            for _ in 0..4 {
                z = moving_average(&z, 6);
            }
            z
        })
        .collect();
    for (i, parent) in parents.iter().enumerate() {
        if let Some((pi, station)) = *parent {
            let target = sample_profile(&profiles[pi], station);
            let offset = target - profiles[i][0];
            for (k, z) in profiles[i].iter_mut().enumerate() {
                *z += offset * (1.0 - k as f64 * STEP_M / 20.0).max(0.0);
            }
        }
    }
    // A loop's far end meets its target too.
    for (i, t) in trails.iter().enumerate() {
        if let (TrailEnd::Junction(_), Some(&last)) = (t.end, t.points.last()) {
            let target_trail = trails
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .min_by(|a, b| dist_to(a.1, last).total_cmp(&dist_to(b.1, last)))
                .map(|(j, _)| j)
                .expect("a loop has a target");
            let (_, station) = attach(&trails[target_trail], last);
            let target = sample_profile(&profiles[target_trail], station);
            let n = profiles[i].len();
            let offset = target - profiles[i][n - 1];
            for (k, z) in profiles[i].iter_mut().enumerate() {
                *z += offset * (1.0 - (n - 1 - k) as f64 * STEP_M / 20.0).max(0.0);
            }
        }
    }
    profiles
}

fn dist_to(t: &Trail, q: [f64; 2]) -> f64 {
    t.points
        .iter()
        .map(|&p| dist(p, q))
        .fold(f64::INFINITY, f64::min)
}

fn moving_average(z: &[f64], half: usize) -> Vec<f64> {
    (0..z.len())
        .map(|i| {
            let (a, b) = (i.saturating_sub(half), (i + half).min(z.len() - 1));
            z[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
        })
        .collect()
}

fn sample_profile(z: &[f64], station: f64) -> f64 {
    let f = (station / STEP_M).clamp(0.0, (z.len() - 1) as f64);
    let k = (f.floor() as usize).min(z.len().saturating_sub(2));
    let t = f - k as f64;
    if z.len() == 1 {
        z[0]
    } else {
        z[k] * (1.0 - t) + z[k + 1] * t
    }
}

/// Big trees lining both sides of the tunnel stretch, close enough that their crowns close over the trail.
fn tunnel_trees(
    tunnel: &[[f64; 2]],
    materials: &Grid<Material>,
    near: &Nearest,
    half_width: f64,
    seed: u64,
) -> Vec<Tree> {
    let mut rng = Rng::stream(seed, 0x70E1);
    let mut out = Vec::new();
    for k in (1..tunnel.len().saturating_sub(1)).step_by(2) {
        let (a, b) = (tunnel[k - 1], tunnel[k + 1]);
        let l = dist(a, b).max(1e-9);
        let nrm = [-(b[1] - a[1]) / l, (b[0] - a[0]) / l];
        for s in [-1.0, 1.0] {
            let mut t = cover::random_tree(&mut rng, 0.0, 0.0, 1.0);
            t.canopy_radius = rng.range(4.0, 5.0);
            t.height = t.height.max(16.0);
            let off = s * (half_width + t.trunk_radius + CLEARANCE_M + rng.range(0.1, 0.6));
            (t.x, t.y) = (tunnel[k][0] + off * nrm[0], tunnel[k][1] + off * nrm[1]);
            let clear = materials.cell_of(t.x, t.y).is_some_and(|(c, r)| {
                f64::from(near.dist[r * materials.width + c])
                    >= half_width + t.trunk_radius + CLEARANCE_M
            });
            if clear && cover::clear_of_lethal_ground(materials, t.x, t.y, t.trunk_radius) {
                out.push(t);
            }
        }
    }
    out
}

/// Arc-length intervals of `trail` whose centreline is under a crown (gaps under 3 m bridged, bits under 4 m
/// dropped).
fn canopy_intervals(trail: &Trail, trees: &TreeIndex) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut station = 0.0;
    let step = 0.5;
    let total = trail.length_m();
    while station <= total {
        let q = trail.point_at(station);
        if trees.canopy_at(q[0], q[1]).is_some() {
            match out.last_mut() {
                Some(last) if station - last[1] <= 3.0 => last[1] = station,
                _ => out.push([station, station]),
            }
        }
        station += step;
    }
    out.retain(|iv| iv[1] - iv[0] >= 4.0);
    out
}
