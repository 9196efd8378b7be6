//! Local SALON costmaps registered into the satellite image's pixel grid through GPS (paper IV-B-1).
//!
//! A drive log holds costmaps in the `odom` frame, odometry in `odom` and GPS fixes. The odom frame is tied to
//! the Earth by the rigid 2-D transform that best maps the odometry positions onto the GPS positions (least
//! squares over every fix); each costmap cell then goes odom → local ENU → WGS84 → satellite pixel. Satellite
//! pixels are pulled from the costmap (not costmap cells pushed into pixels), so no pixel is skipped whichever
//! grid is finer; overlapping passable observations are averaged, lethal ones are kept apart.

use std::path::Path;

use farsight_bag::BagReader;
use farsight_msgs::builtin_interfaces::msg::Time;
use farsight_msgs::nav_msgs::msg::Odometry;
use farsight_msgs::sensor_msgs::msg::NavSatFix;
use farsight_msgs::{CostMap, yaw_of};
use farsight_vehicle::geodesy::{EnuFrame, Geodetic};

use crate::PriorError;

/// Where a drive log keeps what registration reads.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogTopics {
    pub odometry: String,
    pub gps: String,
    pub costmap: String,
}

impl Default for LogTopics {
    fn default() -> Self {
        Self {
            odometry: "/odom".into(),
            gps: "/gps/fix".into(),
            costmap: "/salon/costmap".into(),
        }
    }
}

/// Nanoseconds of a ROS time.
pub fn nanoseconds(t: &Time) -> i64 {
    farsight_msgs::ns_of_time(t)
}

/// A planar odometry sample: stamp [ns], position [m] and yaw [rad] in `odom`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdomSample {
    pub stamp_ns: i64,
    pub x: f64,
    pub y: f64,
    pub yaw: f64,
}

impl OdomSample {
    pub fn from_msg(m: &Odometry) -> Self {
        let p = &m.pose.pose;
        Self {
            stamp_ns: nanoseconds(&m.header.stamp),
            x: p.position.x,
            y: p.position.y,
            yaw: yaw_of(&p.orientation),
        }
    }
}

/// A vehicle track: odometry sorted by stamp.
#[derive(Debug, Clone, Default)]
pub struct Track {
    samples: Vec<OdomSample>,
}

/// Fixes further than this from the nearest odometry sample are not paired (the vehicle may have moved).
const MAX_PAIRING_GAP_NS: i64 = 250_000_000;

impl Track {
    pub fn new(mut samples: Vec<OdomSample>) -> Self {
        samples.sort_by_key(|s| s.stamp_ns);
        Self { samples }
    }

    pub fn samples(&self) -> &[OdomSample] {
        &self.samples
    }

    /// The pose at `stamp_ns`, linear between the two samples around it; `None` outside the track or across
    /// a gap in it.
    pub fn at(&self, stamp_ns: i64) -> Option<OdomSample> {
        let i = self.samples.partition_point(|s| s.stamp_ns < stamp_ns);
        let after = *self.samples.get(i)?;
        if after.stamp_ns == stamp_ns {
            return Some(after);
        }
        let before = *self.samples.get(i.checked_sub(1)?)?;
        if after.stamp_ns - before.stamp_ns > 2 * MAX_PAIRING_GAP_NS {
            return None;
        }
        let f = (stamp_ns - before.stamp_ns) as f64 / (after.stamp_ns - before.stamp_ns) as f64;
        let dyaw = (after.yaw - before.yaw + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        Some(OdomSample {
            stamp_ns,
            x: before.x + f * (after.x - before.x),
            y: before.y + f * (after.y - before.y),
            yaw: before.yaw + f * dyaw,
        })
    }
}

/// A GPS fix that reported a position.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fix {
    pub stamp_ns: i64,
    pub position: Geodetic,
}

impl Fix {
    /// `None` for "no fix" (status −1) and for non-finite coordinates.
    pub fn from_msg(m: &NavSatFix) -> Option<Self> {
        let ok = m.status.status >= 0
            && m.latitude.is_finite()
            && m.longitude.is_finite()
            && m.altitude.is_finite();
        ok.then(|| Self {
            stamp_ns: nanoseconds(&m.header.stamp),
            position: Geodetic {
                latitude_deg: m.latitude,
                longitude_deg: m.longitude,
                altitude_m: m.altitude,
            },
        })
    }
}

