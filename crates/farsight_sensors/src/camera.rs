//! The pinhole camera, rendered on the CPU by casting one ray per pixel through the [`Scene`].

use crate::light::GroundLight;
use crate::noise::{fbm2, value2, value3};
use crate::pose::Pose;
use crate::scene::{Hit, HitKind, Scene, TreePart, material};
use farsight_world::Material;
use nalgebra::{Isometry3, Point3, Rotation3, UnitQuaternion, Vector3};
use rayon::prelude::*;

/// Rows rendered together, bottom-up (the unit of parallel work).
const BAND_ROWS: usize = 16;

/// Pinhole intrinsics, OpenCV convention: pixel (u, v) is the centre of column u, row v, and a point
/// (x, y, z) in the optical frame lands on u = fx·x/z + cx, v = fy·y/z + cy. No distortion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intrinsics {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
}

impl Intrinsics {
    /// The TartanDrive 2.0 camera: 1024×544, fx = fy = 477.6, cx = 499.5, cy = 252.
    pub const fn tartan_drive() -> Self {
        Self {
            width: 1024,
            height: 544,
            fx: 477.6,
            fy: 477.6,
            cx: 499.5,
            cy: 252.0,
        }
    }

    /// The same camera binned `factor`×: focal lengths divide by `factor`, and the principal point moves so
    /// that it still falls on the same spot of the scene under the pixel-centre convention
    /// (c' = (c + 0.5)/factor − 0.5; 512×272 gets cx = 249.5, cy = 125.75).
    pub fn downscaled(&self, factor: u32) -> Self {
        let f = f64::from(factor);
        Self {
            width: self.width / factor,
            height: self.height / factor,
            fx: self.fx / f,
            fy: self.fy / f,
            cx: (self.cx + 0.5) / f - 0.5,
            cy: (self.cy + 0.5) / f - 0.5,
        }
    }

    /// CameraInfo `k`, row-major.
    pub fn k(&self) -> [f64; 9] {
        [self.fx, 0.0, self.cx, 0.0, self.fy, self.cy, 0.0, 0.0, 1.0]
    }

    /// CameraInfo `p` (a monocular camera: no baseline), row-major 3×4. `d` is empty ("plumb_bob" with
    /// zeros works too) and `r` the identity.
    pub fn p(&self) -> [f64; 12] {
        [
            self.fx, 0.0, self.cx, 0.0, 0.0, self.fy, self.cy, 0.0, 0.0, 0.0, 1.0, 0.0,
        ]
    }

    /// Pixel coordinates of a point in the optical frame, if it is in front of the camera.
    pub fn project(&self, p: &Point3<f64>) -> Option<[f64; 2]> {
        (p.z > 0.0).then(|| [self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy])
    }

    /// Unit ray through pixel (u, v) in the optical frame.
    pub fn ray(&self, u: f64, v: f64) -> Vector3<f64> {
        Vector3::new((u - self.cx) / self.fx, (v - self.cy) / self.fy, 1.0).normalize()
    }
}

/// Sun, sky and air. Colours are sRGB.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lighting {
    /// Towards the sun: azimuth counter-clockwise from east (ENU) and elevation [rad].
    pub sun_azimuth: f64,
    pub sun_elevation: f64,
    /// Direct sun on a surface facing it, and the sky's ambient light, as fractions of the base colour.
    pub sun: f32,
    pub ambient: f32,
    /// Crowns cast shadows on the ground, trunks and other crowns (the terrain's own shadows are left to
    /// Lambert's cosine).
    pub tree_shadows: bool,
    /// Distance at which haze hides 63 % of a surface [m].
    pub haze_distance: f64,
    pub sky_zenith: [u8; 3],
    /// Also the haze colour, so that far ground fades into the horizon.
    pub sky_horizon: [u8; 3],
}

impl Default for Lighting {
    fn default() -> Self {
        Self {
            sun_azimuth: -2.2,
            sun_elevation: 0.75,
            sun: 0.85,
            ambient: 0.45,
            tree_shadows: true,
            haze_distance: 450.0,
            sky_zenith: [92, 140, 205],
            sky_horizon: [196, 210, 222],
        }
    }
}

/// What a pixel's ray met: for masks and ground truth (issue 7 needs the world point of every pixel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelHit {
    pub kind: HitKind,
    /// Distance from the camera along the ray [m]; infinite for sky.
    pub range: f32,
    /// World ENU point hit; NaN for sky.
    pub point: [f32; 3],
}

