//! Charts drawn with plotters onto our RGB [`Canvas`]: learning curves as a grid of line
//! charts with axes, tick labels and legends, and the key (legend and scale bar) under a
//! picture of the world. Text is set in the bundled DejaVu Sans (`assets/fonts/`), so a chart
//! looks the same on every machine and needs no system font.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::render::{Canvas, Rgb};

/// One chart: a title, the x axis's name and one or more series of (x, y) points (non-finite
/// points are skipped and break the line).
pub struct Panel {
    /// The chart's title.
    pub title: String,
    /// What x counts (`iteration`, `epoch`).
    pub x_label: String,
    /// The series, each a line of its own colour.
    pub series: Vec<Vec<(f64, f64)>>,
    /// A legend entry per series; with fewer names than series (or none) the rest go unnamed,
    /// and a chart with no named series has no legend.
    pub names: Vec<String>,
}

impl Panel {
    /// A chart of one unnamed series.
    pub fn single(title: impl Into<String>, x_label: impl Into<String>, series: Vec<(f64, f64)>) -> Self {
        Self { title: title.into(), x_label: x_label.into(), series: vec![series], names: Vec::new() }
    }
}

/// The colours of a chart's series, in order (matplotlib's first four).
pub const COLOURS: [Rgb; 4] = [[31, 119, 180], [214, 39, 40], [44, 160, 44], [148, 103, 189]];
const FONT: &str = "sans-serif";

fn register_font() {
    static FONT_ONCE: Once = Once::new();
    FONT_ONCE.call_once(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, include_bytes!("../assets/fonts/DejaVuSans.ttf"))
            .unwrap_or_else(|_| panic!("the bundled DejaVu Sans is a valid font"));
    });
}

fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Runs `draw` on a plotters drawing area over `canvas`, then keeps what it drew.
pub fn draw_on<R>(canvas: &mut Canvas, draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, Shift>) -> R) -> R {
    register_font();
    let (w, h) = (canvas.width as u32, canvas.height as u32);
    let mut bytes = canvas.rgb_bytes();
    let result = {
        let area = BitMapBackend::with_buffer(&mut bytes, (w, h)).into_drawing_area();
        let result = draw(&area);
        // Drawing into a buffer cannot fail to present.
        let _ = area.present();
        result
    };
    canvas.set_rgb_bytes(&bytes);
    result
}

/// Draws `panels` on a grid of `columns` and writes the PNG (write, then rename).
pub fn save_panels(panels: &[Panel], columns: usize, path: &Path) -> std::io::Result<()> {
    panels_canvas(panels, columns).save_png(path)
}

/// `panels` on a grid of `columns` charts of 360 × 240 pixels.
pub fn panels_canvas(panels: &[Panel], columns: usize) -> Canvas {
    let (pw, ph) = (360usize, 240usize);
    let columns = columns.max(1);
    let rows = panels.len().div_ceil(columns).max(1);
    let mut canvas = Canvas::new(columns * pw, rows * ph, [255, 255, 255]);
    draw_on(&mut canvas, |root| {
        for (panel, area) in panels.iter().zip(root.split_evenly((rows, columns))) {
            // A chart that cannot be drawn (a degenerate range) is left blank rather than
            // losing the others.
            let _ = draw_panel(&area, panel);
        }
    });
    canvas
}

fn draw_panel(area: &DrawingArea<BitMapBackend<'_>, Shift>, panel: &Panel) -> Result<(), Box<dyn std::error::Error>> {
    let points: Vec<(f64, f64)> =
        panel.series.iter().flatten().copied().filter(|(x, y)| x.is_finite() && y.is_finite()).collect();
    if points.is_empty() {
        area.draw(&Text::new(format!("{}: no data", panel.title), (12, 12), (FONT, 14).into_font().color(&BLACK)))?;
        return Ok(());
    }
    let (mut x0, mut x1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if x1 - x0 < 1e-12 {
        x0 -= 0.5;
        x1 += 0.5;
    }
    let pad = if y1 - y0 < 1e-12 { if y0 == 0.0 { 1e-3 } else { y0.abs() * 0.1 } } else { 0.05 * (y1 - y0) };
    y0 -= pad;
    y1 += pad;
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, (FONT, 15))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(56)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(panel.x_label.as_str())
        .x_labels(5)
        .y_labels(5)
        .x_label_formatter(&|v| tick_label(*v, x1 - x0))
        .y_label_formatter(&|v| tick_label(*v, y1 - y0))
        .label_style((FONT, 11))
        .axis_desc_style((FONT, 12))
        .light_line_style(ShapeStyle::from(&RGBColor(240, 240, 240)))
        .bold_line_style(ShapeStyle::from(&RGBColor(215, 215, 215)))
        .draw()?;
    let mut named = false;
    for (s, series) in panel.series.iter().enumerate() {
        let colour = rgb(COLOURS[s % COLOURS.len()]);
        let mut first = true;
        for run in series.split(|(x, y)| !(x.is_finite() && y.is_finite())).filter(|run| !run.is_empty()) {
            // A lone point has no line to draw: it gets a dot.
            let drawn = if run.len() == 1 {
                chart.draw_series(run.iter().map(|&p| Circle::new(p, 3, colour.filled())))?
            } else {
                chart.draw_series(LineSeries::new(run.iter().copied(), colour.stroke_width(2)))?
            };
            if first && let Some(name) = panel.names.get(s).filter(|n| !n.is_empty()) {
                drawn
                    .label(name.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2)));
                named = true;
            }
            first = false;
        }
    }
    if named {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(ShapeStyle::from(&RGBColor(160, 160, 160)))
            .label_font((FONT, 11))
            .draw()?;
    }
    Ok(())
}