/// The rigid transform from `odom` to a local ENU frame, fitted to GPS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// The ENU frame the transform maps into (at the first fix).
    pub frame: EnuFrame,
    /// Rotation odom → ENU [rad] and translation [m].
    pub rotation: f64,
    pub translation: [f64; 2],
    /// Root-mean-square distance between the mapped odometry and the GPS positions [m].
    pub rms_m: f64,
    pub pairs: usize,
}

/// An odometry position and the GPS position at the same stamp, in ENU.
type Pair = ([f64; 2], [f64; 2]);

/// Odometry must span at least this much ground for the rotation to be observable.
const MIN_SPAN_M: f64 = 5.0;

impl Alignment {
    /// Least-squares fit (2-D Kabsch) of odometry positions onto GPS positions at the fixes' stamps.
    pub fn fit(track: &Track, fixes: &[Fix]) -> Result<Self, PriorError> {
        let first = fixes.first().ok_or(PriorError::NoFixes)?;
        let frame = EnuFrame::new(first.position);
        let pairs: Vec<Pair> = fixes
            .iter()
            .filter_map(|f| {
                let o = track.at(f.stamp_ns)?;
                let e = frame.geodetic_to_enu(f.position);
                Some(([o.x, o.y], [e[0], e[1]]))
            })
            .collect();
        let n = pairs.len() as f64;
        let mean = |pick: fn(&Pair) -> [f64; 2]| {
            pairs
                .iter()
                .map(pick)
                .fold([0.0; 2], |a, p| [a[0] + p[0] / n, a[1] + p[1] / n])
        };
        let (mo, me) = (mean(|p| p.0), mean(|p| p.1));
        // Cross-covariance terms of the centred point sets give the optimal rotation in closed form.
        let (mut sxx, mut sxy, mut span) = (0.0, 0.0, 0.0f64);
        for (o, e) in &pairs {
            let (a, b) = ([o[0] - mo[0], o[1] - mo[1]], [e[0] - me[0], e[1] - me[1]]);
            sxx += a[0] * b[0] + a[1] * b[1];
            sxy += a[0] * b[1] - a[1] * b[0];
            span = span.max(a[0].hypot(a[1]));
        }
        if pairs.len() < 3 || span < MIN_SPAN_M / 2.0 {
            return Err(PriorError::TooLittleMotion {
                pairs: pairs.len(),
                span_m: 2.0 * span,
            });
        }
        let rotation = sxy.atan2(sxx);
        let (s, c) = rotation.sin_cos();
        let translation = [
            me[0] - (c * mo[0] - s * mo[1]),
            me[1] - (s * mo[0] + c * mo[1]),
        ];
        let mut fitted = Self {
            frame,
            rotation,
            translation,
            rms_m: 0.0,
            pairs: pairs.len(),
        };
        let sq: f64 = pairs
            .iter()
            .map(|(o, e)| {
                let m = fitted.odom_to_enu(*o);
                (m[0] - e[0]).powi(2) + (m[1] - e[1]).powi(2)
            })
            .sum();
        fitted.rms_m = (sq / n).sqrt();
        Ok(fitted)
    }

    pub fn odom_to_enu(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.rotation.sin_cos();
        [
            c * p[0] - s * p[1] + self.translation[0],
            s * p[0] + c * p[1] + self.translation[1],
        ]
    }

    /// Where an odom point is on the Earth.
    pub fn odom_to_geodetic(&self, p: [f64; 2]) -> Geodetic {
        let e = self.odom_to_enu(p);
        self.frame.enu_to_geodetic([e[0], e[1], 0.0])
    }
}

/// An affine map between two planes, `q = A p + b`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    pub a: [[f64; 2]; 2],
    pub b: [f64; 2],
}

