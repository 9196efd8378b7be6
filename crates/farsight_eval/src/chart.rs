//! A bar chart of one metric of a [`Table`]: a group of bars per split, one colour per method, the value above
//! each bar, split names below and a legend of methods, lettered with a built-in 3×5 pixel font (upper case,
//! digits, ± and a little punctuation; enough for metric, method and split names).

use image::{Rgb, RgbImage};

use crate::table::{Better, Table, TableError};

/// Screen pixels per font pixel.
const SCALE: u32 = 2;
/// Horizontal advance and line height of a glyph, in screen pixels.
const ADVANCE: u32 = 4 * SCALE;
const LINE: u32 = 7 * SCALE;
const MARGIN: u32 = 16;
/// Wide enough for a value label such as "0.69".
const BAR_WIDTH: u32 = 36;
const BAR_GAP: u32 = 6;
const GROUP_GAP: u32 = 28;
const PLOT_HEIGHT: u32 = 200;
const SWATCH: u32 = 10;

const BACKGROUND: Rgb<u8> = Rgb([255, 255, 255]);
const INK: Rgb<u8> = Rgb([40, 40, 40]);
/// Method colours (Okabe–Ito, distinguishable with colour-vision deficiencies), repeated past eight methods.
const PALETTE: [Rgb<u8>; 8] = [
    Rgb([0, 114, 178]),
    Rgb([230, 159, 0]),
    Rgb([0, 158, 115]),
    Rgb([204, 121, 167]),
    Rgb([86, 180, 233]),
    Rgb([213, 94, 0]),
    Rgb([240, 228, 66]),
    Rgb([120, 120, 120]),
];

impl Table {
    /// The rows of `metric` as a bar chart: one group of bars per row (split), bars from 0 up to the largest
    /// value at full height (negative values draw no bar), "--" for a missing value.
    pub fn bar_chart(&self, metric: &str) -> Result<RgbImage, TableError> {
        let rows: Vec<_> = self.rows.iter().filter(|r| r.metric == metric).collect();
        let Some(first) = rows.first() else {
            return Err(TableError::NoSuchMetric(metric.to_owned()));
        };
        let title = match first.better {
            Better::Higher => format!("{metric} (higher is better)"),
            Better::Lower => format!("{metric} (lower is better)"),
            Better::Neither => metric.to_owned(),
        };
        let methods = self.methods.len() as u32;
        let bars_width = methods * BAR_WIDTH + methods.saturating_sub(1) * BAR_GAP;
        // Wide enough for the longest split name too, so that names never run into each other.
        let group_width = rows
            .iter()
            .map(|r| text_width(&r.group))
            .fold(bars_width, u32::max);
        let groups = rows.len() as u32;
        let plot_width = groups * group_width + (groups - 1) * GROUP_GAP;
        let legend_width = self
            .methods
            .iter()
            .map(|m| SWATCH + ADVANCE + text_width(m))
            .max()
            .unwrap_or(0);
        let width = 2 * MARGIN + plot_width.max(legend_width).max(text_width(&title));
        let baseline = MARGIN + 2 * LINE + PLOT_HEIGHT;
        let legend_top = baseline + LINE + LINE;
        let height = legend_top + methods * LINE + MARGIN;
        let mut image = RgbImage::from_pixel(width, height, BACKGROUND);
        draw_text(&mut image, MARGIN, MARGIN, &title, INK);

        let top = rows
            .iter()
            .flat_map(|r| r.values.iter().flatten())
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let top = if top > 0.0 { top } else { 1.0 };
        for (g, row) in rows.iter().enumerate() {
            let left = MARGIN + g as u32 * (group_width + GROUP_GAP);
            let bars_left = left + (group_width - bars_width) / 2;
            for (m, value) in row.values.iter().enumerate() {
                let x = bars_left + m as u32 * (BAR_WIDTH + BAR_GAP);
                let label = match value {
                    Some(v) => format!("{v:.2}"),
                    None => "--".to_owned(),
                };
                let bar = bar_height(value.unwrap_or(0.0), top);
                fill(&mut image, x, baseline - bar, BAR_WIDTH, bar, colour(m));
                let label_x = x + BAR_WIDTH.saturating_sub(text_width(&label)) / 2;
                draw_text(&mut image, label_x, baseline - bar - LINE, &label, INK);
            }
            let label_x = left + group_width.saturating_sub(text_width(&row.group)) / 2;
            draw_text(&mut image, label_x, baseline + SCALE * 2, &row.group, INK);
        }
        fill(&mut image, MARGIN, baseline, plot_width, 1, INK);
        for (m, method) in self.methods.iter().enumerate() {
            let y = legend_top + m as u32 * LINE;
            fill(&mut image, MARGIN, y, SWATCH, SWATCH, colour(m));
            draw_text(&mut image, MARGIN + SWATCH + ADVANCE, y, method, INK);
        }
        Ok(image)
    }
}

