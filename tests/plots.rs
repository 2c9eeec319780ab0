//! The plots of `render::plot` and the bitmap font of `render::font`: PNGs decode at the requested
//! size, curves, bars and markers are where the data put them, SVGs are well formed.

use rectmesh::decomposition::greedy::{LogEntry, Operator};
use rectmesh::render::canvas::BACKGROUND;
use rectmesh::render::font::{draw_text, text_height, text_width};
use rectmesh::render::plot::{
    COVERAGE_COLOUR, MARKER_COLOUR, deviation_histogram, deviation_histogram_svg, energy_plot,
    energy_plot_svg,
};
use rectmesh::render::{Canvas, Rgb};

const W: usize = 800;
const H: usize = 500;

/// A log of `n` steps whose E_v follows `coverage(step)` and whose E_f grows slowly.
fn log(n: usize, coverage: impl Fn(f64) -> f64) -> Vec<LogEntry> {
    (1..=n)
        .map(|step| LogEntry {
            step,
            operator: if step % 7 == 0 {
                Operator::Relocate(step as u32, 0)
            } else {
                Operator::Add(step as u32)
            },
            delta: -1.0,
            coverage_energy: coverage(step as f64).round().max(0.0) as u64,
            conformity_energy: 20.0 + 0.1 * step as f64,
        })
        .collect()
}

/// E_v dropping by three orders of magnitude (a log-scale y axis).
fn steep() -> Vec<LogEntry> {
    log(200, |s| 5000.0 * (-s / 30.0).exp())
}

/// E_v dropping by a factor of two (a linear y axis).
fn gentle() -> Vec<LogEntry> {
    log(120, |s| 160.0 - 0.6 * s)
}

fn decode(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buffer = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buffer).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buffer.truncate(info.buffer_size());
    (info.width, info.height, buffer)
}

/// Pixels of exactly `colour`.
fn pixels_of(canvas: &Canvas, colour: Rgb) -> Vec<(usize, usize)> {
    (0..canvas.height)
        .flat_map(|y| (0..canvas.width).map(move |x| (x, y)))
        .filter(|&(x, y)| canvas.pixels[y * canvas.width + x] == colour)
        .collect()
}

/// For each column holding `colour`, its lowest such pixel (largest y).
fn lowest_per_column(canvas: &Canvas, colour: Rgb) -> Vec<(usize, usize)> {
    let mut lowest = vec![None; canvas.width];
    for (x, y) in pixels_of(canvas, colour) {
        lowest[x] = Some(lowest[x].map_or(y, |l: usize| l.max(y)));
    }
    lowest
        .into_iter()
        .enumerate()
        .filter_map(|(x, y)| y.map(|y| (x, y)))
        .collect()
}

/// Mean height (y) of the curve over its leftmost and rightmost fifths.
fn left_and_right_heights(canvas: &Canvas, colour: Rgb) -> (f64, f64) {
    let columns = lowest_per_column(canvas, colour);
    let (first, last) = (columns[0].0, columns[columns.len() - 1].0);
    let fifth = (last - first) / 5;
    let mean = |range: std::ops::RangeInclusive<usize>| {
        let ys: Vec<f64> = columns
            .iter()
            .filter(|(x, _)| range.contains(x))
            .map(|&(_, y)| y as f64)
            .collect();
        ys.iter().sum::<f64>() / ys.len() as f64
    };
    (mean(first..=first + fifth), mean(last - fifth..=last))
}

/// The column holding most pixels of `colour`, and how many.
fn busiest_column(canvas: &Canvas, colour: Rgb) -> (usize, usize) {
    let mut count = vec![0; canvas.width];
    for (x, _) in pixels_of(canvas, colour) {
        count[x] += 1;
    }
    let (x, n) = count.iter().enumerate().max_by_key(|(_, n)| **n).unwrap();
    (x, *n)
}

#[test]
fn the_energy_plot_is_a_png_of_the_requested_size() {
    let canvas = energy_plot(&steep(), 0.5, W, H);
    assert_eq!((canvas.width, canvas.height), (W, H));
    let mut bytes = Vec::new();
    canvas.write_png(&mut bytes).unwrap();
    let (w, h, rgb) = decode(&bytes);
    assert_eq!((w as usize, h as usize), (W, H));
    assert_eq!(rgb.len(), W * H * 3);
    let inked = rgb.chunks(3).filter(|p| *p != BACKGROUND).count() as f64 / (W * H) as f64;
    assert!(
        (0.02..0.5).contains(&inked),
        "{inked} of the pixels are inked"
    );
}

#[test]
fn the_coverage_curve_spans_the_plot_and_falls() {
    for (name, log) in [("steep", steep()), ("gentle", gentle())] {
        let canvas = energy_plot(&log, 0.5, W, H);
        let columns = lowest_per_column(&canvas, COVERAGE_COLOUR);
        assert!(!columns.is_empty(), "{name}: no E_v pixels");
        let span = columns[columns.len() - 1].0 - columns[0].0;
        assert!(
            span as f64 > 0.7 * W as f64,
            "{name}: E_v spans {span} columns"
        );
        let (left, right) = left_and_right_heights(&canvas, COVERAGE_COLOUR);
        assert!(
            left + 20.0 < right,
            "{name}: E_v is at y = {left} on the left and {right} on the right"
        );
    }
}

