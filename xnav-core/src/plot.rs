//! Learning curves as a PNG: a grid of small line charts, each titled, with its y range and its
//! x range written beside it in a 5×7 bitmap font (upper case; lower-case letters are drawn as
//! capitals).

use std::path::Path;

use crate::render::{Canvas, Rgb};

/// One chart: a title and one or more series of (x, y) points (non-finite points are skipped).
pub struct Panel {
    pub title: String,
    pub series: Vec<Vec<(f64, f64)>>,
}

const COLOURS: [Rgb; 4] = [[31, 119, 180], [214, 39, 40], [44, 160, 44], [148, 103, 189]];
const INK: Rgb = [30, 30, 30];
const GRID: Rgb = [225, 225, 225];

/// Draws `panels` on a grid of `columns` and writes the PNG (write, then rename).
pub fn save_panels(panels: &[Panel], columns: usize, path: &Path) -> std::io::Result<()> {
    panels_canvas(panels, columns).save_png(path)
}

pub fn panels_canvas(panels: &[Panel], columns: usize) -> Canvas {
    let (pw, ph) = (320usize, 200usize);
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let mut canvas = Canvas::new(columns * pw, rows * ph, [255, 255, 255]);
    for (i, panel) in panels.iter().enumerate() {
        let (ox, oy) = ((i % columns * pw) as i64, (i / columns * ph) as i64);
        draw_panel(&mut canvas, panel, ox, oy, pw as i64, ph as i64);
    }
    canvas
}