/// Bar height in pixels for `value` on an axis from 0 to `top` (NaN and negative values: none).
fn bar_height(value: f64, top: f64) -> u32 {
    (value.max(0.0) / top * f64::from(PLOT_HEIGHT)).round() as u32
}

fn colour(method: usize) -> Rgb<u8> {
    PALETTE[method % PALETTE.len()]
}

fn fill(image: &mut RgbImage, x: u32, y: u32, width: u32, height: u32, colour: Rgb<u8>) {
    for yy in y..(y + height).min(image.height()) {
        for xx in x..(x + width).min(image.width()) {
            image.put_pixel(xx, yy, colour);
        }
    }
}

fn text_width(text: &str) -> u32 {
    (text.chars().count() as u32 * ADVANCE).saturating_sub(SCALE)
}

fn draw_text(image: &mut RgbImage, x: u32, y: u32, text: &str, colour: Rgb<u8>) {
    for (i, c) in text.chars().enumerate() {
        let rows = glyph(c);
        for (r, bits) in rows.iter().enumerate() {
            for col in 0..3 {
                if bits >> (2 - col) & 1 == 1 {
                    let px = x + i as u32 * ADVANCE + col * SCALE;
                    fill(image, px, y + r as u32 * SCALE, SCALE, SCALE, colour);
                }
            }
        }
    }
}