/// One rendered image.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// rgb8, row-major, `width * 3` bytes a row (sensor_msgs/Image "rgb8", step = width·3).
    pub rgb: Vec<u8>,
    /// Per pixel, same order as `rgb`, when asked for.
    pub hits: Option<Vec<PixelHit>>,
}

/// A camera on the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    pub intrinsics: Intrinsics,
    /// `base_link → camera_link` (REP 103 body axes; the optical frame is rotated from it as ROS does).
    pub mount: Pose,
    pub lighting: Lighting,
    /// Farther than this is sky [m].
    pub max_range: f64,
}

impl Default for Camera {
    /// TartanDrive intrinsics, on the roll cage at the front of a Yamaha Viking, 1.6 m up, pitched 5.7° down.
    fn default() -> Self {
        Self {
            intrinsics: Intrinsics::tartan_drive(),
            mount: Pose::new(1.5, 0.0, 1.6, 0.0, 0.1, 0.0),
            lighting: Lighting::default(),
            max_range: 300.0,
        }
    }
}

/// `camera_link → camera_optical`: z forward, x right, y down.
fn body_to_optical() -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(nalgebra::Matrix3::new(
        0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.0, -1.0, 0.0,
    )))
}

impl Camera {
    /// `base_link → camera_optical`, for the TF tree and for projecting points into the image.
    pub fn optical_in_base(&self) -> Isometry3<f64> {
        let mut iso = self.mount.isometry();
        iso.rotation *= body_to_optical();
        iso
    }

    /// `world → camera_optical` for the vehicle at `vehicle` (world → base_link).
    pub fn optical_in_world(&self, vehicle: &Pose) -> Isometry3<f64> {
        vehicle.isometry() * self.optical_in_base()
    }

    /// Renders the image the camera sees with the vehicle at `vehicle`.
    pub fn render(&self, scene: &Scene, vehicle: &Pose) -> Frame {
        self.render_inner(scene, vehicle, false)
    }

    /// [`Camera::render`], and what each pixel's ray hit.
    pub fn render_with_hits(&self, scene: &Scene, vehicle: &Pose) -> Frame {
        self.render_inner(scene, vehicle, true)
    }

    fn render_inner(&self, scene: &Scene, vehicle: &Pose, want_hits: bool) -> Frame {
        let (w, h) = (
            self.intrinsics.width as usize,
            self.intrinsics.height as usize,
        );
        let pose = self.optical_in_world(vehicle);
        let shader = Shader::new(self, scene);
        let mut rgb = vec![0u8; w * h * 3];
        let no_hit = PixelHit {
            kind: HitKind::Sky,
            range: f32::INFINITY,
            point: [f32::NAN; 3],
        };
        // Bands of rows, each walked bottom-up so that a pixel's ground walk can start where the pixel below
        // it was known to clear the ground (see `Scene::clears_ground_like`). Trees are found first, by
        // testing each trunk and crown against the pixels of its box on the image.
        let origin = Point3::from(pose.translation.vector);
        let rotation = pose.rotation.to_rotation_matrix();
        let footprints = footprints(scene, &pose, &self.intrinsics, self.max_range);
        let band = |v0: usize, rgb_band: &mut [u8], mut hits_band: Option<&mut [PixelHit]>| {
            let rows = rgb_band.len() / (w * 3);
            let last = v0 + rows - 1;
            let dirs: Vec<Vector3<f64>> = (0..rows * w)
                .map(|i| rotation * self.intrinsics.ray((i % w) as f64, (v0 + i / w) as f64))
                .collect();
            // Per pixel: the nearest tree hit so far (the range where none), and its part.
            let mut tree_t = vec![self.max_range; rows * w];
            let mut trees: Vec<Option<(f64, TreePart)>> = vec![None; rows * w];
            for f in footprints.iter().filter(|f| f.v[0] <= last && f.v[1] >= v0) {
                for v in f.v[0].max(v0)..=f.v[1].min(last) {
                    let (a, b) = ((v - v0) * w + f.u[0], (v - v0) * w + f.u[1]);
                    for i in a..=b {
                        // Parts come nearest first: one farther than this pixel's tree is hidden.
                        if tree_t[i] < f.near {
                            continue;
                        }
                        if let Some(t) = scene.part_hit(f.part, &origin, &dirs[i], tree_t[i]) {
                            tree_t[i] = t;
                            trees[i] = Some((t, f.part));
                        }
                    }
                }
            }
            let mut below: Vec<Option<(Vector3<f64>, f64)>> = vec![None; w];
            for r in (0..rows).rev() {
                for (u, prev) in below.iter_mut().enumerate() {
                    let i = r * w + u;
                    let dir = dirs[i];
                    let clear = prev
                        .filter(|(d, _)| scene.clears_ground_like(d, &dir))
                        .map_or(0.0, |(_, t)| t);
                    let (hit, clear) =
                        scene.cast_past_trees(&origin, &dir, self.max_range, clear, trees[i]);
                    *prev = Some((dir, clear));
                    rgb_band[i * 3..i * 3 + 3].copy_from_slice(&shader.pixel(hit.as_ref(), &dir));
                    if let Some(hits) = hits_band.as_deref_mut() {
                        hits[i] = hit.map_or(no_hit, |h| PixelHit {
                            kind: h.kind,
                            range: h.range as f32,
                            point: [h.point.x as f32, h.point.y as f32, h.point.z as f32],
                        });
                    }
                }
            }
        };
        let hits = if want_hits {
            let mut hits = vec![no_hit; w * h];
            rgb.par_chunks_mut(w * 3 * BAND_ROWS)
                .zip(hits.par_chunks_mut(w * BAND_ROWS))
                .enumerate()
                .for_each(|(b, (r, hr))| band(b * BAND_ROWS, r, Some(hr)));
            Some(hits)
        } else {
            rgb.par_chunks_mut(w * 3 * BAND_ROWS)
                .enumerate()
                .for_each(|(b, r)| band(b * BAND_ROWS, r, None));
            None
        };
        Frame {
            width: w as u32,
            height: h as u32,
            rgb,
            hits,
        }
    }
}

