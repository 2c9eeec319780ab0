//! Two plots of the paper, as PNG-ready [`Canvas`]es and as self-contained SVG strings.
//!
//! * [`energy_plot`] (Fig. 5): the energies of the greedy decomposition against the number of
//!   operators applied — coverage E_v, weighted conformity α·E_f and their sum E.
//! * [`deviation_histogram`] (Fig. 13): the area-weighted histogram of the deviation between the
//!   output polygons' normals and the surface normals, in degrees, with the tolerance ε marked.
//!
//! Each plot is built once as a list of shapes in pixel coordinates (a private `Scene`: rectangles,
//! lines, polylines, texts) and handed to one of two backends: the raster backend draws it on a
//! [`Canvas`] with the anti-aliased lines of [`Canvas::line`] and our own bitmap [`font`]; the SVG
//! backend writes one element per shape. Both backends therefore show the same layout; only the
//! glyph shapes differ (the SVG asks for a sans-serif font of the same size). A private `Frame`
//! maps data to pixels (linear or logarithmic axes), chooses round ticks (1, 2 or 5 × 10^k) and
//! draws the grid, the axes, the tick labels and the axis labels for both plots.
//!
//! Conventions: pixel `(0, 0)` is the top-left corner, y grows downwards; the background is
//! [`BACKGROUND`] (white); the sizes of lines and text grow with the picture (one font pixel is
//! about 1/400 of the smaller relative dimension, at least 1). Non-finite data are skipped, empty
//! data give a plot with axes and a short note instead of curves or bars; nothing here panics on
//! such input, prints, or touches the file system.

use super::canvas::{BACKGROUND, Canvas, Rgb};
use super::font;
use crate::decomposition::greedy::LogEntry;
use std::fmt::Write as _;

/// Colour of the coverage energy E_v (a dark blue).
pub const COVERAGE_COLOUR: Rgb = [31, 80, 150];
/// Colour of the weighted conformity energy α·E_f (an orange).
pub const CONFORMITY_COLOUR: Rgb = [222, 120, 24];
/// Colour of the total energy E (a mid grey, dashed).
pub const TOTAL_COLOUR: Rgb = [128, 128, 128];
/// Colour of the histogram bars within ε (a muted blue).
pub const WITHIN_COLOUR: Rgb = [92, 138, 190];
/// Colour of the histogram bars beyond ε (a light orange).
pub const BEYOND_COLOUR: Rgb = [236, 170, 110];
/// Colour of the ε marker and its label (a brick red).
pub const MARKER_COLOUR: Rgb = [190, 45, 40];

/// Text and tick labels.
const INK: Rgb = [45, 45, 45];
/// Secondary text (notes).
const MUTED: Rgb = [120, 120, 120];
/// The two axis lines and the tick marks.
const AXIS: Rgb = [80, 80, 80];
/// Grid lines.
const GRID: Rgb = [226, 226, 226];

// ---------------------------------------------------------------------------------------------
// Scene: what both backends draw.
// ---------------------------------------------------------------------------------------------

/// Where a text's anchor point sits along the text.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Anchor {
    Start,
    Middle,
    End,
}

/// One drawing primitive in pixel coordinates.
#[derive(Clone, Debug)]
enum Shape {
    /// A filled rectangle `[x0, x1) × [y0, y1)`.
    Rect {
        x0: f64,
        y0: f64,
        x1: f64,
        y1: f64,
        fill: Rgb,
    },
    /// A straight segment.
    Line {
        a: [f64; 2],
        b: [f64; 2],
        colour: Rgb,
        width: f64,
    },
    /// A data curve; `dash` is the length of dashes and gaps, if dashed.
    Polyline {
        points: Vec<[f64; 2]>,
        colour: Rgb,
        width: f64,
        dash: Option<f64>,
    },
    /// A line of text. Horizontal text: `(x, y)` is the anchor on the top of the glyph cell.
    /// Vertical text (reading bottom to top): `x` is the left of the turned cell, `y` the anchor
    /// along the text (`Start` = bottom end).
    Text {
        x: f64,
        y: f64,
        text: String,
        colour: Rgb,
        scale: u32,
        anchor: Anchor,
        vertical: bool,
    },
}

/// A picture as a list of shapes, painted in order.
#[derive(Clone, Debug)]
struct Scene {
    width: usize,
    height: usize,
    shapes: Vec<Shape>,
}

impl Scene {
    fn new(width: usize, height: usize) -> Self {
        Scene {
            width,
            height,
            shapes: Vec::new(),
        }
    }

    fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, fill: Rgb) {
        self.shapes.push(Shape::Rect {
            x0,
            y0,
            x1,
            y1,
            fill,
        });
    }

    fn line(&mut self, a: [f64; 2], b: [f64; 2], colour: Rgb, width: f64) {
        self.shapes.push(Shape::Line {
            a,
            b,
            colour,
            width,
        });
    }

    fn text(&mut self, x: f64, y: f64, text: &str, colour: Rgb, scale: u32, anchor: Anchor) {
        self.shapes.push(Shape::Text {
            x,
            y,
            text: text.to_owned(),
            colour,
            scale,
            anchor,
            vertical: false,
        });
    }

    fn vertical_text(&mut self, x: f64, y: f64, text: &str, colour: Rgb, scale: u32) {
        self.shapes.push(Shape::Text {
            x,
            y,
            text: text.to_owned(),
            colour,
            scale,
            anchor: Anchor::Middle,
            vertical: true,
        });
    }

    /// The raster backend.
    fn to_canvas(&self) -> Canvas {
        let mut canvas = Canvas::new(self.width, self.height, BACKGROUND);
        for shape in &self.shapes {
            match shape {
                Shape::Rect {
                    x0,
                    y0,
                    x1,
                    y1,
                    fill,
                } => canvas.fill_rect(pixel(*x0), pixel(*y0), pixel(*x1), pixel(*y1), *fill),
                Shape::Line {
                    a,
                    b,
                    colour,
                    width,
                } => canvas.line(*a, *b, *colour, *width),
                Shape::Polyline {
                    points,
                    colour,
                    width,
                    dash,
                } => draw_polyline(&mut canvas, points, *colour, *width, *dash),
                Shape::Text {
                    x,
                    y,
                    text,
                    colour,
                    scale,
                    anchor,
                    vertical,
                } => {
                    let length = font::text_width(text, *scale) as f64;
                    let shift = match anchor {
                        Anchor::Start => 0.0,
                        Anchor::Middle => 0.5 * length,
                        Anchor::End => length,
                    };
                    if *vertical {
                        let top = y - length + shift;
                        font::draw_text_vertical(
                            &mut canvas,
                            pixel(*x),
                            pixel(top),
                            text,
                            *colour,
                            *scale,
                        );
                    } else {
                        let left = x - shift;
                        font::draw_text(&mut canvas, pixel(left), pixel(*y), text, *colour, *scale);
                    }
                }
            }
        }
        canvas
    }

    /// The SVG backend: a self-contained document with a white background.
    fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let mut svg = String::new();
        let _ = writeln!(
            svg,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
             viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">"
        );
        let _ = writeln!(
            svg,
            "<rect x=\"0\" y=\"0\" width=\"{w}\" height=\"{h}\" fill=\"{}\"/>",
            hex(BACKGROUND)
        );
        for shape in &self.shapes {
            match shape {
                Shape::Rect {
                    x0,
                    y0,
                    x1,
                    y1,
                    fill,
                } => {
                    let _ = writeln!(
                        svg,
                        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                        num(x0.min(*x1)),
                        num(y0.min(*y1)),
                        num((x1 - x0).abs()),
                        num((y1 - y0).abs()),
                        hex(*fill)
                    );
                }
                Shape::Line {
                    a,
                    b,
                    colour,
                    width,
                } => {
                    let _ = writeln!(
                        svg,
                        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{}\" \
                         stroke-width=\"{}\"/>",
                        num(a[0]),
                        num(a[1]),
                        num(b[0]),
                        num(b[1]),
                        hex(*colour),
                        num(*width)
                    );
                }
                Shape::Polyline {
                    points,
                    colour,
                    width,
                    dash,
                } => {
                    let mut list: Vec<String> = points
                        .iter()
                        .map(|p| format!("{},{}", num(p[0]), num(p[1])))
                        .collect();
                    if list.len() == 1 {
                        // A single point: a zero-length segment, shown as a dot by the round cap.
                        list.push(list[0].clone());
                    }
                    let dash = dash
                        .map(|d| format!(" stroke-dasharray=\"{} {}\"", num(d), num(d)))
                        .unwrap_or_default();
                    let _ = writeln!(
                        svg,
                        "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" \
                         stroke-linejoin=\"round\" stroke-linecap=\"round\"{dash}/>",
                        list.join(" "),
                        hex(*colour),
                        num(*width)
                    );
                }
                Shape::Text {
                    x,
                    y,
                    text,
                    colour,
                    scale,
                    anchor,
                    vertical,
                } => {
                    let s = *scale as f64;
                    let anchor = match anchor {
                        Anchor::Start => "start",
                        Anchor::Middle => "middle",
                        Anchor::End => "end",
                    };
                    // The bitmap's cap height is 7 font pixels; a sans-serif cap is about 0.72 em.
                    let size = num(10.0 * s);
                    let baseline = font::CAP_ROWS as f64 * s;
                    let position = if *vertical {
                        format!(
                            "transform=\"translate({},{}) rotate(-90)\"",
                            num(x + baseline),
                            num(*y)
                        )
                    } else {
                        format!("x=\"{}\" y=\"{}\"", num(*x), num(y + baseline))
                    };
                    let _ = writeln!(
                        svg,
                        "<text {position} font-size=\"{size}\" fill=\"{}\" \
                         text-anchor=\"{anchor}\">{}</text>",
                        hex(*colour),
                        escape(text)
                    );
                }
            }
        }
        svg.push_str("</svg>\n");
        svg
    }
}

