//! The loss curves as a PNG: axes with ticks, training and validation loss per epoch and, for a loss of
//! several parts (ours: EMD and regulariser), each part, a legend. Text comes from an 8×8 bitmap font, so no
//! font file or rasteriser is needed.

use std::path::Path;

use image::{Rgb, RgbImage};

use crate::{EpochLosses, TrainError, param};

const WIDTH: u32 = 960;
const HEIGHT: u32 = 600;
/// Plot area inside the margins: room for y tick labels on the left, the legend on the right (outside, so it
/// hides no curve), x ticks and the axis name below.
const LEFT: i32 = 110;
const RIGHT: i32 = WIDTH as i32 - 240;
const TOP: i32 = 50;
const BOTTOM: i32 = HEIGHT as i32 - 60;
/// Training and validation total, then each part's training and validation (matplotlib's first six).
const COLOURS: [Rgb<u8>; 6] = [
    Rgb([31, 119, 180]),
    Rgb([255, 127, 14]),
    Rgb([44, 160, 44]),
    Rgb([214, 39, 40]),
    Rgb([148, 103, 189]),
    Rgb([140, 86, 75]),
];
const INK: Rgb<u8> = Rgb([0, 0, 0]);
const GRID: Rgb<u8> = Rgb([225, 225, 225]);

/// Writes `history` as a PNG at `path`: loss against epoch, training in blue, validation in orange, and the
/// parts of the loss (where it has more than one) in further colours.
pub fn loss_curve_png(history: &[EpochLosses], title: &str, path: &Path) -> Result<(), TrainError> {
    if history.is_empty() {
        return Err(param("history", "[]", "at least one epoch"));
    }
    let series = series(history);
    let values = series
        .iter()
        .flat_map(|(_, points)| points.iter().map(|p| p.1));
    let (lo, hi) = values.fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let pad = ((hi - lo) * 0.05)
        .max(hi.abs() * 1e-3)
        .max(f32::MIN_POSITIVE);
    let (y0, y1) = (f64::from(lo - pad), f64::from(hi + pad));
    let last = history.last().map_or(1, |e| e.epoch) as f64;
    let (x0, x1) = if last > 1.0 { (1.0, last) } else { (0.5, 1.5) };
    let px = |x: f64| LEFT + ((x - x0) / (x1 - x0) * f64::from(RIGHT - LEFT)).round() as i32;
    let py = |y: f64| BOTTOM - ((y - y0) / (y1 - y0) * f64::from(BOTTOM - TOP)).round() as i32;

    let mut img = RgbImage::from_pixel(WIDTH, HEIGHT, Rgb([255, 255, 255]));
    for y in ticks(y0, y1) {
        line(&mut img, (LEFT, py(y)), (RIGHT, py(y)), GRID, 1);
        let label = format_tick(y, y1 - y0);
        text(
            &mut img,
            LEFT - 8 - 8 * label.len() as i32,
            py(y) - 4,
            &label,
            1,
        );
    }
    for x in ticks(x0, x1).into_iter().filter(|x| x.fract() == 0.0) {
        line(&mut img, (px(x), BOTTOM), (px(x), BOTTOM + 5), INK, 1);
        let label = format!("{x}");
        text(
            &mut img,
            px(x) - 4 * label.len() as i32,
            BOTTOM + 10,
            &label,
            1,
        );
    }
    line(&mut img, (LEFT, TOP), (LEFT, BOTTOM), INK, 1);
    line(&mut img, (LEFT, BOTTOM), (RIGHT, BOTTOM), INK, 1);
    text(&mut img, (LEFT + RIGHT) / 2 - 40, BOTTOM + 32, "epoch", 2);
    text(&mut img, 10, TOP - 30, "loss", 2);
    // Half size where a long title (DOS's settings) would run off the image.
    let scale = if LEFT + 16 * title.len() as i32 <= WIDTH as i32 {
        2
    } else {
        1
    };
    text(&mut img, LEFT, 12, title, scale);

    let mut legend_y = TOP;
    for ((name, points), colour) in series.iter().zip(COLOURS.iter().cycle()) {
        if points.is_empty() {
            continue;
        }
        let at = |&(x, y): &(f64, f32)| (px(x), py(f64::from(y)));
        for pair in points.windows(2) {
            line(&mut img, at(&pair[0]), at(&pair[1]), *colour, 2);
        }
        for p in points {
            let (x, y) = at(p);
            fill(&mut img, x - 3, y - 3, 7, 7, *colour);
        }
        line(
            &mut img,
            (RIGHT + 20, legend_y + 3),
            (RIGHT + 45, legend_y + 3),
            *colour,
            2,
        );
        text(&mut img, RIGHT + 55, legend_y, name, 1);
        legend_y += 16;
    }
    img.save(path).map_err(|source| TrainError::Image {
        path: path.to_owned(),
        source,
    })
}