#[test]
fn a_rising_coverage_curve_rises_on_the_picture() {
    // The same measure on a log whose E_v grows: the opposite order.
    let rising = log(150, |s| 20.0 + 3.0 * s);
    let canvas = energy_plot(&rising, 0.5, W, H);
    let (left, right) = left_and_right_heights(&canvas, COVERAGE_COLOUR);
    assert!(left > right + 20.0, "E_v at y = {left} left, {right} right");
}

#[test]
fn an_empty_log_gives_axes_and_a_note() {
    let canvas = energy_plot(&[], 0.5, W, H);
    assert!(canvas.fraction_not(BACKGROUND) > 0.005);
    assert!(
        pixels_of(&canvas, COVERAGE_COLOUR).len() < 200,
        "only the legend swatch"
    );
    let svg = energy_plot_svg(&[], 0.5, W, H);
    assert!(svg.contains(">no operators applied</text>"));
    assert_eq!(svg.matches("<polyline").count(), 0);
    well_formed(&svg);
}

#[test]
fn the_energy_svg_has_one_polyline_per_series() {
    for log in [steep(), gentle()] {
        let svg = energy_plot_svg(&log, 0.25, W, H);
        well_formed(&svg);
        assert_eq!(svg.matches("<polyline").count(), 3);
        assert!(svg.contains(&format!("viewBox=\"0 0 {W} {H}\"")));
        assert!(svg.contains("α·E_f conformity (α = 0.25)"));
        assert!(svg.contains(">operators applied</text>"));
        let blue = format!(
            "stroke=\"#{:02x}{:02x}{:02x}\"",
            COVERAGE_COLOUR[0], COVERAGE_COLOUR[1], COVERAGE_COLOUR[2]
        );
        assert!(svg.contains(&blue));
    }
    assert!(energy_plot_svg(&steep(), 0.5, W, H).contains("energy (log scale)"));
    assert!(!energy_plot_svg(&gentle(), 0.5, W, H).contains("log scale"));
}

/// Deviations 0°–80°, mostly small, weighted by a varying area.
fn deviations() -> (Vec<f64>, Vec<f64>) {
    let deviation: Vec<f64> = (0..400)
        .map(|i| {
            let t = i as f64 / 400.0;
            80.0 * t.powi(3)
        })
        .collect();
    let weight = (0..400).map(|i| 1.0 + (i % 5) as f64).collect();
    (deviation, weight)
}

#[test]
fn the_epsilon_marker_sits_where_the_axis_puts_it() {
    let (deviation, weight) = deviations();
    // The x range is 0°–80° for every ε below: equal steps of ε move the marker by equal steps.
    let columns: Vec<usize> = [15.0, 30.0, 45.0]
        .into_iter()
        .map(|epsilon| {
            let canvas = deviation_histogram(&deviation, &weight, epsilon, W, H);
            let (x, n) = busiest_column(&canvas, MARKER_COLOUR);
            assert!(n as f64 > 0.5 * H as f64, "marker only {n} pixels tall");
            x
        })
        .collect();
    let (a, b) = (columns[1] - columns[0], columns[2] - columns[1]);
    assert!(a > W / 8 && a.abs_diff(b) <= 2, "markers at {columns:?}");
    // 0° is three such steps left of 45°, 80° lies 35/15 steps right of it: the plot width.
    let zero = columns[0] as f64 - a as f64;
    let plot = 80.0 / 15.0 * a as f64;
    assert!(
        zero > 0.0 && zero + plot < W as f64,
        "plot from {zero} over {plot}"
    );
}

#[test]
fn histogram_bars_carry_the_area() {
    let (deviation, weight) = deviations();
    let canvas = deviation_histogram(&deviation, &weight, 15.0, W, H);
    let within = rectmesh::render::plot::WITHIN_COLOUR;
    let beyond = rectmesh::render::plot::BEYOND_COLOUR;
    let (n_within, n_beyond) = (
        pixels_of(&canvas, within).len(),
        pixels_of(&canvas, beyond).len(),
    );
    // Most of the area deviates by less than 15° (t³ < 3/16 for 57% of the entries).
    assert!(
        n_within > n_beyond && n_beyond > 0,
        "{n_within} vs {n_beyond}"
    );
    // Bars within ε lie left of the marker, bars beyond right of it.
    let (marker, _) = busiest_column(&canvas, MARKER_COLOUR);
    assert!(
        pixels_of(&canvas, within)
            .iter()
            .all(|&(x, _)| x <= marker + 2)
    );
    assert!(
        pixels_of(&canvas, beyond)
            .iter()
            .all(|&(x, _)| x + 2 >= marker)
    );
}