/// A tick label on an axis spanning `span`: enough decimals to tell neighbouring ticks apart.
pub fn tick_label(v: f64, span: f64) -> String {
    if !(span.is_finite() && span > 0.0) {
        return number(v);
    }
    let a = v.abs();
    if a >= 1e5 || (a != 0.0 && a < 1e-3 && span < 1e-3) {
        return format!("{v:.2e}");
    }
    let decimals = (1.0 - span.log10().floor()).clamp(0.0, 6.0) as usize;
    format!("{v:.decimals$}")
}

/// A short label for a number: at most about 8 characters.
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

/// How a legend entry of a world picture is marked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A filled circle (start, goal).
    Disc,
    /// A line (a path).
    Line,
    /// A filled square (obstacles, walls).
    Square,
}

/// `text` in the top-left corner of `canvas`, on a white box.
pub fn caption(canvas: &mut Canvas, text: &str) {
    draw_on(canvas, |area| {
        let width = 8 + 7 * text.chars().count() as i32;
        let _ = area.draw(&Rectangle::new([(2, 2), (2 + width, 20)], WHITE.filled()));
        let _ = area.draw(&Text::new(text.to_string(), (6, 4), (FONT, 13).into_font().color(&BLACK)));
    });
}

/// `picture` (a top view at `pixels_per_metre`) with a strip below it: a scale bar of a round
/// length in metres, then `entries` as a legend.
pub fn with_key(picture: &Canvas, pixels_per_metre: f64, entries: &[(&str, Rgb, Mark)]) -> Canvas {
    let strip = 30usize;
    let mut canvas = Canvas::new(picture.width.max(240), picture.height + strip, [255, 255, 255]);
    for y in 0..picture.height {
        for x in 0..picture.width {
            canvas.set(x as i64, y as i64, picture.get(x, y));
        }
    }
    let top = picture.height as i32;
    let metres = scale_bar_metres(pixels_per_metre, 0.25 * picture.width as f64);
    draw_on(&mut canvas, |area| {
        let font = (FONT, 13).into_font().color(&BLACK);
        let y = top + strip as i32 / 2;
        let length = (metres * pixels_per_metre).round() as i32;
        let (x0, x1) = (10, 10 + length);
        let ink = ShapeStyle::from(&BLACK).stroke_width(2);
        let _ = area.draw(&PathElement::new(vec![(x0, y), (x1, y)], ink));
        let _ = area.draw(&PathElement::new(vec![(x0, y - 5), (x0, y + 5)], ink));
        let _ = area.draw(&PathElement::new(vec![(x1, y - 5), (x1, y + 5)], ink));
        let _ = area.draw(&Text::new(format!("{} m", number(metres)), (x1 + 6, y - 7), font.clone()));
        let mut x = x1 + 60;
        for &(name, colour, mark) in entries {
            let c = rgb(colour);
            let _ = match mark {
                Mark::Disc => area.draw(&Circle::new((x + 6, y), 5, c.filled())),
                Mark::Line => area.draw(&PathElement::new(vec![(x, y), (x + 14, y)], c.stroke_width(3))),
                Mark::Square => area.draw(&Rectangle::new([(x + 1, y - 5), (x + 11, y + 5)], c.filled())),
            };
            let _ = area.draw(&Text::new(name.to_string(), (x + 18, y - 7), font.clone()));
            x += 26 + 8 * name.len() as i32;
        }
    });
    canvas
}

