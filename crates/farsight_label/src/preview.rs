//! A picture of one pose's labels, for people: the satellite image under the planning crop, every traced path
//! (coloured by its traversability), the frontiers (red), the demonstrated frontier (cyan) and the vehicle.

use farsight_world::products::cost_colour;
use image::{Rgb, RgbImage};

use crate::sample::PoseLabels;

/// The crop at one output pixel per crop cell.
pub fn preview(satellite: &RgbImage, labels: &PoseLabels) -> RgbImage {
    let crop = &labels.crop;
    let mut out = RgbImage::from_fn(crop.width as u32, crop.height as u32, |c, r| {
        let p = labels.to_pixel([f64::from(c) + 0.5, f64::from(r) + 0.5]);
        let inside = p[0] >= 0.0
            && p[1] >= 0.0
            && (p[0] as u32) < satellite.width()
            && (p[1] as u32) < satellite.height();
        if inside {
            // Dimmed so that the drawing stands out.
            let Rgb(s) = *satellite.get_pixel(p[0] as u32, p[1] as u32);
            Rgb(s.map(|v| (u16::from(v) * 3 / 5) as u8))
        } else {
            Rgb([0, 0, 0])
        }
    });
    for path in &labels.paths {
        let t = crate::frontier::mean_traversability(crop, path) as f32;
        let colour = cost_colour(1.0 - t);
        for w in path.windows(2) {
            line(&mut out, w[0], w[1], colour);
        }
    }
    for f in &labels.labels.frontiers {
        dot(&mut out, f.point, 3, Rgb([230, 30, 30]));
    }
    if let Some(d) = &labels.labels.demonstrated {
        dot(&mut out, d.point, 4, Rgb([40, 220, 230]));
    }
    dot(&mut out, labels.pose.position, 4, Rgb([255, 230, 0]));
    out
}

fn put(image: &mut RgbImage, p: [f64; 2], colour: Rgb<u8>) {
    if p[0] >= 0.0 && p[1] >= 0.0 && (p[0] as u32) < image.width() && (p[1] as u32) < image.height()
    {
        image.put_pixel(p[0] as u32, p[1] as u32, colour);
    }
}

fn line(image: &mut RgbImage, a: [f64; 2], b: [f64; 2], colour: Rgb<u8>) {
    let steps = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()) * 2.0)
        .ceil()
        .max(1.0) as usize;
    for s in 0..=steps {
        let f = s as f64 / steps as f64;
        put(
            image,
            [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])],
            colour,
        );
    }
}

fn dot(image: &mut RgbImage, p: [f64; 2], radius: i32, colour: Rgb<u8>) {
    for dy in -radius..=radius {
        for dx in -radius..=radius {
            if dx * dx + dy * dy <= radius * radius {
                put(image, [p[0] + f64::from(dx), p[1] + f64::from(dy)], colour);
            }
        }
    }
}