/// The pixels (columns `u[0]..=u[1]`, rows `v[0]..=v[1]`) whose rays may meet a tree part.
struct Footprint {
    part: TreePart,
    /// The distance from the camera to the part's bounding box [m].
    near: f64,
    u: [usize; 2],
    v: [usize; 2],
}

/// Each tree part within range and in view, with the pixel box its bounding box projects to, nearest first.
fn footprints(
    scene: &Scene,
    pose: &Isometry3<f64>,
    k: &Intrinsics,
    max_range: f64,
) -> Vec<Footprint> {
    /// The near plane the boxes are cut at [m]: rays meet nothing behind the camera.
    const NEAR: f64 = 1e-6;
    let o = pose.translation.vector;
    let (w, h) = (f64::from(k.width), f64::from(k.height));
    let mut out: Vec<Footprint> = scene
        .tree_parts()
        .filter_map(|(part, [lo, hi])| {
            let gap2: f64 = (0..3)
                .map(|i| (lo[i] - o[i]).max(o[i] - hi[i]).max(0.0).powi(2))
                .sum();
            if gap2 > max_range * max_range {
                return None;
            }
            let corners: [Point3<f64>; 8] = std::array::from_fn(|i| {
                let pick = |b: usize, a: usize| if i & b == 0 { lo[a] } else { hi[a] };
                pose.inverse_transform_point(&Point3::new(pick(1, 0), pick(2, 1), pick(4, 2)))
            });
            // The box's bounds on the image: its corners in front of the camera, and where its edges
            // cross the near plane.
            let mut b = [
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ];
            let mut add = |p: Point3<f64>| {
                let (u, v) = (k.fx * p.x / p.z + k.cx, k.fy * p.y / p.z + k.cy);
                b = [b[0].min(u), b[1].max(u), b[2].min(v), b[3].max(v)];
            };
            for (i, c) in corners.iter().enumerate() {
                if c.z >= NEAR {
                    add(*c);
                }
                for e in [1, 2, 4].map(|bit| corners[i | bit]) {
                    if (c.z < NEAR) != (e.z < NEAR) {
                        add(c + (e - c) * ((NEAR - c.z) / (e.z - c.z)));
                    }
                }
            }
            // A pixel's margin for rounding.
            let (u0, u1) = (
                (b[0] - 1.0).floor().max(0.0),
                (b[1] + 1.0).ceil().min(w - 1.0),
            );
            let (v0, v1) = (
                (b[2] - 1.0).floor().max(0.0),
                (b[3] + 1.0).ceil().min(h - 1.0),
            );
            (u0 <= u1 && v0 <= v1).then(|| Footprint {
                part,
                near: gap2.sqrt(),
                u: [u0 as usize, u1 as usize],
                v: [v0 as usize, v1 as usize],
            })
        })
        .collect();
    // Stable, so that ties keep tree order.
    out.sort_by(|a, b| a.near.total_cmp(&b.near));
    out
}

