//! Table I's ground truth: which heatmap pixels see the ground on a viable path, from the renderer's per-pixel
//! hits and the true paths drawn into the map's pixels.

use farsight_sensors::{HitKind, PixelHit};

/// Map pixels on viable paths (row-major, `width` × `height`).
#[derive(Debug, Clone, PartialEq)]
pub struct PathRaster {
    width: usize,
    height: usize,
    on_path: Vec<bool>,
}

impl PathRaster {
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            on_path: vec![false; width * height],
        }
    }

    /// Marks the pixels within `half_width_px` of `polyline` (map pixel coordinates, corners at integers),
    /// sampling it every half pixel; parts outside the map are dropped.
    pub fn draw(&mut self, polyline: &[[f64; 2]], half_width_px: f64) {
        let r = half_width_px.ceil() as i64;
        for pair in polyline.windows(2) {
            let [a, b] = [pair[0], pair[1]];
            let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.5).ceil().max(1.0) as usize;
            for s in 0..=steps {
                let f = s as f64 / steps as f64;
                let p = [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
                for dr in -r..=r {
                    for dc in -r..=r {
                        if ((dc * dc + dr * dr) as f64).sqrt() > half_width_px {
                            continue;
                        }
                        let (c, row) = (p[0].floor() as i64 + dc, p[1].floor() as i64 + dr);
                        if c >= 0
                            && row >= 0
                            && (c as usize) < self.width
                            && (row as usize) < self.height
                        {
                            self.on_path[row as usize * self.width + c as usize] = true;
                        }
                    }
                }
            }
        }
    }

    /// Whether the pixel containing `p` is marked (false outside the map).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let inside = p[0] >= 0.0
            && p[1] >= 0.0
            && (p[0] as usize) < self.width
            && (p[1] as usize) < self.height;
        inside && self.on_path[p[1] as usize * self.width + p[0] as usize]
    }
}

/// The truth of one evaluated (non-sky) heatmap pixel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PixelTruth {
    /// Its ray meets the ground on a viable path.
    pub positive: bool,
    /// Its ray meets the ground beyond the far-field distance (where frontiers are).
    pub far: bool,
}

/// Per pixel hit: `None` for sky, otherwise whether the ground point is on `paths` (trunks and crowns are
/// negatives, never far). `to_pixel` maps a world ENU point (x, y) to map pixel coordinates; distances are
/// horizontal, from the vehicle's position `vehicle` (ENU).
pub fn ground_truth_mask(
    hits: &[PixelHit],
    paths: &PathRaster,
    to_pixel: impl Fn([f64; 2]) -> [f64; 2],
    vehicle: [f64; 2],
    far_field_m: f64,
) -> Vec<Option<PixelTruth>> {
    hits.iter()
        .map(|hit| match hit.kind {
            HitKind::Sky => None,
            HitKind::Trunk | HitKind::Crown => Some(PixelTruth {
                positive: false,
                far: false,
            }),
            HitKind::Ground => {
                let p = [f64::from(hit.point[0]), f64::from(hit.point[1])];
                Some(PixelTruth {
                    positive: paths.contains(to_pixel(p)),
                    far: (p[0] - vehicle[0]).hypot(p[1] - vehicle[1]) > far_field_m,
                })
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hit(kind: HitKind, x: f32, y: f32) -> PixelHit {
        PixelHit {
            kind,
            range: 1.0,
            point: [x, y, 0.0],
        }
    }

    #[test]
    fn a_drawn_path_marks_its_width_and_nothing_else() {
        let mut raster = PathRaster::new(10, 6);
        raster.draw(&[[1.5, 2.5], [8.5, 2.5]], 1.0);
        for row in 0..6 {
            for col in 0..10 {
                let marked = raster.contains([col as f64 + 0.5, row as f64 + 0.5]);
                // Within one pixel of the centres (1..=8, 2): the row itself one column longer each way.
                let expected = match row {
                    2 => col <= 9,
                    1 | 3 => (1..=8).contains(&col),
                    _ => false,
                };
                assert_eq!(marked, expected, "{col}, {row}");
            }
        }
        assert!(!raster.contains([-0.5, 2.5]) && !raster.contains([10.5, 2.5]));
        // A single point draws nothing; a path leaving the map is clipped.
        let mut point = PathRaster::new(4, 4);
        point.draw(&[[1.5, 1.5]], 1.0);
        point.draw(&[[3.5, 3.5], [9.5, 3.5]], 0.0);
        assert_eq!(
            (0..16).filter(|i| point.on_path[*i]).collect::<Vec<_>>(),
            vec![15]
        );
    }

    #[test]
    fn sky_is_left_out_trunks_are_negatives_and_far_ground_is_beyond_the_distance() {
        let mut raster = PathRaster::new(100, 100);
        raster.draw(&[[0.5, 50.5], [99.5, 50.5]], 0.0);
        // One map pixel per metre, y flipped (rows grow southwards), the vehicle at (10, −50).
        let to_pixel = |p: [f64; 2]| [p[0], -p[1]];
        let hits = [
            hit(HitKind::Sky, f32::NAN, f32::NAN),
            hit(HitKind::Trunk, 40.0, -50.5),
            hit(HitKind::Ground, 20.0, -50.5),
            hit(HitKind::Ground, 40.0, -50.5),
            hit(HitKind::Ground, 40.0, -60.0),
        ];
        let mask = ground_truth_mask(&hits, &raster, to_pixel, [10.0, -50.5], 20.0);
        let t = |positive, far| Some(PixelTruth { positive, far });
        assert_eq!(
            mask,
            vec![
                None,
                t(false, false),
                t(true, false),
                t(true, true),
                t(false, true)
            ]
        );
    }
}