/// The pixel whose area contains coordinate `v` (saturating for non-finite input).
fn pixel(v: f64) -> i64 {
    if v.is_finite() { v.round() as i64 } else { 0 }
}

/// `#rrggbb`.
fn hex(c: Rgb) -> String {
    format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2])
}

/// A coordinate for SVG: at most two decimals, no trailing zeros, 0 for non-finite values.
fn num(v: f64) -> String {
    if !v.is_finite() {
        return "0".to_owned();
    }
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// Escapes text for SVG character data and attribute values.
fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => {}
            c => out.push(c),
        }
    }
    out
}

/// Draws the polyline `points` on `canvas`, dashed if `dash` is given (dash length = gap length,
/// the pattern running on across vertices).
fn draw_polyline(
    canvas: &mut Canvas,
    points: &[[f64; 2]],
    colour: Rgb,
    width: f64,
    dash: Option<f64>,
) {
    if points.len() == 1 {
        canvas.line(points[0], points[0], colour, width);
        return;
    }
    let Some(period) = dash.filter(|d| *d > 0.0) else {
        for pair in points.windows(2) {
            canvas.line(pair[0], pair[1], colour, width);
        }
        return;
    };
    // Distance along the curve modulo 2·period: ink while below `period`.
    let mut phase = 0.0;
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let length = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        if !length.is_finite() || length == 0.0 {
            continue;
        }
        let at = |t: f64| [a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t];
        let mut done = 0.0;
        while done < length {
            let in_dash = phase < period;
            let step = if in_dash {
                period - phase
            } else {
                2.0 * period - phase
            };
            let next = (done + step).min(length);
            if in_dash {
                canvas.line(at(done / length), at(next / length), colour, width);
            }
            phase = (phase + next - done) % (2.0 * period);
            done = next;
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Axes and frame.
// ---------------------------------------------------------------------------------------------

/// One axis: the data interval it shows, how it maps values, and its labelled ticks.
#[derive(Clone, Debug)]
struct Axis {
    /// Shown interval; for a log axis, in log10 units.
    lo: f64,
    hi: f64,
    log: bool,
    /// Ticks: value (in data units; 0 for the zero band of a log axis) and label.
    ticks: Vec<(f64, String)>,
}

impl Axis {
    /// A linear axis over `[lo, hi]` with about `target` round ticks (1, 2 or 5 × 10^k apart, at
    /// least `min_step`). With `extend`, `hi` grows to the next tick so that the top is labelled.
    fn linear(lo: f64, hi: f64, target: usize, min_step: f64, extend: bool) -> Axis {
        let (lo, mut hi) = if lo.is_finite() && hi.is_finite() && hi > lo {
            (lo, hi)
        } else if lo.is_finite() {
            (lo, lo + 1.0)
        } else {
            (0.0, 1.0)
        };
        let step = nice_step((hi - lo) / target.max(1) as f64).max(min_step);
        if extend {
            hi = lo + ((hi - lo) / step - 1e-9).ceil().max(1.0) * step;
        }
        let first = (lo / step - 1e-9).ceil() as i64;
        let last = (hi / step + 1e-9).floor() as i64;
        let ticks = (first..=last.min(first + 1000))
            .map(|k| {
                let v = k as f64 * step;
                (v, format_tick(v, step))
            })
            .collect();
        Axis {
            lo,
            hi,
            log: false,
            ticks,
        }
    }

    /// A log axis from the decade at or below `min_positive` to the decade at or above `max`,
    /// ticks at powers of ten. With `zero_band`, one more decade is added at the bottom, labelled
    /// 0, where values ≤ 0 are drawn.
    fn log(min_positive: f64, max: f64, zero_band: bool) -> Axis {
        let l0 = min_positive.log10().floor();
        let l1 = max.log10().ceil().max(l0 + 1.0);
        let lo = if zero_band { l0 - 1.0 } else { l0 };
        let decades = (l1 - l0) as i64;
        let every = (decades / 7 + 1).max(1);
        let mut ticks = Vec::new();
        if zero_band {
            ticks.push((0.0, "0".to_owned()));
        }
        for k in (l0 as i64..=l1 as i64).filter(|k| (k - l0 as i64) % every == 0) {
            ticks.push((10f64.powi(k as i32), power_of_ten(k)));
        }
        Axis {
            lo,
            hi: l1,
            log: true,
            ticks,
        }
    }

    /// `v`'s position on the axis, 0 at `lo` and 1 at `hi`; `None` for non-finite `v`.
    fn unit(&self, v: f64) -> Option<f64> {
        if !v.is_finite() {
            return None;
        }
        let u = if self.log {
            if v > 0.0 {
                v.log10().max(self.lo)
            } else {
                self.lo
            }
        } else {
            v
        };
        let span = self.hi - self.lo;
        Some(if span > 0.0 {
            (u - self.lo) / span
        } else {
            0.0
        })
    }
}

/// The 1, 2, 5 × 10^k nearest to `raw` (thresholds 1.5, 3.5, 7.5; 1 for non-positive or
/// non-finite input).
fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let magnitude = 10f64.powf(raw.log10().floor());
    let r = raw / magnitude;
    let m = if r < 1.5 {
        1.0
    } else if r < 3.5 {
        2.0
    } else if r < 7.5 {
        5.0
    } else {
        10.0
    };
    m * magnitude
}

/// A tick label for `v` on an axis whose ticks are `step` apart: as many decimals as the step
/// needs; from 10⁵ on, as m×10ᵏ.
fn format_tick(v: f64, step: f64) -> String {
    if v.abs() < step * 1e-6 {
        return "0".to_owned();
    }
    if v.abs() >= 1e5 {
        let k = v.abs().log10().floor() as i64;
        let m = v / 10f64.powi(k as i32);
        let m = format!("{m:.2}");
        let m = m.trim_end_matches('0').trim_end_matches('.');
        return if m == "1" {
            power_of_ten(k)
        } else {
            format!("{m}×{}", power_of_ten(k))
        };
    }
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10().floor()).clamp(0.0, 9.0) as usize
    };
    format!("{v:.decimals$}")
}