/// The curves by name, (epoch, loss) each: the training and validation totals, then, for a loss of several
/// parts, each part's training and validation.
fn series(history: &[EpochLosses]) -> Vec<(String, Vec<(f64, f32)>)> {
    let parts: Vec<&str> = history[0].train.parts.iter().map(|(n, _)| *n).collect();
    let mut curves = vec![None];
    if parts.len() > 1 {
        curves.extend(parts.into_iter().map(Some));
    }
    let mut out = Vec::new();
    for part in curves {
        for side in ["train", "validation"] {
            let value = |e: &EpochLosses| {
                let l = if side == "train" {
                    &e.train
                } else {
                    e.validation.as_ref()?
                };
                match part {
                    None => Some(l.total),
                    Some(name) => l.parts.iter().find(|(n, _)| *n == name).map(|p| p.1),
                }
            };
            let points = (history.iter())
                .filter_map(|e| Some((e.epoch as f64, value(e)?)))
                .collect();
            out.push((
                part.map_or(side.to_owned(), |p| format!("{side} {p}")),
                points,
            ));
        }
    }
    out
}

/// About five round tick values (1, 2 or 5 times a power of ten apart) inside [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 5.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// Enough digits to tell neighbouring ticks apart; scientific notation for very small or large losses.
fn format_tick(value: f64, span: f64) -> String {
    let scale = value.abs().max(span);
    if scale != 0.0 && !(1e-2..1e4).contains(&scale) {
        format!("{value:.2e}")
    } else {
        let decimals = (-(span / 5.0).log10().floor()).clamp(0.0, 6.0) as usize;
        format!("{value:.decimals$}")
    }
}

fn put(img: &mut RgbImage, x: i32, y: i32, colour: Rgb<u8>) {
    if (0..WIDTH as i32).contains(&x) && (0..HEIGHT as i32).contains(&y) {
        img.put_pixel(x as u32, y as u32, colour);
    }
}

fn fill(img: &mut RgbImage, x: i32, y: i32, w: i32, h: i32, colour: Rgb<u8>) {
    for yy in y..y + h {
        for xx in x..x + w {
            put(img, xx, yy, colour);
        }
    }
}

/// A straight line `thickness` pixels wide (Bresenham, each step a square).
fn line(img: &mut RgbImage, a: (i32, i32), b: (i32, i32), colour: Rgb<u8>, thickness: i32) {
    let (dx, dy) = ((b.0 - a.0).abs(), -(b.1 - a.1).abs());
    let (sx, sy) = ((b.0 - a.0).signum(), (b.1 - a.1).signum());
    let (mut x, mut y, mut err) = (a.0, a.1, dx + dy);
    loop {
        fill(img, x, y, thickness, thickness, colour);
        if (x, y) == b {
            break;
        }
        let e2 = 2 * err;
        if e2 >= dy {
            err += dy;
            x += sx;
        }
        if e2 <= dx {
            err += dx;
            y += sy;
        }
    }
}

/// ASCII text at (x, y) (top left), each glyph 8·scale pixels square; other characters draw as '?'.
fn text(img: &mut RgbImage, x: i32, y: i32, s: &str, scale: i32) {
    for (i, c) in s.chars().enumerate() {
        let code = if c.is_ascii() {
            c as usize
        } else {
            '?' as usize
        };
        let glyph = font8x8::legacy::BASIC_LEGACY[code];
        let left = x + i as i32 * 8 * scale;
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..8 {
                // Bit 0 is the leftmost pixel.
                if bits >> col & 1 == 1 {
                    fill(
                        img,
                        left + col * scale,
                        y + row as i32 * scale,
                        scale,
                        scale,
                        INK,
                    );
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        assert_eq!(
            ticks(0.0, 1.0),
            [0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        let t = ticks(3.1e-4, 7.9e-4);
        assert!(
            t.len() >= 4 && t.iter().all(|v| (3.1e-4..=7.9e-4).contains(v)),
            "{t:?}"
        );
        assert_eq!(format_tick(4e-4, 5e-4), "4.00e-4");
        assert_eq!(format_tick(0.25, 1.0), "0.2");
        assert_eq!(format_tick(12.0, 20.0), "12");
    }
}