impl Affine {
    /// The affine map through three point pairs (the corners of a small patch, where a map projection is
    /// affine to well under a millimetre).
    pub fn through(from: [[f64; 2]; 3], to: [[f64; 2]; 3]) -> Option<Self> {
        let (u, v) = (sub(from[1], from[0]), sub(from[2], from[0]));
        let det = u[0] * v[1] - u[1] * v[0];
        if det.abs() < 1e-12 {
            return None;
        }
        let (du, dv) = (sub(to[1], to[0]), sub(to[2], to[0]));
        // A [u v] = [du dv]  ⇒  A = [du dv] [u v]⁻¹.
        let inv = [[v[1] / det, -v[0] / det], [-u[1] / det, u[0] / det]];
        let a = [
            [
                du[0] * inv[0][0] + dv[0] * inv[1][0],
                du[0] * inv[0][1] + dv[0] * inv[1][1],
            ],
            [
                du[1] * inv[0][0] + dv[1] * inv[1][0],
                du[1] * inv[0][1] + dv[1] * inv[1][1],
            ],
        ];
        let b = sub(to[0], apply(&a, from[0]));
        Some(Self { a, b })
    }

    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let q = apply(&self.a, p);
        [q[0] + self.b[0], q[1] + self.b[1]]
    }

    pub fn inverse(&self) -> Option<Self> {
        let a = &self.a;
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        if det.abs() < 1e-12 {
            return None;
        }
        let inv = [
            [a[1][1] / det, -a[0][1] / det],
            [-a[1][0] / det, a[0][0] / det],
        ];
        let b = apply(&inv, self.b);
        Some(Self {
            a: inv,
            b: [-b[0], -b[1]],
        })
    }
}

fn sub(p: [f64; 2], q: [f64; 2]) -> [f64; 2] {
    [p[0] - q[0], p[1] - q[1]]
}

fn apply(a: &[[f64; 2]; 2], p: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * p[0] + a[0][1] * p[1],
        a[1][0] * p[0] + a[1][1] * p[1],
    ]
}

/// Costmaps merged into a satellite pixel grid. Lethal observations (cost 1: a LiDAR step) are counted
/// apart from passable ones, so that a lethal cell seen among passable observations is not averaged away.
#[derive(Debug, Clone, PartialEq)]
pub struct Registration {
    pub width: usize,
    pub height: usize,
    /// Sum of the passable observations' costs.
    sum: Vec<f64>,
    count: Vec<u32>,
    lethal: Vec<u32>,
}

impl Registration {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            sum: vec![0.0; width * height],
            count: vec![0; width * height],
            lethal: vec![0; width * height],
        }
    }

    /// Adds one costmap; `odom_to_pixel` maps an odom point to continuous satellite pixel coordinates
    /// (col, row; pixel (c, r) covers [c, c+1) × [r, r+1)). Returns how many pixels it labelled.
    pub fn add(
        &mut self,
        map: &CostMap,
        odom_to_pixel: impl Fn([f64; 2]) -> Option<[f64; 2]>,
    ) -> Result<usize, PriorError> {
        map.validate()
            .map_err(|e| PriorError::BadCostmap(e.to_string()))?;
        let info = &map.info;
        let (w, h, res) = (
            info.width as usize,
            info.height as usize,
            f64::from(info.resolution),
        );
        let origin = &info.origin;
        let (s, c) = yaw_of(&origin.orientation).sin_cos();
        // Grid (cell units) → odom, then odom → pixel; the composition is affine over one costmap.
        let grid_to_odom = |g: [f64; 2]| {
            [
                origin.position.x + res * (c * g[0] - s * g[1]),
                origin.position.y + res * (s * g[0] + c * g[1]),
            ]
        };
        let corners = [[0.0, 0.0], [w as f64, 0.0], [0.0, h as f64]];
        let mut pixels = [[0.0; 2]; 3];
        for (p, g) in pixels.iter_mut().zip(corners) {
            *p = odom_to_pixel(grid_to_odom(g)).ok_or(PriorError::OutsideImage)?;
        }
        let grid_to_pixel = Affine::through(corners, pixels).ok_or(PriorError::OutsideImage)?;
        let pixel_to_grid = grid_to_pixel.inverse().ok_or(PriorError::OutsideImage)?;
        let far = grid_to_pixel.apply([w as f64, h as f64]);
        let xs = [pixels[0][0], pixels[1][0], pixels[2][0], far[0]];
        let ys = [pixels[0][1], pixels[1][1], pixels[2][1], far[1]];
        // The pixels the costmap's footprint touches, clipped to the image.
        let span = |v: [f64; 4], n: usize| {
            let (min, max) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            min.floor().clamp(0.0, n as f64) as usize..max.ceil().clamp(0.0, n as f64) as usize
        };
        let mut labelled = 0;
        let cols = span(xs, self.width);
        for row in span(ys, self.height) {
            for col in cols.clone() {
                let g = pixel_to_grid.apply([col as f64 + 0.5, row as f64 + 0.5]);
                let (gc, gr) = (g[0].floor(), g[1].floor());
                if gc < 0.0 || gr < 0.0 || gc >= w as f64 || gr >= h as f64 {
                    continue;
                }
                let cost = map.cost[gr as usize * w + gc as usize];
                if cost.is_nan() {
                    continue;
                }
                let i = row * self.width + col;
                if cost >= 1.0 {
                    self.lethal[i] += 1;
                } else {
                    self.sum[i] += f64::from(cost);
                }
                self.count[i] += 1;
                labelled += 1;
            }
        }
        Ok(labelled)
    }

    /// How many observations each pixel has.
    pub fn counts(&self) -> &[u32] {
        &self.count
    }

    /// Mean cost of the passable observations per pixel, in [0,1); NaN where none was passable.
    pub fn cost(&self) -> Vec<f32> {
        (0..self.sum.len())
            .map(|i| {
                let passable = self.count[i] - self.lethal[i];
                if passable == 0 {
                    f32::NAN
                } else {
                    (self.sum[i] / f64::from(passable)) as f32
                }
            })
            .collect()
    }

    /// Per pixel 1 where any observation was lethal, 0 where observed and never lethal, NaN where never
    /// observed: the lethal evidence the prior learns apart from the cost.
    pub fn lethal(&self) -> Vec<f32> {
        self.count
            .iter()
            .zip(&self.lethal)
            .map(|(&n, &l)| match (n, l) {
                (0, _) => f32::NAN,
                (_, 0) => 0.0,
                _ => 1.0,
            })
            .collect()
    }
}