/// `10ᵏ` with a superscript exponent.
fn power_of_ten(k: i64) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::from("10");
    if k < 0 {
        s.push('⁻');
    }
    for d in k.unsigned_abs().to_string().bytes() {
        s.push(DIGITS[(d - b'0') as usize]);
    }
    s
}

/// Sizes shared by a plot's layout, in pixels, from the font scale.
#[derive(Clone, Copy, Debug)]
struct Metrics {
    /// Font scale.
    s: u32,
    /// One font pixel, as a float.
    u: f64,
    /// Height of a line of text.
    line: f64,
}

impl Metrics {
    fn for_size(width: usize, height: usize) -> Metrics {
        let fit = (width as f64 / 400.0).min(height as f64 / 250.0);
        let s = if fit.is_finite() {
            fit.round().clamp(1.0, 8.0) as u32
        } else {
            1
        };
        Metrics {
            s,
            u: s as f64,
            line: font::text_height(s) as f64,
        }
    }
}

/// The plotting area of a picture with its two axes: maps data to pixels and draws the grid, the
/// axes, the ticks and their labels.
#[derive(Clone, Debug)]
struct Frame {
    left: f64,
    top: f64,
    right: f64,
    bottom: f64,
    x: Axis,
    y: Axis,
    m: Metrics,
}

impl Frame {
    /// Places the plotting area in a `width × height` picture whose top `header` pixels hold the
    /// title and legend, leaving room for the tick labels and axis labels.
    fn place(width: usize, height: usize, header: f64, x: Axis, y: Axis, m: Metrics) -> Frame {
        let (u, line) = (m.u, m.line);
        let widest_y_label = y
            .ticks
            .iter()
            .map(|(_, l)| font::text_width(l, m.s))
            .max()
            .unwrap_or(0) as f64;
        let last_x_label = x.ticks.last().map_or(0, |(_, l)| font::text_width(l, m.s)) as f64;
        let left = 6.0 * u + line + 6.0 * u + widest_y_label + 3.0 * u + 4.0 * u;
        let right = width as f64 - (6.0 * u).max(0.5 * last_x_label + 2.0 * u);
        let top = header;
        let bottom = height as f64 - (6.0 * u + line + 4.0 * u + line + 3.0 * u + 4.0 * u);
        Frame {
            left: left.round(),
            top: top.round(),
            right: right.round().max(left.round() + 1.0),
            bottom: bottom.round().max(top.round() + 1.0),
            x,
            y,
            m,
        }
    }

    /// Pixel x of data x (the left edge for non-finite input).
    fn px(&self, v: f64) -> f64 {
        self.left + self.x.unit(v).unwrap_or(0.0) * (self.right - self.left)
    }

    /// Pixel y of data y (the bottom edge for non-finite input).
    fn py(&self, v: f64) -> f64 {
        self.bottom - self.y.unit(v).unwrap_or(0.0) * (self.bottom - self.top)
    }

    /// Grid lines (at every tick of the axes asked for), drawn first.
    fn grid(&self, scene: &mut Scene, vertical: bool, horizontal: bool) {
        if horizontal {
            for (v, _) in &self.y.ticks {
                let y = crisp(self.py(*v), 1.0);
                scene.line([self.left, y], [self.right, y], GRID, 1.0);
            }
        }
        if vertical {
            for (v, _) in &self.x.ticks {
                let x = crisp(self.px(*v), 1.0);
                scene.line([x, self.top], [x, self.bottom], GRID, 1.0);
            }
        }
    }