fn rgb(c: [u8; 3]) -> Vector3<f32> {
    Vector3::new(c[0] as f32, c[1] as f32, c[2] as f32) / 255.0
}

/// How a material's surface varies: base wavelength [m], octaves, and contrast of its texture.
fn texture(m: Material) -> (f64, u32, f32) {
    match m {
        Material::Trail => (1.6, 4, 0.30),
        Material::ShortGrass => (2.5, 4, 0.35),
        Material::TallGrass => (1.2, 4, 0.55),
        Material::Brush => (0.9, 4, 0.80),
        Material::ForestFloor => (1.4, 4, 0.60),
        Material::Water => (3.0, 2, 0.10),
        Material::Mud => (1.5, 3, 0.35),
        Material::Rock => (0.8, 4, 0.45),
    }
}

/// Direct sun left in a crown's shadow.
const SHADOW: f32 = 0.15;

/// Strength of a material's centimetre-scale detail.
fn detail(m: Material) -> f32 {
    match m {
        Material::ShortGrass | Material::TallGrass | Material::Brush => 0.9,
        Material::ForestFloor | Material::Trail => 0.7,
        Material::Rock | Material::Mud => 0.4,
        Material::Water => 0.0,
    }
}

/// Everything per frame that every pixel shares.
struct Shader<'a> {
    scene: &'a Scene,
    /// Sun and sky on the ground, when crowns cast shadows.
    ground_light: Option<std::sync::Arc<GroundLight>>,
    light: Lighting,
    sun_dir: Vector3<f64>,
    zenith: Vector3<f32>,
    horizon: Vector3<f32>,
    /// Metres per pixel per metre of range, for texture level of detail.
    footprint: f64,
    max_range: f64,
}

impl<'a> Shader<'a> {
    fn new(camera: &Camera, scene: &'a Scene) -> Self {
        let l = camera.lighting;
        let (ce, se) = (l.sun_elevation.cos(), l.sun_elevation.sin());
        let sun_dir = Vector3::new(ce * l.sun_azimuth.cos(), ce * l.sun_azimuth.sin(), se);
        Self {
            scene,
            ground_light: l.tree_shadows.then(|| scene.ground_light(&sun_dir)),
            light: l,
            sun_dir,
            zenith: rgb(l.sky_zenith),
            horizon: rgb(l.sky_horizon),
            footprint: 1.0 / camera.intrinsics.fx.min(camera.intrinsics.fy),
            max_range: camera.max_range,
        }
    }

    fn pixel(&self, hit: Option<&Hit>, dir: &Vector3<f64>) -> [u8; 3] {
        let c = match hit {
            None => self.sky(dir),
            Some(h) => {
                let surface = self.surface(h, dir);
                // Haze, and a fade to the horizon over the last fifth of the range so the cut-off never shows.
                let fog = 1.0 - (-h.range / self.light.haze_distance).exp();
                let edge = ((h.range / self.max_range - 0.8) / 0.2).clamp(0.0, 1.0);
                let f = fog.max(edge * edge * (3.0 - 2.0 * edge)) as f32;
                surface * (1.0 - f) + self.horizon * f
            }
        };
        c.map(|x| (x.clamp(0.0, 1.0) * 255.0 + 0.5) as u8).into()
    }

    fn sky(&self, dir: &Vector3<f64>) -> Vector3<f32> {
        let up = dir.z.clamp(0.0, 1.0).sqrt() as f32;
        let mut c = self.horizon * (1.0 - up) + self.zenith * up;
        let to_sun = dir.dot(&self.sun_dir);
        if to_sun > 0.98 {
            let glow = ((to_sun - 0.98) / 0.02).powi(8) as f32;
            c += Vector3::new(1.0, 0.95, 0.85) * glow;
        }
        c
    }

