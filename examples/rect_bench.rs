//! Timing of the rectangle search: `cargo run --release --example rect_bench`.
//!
//! Prints µs per `largest_rect` call (default `RectSearch`) and per `largest_rect_at` call for random
//! star polygons with n segments (a quarter of them with a hole), and for ruled strips of aspect 100
//! with zig-zag edges (with the area ratio to the optimum).

use std::f64::consts::TAU;
use std::hint::black_box;
use std::time::Instant;

use glam::DVec2;
use rectmesh::metric::largest_rect::{RectSearch, Segment2, largest_rect, largest_rect_at};

/// SplitMix64, so that the inputs are the same on every run.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn closed(points: &[DVec2]) -> impl Iterator<Item = Segment2> + '_ {
    (0..points.len()).map(|i| Segment2 {
        a: points[i],
        b: points[(i + 1) % points.len()],
    })
}

/// A star polygon with `n` segments in total (a hole of n/5 of them for a quarter of the seeds) and
/// a query point near the centre.
fn star_case(rng: &mut Rng, n: usize) -> (Vec<Segment2>, DVec2) {
    let star = |rng: &mut Rng, centre: DVec2, m: usize, lo: f64, hi: f64| -> Vec<DVec2> {
        (0..m)
            .map(|k| {
                let a = (k as f64 + 0.8 * rng.next() - 0.4) * TAU / m as f64;
                centre + DVec2::from_angle(a) * (lo + (hi - lo) * rng.next())
            })
            .collect()
    };
    let with_hole = n >= 20 && rng.next() < 0.25;
    let m = if with_hole { n / 5 } else { 0 };
    let mut segs: Vec<Segment2> = closed(&star(rng, DVec2::ZERO, n - m, 0.4, 1.0)).collect();
    if with_hole {
        let mut hole = star(rng, DVec2::new(0.15, 0.0), m, 0.03, 0.08);
        hole.reverse();
        segs.extend(closed(&hole));
    }
    let q = DVec2::new(0.3 * rng.next() - 0.15, -0.1 - 0.1 * rng.next());
    (segs, q)
}

fn strip_case(angle_deg: f64) -> (Vec<Segment2>, DVec2, f64) {
    let (length, width, teeth) = (10.0, 0.1, 50);
    let (hl, hw, depth, pitch) = (5.0, 0.05, 0.002, length / teeth as f64);
    let mut pts = Vec::new();
    for k in 0..teeth {
        let x = -hl + k as f64 * pitch;
        pts.push(DVec2::new(x, -hw));
        pts.push(DVec2::new(x + 0.5 * pitch, -hw - depth));
    }
    pts.push(DVec2::new(hl, -hw));
    for k in 0..teeth {
        let x = hl - k as f64 * pitch;
        pts.push(DVec2::new(x, hw));
        pts.push(DVec2::new(x - 0.5 * pitch, hw + depth));
    }
    pts.push(DVec2::new(-hl, hw));
    let rot = DVec2::from_angle(angle_deg.to_radians());
    let pts: Vec<DVec2> = pts.into_iter().map(|p| rot.rotate(p)).collect();
    (
        closed(&pts).collect(),
        rot.rotate(DVec2::new(1.3, 0.01)),
        length * width,
    )
}

/// µs per call of `f` over all cases: the fastest of 15 windows of about 20 ms each, which filters
/// out the time slices lost to other processes on a shared machine.
fn time<T>(cases: &[(Vec<Segment2>, DVec2)], mut f: impl FnMut(&[Segment2], DVec2) -> T) -> f64 {
    (0..15)
        .map(|_| {
            let mut calls = 0usize;
            let start = Instant::now();
            while start.elapsed().as_secs_f64() < 0.02 {
                for (segs, q) in cases {
                    black_box(f(black_box(segs), black_box(*q)));
                    calls += 1;
                }
            }
            start.elapsed().as_secs_f64() * 1e6 / calls as f64
        })
        .fold(f64::INFINITY, f64::min)
}

fn main() {
    let params = RectSearch::default();
    let mut rng = Rng(2024);
    println!(
        "{:>6}  {:>16}  {:>19}",
        "n", "largest_rect µs", "largest_rect_at µs"
    );
    for n in [16, 40, 100, 200, 400] {
        let cases: Vec<_> = (0..64).map(|_| star_case(&mut rng, n)).collect();
        let full = time(&cases, |s, q| largest_rect(s, q, &params));
        let mut k = 0usize;
        let single = time(&cases, |s, q| {
            k += 1;
            largest_rect_at(s, q, 0.1 * (k % 15) as f64)
        });
        println!("{n:>6}  {full:>16.2}  {single:>19.2}");
    }
    println!();
    println!(
        "{:>8}  {:>6}  {:>16}  {:>12}",
        "strip°", "n", "largest_rect µs", "area/best"
    );
    for angle in [18.4, 7.0, 33.3, 61.0] {
        let (segs, q, best) = strip_case(angle);
        let ratio = largest_rect(&segs, q, &params).map_or(0.0, |r| r.area() / best);
        let full = time(&[(segs.clone(), q)], |s, q| largest_rect(s, q, &params));
        println!(
            "{angle:>8.1}  {:>6}  {full:>16.2}  {ratio:>12.6}",
            segs.len()
        );
    }
}