    /// The left and bottom axis lines, tick marks, tick labels and axis labels, drawn last.
    fn axes(&self, scene: &mut Scene, x_label: &str, y_label: &str) {
        let (u, s, line) = (self.m.u, self.m.s, self.m.line);
        let w = u.max(1.0);
        let (xl, yb) = (crisp(self.left, w), crisp(self.bottom, w));
        scene.line([xl, self.top], [xl, yb], AXIS, w);
        scene.line([xl, yb], [self.right, yb], AXIS, w);
        let tick = 4.0 * u;
        for (v, label) in &self.x.ticks {
            let x = crisp(self.px(*v), w);
            scene.line([x, yb], [x, yb + tick], AXIS, w);
            scene.text(x, yb + tick + 3.0 * u, label, INK, s, Anchor::Middle);
        }
        for (v, label) in &self.y.ticks {
            let y = crisp(self.py(*v), w);
            scene.line([xl - tick, y], [xl, y], AXIS, w);
            let top = y - 0.5 * font::CAP_ROWS as f64 * u;
            scene.text(xl - tick - 3.0 * u, top, label, INK, s, Anchor::End);
        }
        let below = yb + tick + 3.0 * u + line + 4.0 * u;
        scene.text(
            0.5 * (self.left + self.right),
            below,
            x_label,
            INK,
            s,
            Anchor::Middle,
        );
        scene.vertical_text(6.0 * u, 0.5 * (self.top + self.bottom), y_label, INK, s);
    }

    /// A note in the middle of the plotting area (for empty data).
    fn note(&self, scene: &mut Scene, text: &str) {
        let y = 0.5 * (self.top + self.bottom) - 0.5 * font::CAP_ROWS as f64 * self.m.u;
        let x = 0.5 * (self.left + self.right);
        scene.text(x, y, text, MUTED, self.m.s, Anchor::Middle);
    }
}

/// `p` moved to where a line of width `w` has crisp edges (pixel centres for odd widths).
fn crisp(p: f64, w: f64) -> f64 {
    let w = w.round().max(1.0) as i64;
    if w % 2 == 1 {
        p.floor() + 0.5
    } else {
        p.round()
    }
}

/// Title at the top left; returns the y below it.
fn title(scene: &mut Scene, m: Metrics, text: &str) -> f64 {
    scene.text(6.0 * m.u, 6.0 * m.u, text, INK, m.s, Anchor::Start);
    6.0 * m.u + m.line + 4.0 * m.u
}

// ---------------------------------------------------------------------------------------------
// Energy plot (Fig. 5).
// ---------------------------------------------------------------------------------------------

/// The energy plot as a picture: see [`energy_plot_svg`] for what is drawn.
pub fn energy_plot(log: &[LogEntry], alpha: f64, width: usize, height: usize) -> Canvas {
    energy_scene(log, alpha, width, height).to_canvas()
}

/// The energy of the greedy decomposition against the operators applied (paper Fig. 5), as a
/// self-contained SVG document of `width × height` pixels.
///
/// x is the step of each log entry (the number of operators applied, from 0); three curves give,
/// after each step, the coverage energy E_v ([`COVERAGE_COLOUR`], solid), the conformity energy
/// weighted by `alpha`, α·E_f ([`CONFORMITY_COLOUR`], solid), and the total E = E_v + α·E_f
/// ([`TOTAL_COLOUR`], dashed, on top) — one polyline each, in that order. A legend under the title
/// names them, with α's value (in short if the picture is too narrow for the long names).
///
/// The y axis is linear from 0 with round ticks, unless every value is ≥ 0 and the positive values
/// span more than two decades (E_v usually drops by orders of magnitude): then it is logarithmic,
/// ticks at powers of ten, the axis label says "log scale", and if some value is 0 a band one
/// decade tall at the bottom, labelled 0, holds the zeros. Non-finite values are left out of the
/// curves. An empty log gives the axes and the note "no operators applied".
pub fn energy_plot_svg(log: &[LogEntry], alpha: f64, width: usize, height: usize) -> String {
    energy_scene(log, alpha, width, height).to_svg()
}