/// What registering one bag did.
#[derive(Debug, Clone, PartialEq)]
pub struct BagRegistration {
    pub alignment: Alignment,
    pub costmaps: usize,
    /// Costmaps not used: malformed, or off the satellite image.
    pub skipped: Vec<String>,
    pub pixels_labelled: usize,
}

/// Registers every costmap of one bag: a first pass reads odometry and GPS and fits the alignment, a
/// second streams the costmaps (a long drive's costmaps do not fit in memory at once).
/// `geodetic_to_pixel` is the satellite image's georeference.
pub fn register_bag(
    bag: &Path,
    topics: &LogTopics,
    registration: &mut Registration,
    geodetic_to_pixel: &dyn Fn(Geodetic) -> Option<[f64; 2]>,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<BagRegistration, PriorError> {
    let reader = BagReader::open(bag)?;
    let (track, fixes) = read_track(&reader, topics)?;
    let alignment = Alignment::fit(&track, &fixes)?;
    let total = reader
        .topics()
        .iter()
        .find(|t| t.topic.name == topics.costmap)
        .map(|t| t.message_count)
        .ok_or_else(|| PriorError::MissingTopic(topics.costmap.clone(), bag.to_owned()))?;
    let mut result = BagRegistration {
        alignment,
        costmaps: 0,
        skipped: Vec::new(),
        pixels_labelled: 0,
    };
    for (i, msg) in reader.messages_on(&[&topics.costmap])?.enumerate() {
        let msg = msg?;
        let map = msg.decode::<CostMap>()?;
        let to_pixel = |p: [f64; 2]| geodetic_to_pixel(alignment.odom_to_geodetic(p));
        match registration.add(&map, to_pixel) {
            Ok(n) => {
                result.costmaps += 1;
                result.pixels_labelled += n;
            }
            Err(e) => result.skipped.push(format!(
                "costmap at {} ns: {e}",
                nanoseconds(&map.header.stamp)
            )),
        }
        progress(i as u64 + 1, total);
    }
    Ok(result)
}

/// The odometry track and the GPS fixes of a bag.
pub fn read_track(reader: &BagReader, topics: &LogTopics) -> Result<(Track, Vec<Fix>), PriorError> {
    for topic in [&topics.odometry, &topics.gps] {
        if !reader.topics().iter().any(|t| &t.topic.name == topic) {
            return Err(PriorError::MissingTopic(
                topic.clone(),
                reader
                    .files()
                    .first()
                    .map(|p| p.to_path_buf())
                    .unwrap_or_default(),
            ));
        }
    }
    let (mut odometry, mut fixes) = (Vec::new(), Vec::new());
    for msg in reader.messages_on(&[&topics.odometry, &topics.gps])? {
        let msg = msg?;
        if msg.topic.name == topics.odometry {
            odometry.push(OdomSample::from_msg(&msg.decode::<Odometry>()?));
        } else if let Some(fix) = Fix::from_msg(&msg.decode::<NavSatFix>()?) {
            fixes.push(fix);
        }
    }
    fixes.sort_by_key(|f| f.stamp_ns);
    Ok((Track::new(odometry), fixes))
}
