//! Pictures a person would rather look at than read: top views of worlds with their start, goal
//! and shortest path, and what a robot's depth camera and laser see. A tiny RGB raster and PNG
//! writing (written atomically).

use std::path::Path;

use crate::world::field::Field;

/// An RGB image.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Pixels across.
    pub width: usize,
    /// Pixels down.
    pub height: usize,
    pixels: Vec<[u8; 3]>,
}

/// A colour: red, green, blue.
pub type Rgb = [u8; 3];

impl Canvas {
    /// A canvas of `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        Self { width, height, pixels: vec![background; width * height] }
    }

    /// The colour at (x, y).
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        self.pixels[y * self.width + x]
    }

    /// Paints (x, y); outside the canvas, nothing.
    pub fn set(&mut self, x: i64, y: i64, colour: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height {
            self.pixels[y as usize * self.width + x as usize] = colour;
        }
    }

    /// Fills the rectangle with corners (x0, y0) and (x1, y1), inclusive.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: Rgb) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.set(x, y, colour);
            }
        }
    }

    /// A filled disc.
    pub fn disc(&mut self, cx: f64, cy: f64, radius: f64, colour: Rgb) {
        let r = radius.ceil() as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                if ((dx * dx + dy * dy) as f64) <= radius * radius {
                    self.set(cx.round() as i64 + dx, cy.round() as i64 + dy, colour);
                }
            }
        }
    }

    /// A line `thickness` pixels wide.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), thickness: f64, colour: Rgb) {
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let steps = (length * 2.0).ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            self.disc(a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1), 0.5 * thickness, colour);
        }
    }

    /// The pixels as RGB bytes, row by row.
    pub fn rgb_bytes(&self) -> Vec<u8> {
        self.pixels.iter().flatten().copied().collect()
    }

    /// Replaces the pixels with `bytes` (RGB, row by row, as [`Self::rgb_bytes`] gives them).
    pub fn set_rgb_bytes(&mut self, bytes: &[u8]) {
        assert_eq!(bytes.len(), 3 * self.pixels.len(), "an RGB image of the canvas's size");
        for (pixel, rgb) in self.pixels.iter_mut().zip(bytes.chunks_exact(3)) {
            *pixel = [rgb[0], rgb[1], rgb[2]];
        }
    }

    /// Writes the image as a PNG, through a temporary file and a rename.
    pub fn save_png(&self, path: &Path) -> std::io::Result<()> {
        let mut bytes = Vec::new();
        {
            let mut encoder = png::Encoder::new(&mut bytes, self.width as u32, self.height as u32);
            encoder.set_color(png::ColorType::Rgb);
            encoder.set_depth(png::BitDepth::Eight);
            let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
            let data: Vec<u8> = self.pixels.iter().flatten().copied().collect();
            writer.write_image_data(&data).map_err(std::io::Error::other)?;
        }
        crate::fsutil::write_atomic(path, &bytes)
    }
}

/// Linear blend of two colours.
pub fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    let t = t.clamp(0.0, 1.0);
    [0, 1, 2].map(|i| (f64::from(a[i]) * (1.0 - t) + f64::from(b[i]) * t).round() as u8)
}

/// The start's colour in pictures.
pub const START: Rgb = [30, 160, 60];
/// The goal's colour in pictures.
pub const GOAL: Rgb = [210, 40, 40];
/// A path's colour in pictures.
pub const PATH: Rgb = [40, 90, 220];

/// Maps world (x, y) in a `size_x × size_y` field centred at the origin to pixels, y up.
pub struct TopView {
    /// Pixels per metre.
    pub scale: f64,
    /// The field's size (x, y) [m].
    pub size: (f64, f64),
}

impl TopView {
    /// The pixel of world point (x, y).
    pub fn pixel(&self, x: f64, y: f64) -> (f64, f64) {
        ((x + 0.5 * self.size.0) * self.scale, (0.5 * self.size.1 - y) * self.scale)
    }
}

/// A top view of a field: ground shaded by height (dark low, light high), obstacles shaded by
/// their height in warm tones, the start (green), the goal (red) and, if given, the path (blue).
pub fn render_field(field: &Field, pixels_per_metre: f64, path: Option<&[(f64, f64)]>) -> Canvas {
    let view = TopView { scale: pixels_per_metre, size: (field.size.x, field.size.y) };
    let (w, h) =
        ((field.size.x * pixels_per_metre).round() as usize, (field.size.y * pixels_per_metre).round() as usize);
    let mut canvas = Canvas::new(w, h, [255, 255, 255]);
    let rough = field.terrain.max_deviation().max(1e-9);
    let tallest = field.obstacles.iter().map(|o| o.height).fold(1e-9, f64::max);
    for py in 0..h {
        for px in 0..w {
            let x = (px as f64 + 0.5) / pixels_per_metre - 0.5 * field.size.x;
            let y = 0.5 * field.size.y - (py as f64 + 0.5) / pixels_per_metre;
            let ground = field.terrain.height(x, y);
            let above = field.obstacles.iter().map(|o| o.height_at(x, y)).fold(0.0, f64::max);
            let colour = if above > 0.0 {
                mix([240, 170, 90], [120, 50, 20], above / tallest)
            } else {
                mix([200, 200, 205], [245, 245, 250], 0.5 + 0.5 * ground / rough)
            };
            canvas.set(px as i64, py as i64, colour);
        }
    }
    if let Some(points) = path {
        for pair in points.windows(2) {
            canvas.line(view.pixel(pair[0].0, pair[0].1), view.pixel(pair[1].0, pair[1].1), 3.0, PATH);
        }
    }
    let marker = (0.25 * pixels_per_metre).max(4.0);
    let (sx, sy) = view.pixel(field.start.0, field.start.1);
    canvas.disc(sx, sy, marker, START);
    let (gx, gy) = view.pixel(field.goal.0, field.goal.1);
    canvas.disc(gx, gy, marker, GOAL);
    canvas
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawing_stays_inside_and_png_round_trips_its_size() {
        let mut c = Canvas::new(20, 10, [0, 0, 0]);
        c.line((-5.0, -5.0), (30.0, 30.0), 2.0, [255, 0, 0]);
        c.disc(10.0, 5.0, 2.0, [0, 255, 0]);
        assert_eq!(c.get(10, 5), [0, 255, 0]);
        let path = std::env::temp_dir().join(format!("xnav-canvas-{}.png", std::process::id()));
        c.save_png(&path).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let width = u32::from_be_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]);
        let height = u32::from_be_bytes([bytes[20], bytes[21], bytes[22], bytes[23]]);
        assert_eq!((width, height), (20, 10));
        std::fs::remove_file(path).unwrap();
    }
}