/// The five 3-bit rows of `c` (lower case drawn as upper case; anything else unknown as "?").
fn glyph(c: char) -> [u8; 5] {
    match c.to_ascii_uppercase() {
        '0' => [0b111, 0b101, 0b101, 0b101, 0b111],
        '1' => [0b010, 0b110, 0b010, 0b010, 0b111],
        '2' => [0b111, 0b001, 0b111, 0b100, 0b111],
        '3' => [0b111, 0b001, 0b111, 0b001, 0b111],
        '4' => [0b101, 0b101, 0b111, 0b001, 0b001],
        '5' => [0b111, 0b100, 0b111, 0b001, 0b111],
        '6' => [0b111, 0b100, 0b111, 0b101, 0b111],
        '7' => [0b111, 0b001, 0b001, 0b001, 0b001],
        '8' => [0b111, 0b101, 0b111, 0b101, 0b111],
        '9' => [0b111, 0b101, 0b111, 0b001, 0b111],
        'A' => [0b010, 0b101, 0b111, 0b101, 0b101],
        'B' => [0b110, 0b101, 0b110, 0b101, 0b110],
        'C' => [0b011, 0b100, 0b100, 0b100, 0b011],
        'D' => [0b110, 0b101, 0b101, 0b101, 0b110],
        'E' => [0b111, 0b100, 0b110, 0b100, 0b111],
        'F' => [0b111, 0b100, 0b110, 0b100, 0b100],
        'G' => [0b011, 0b100, 0b101, 0b101, 0b011],
        'H' => [0b101, 0b101, 0b111, 0b101, 0b101],
        'I' => [0b111, 0b010, 0b010, 0b010, 0b111],
        'J' => [0b001, 0b001, 0b001, 0b101, 0b010],
        'K' => [0b101, 0b101, 0b110, 0b101, 0b101],
        'L' => [0b100, 0b100, 0b100, 0b100, 0b111],
        'M' => [0b101, 0b111, 0b111, 0b101, 0b101],
        'N' => [0b110, 0b101, 0b101, 0b101, 0b101],
        'O' => [0b010, 0b101, 0b101, 0b101, 0b010],
        'P' => [0b110, 0b101, 0b110, 0b100, 0b100],
        'Q' => [0b010, 0b101, 0b101, 0b110, 0b011],
        'R' => [0b110, 0b101, 0b110, 0b101, 0b101],
        'S' => [0b011, 0b100, 0b010, 0b001, 0b110],
        'T' => [0b111, 0b010, 0b010, 0b010, 0b010],
        'U' => [0b101, 0b101, 0b101, 0b101, 0b111],
        'V' => [0b101, 0b101, 0b101, 0b101, 0b010],
        'W' => [0b101, 0b101, 0b111, 0b111, 0b101],
        'X' => [0b101, 0b101, 0b010, 0b101, 0b101],
        'Y' => [0b101, 0b101, 0b010, 0b010, 0b010],
        'Z' => [0b111, 0b001, 0b010, 0b100, 0b111],
        ' ' => [0; 5],
        '.' => [0, 0, 0, 0, 0b010],
        ',' => [0, 0, 0, 0b010, 0b100],
        ':' => [0, 0b010, 0, 0b010, 0],
        '-' => [0, 0, 0b111, 0, 0],
        '_' => [0, 0, 0, 0, 0b111],
        '+' => [0, 0b010, 0b111, 0b010, 0],
        '*' => [0, 0b101, 0b010, 0b101, 0],
        '/' => [0b001, 0b001, 0b010, 0b100, 0b100],
        '%' => [0b101, 0b001, 0b010, 0b100, 0b101],
        '(' => [0b001, 0b010, 0b010, 0b010, 0b001],
        ')' => [0b100, 0b010, 0b010, 0b010, 0b100],
        '[' => [0b011, 0b010, 0b010, 0b010, 0b011],
        ']' => [0b110, 0b010, 0b010, 0b010, 0b110],
        '>' => [0b100, 0b010, 0b001, 0b010, 0b100],
        '±' => [0b010, 0b111, 0b010, 0, 0b111],
        _ => [0b111, 0b001, 0b011, 0, 0b010],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table I of the paper, AUROC and F1 rows.
    fn table_i() -> Table {
        let mut table = Table::new("Environment", &["LRN", "Ours Demo. Only", "Ours"]);
        for (split, auroc, f1) in [
            ("Similar", [0.61, 0.46, 0.69], [0.18, 0.27, 0.35]),
            ("OOD", [0.56, 0.35, 0.61], [0.10, 0.07, 0.24]),
        ] {
            table
                .push(split, "AUROC", Better::Higher, &auroc.map(Some))
                .unwrap()
                .push(split, "F1", Better::Higher, &f1.map(Some))
                .unwrap();
        }
        table
    }

    #[test]
    fn bars_have_the_values_heights_in_split_groups() {
        let table = table_i();
        let image = table.bar_chart("AUROC").unwrap();
        let baseline = MARGIN + 2 * LINE + PLOT_HEIGHT;
        // Each method's bars, left to right: (first column, height) of each run of its colour above the axis.
        for (m, expected) in [[0.61, 0.56], [0.46, 0.35], [0.69, 0.61]]
            .iter()
            .enumerate()
        {
            let mut bars = Vec::new();
            for x in 0..image.width() {
                let height = (0..baseline)
                    .filter(|&y| *image.get_pixel(x, y) == colour(m))
                    .count() as u32;
                let starts_bar = x == 0 || *image.get_pixel(x - 1, baseline - 1) != colour(m);
                if height > 0 && starts_bar {
                    bars.push(height);
                }
            }
            let heights: Vec<u32> = expected.iter().map(|&v| bar_height(v, 0.69)).collect();
            assert_eq!(bars, heights, "method {m}");
        }
        assert_eq!(bar_height(0.69, 0.69), PLOT_HEIGHT);
        // The title, value labels, split names and legend are drawn in ink.
        let ink_rows = (0..image.height())
            .filter(|&y| (0..image.width()).any(|x| *image.get_pixel(x, y) == INK))
            .count();
        assert!(ink_rows > 5 * LINE as usize, "{ink_rows} rows with text");
        assert_eq!(
            table.bar_chart("MHD"),
            Err(TableError::NoSuchMetric("MHD".into()))
        );
    }
}