/// The longest of 1, 2 or 5 × 10ⁿ m that is at most `at_most_pixels` long.
fn scale_bar_metres(pixels_per_metre: f64, at_most_pixels: f64) -> f64 {
    let limit = (at_most_pixels / pixels_per_metre).max(1e-9);
    let decade = 10f64.powf(limit.log10().floor());
    [5.0, 2.0, 1.0].into_iter().map(|m| m * decade).find(|&m| m <= limit).unwrap_or(decade)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn count(c: &Canvas, colour: Rgb) -> usize {
        (0..c.height).flat_map(|y| (0..c.width).map(move |x| (x, y))).filter(|&(x, y)| c.get(x, y) == colour).count()
    }

    fn dark(c: &Canvas) -> usize {
        (0..c.height)
            .flat_map(|y| (0..c.width).map(move |x| (x, y)))
            .filter(|&(x, y)| c.get(x, y).iter().all(|&v| v < 100))
            .count()
    }

    #[test]
    fn a_series_is_drawn_inside_its_panel_with_labelled_axes() {
        let panel = Panel::single("mean_return", "iteration", (0..50).map(|i| (i as f64, (i as f64).sqrt())).collect());
        let c = panels_canvas(&[panel], 1);
        assert!(count(&c, COLOURS[0]) > 100, "{} curve pixels", count(&c, COLOURS[0]));
        let blank = panels_canvas(&[Panel::single("mean_return", "iteration", Vec::new())], 1);
        assert!(
            dark(&c) > dark(&blank) + 200,
            "axes, ticks and tick labels are drawn: {} dark pixels, {} without data",
            dark(&c),
            dark(&blank)
        );
    }

    #[test]
    fn named_series_get_a_legend_and_lower_case_is_its_own() {
        let series = vec![
            (0..20).map(|i| (i as f64, i as f64)).collect::<Vec<_>>(),
            (0..20).map(|i| (i as f64, 0.5 * i as f64)).collect(),
        ];
        let plain = panels_canvas(
            &[Panel { title: "loss".into(), x_label: "epoch".into(), series: series.clone(), names: Vec::new() }],
            1,
        );
        let named = panels_canvas(
            &[Panel {
                title: "loss".into(),
                x_label: "epoch".into(),
                series: series.clone(),
                names: vec!["train".into(), "validation".into()],
            }],
            1,
        );
        assert!(count(&named, COLOURS[1]) > 0 && dark(&named) > dark(&plain), "a legend adds its entries");
        let upper = panels_canvas(
            &[Panel { title: "LOSS".into(), x_label: "epoch".into(), series: series.clone(), names: Vec::new() }],
            1,
        );
        assert_ne!(plain, upper, "a lower-case title is not drawn as capitals");
    }

    #[test]
    fn the_key_has_a_scale_bar_of_a_round_length() {
        assert_eq!(scale_bar_metres(24.0, 60.0), 2.0);
        assert_eq!(scale_bar_metres(24.0, 120.0), 5.0);
        assert_eq!(scale_bar_metres(100.0, 30.0), 0.2);
        let picture = Canvas::new(240, 240, [200, 200, 200]);
        let keyed =
            with_key(&picture, 24.0, &[("start", [30, 160, 60], Mark::Disc), ("path", [40, 90, 220], Mark::Line)]);
        assert_eq!((keyed.width, keyed.height), (240, 270));
        assert_eq!(keyed.get(5, 5), [200, 200, 200], "the picture is kept");
        assert!(count(&keyed, [30, 160, 60]) > 20 && count(&keyed, [40, 90, 220]) > 20);
    }

    #[test]
    fn tick_labels_tell_close_ticks_apart() {
        assert_eq!([2.8402, 2.8404].map(|v| tick_label(v, 0.006)), ["2.8402", "2.8404"]);
        assert_eq!(tick_label(1.5, 1.0), "1.5");
        assert_eq!(tick_label(1500.0, 2000.0), "1500");
        assert_eq!(tick_label(7e-4, 3e-4), "7.00e-4");
    }

    #[test]
    fn a_lone_point_is_drawn() {
        let c = panels_canvas(&[Panel::single("mean_return", "iteration", vec![(1.0, f64::NAN), (2.0, 10.5)])], 1);
        assert!(count(&c, COLOURS[0]) > 10, "{} pixels of the point", count(&c, COLOURS[0]));
    }

    #[test]
    fn labels_are_short() {
        for v in [0.0, 1.0, -3.25, 0.0123, 12345.0, 1e-7, -2.5e9] {
            assert!(number(v).len() <= 9, "{v} -> {}", number(v));
        }
    }
}
