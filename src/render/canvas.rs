//! An 8-bit RGB raster image with the few drawing operations the pictures and plots need, and PNG
//! encoding through the `png` crate.
//!
//! Pixel `(x, y)` is `pixels[y * width + x]`, `y` growing downwards (image convention).

use std::io::Write;

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// The background of every picture and plot.
pub const BACKGROUND: Rgb = [255, 255, 255];

/// A `width × height` RGB image.
#[derive(Clone, Debug, PartialEq)]
pub struct Canvas {
    pub width: usize,
    pub height: usize,
    pub pixels: Vec<Rgb>,
}

impl Canvas {
    /// A canvas filled with `colour`.
    pub fn new(width: usize, height: usize, colour: Rgb) -> Self {
        Self {
            width,
            height,
            pixels: vec![colour; width * height],
        }
    }

    /// The colour at `(x, y)`, or `None` outside the canvas.
    pub fn get(&self, x: i64, y: i64) -> Option<Rgb> {
        self.index(x, y).map(|i| self.pixels[i])
    }

    /// Sets `(x, y)`; points outside the canvas are ignored.
    pub fn set(&mut self, x: i64, y: i64, colour: Rgb) {
        if let Some(i) = self.index(x, y) {
            self.pixels[i] = colour;
        }
    }

    /// Blends `colour` over `(x, y)` with opacity `alpha` ∈ [0, 1].
    pub fn blend(&mut self, x: i64, y: i64, colour: Rgb, alpha: f64) {
        if let Some(i) = self.index(x, y) {
            let a = alpha.clamp(0.0, 1.0);
            let old = self.pixels[i];
            self.pixels[i] = std::array::from_fn(|c| {
                (old[c] as f64 * (1.0 - a) + colour[c] as f64 * a).round() as u8
            });
        }
    }

    /// Fills the axis-aligned rectangle `[x0, x1) × [y0, y1)`, clipped to the canvas.
    pub fn fill_rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, colour: Rgb) {
        let (x0, x1) = (x0.max(0), x1.min(self.width as i64));
        let (y0, y1) = (y0.max(0), y1.min(self.height as i64));
        for y in y0..y1 {
            for x in x0..x1 {
                self.pixels[y as usize * self.width + x as usize] = colour;
            }
        }
    }

    /// Draws an anti-aliased line segment from `a` to `b` (pixel coordinates, pixel centres at
    /// integer + 0.5) of width about `width` pixels.
    pub fn line(&mut self, a: [f64; 2], b: [f64; 2], colour: Rgb, width: f64) {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = (dx * dx + dy * dy).sqrt();
        let half = 0.5 * width.max(1.0);
        let (x0, x1) = (a[0].min(b[0]) - half - 1.0, a[0].max(b[0]) + half + 1.0);
        let (y0, y1) = (a[1].min(b[1]) - half - 1.0, a[1].max(b[1]) + half + 1.0);
        if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
            return;
        }
        if length > 1e6 {
            return;
        }
        // Distance from each pixel centre of the segment's box to the segment, coverage by a 1-px ramp.
        let (xa, xb) = (
            x0.floor().max(0.0) as i64,
            x1.ceil().min(self.width as f64) as i64,
        );
        let (ya, yb) = (
            y0.floor().max(0.0) as i64,
            y1.ceil().min(self.height as f64) as i64,
        );
        let l2 = length * length;
        for y in ya..yb {
            for x in xa..xb {
                let (px, py) = (x as f64 + 0.5, y as f64 + 0.5);
                let t = if l2 > 0.0 {
                    (((px - a[0]) * dx + (py - a[1]) * dy) / l2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let (qx, qy) = (a[0] + t * dx - px, a[1] + t * dy - py);
                let d = (qx * qx + qy * qy).sqrt();
                let coverage = (half + 0.5 - d).clamp(0.0, 1.0);
                if coverage > 0.0 {
                    self.blend(x, y, colour, coverage);
                }
            }
        }
    }

    /// The share of pixels that differ from `colour`.
    pub fn fraction_not(&self, colour: Rgb) -> f64 {
        if self.pixels.is_empty() {
            return 0.0;
        }
        self.pixels.iter().filter(|&&p| p != colour).count() as f64 / self.pixels.len() as f64
    }

    /// Encodes the canvas as an 8-bit RGB PNG.
    pub fn write_png(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let mut encoder = png::Encoder::new(out, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(std::io::Error::other)?;
        let bytes: Vec<u8> = self.pixels.iter().flatten().copied().collect();
        writer
            .write_image_data(&bytes)
            .map_err(std::io::Error::other)?;
        writer.finish().map_err(std::io::Error::other)
    }

    fn index(&self, x: i64, y: i64) -> Option<usize> {
        (x >= 0 && y >= 0 && (x as usize) < self.width && (y as usize) < self.height)
            .then(|| y as usize * self.width + x as usize)
    }
}

/// A colour for id `i` among many: golden-ratio hues, saturated but light enough for dark edges.
pub fn id_colour(i: u32) -> Rgb {
    let hue = (i as f64 * 0.618_033_988_749_895).fract();
    let s = 0.45 + 0.25 * ((i as f64 * 0.377).fract());
    hsv(hue, s, 0.95)
}

/// The colour of coverage v(f), in the pictures and the EXR preview: orphans (0) red, single
/// coverage (1) a calm green, overlaps warm (2 yellow, 3 and more orange).
pub fn coverage_colour(v: u32) -> Rgb {
    match v {
        0 => [214, 60, 60],
        1 => [150, 200, 140],
        2 => [236, 206, 90],
        _ => [234, 130, 50],
    }
}

/// HSV (all in [0, 1]) to RGB.
pub fn hsv(h: f64, s: f64, v: f64) -> Rgb {
    let h6 = (h.rem_euclid(1.0)) * 6.0;
    let c = v * s;
    let x = c * (1.0 - ((h6 % 2.0) - 1.0).abs());
    let (r, g, b) = match h6 as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    [r, g, b].map(|t| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8)
}

/// A perceptually ordered colour ramp for t ∈ [0, 1] (dark blue → teal → yellow, viridis-like).
pub fn ramp(t: f64) -> Rgb {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (STOPS.len() - 1) as f64;
    let i = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - i as f64;
    std::array::from_fn(|c| (STOPS[i][c] * (1.0 - f) + STOPS[i + 1][c] * f).round() as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trips_through_the_decoder() {
        let mut canvas = Canvas::new(7, 5, BACKGROUND);
        canvas.set(3, 2, [10, 20, 30]);
        let mut bytes = Vec::new();
        canvas.write_png(&mut bytes).unwrap();
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buffer).unwrap();
        assert_eq!((info.width, info.height), (7, 5));
        assert_eq!(&buffer[(2 * 7 + 3) * 3..(2 * 7 + 3) * 3 + 3], &[10, 20, 30]);
        assert_eq!(&buffer[0..3], &BACKGROUND);
    }

    #[test]
    fn a_line_marks_the_pixels_it_crosses() {
        let mut canvas = Canvas::new(20, 20, BACKGROUND);
        canvas.line([2.0, 10.5], [18.0, 10.5], [0, 0, 0], 1.0);
        assert_eq!(canvas.get(10, 10), Some([0, 0, 0]));
        assert_eq!(canvas.get(10, 2), Some(BACKGROUND));
    }
}