fn energy_scene(log: &[LogEntry], alpha: f64, width: usize, height: usize) -> Scene {
    let m = Metrics::for_size(width, height);
    let mut scene = Scene::new(width, height);
    let below_title = title(&mut scene, m, "Energy of the decomposition");

    // The three series.
    let coverage: Vec<[f64; 2]> = log
        .iter()
        .map(|e| [e.step as f64, e.coverage_energy as f64])
        .collect();
    let conformity: Vec<[f64; 2]> = log
        .iter()
        .map(|e| [e.step as f64, alpha * e.conformity_energy])
        .collect();
    let total: Vec<[f64; 2]> = coverage
        .iter()
        .zip(&conformity)
        .map(|(v, f)| [v[0], v[1] + f[1]])
        .collect();
    let finite = |p: &&[f64; 2]| p[0].is_finite() && p[1].is_finite();
    let values: Vec<f64> = [&coverage, &conformity, &total]
        .iter()
        .flat_map(|s| s.iter().filter(finite).map(|p| p[1]))
        .collect();

    // Axes.
    let last_step = log.iter().map(|e| e.step).max().unwrap_or(0).max(1) as f64;
    let x = Axis::linear(0.0, last_step, 6, 1.0, false);
    let min_value = values.iter().copied().fold(f64::INFINITY, f64::min);
    let max_value = values.iter().copied().fold(0.0, f64::max);
    let min_positive = values
        .iter()
        .copied()
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let log_scale =
        min_value >= 0.0 && min_positive.is_finite() && max_value / min_positive > 100.0;
    let (y, y_label) = if log_scale {
        let zero_band = values.iter().any(|v| *v <= 0.0);
        (
            Axis::log(min_positive, max_value, zero_band),
            "energy (log scale)",
        )
    } else {
        let lo = min_value.min(0.0);
        let lo = if lo < 0.0 { -nice_step(-lo) } else { 0.0 };
        let hi = if max_value > lo { max_value } else { lo + 1.0 };
        (Axis::linear(lo, hi, 5, 0.0, true), "energy")
    };

    // Legend row under the title; short labels if the long ones do not fit.
    let alpha_text = format_value(alpha);
    let swatch = 14.0 * m.u;
    let legend = |labels: [String; 3]| {
        let width: f64 = labels
            .iter()
            .map(|l| swatch + 4.0 * m.u + font::text_width(l, m.s) as f64 + 14.0 * m.u)
            .sum();
        (labels, width)
    };
    let (labels, needed) = legend([
        "E_v coverage".to_owned(),
        format!("α·E_f conformity (α = {alpha_text})"),
        "E total".to_owned(),
    ]);
    let labels = if needed <= width as f64 {
        labels
    } else {
        legend([
            "E_v".to_owned(),
            format!("α·E_f (α = {alpha_text})"),
            "E".to_owned(),
        ])
        .0
    };
    let [coverage_label, conformity_label, total_label] = labels;
    let entries = [
        (COVERAGE_COLOUR, None, coverage_label),
        (CONFORMITY_COLOUR, None, conformity_label),
        (TOTAL_COLOUR, Some(3.0 * m.u), total_label),
    ];
    let legend_y = below_title;
    let mut pen = 6.0 * m.u;
    for (colour, dash, label) in &entries {
        let yc = legend_y + 0.5 * font::CAP_ROWS as f64 * m.u;
        match dash {
            // Legend swatches are lines, not polylines: one polyline per data series.
            None => scene.line([pen, yc], [pen + swatch, yc], *colour, 2.0 * m.u),
            Some(d) => {
                let mut x0 = pen;
                while x0 < pen + swatch {
                    let x1 = (x0 + d).min(pen + swatch);
                    scene.line([x0, yc], [x1, yc], *colour, 1.5 * m.u);
                    x0 += 2.0 * d;
                }
            }
        }
        pen += swatch + 4.0 * m.u;
        scene.text(pen, legend_y, label, INK, m.s, Anchor::Start);
        pen += font::text_width(label, m.s) as f64 + 14.0 * m.u;
    }
    let header = legend_y + m.line + 6.0 * m.u;

    let frame = Frame::place(width, height, header, x, y, m);
    frame.grid(&mut scene, true, true);
    if log.is_empty() {
        frame.note(&mut scene, "no operators applied");
    } else {
        let series = [
            (&coverage, COVERAGE_COLOUR, 2.0 * m.u, None),
            (&conformity, CONFORMITY_COLOUR, 2.0 * m.u, None),
            (&total, TOTAL_COLOUR, 1.5 * m.u, Some(3.0 * m.u)),
        ];
        for (points, colour, width, dash) in series {
            let points: Vec<[f64; 2]> = points
                .iter()
                .filter(finite)
                .map(|p| [frame.px(p[0]), frame.py(p[1])])
                .collect();
            scene.shapes.push(Shape::Polyline {
                points,
                colour,
                width,
                dash,
            });
        }
    }
    frame.axes(&mut scene, "operators applied", y_label);
    scene
}