#[test]
fn nan_entries_are_ignored() {
    let (deviation, weight) = deviations();
    let clean = deviation_histogram(&deviation, &weight, 15.0, W, H);
    let (mut noisy_d, mut noisy_w) = (deviation.clone(), weight.clone());
    noisy_d.extend([f64::NAN, 3.0, f64::INFINITY]);
    noisy_w.extend([2.0, f64::NAN, 1.0]);
    assert_eq!(deviation_histogram(&noisy_d, &noisy_w, 15.0, W, H), clean);
    let nothing = deviation_histogram(&[f64::NAN], &[1.0], 15.0, W, H);
    assert!(nothing.fraction_not(BACKGROUND) > 0.005);
    let svg = deviation_histogram_svg(&[f64::NAN], &[], 15.0, W, H);
    assert!(svg.contains("no area to measure"));
    well_formed(&svg);
}

#[test]
fn the_histogram_svg_labels_epsilon_and_the_share_within() {
    let svg = deviation_histogram_svg(&[1.0, 2.0, 20.0, 5.0], &[1.0, 1.0, 1.0, 1.0], 15.0, W, H);
    well_formed(&svg);
    assert!(svg.contains(">ε = 15°</text>"));
    assert!(svg.contains(">within ε: 75.0% of the area</text>"));
    assert!(svg.contains(">share of area (%)</text>"));
    assert_eq!(svg.matches("<polyline").count(), 0);
    assert!(
        svg.matches("<rect").count() >= 4,
        "background and three bars"
    );
}

#[test]
fn text_is_drawn_as_wide_as_text_width_says() {
    for (text, scale) in [("Hello 10%", 1), ("E_v = 3.5e-4", 2), ("ε = 15° (α)", 3)] {
        let mut canvas = Canvas::new(400, 60, BACKGROUND);
        draw_text(&mut canvas, 5, 7, text, [0, 0, 0], scale);
        let ink = pixels_of(&canvas, [0, 0, 0]);
        assert!(
            ink.len() > 20 * (scale * scale) as usize,
            "{text}: {} pixels",
            ink.len()
        );
        let (x0, x1) = (ink.iter().map(|p| p.0).min(), ink.iter().map(|p| p.0).max());
        let (y0, y1) = (ink.iter().map(|p| p.1).min(), ink.iter().map(|p| p.1).max());
        assert_eq!(x0, Some(5), "{text}");
        assert_eq!(
            x1.unwrap() as i64 - 5 + 1,
            text_width(text, scale),
            "{text}"
        );
        assert!(y0.unwrap() >= 7 && (y1.unwrap() as i64) < 7 + text_height(scale));
    }
    assert_eq!(text_width("", 2), 0);
}

/// Starts with `<svg`, every tag closes in order, every `&` starts an entity.
fn well_formed(svg: &str) {
    assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
    assert!(svg.trim_end().ends_with("</svg>"));
    let mut open: Vec<&str> = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find('<') {
        let text = &rest[..start];
        assert!(!text.contains('>'), "stray > in {text:?}");
        check_entities(text);
        let end = rest[start..].find('>').expect("unclosed tag") + start;
        let tag = &rest[start + 1..end];
        assert!(!tag.contains('<'), "< inside a tag: {tag:?}");
        let quotes = tag.matches('"').count();
        assert_eq!(quotes % 2, 0, "unbalanced quotes in {tag:?}");
        check_entities(tag);
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(open.pop(), Some(name), "misnested </{name}>");
        } else if !tag.ends_with('/') {
            open.push(tag.split_whitespace().next().unwrap());
        }
        rest = &rest[end + 1..];
    }
    assert!(open.is_empty(), "unclosed {open:?}");
}

fn check_entities(text: &str) {
    for (i, _) in text.match_indices('&') {
        let entity = &text[i..];
        assert!(
            ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                .iter()
                .any(|e| entity.starts_with(e)),
            "bare & in {text:?}"
        );
    }
}

/// Writes one of each plot to /tmp for a look: `cargo test -p rectmesh --test plots -- --ignored`.
#[test]
#[ignore]
fn write_examples_to_tmp() {
    let (deviation, weight) = deviations();
    let pictures = [
        ("/tmp/plot-energy.png", energy_plot(&steep(), 0.5, W, H)),
        (
            "/tmp/plot-energy-linear.png",
            energy_plot(&gentle(), 0.5, W, H),
        ),
        (
            "/tmp/plot-energy-empty.png",
            energy_plot(&[], 0.5, 640, 400),
        ),
        (
            "/tmp/plot-energy-zeros.png",
            energy_plot(
                &log(200, |s| 3000.0 * (-s / 25.0).exp() - 1.0),
                0.5,
                640,
                400,
            ),
        ),
        (
            "/tmp/plot-deviation.png",
            deviation_histogram(&deviation, &weight, 15.0, W, H),
        ),
    ];
    for (path, canvas) in pictures {
        let mut file = std::fs::File::create(path).unwrap();
        canvas.write_png(&mut file).unwrap();
    }
    std::fs::write("/tmp/plot-energy.svg", energy_plot_svg(&steep(), 0.5, W, H)).unwrap();
    std::fs::write(
        "/tmp/plot-deviation.svg",
        deviation_histogram_svg(&deviation, &weight, 15.0, W, H),
    )
    .unwrap();
}