fn draw_panel(canvas: &mut Canvas, panel: &Panel, ox: i64, oy: i64, w: i64, h: i64) {
    text(canvas, ox + 8, oy + 6, &panel.title, INK);
    let (left, right, top, bottom) = (ox + 56, ox + w - 10, oy + 22, oy + h - 24);
    let points: Vec<(f64, f64)> = panel.series.iter().flatten().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
    for k in 0..=4 {
        let y = top + (bottom - top) * k / 4;
        canvas.line((left as f64, y as f64), (right as f64, y as f64), 1.0, GRID);
    }
    canvas.line((left as f64, top as f64), (left as f64, bottom as f64), 1.0, INK);
    canvas.line((left as f64, bottom as f64), (right as f64, bottom as f64), 1.0, INK);
    if points.is_empty() {
        text(canvas, left + 8, (top + bottom) / 2, "no data", INK);
        return;
    }
    let (mut x0, mut x1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if x1 - x0 < 1e-12 {
        x0 -= 0.5;
        x1 += 0.5;
    }
    if y1 - y0 < 1e-12 {
        let pad = if y0 == 0.0 { 1e-3 } else { y0.abs() * 0.1 };
        y0 -= pad;
        y1 += pad;
    }
    let px = |x: f64| left as f64 + (x - x0) / (x1 - x0) * (right - left) as f64;
    let py = |y: f64| bottom as f64 - (y - y0) / (y1 - y0) * (bottom - top) as f64;
    for (s, series) in panel.series.iter().enumerate() {
        let colour = COLOURS[s % COLOURS.len()];
        let mut previous: Option<(f64, f64)> = None;
        for &(x, y) in series {
            if !(x.is_finite() && y.is_finite()) {
                previous = None;
                continue;
            }
            let p = (px(x), py(y));
            match previous {
                Some(q) => canvas.line(q, p, 1.5, colour),
                None => canvas.disc(p.0, p.1, 1.0, colour),
            }
            previous = Some(p);
        }
    }
    text(canvas, ox + 4, top - 3, &number(y1), INK);
    text(canvas, ox + 4, bottom - 4, &number(y0), INK);
    text(canvas, left, bottom + 6, &number(x0), INK);
    let last = number(x1);
    text(canvas, right - 6 * last.len() as i64, bottom + 6, &last, INK);
}

/// A short label for an axis end: at most about 8 characters.
pub fn number(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else if a >= 100.0 || v.fract() == 0.0 {
        format!("{v:.0}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

/// Writes `s` with its top-left corner at (x, y), 6 pixels per character.
pub fn text(canvas: &mut Canvas, x: i64, y: i64, s: &str, colour: Rgb) {
    for (i, c) in s.chars().enumerate() {
        let columns = glyph(c.to_ascii_uppercase());
        for (cx, bits) in columns.iter().enumerate() {
            for cy in 0..7 {
                if bits >> cy & 1 == 1 {
                    canvas.set(x + 6 * i as i64 + cx as i64, y + cy, colour);
                }
            }
        }
    }
}

/// The classic 5×7 font, column-major, bit 0 at the top; unknown characters draw as '?'.
fn glyph(c: char) -> [u8; 5] {
    const FONT: [[u8; 5]; 64] = [
        [0x00, 0x00, 0x00, 0x00, 0x00],
        [0x00, 0x00, 0x5F, 0x00, 0x00],
        [0x00, 0x07, 0x00, 0x07, 0x00],
        [0x14, 0x7F, 0x14, 0x7F, 0x14],
        [0x24, 0x2A, 0x7F, 0x2A, 0x12],
        [0x23, 0x13, 0x08, 0x64, 0x62],
        [0x36, 0x49, 0x55, 0x22, 0x50],
        [0x00, 0x05, 0x03, 0x00, 0x00],
        [0x00, 0x1C, 0x22, 0x41, 0x00],
        [0x00, 0x41, 0x22, 0x1C, 0x00],
        [0x08, 0x2A, 0x1C, 0x2A, 0x08],
        [0x08, 0x08, 0x3E, 0x08, 0x08],
        [0x00, 0x50, 0x30, 0x00, 0x00],
        [0x08, 0x08, 0x08, 0x08, 0x08],
        [0x00, 0x60, 0x60, 0x00, 0x00],
        [0x20, 0x10, 0x08, 0x04, 0x02],
        [0x3E, 0x51, 0x49, 0x45, 0x3E],
        [0x00, 0x42, 0x7F, 0x40, 0x00],
        [0x42, 0x61, 0x51, 0x49, 0x46],
        [0x21, 0x41, 0x45, 0x4B, 0x31],
        [0x18, 0x14, 0x12, 0x7F, 0x10],
        [0x27, 0x45, 0x45, 0x45, 0x39],
        [0x3C, 0x4A, 0x49, 0x49, 0x30],
        [0x01, 0x71, 0x09, 0x05, 0x03],
        [0x36, 0x49, 0x49, 0x49, 0x36],
        [0x06, 0x49, 0x49, 0x29, 0x1E],
        [0x00, 0x36, 0x36, 0x00, 0x00],
        [0x00, 0x56, 0x36, 0x00, 0x00],
        [0x00, 0x08, 0x14, 0x22, 0x41],
        [0x14, 0x14, 0x14, 0x14, 0x14],
        [0x41, 0x22, 0x14, 0x08, 0x00],
        [0x02, 0x01, 0x51, 0x09, 0x06],
        [0x32, 0x49, 0x79, 0x41, 0x3E],
        [0x7E, 0x11, 0x11, 0x11, 0x7E],
        [0x7F, 0x49, 0x49, 0x49, 0x36],
        [0x3E, 0x41, 0x41, 0x41, 0x22],
        [0x7F, 0x41, 0x41, 0x22, 0x1C],
        [0x7F, 0x49, 0x49, 0x49, 0x41],
        [0x7F, 0x09, 0x09, 0x01, 0x01],
        [0x3E, 0x41, 0x41, 0x51, 0x32],
        [0x7F, 0x08, 0x08, 0x08, 0x7F],
        [0x00, 0x41, 0x7F, 0x41, 0x00],
        [0x20, 0x40, 0x41, 0x3F, 0x01],
        [0x7F, 0x08, 0x14, 0x22, 0x41],
        [0x7F, 0x40, 0x40, 0x40, 0x40],
        [0x7F, 0x02, 0x04, 0x02, 0x7F],
        [0x7F, 0x04, 0x08, 0x10, 0x7F],
        [0x3E, 0x41, 0x41, 0x41, 0x3E],
        [0x7F, 0x09, 0x09, 0x09, 0x06],
        [0x3E, 0x41, 0x51, 0x21, 0x5E],
        [0x7F, 0x09, 0x19, 0x29, 0x46],
        [0x46, 0x49, 0x49, 0x49, 0x31],
        [0x01, 0x01, 0x7F, 0x01, 0x01],
        [0x3F, 0x40, 0x40, 0x40, 0x3F],
        [0x1F, 0x20, 0x40, 0x20, 0x1F],
        [0x7F, 0x20, 0x18, 0x20, 0x7F],
        [0x63, 0x14, 0x08, 0x14, 0x63],
        [0x03, 0x04, 0x78, 0x04, 0x03],
        [0x61, 0x51, 0x49, 0x45, 0x43],
        [0x00, 0x00, 0x7F, 0x41, 0x41],
        [0x02, 0x04, 0x08, 0x10, 0x20],
        [0x41, 0x41, 0x7F, 0x00, 0x00],
        [0x04, 0x02, 0x01, 0x02, 0x04],
        [0x40, 0x40, 0x40, 0x40, 0x40],
    ];
    let code = c as u32;
    if (0x20..0x60).contains(&code) { FONT[(code - 0x20) as usize] } else { FONT[('?' as u32 - 0x20) as usize] }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_series_is_drawn_inside_its_panel() {
        let panel = Panel { title: "mean_return".into(), series: vec![(0..50).map(|i| (i as f64, (i as f64).sqrt())).collect()] };
        let c = panels_canvas(&[panel], 1);
        let blue = (0..c.height).flat_map(|y| (0..c.width).map(move |x| (x, y))).filter(|&(x, y)| c.get(x, y) == COLOURS[0]).count();
        assert!(blue > 100, "{blue} curve pixels");
    }

    #[test]
    fn labels_are_short() {
        for v in [0.0, 1.0, -3.25, 0.0123, 12345.0, 1e-7, -2.5e9] {
            assert!(number(v).len() <= 9, "{v} -> {}", number(v));
        }
    }
}