/// A parameter value for a label: up to three significant decimals, no trailing zeros.
fn format_value(v: f64) -> String {
    if !v.is_finite() {
        return if v.is_nan() {
            "NaN".to_owned()
        } else if v > 0.0 {
            "∞".to_owned()
        } else {
            "-∞".to_owned()
        };
    }
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

// ---------------------------------------------------------------------------------------------
// Deviation histogram (Fig. 13).
// ---------------------------------------------------------------------------------------------

/// The deviation histogram as a picture: see [`deviation_histogram_svg`] for what is drawn.
pub fn deviation_histogram(
    deviation_deg: &[f64],
    weight: &[f64],
    epsilon_deg: f64,
    width: usize,
    height: usize,
) -> Canvas {
    deviation_scene(deviation_deg, weight, epsilon_deg, width, height).to_canvas()
}

/// The area-weighted histogram of normal deviation (paper Fig. 13), as a self-contained SVG
/// document of `width × height` pixels.
///
/// Entry i is a deviation `deviation_deg[i]` in degrees carrying the area `weight[i]` (an empty
/// `weight` gives every entry weight 1; otherwise the shorter slice decides how many entries
/// count). Entries with a non-finite deviation or a non-finite or negative weight are ignored;
/// negative deviations count as 0. The x axis runs from 0° to max(largest deviation, 1.5·ε, 1°)
/// rounded up to whole bins of a round width (1, 2 or 5 × 10^k degrees, about 30 bins); bar
/// heights are each bin's share of the total area in percent (y axis "share of area (%)"). Bars
/// are [`WITHIN_COLOUR`] left of ε and [`BEYOND_COLOUR`] right of it (a bin across ε is split in
/// two colours). A vertical line
/// at ε ([`MARKER_COLOUR`]) is labelled "ε = …°", and the top-right corner says which share of the
/// area deviates by at most ε. A non-finite or non-positive ε draws no marker. No entries give
/// the axes and the note "no area to measure".
pub fn deviation_histogram_svg(
    deviation_deg: &[f64],
    weight: &[f64],
    epsilon_deg: f64,
    width: usize,
    height: usize,
) -> String {
    deviation_scene(deviation_deg, weight, epsilon_deg, width, height).to_svg()
}

fn deviation_scene(
    deviation_deg: &[f64],
    weight: &[f64],
    epsilon_deg: f64,
    width: usize,
    height: usize,
) -> Scene {
    let m = Metrics::for_size(width, height);
    let mut scene = Scene::new(width, height);
    let header = title(&mut scene, m, "Normal deviation, weighted by area") + 2.0 * m.u;

    let entries: Vec<(f64, f64)> = if weight.is_empty() {
        deviation_deg.iter().map(|d| (*d, 1.0)).collect()
    } else {
        deviation_deg
            .iter()
            .copied()
            .zip(weight.iter().copied())
            .collect()
    };
    let entries: Vec<(f64, f64)> = entries
        .into_iter()
        .filter(|(d, w)| d.is_finite() && w.is_finite() && *w >= 0.0)
        .map(|(d, w)| (d.max(0.0), w))
        .collect();
    let total: f64 = entries.iter().map(|(_, w)| w).sum();
    let epsilon = (epsilon_deg.is_finite() && epsilon_deg > 0.0).then_some(epsilon_deg);

    // Bins.
    let largest = entries.iter().map(|(d, _)| *d).fold(0.0, f64::max);
    let extent = largest.max(1.5 * epsilon.unwrap_or(0.0)).max(1.0);
    let bin = nice_step(extent / 30.0);
    let bins = ((extent / bin - 1e-9).ceil().max(1.0) as usize).min(10_000);
    let hi = bins as f64 * bin;
    let mut share = vec![0.0; bins];
    if total > 0.0 {
        for (d, w) in &entries {
            let i = ((d / bin) as usize).min(bins - 1);
            share[i] += 100.0 * w / total;
        }
    }
    let within = epsilon.filter(|_| total > 0.0).map(|e| {
        100.0
            * entries
                .iter()
                .filter(|(d, _)| *d <= e)
                .map(|(_, w)| w)
                .sum::<f64>()
            / total
    });

    let x = Axis::linear(0.0, hi, 6, bin, false);
    let top_share = share.iter().copied().fold(0.0, f64::max);
    let y = Axis::linear(
        0.0,
        if top_share > 0.0 { top_share } else { 10.0 },
        5,
        0.0,
        true,
    );
    let frame = Frame::place(width, height, header, x, y, m);
    frame.grid(&mut scene, false, true);

    // Bars, with a one-pixel gap when they are wide enough.
    let bar_width = (frame.right - frame.left) / bins as f64;
    let gap = if bar_width >= 4.0 { 1.0 } else { 0.0 };
    let split = epsilon.map_or(f64::INFINITY, |e| frame.px(e).round());
    for (i, s) in share.iter().enumerate().filter(|(_, s)| **s > 0.0) {
        let (x0, x1) = (
            frame.px(i as f64 * bin).round(),
            frame.px((i + 1) as f64 * bin).round() - gap,
        );
        let x1 = x1.max(x0 + 1.0);
        let y0 = frame.py(*s).round().min(frame.bottom - 1.0);
        if x0 < split {
            scene.rect(x0, y0, x1.min(split), frame.bottom, WITHIN_COLOUR);
        }
        if x1 > split {
            scene.rect(x0.max(split), y0, x1, frame.bottom, BEYOND_COLOUR);
        }
    }
    if entries.is_empty() || total <= 0.0 {
        frame.note(&mut scene, "no area to measure");
    }

    // The share within ε, in the top-right corner.
    let corner_y = frame.top + 4.0 * m.u;
    let corner = within
        .map(|p| format!("within ε: {p:.1}% of the area"))
        .unwrap_or_default();
    let corner_left = frame.right - 6.0 * m.u - font::text_width(&corner, m.s) as f64;
    if !corner.is_empty() {
        scene.rect(
            corner_left - 3.0 * m.u,
            corner_y - 3.0 * m.u,
            frame.right - 3.0 * m.u,
            corner_y + m.line + 2.0 * m.u,
            BACKGROUND,
        );
        scene.text(
            frame.right - 6.0 * m.u,
            corner_y,
            &corner,
            INK,
            m.s,
            Anchor::End,
        );
    }

    // The ε marker, labelled to its right (one row lower if the corner text is in the way).
    if let Some(e) = epsilon {
        let w = (2.0 * m.u).round();
        let xe = crisp(frame.px(e), w);
        scene.line([xe, frame.top], [xe, frame.bottom], MARKER_COLOUR, w);
        let label = format!("ε = {}°", format_value(e));
        let label_x = xe + w + 3.0 * m.u;
        let label_end = label_x + font::text_width(&label, m.s) as f64;
        let label_y = if !corner.is_empty() && label_end > corner_left - 6.0 * m.u {
            corner_y + m.line + 6.0 * m.u
        } else {
            corner_y
        };
        scene.text(label_x, label_y, &label, MARKER_COLOUR, m.s, Anchor::Start);
    }

    frame.axes(&mut scene, "normal deviation (°)", "share of area (%)");
    scene
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_the_nearest_one_two_or_five_times_a_power_of_ten() {
        assert_eq!(nice_step(0.9), 1.0);
        assert_eq!(nice_step(1.3), 1.0);
        assert_eq!(nice_step(3.0), 2.0);
        assert_eq!(nice_step(4.0), 5.0);
        assert_eq!(nice_step(8.0), 10.0);
        assert_eq!(nice_step(140.0), 100.0);
        assert!((nice_step(0.03) - 0.02).abs() < 1e-12);
        assert_eq!(nice_step(f64::NAN), 1.0);
    }

    #[test]
    fn linear_ticks_are_round_and_cover_the_data() {
        let axis = Axis::linear(0.0, 137.0, 6, 1.0, true);
        let values: Vec<f64> = axis.ticks.iter().map(|t| t.0).collect();
        assert_eq!(values, [0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0, 140.0]);
        assert_eq!(axis.hi, 140.0);
        assert_eq!(axis.ticks[3].1, "60");
        let small = Axis::linear(0.0, 0.37, 4, 0.0, true);
        assert_eq!(small.ticks[1].1, "0.1");
        assert_eq!(format_tick(3e6, 1e6), "3×10⁶");
    }

    #[test]
    fn log_axes_tick_at_powers_of_ten_with_a_zero_band() {
        let axis = Axis::log(3.0, 25_000.0, true);
        let labels: Vec<&str> = axis.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, ["0", "10⁰", "10¹", "10²", "10³", "10⁴", "10⁵"]);
        assert_eq!(axis.unit(0.0), Some(0.0));
        assert!((axis.unit(1.0).unwrap() - 1.0 / 6.0).abs() < 1e-12);
        assert_eq!(axis.unit(1e5), Some(1.0));
        assert_eq!(axis.unit(f64::NAN), None);
        assert_eq!(power_of_ten(-12), "10⁻¹²");
    }

    #[test]
    fn svg_text_is_escaped() {
        assert_eq!(
            escape("a<b & \"c\" > 'd'"),
            "a&lt;b &amp; &quot;c&quot; &gt; &apos;d&apos;"
        );
        let mut scene = Scene::new(10, 10);
        scene.text(1.0, 1.0, "<&>", INK, 1, Anchor::Start);
        let svg = scene.to_svg();
        assert!(svg.contains(">&lt;&amp;&gt;</text>"));
    }

    #[test]
    fn numbers_in_svg_are_short_and_finite() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(2.345), "2.35");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(f64::NAN), "0");
    }

    #[test]
    fn tiny_and_degenerate_sizes_do_not_panic() {
        for (w, h) in [(0, 0), (1, 1), (30, 20), (5000, 40)] {
            let _ = energy_plot(&[], 0.5, w, h);
            let _ = deviation_histogram(&[f64::NAN, 3.0], &[1.0, f64::INFINITY], f64::NAN, w, h);
        }
    }
}