    /// Lit surface colour at a hit.
    fn surface(&self, h: &Hit, dir: &Vector3<f64>) -> Vector3<f32> {
        let p = &h.point;
        let footprint = h.range * self.footprint / h.normal.dot(dir).abs().max(0.05).sqrt();
        let (albedo, ambient_occlusion, relief) = match h.kind {
            HitKind::Ground => self.ground(p, footprint),
            HitKind::Trunk => {
                // Bark: vertical streaks.
                let streak = value3(p.x * 6.0, p.y * 6.0, p.z * 0.8, 11);
                let a = rgb([84, 70, 56]) * (0.5 + streak);
                (a, 0.9, 1.0)
            }
            HitKind::Crown => self.crown(h, footprint),
            HitKind::Sky => unreachable!("a hit is never sky"),
        };
        let mut sun = h.normal.dot(&self.sun_dir).max(0.0) as f32 * relief;
        let mut ambient = ambient_occlusion;
        match &self.ground_light {
            Some(light) if h.kind == HitKind::Ground => {
                let (lit, open) = light.at(self.scene, p.x, p.y);
                sun *= SHADOW + (1.0 - SHADOW) * lit;
                ambient *= 0.7 + 0.3 * open;
            }
            Some(light)
                if sun > 0.0 && light.shadowed(self.scene, &(p + h.normal * 0.05), h.tree) =>
            {
                sun *= SHADOW;
            }
            _ => {}
        }
        albedo * (self.light.ambient * ambient + self.light.sun * sun)
    }

    /// Ground albedo, ambient occlusion (none: the canopy's comes from the ground light), and a relief factor
    /// for the direct light.
    fn ground(&self, p: &Point3<f64>, footprint: f64) -> (Vector3<f32>, f32, f32) {
        let world = self.scene.world();
        // Jitter the material lookup at two scales so that cell edges become ragged, natural borders.
        let res = world.materials.resolution;
        let jitter = |seed: u32| {
            let coarse = value2(p.x * 0.8, p.y * 0.8, seed) - 0.5;
            let fine = value2(p.x * 3.0, p.y * 3.0, seed + 1) - 0.5;
            f64::from(1.5 * coarse + 0.7 * fine) * res
        };
        let m = material(world, p.x + jitter(3), p.y + jitter(5))
            .or_else(|| material(world, p.x, p.y))
            .unwrap_or(Material::ShortGrass);
        let (wl, octaves, contrast) = texture(m);
        let n = fbm2(p.x, p.y, wl, octaves, footprint, m as u32 * 7 + 1);
        // Slow patches of colour, larger than any cell, so that a meadow is not one flat green.
        let patch = value2(p.x / 17.0, p.y / 17.0, 5) - 0.5;
        let mut a = rgb(m.color()) * (1.0 + contrast * n) * (1.0 + 0.25 * patch);
        if m == Material::ShortGrass || m == Material::TallGrass {
            // Dry, yellower tufts.
            let dry = (value2(p.x / 3.0, p.y / 3.0, 6) - 0.55).max(0.0) * 1.2;
            a += Vector3::new(0.10, 0.06, -0.02) * dry;
        }
        // Blades, twigs and gravel: detail a few centimetres across, seen only up close.
        a *= 1.0 + detail(m) * fbm2(p.x, p.y, 0.12, 2, footprint, 9);
        (a, 1.0, 1.0 + contrast * 0.4 * n)
    }

    /// Crown albedo with leaf clumps, darker low inside the crown.
    fn crown(&self, h: &Hit, footprint: f64) -> (Vector3<f32>, f32, f32) {
        let p = &h.point;
        let id = h.tree.unwrap_or(0) as u32;
        let tint = value2(id as f64 * 0.37, 0.5, 21);
        let base = rgb([52, 84, 34]) * (1.0 - tint) + rgb([76, 98, 40]) * tint;
        let clump = if footprint < 0.6 {
            value3(p.x * 1.6, p.y * 1.6, p.z * 1.6, 17)
        } else {
            0.5
        };
        let fine = if footprint < 0.15 {
            value3(p.x * 6.0, p.y * 6.0, p.z * 6.0, 19) - 0.5
        } else {
            0.0
        };
        let a = base * (0.7 + 0.6 * clump + 0.5 * fine);
        // The normal's upward part stands in for how deep inside the crown a point is.
        let depth = (0.65 + 0.35 * h.normal.z) as f32;
        (a, depth, 0.6 + 0.8 * clump)
    }
}
