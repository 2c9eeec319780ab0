//! Tests of the largest-rectangle kernel, the orientation search and the boundary simplification.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::DVec2;
use proptest::prelude::*;
use rectmesh::metric::largest_rect::{
    OrientedRect, RectSearch, Segment2, largest_rect, largest_rect_at,
};
use rectmesh::metric::simplify::simplify_loop;

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

/// Segments of closed loops.
fn segments_of(loops: &[Vec<DVec2>]) -> Vec<Segment2> {
    loops
        .iter()
        .flat_map(|l| {
            (0..l.len()).map(move |i| Segment2 {
                a: l[i],
                b: l[(i + 1) % l.len()],
            })
        })
        .collect()
}

fn rotate(p: DVec2, angle: f64) -> DVec2 {
    DVec2::from_angle(angle).rotate(p)
}

/// Even-odd point-in-region test over all segments.
fn inside(segs: &[Segment2], p: DVec2) -> bool {
    let mut odd = false;
    for s in segs {
        if (s.a.y > p.y) != (s.b.y > p.y) {
            let x = s.a.x + (s.b.x - s.a.x) * (p.y - s.a.y) / (s.b.y - s.a.y);
            if x > p.x {
                odd = !odd;
            }
        }
    }
    odd
}

/// Asserts that `r` contains q and its interior, shrunk by `tol`, meets no segment.
fn assert_valid(r: &OrientedRect, segs: &[Segment2], q: DVec2, tol: f64) {
    assert!(r.half.x >= 0.0 && r.half.y >= 0.0, "negative extent {r:?}");
    assert!((r.axis.length() - 1.0).abs() < 1e-12, "axis not unit {r:?}");
    let angle = r.axis.y.atan2(r.axis.x);
    assert!(
        (0.0..FRAC_PI_2).contains(&angle),
        "axis angle {angle} out of [0, π/2)"
    );
    assert!(r.contains(q, tol), "q {q} not in {r:?}");
    let shrunk = OrientedRect {
        half: (r.half - DVec2::splat(tol)).max(DVec2::ZERO),
        ..*r
    };
    for s in segs {
        assert!(
            !shrunk.interior_meets(s),
            "segment {s:?} meets the interior of {r:?}"
        );
    }
}

/// SplitMix64: a tiny deterministic generator driving the random polygons from one proptest seed.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// A star polygon around `centre` with `n` vertices, radii in `[r_lo, r_hi]`, counter-clockwise.
fn star(rng: &mut Rng, centre: DVec2, n: usize, r_lo: f64, r_hi: f64) -> Vec<DVec2> {
    (0..n)
        .map(|k| {
            let a = (k as f64 + rng.range(-0.4, 0.4)) * TAU / n as f64;
            centre + DVec2::from_angle(a) * rng.range(r_lo, r_hi)
        })
        .collect()
}

/// A random star polygon (30–200 vertices) with a star hole half of the time, and a random q inside.
fn random_region(seed: u64) -> (Vec<Vec<DVec2>>, DVec2) {
    let mut rng = Rng(seed);
    let n = 30 + (rng.next() * 171.0) as usize;
    let mut loops = vec![star(&mut rng, DVec2::ZERO, n, 0.4, 1.0)];
    if rng.next() < 0.5 {
        let c = DVec2::from_angle(rng.range(0.0, TAU)) * 0.15;
        let m = 6 + (rng.next() * 15.0) as usize;
        let r = rng.range(0.05, 0.12);
        let mut hole = star(&mut rng, c, m, 0.5 * r, r);
        hole.reverse();
        loops.push(hole);
    }
    let segs = segments_of(&loops);
    let q = loop {
        let p = DVec2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
        if inside(&segs, p) {
            break p;
        }
    };
    (loops, q)
}

/// Grid oracle (algorithm.md §2.2) at angle θ: cells of size `h` in the rotated frame count as free
/// when their centre is in the region (even-odd) and no segment touches the closed cell; returns the
/// area of the largest rectangle of free cells containing q's cell. Such a rectangle is empty and
/// contains q, so the exact kernel can never do worse.
fn grid_oracle(segs: &[Segment2], q: DVec2, theta: f64, cells: usize) -> f64 {
    let rot: Vec<Segment2> = segs
        .iter()
        .map(|s| Segment2 {
            a: rotate(s.a - q, -theta),
            b: rotate(s.b - q, -theta),
        })
        .collect();
    let (lo, hi) = rot.iter().fold((DVec2::MAX, DVec2::MIN), |(lo, hi), s| {
        (lo.min(s.a).min(s.b), hi.max(s.a).max(s.b))
    });
    let h = (hi - lo).max_element() / cells as f64;
    // Align the grid so that q = 0 is a cell centre.
    let origin = ((lo / h).floor() - DVec2::splat(1.5)) * h;
    let origin = origin + DVec2::splat(0.5 * h) - (origin / h).fract() * h;
    let (nx, ny) = (cells + 4, cells + 4);
    let mut free = vec![false; nx * ny];
    for r in 0..ny {
        let y = origin.y + (r as f64 + 0.5) * h;
        let mut xs: Vec<f64> = rot
            .iter()
            .filter(|s| (s.a.y > y) != (s.b.y > y))
            .map(|s| s.a.x + (s.b.x - s.a.x) * (y - s.a.y) / (s.b.y - s.a.y))
            .collect();
        xs.sort_by(f64::total_cmp);
        for (c, cell) in free[r * nx..(r + 1) * nx].iter_mut().enumerate() {
            let x = origin.x + (c as f64 + 0.5) * h;
            *cell = xs.iter().filter(|&&v| v > x).count() % 2 == 1;
        }
    }
    let pad = 1e-9 * h;
    for s in &rot {
        let (slo, shi) = (s.a.min(s.b), s.a.max(s.b));
        let c0 = (((slo.x - origin.x) / h).floor() as isize - 1).max(0) as usize;
        let c1 = ((((shi.x - origin.x) / h).floor() as isize) + 1).min(nx as isize - 1) as usize;
        let r0 = (((slo.y - origin.y) / h).floor() as isize - 1).max(0) as usize;
        let r1 = ((((shi.y - origin.y) / h).floor() as isize) + 1).min(ny as isize - 1) as usize;
        for r in r0..=r1 {
            for c in c0..=c1 {
                let cell = OrientedRect {
                    center: origin + DVec2::new(c as f64 + 0.5, r as f64 + 0.5) * h,
                    axis: DVec2::X,
                    half: DVec2::splat(0.5 * h + pad),
                };
                if cell.interior_meets(s) {
                    free[r * nx + c] = false;
                }
            }
        }
    }
    let qc = ((-origin.x) / h).floor() as usize;
    let qr = ((-origin.y) / h).floor() as usize;
    if !free[qr * nx + qc] {
        return 0.0;
    }
    // Run of free cells around column qc in each row.
    let runs: Vec<Option<(usize, usize)>> = (0..ny)
        .map(|r| {
            let row = &free[r * nx..(r + 1) * nx];
            row[qc].then(|| {
                let mut a = qc;
                while a > 0 && row[a - 1] {
                    a -= 1;
                }
                let mut b = qc;
                while b + 1 < nx && row[b + 1] {
                    b += 1;
                }
                (a, b)
            })
        })
        .collect();
    // Exhaustive: rows r0 ≤ qr ≤ r1, columns the intersection of the runs.
    let mut best_area = 0.0_f64;
    for r0 in (0..=qr).rev() {
        if runs[r0].is_none() {
            break;
        }
        for r1 in qr..ny {
            let Some((a, b)) = (r0..=r1).try_fold((0usize, nx), |(a, b), r| {
                runs[r].map(|(ra, rb)| (a.max(ra), b.min(rb)))
            }) else {
                break;
            };
            best_area = best_area.max(((r1 - r0 + 1) * (b - a + 1)) as f64 * h * h);
        }
    }
    best_area
}

// ---------------------------------------------------------------------------------------------
// 1. Brute-force oracle on random star polygons with holes
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn kernel_beats_grid_oracle_and_never_violates(seed in any::<u64>(), theta in 0.0..FRAC_PI_2) {
        let (loops, q) = random_region(seed);
        let segs = segments_of(&loops);
        let r = largest_rect_at(&segs, q, theta).expect("q is enclosed");
        assert_valid(&r, &segs, q, 1e-12);
        prop_assert!((r.axis.y.atan2(r.axis.x) - theta).abs() < 1e-12);
        let oracle = grid_oracle(&segs, q, theta, 120);
        prop_assert!(r.area() >= oracle * (1.0 - 1e-9), "kernel {} < oracle {}", r.area(), oracle);
    }

    #[test]
    fn search_is_valid_and_beats_every_coarse_direction(seed in any::<u64>()) {
        let (loops, q) = random_region(seed);
        let segs = segments_of(&loops);
        let params = RectSearch::default();
        let best = largest_rect(&segs, q, &params).expect("q is enclosed");
        assert_valid(&best, &segs, q, 1e-12);
        for k in 0..params.coarse_directions {
            let theta = k as f64 * FRAC_PI_2 / params.coarse_directions as f64;
            let at = largest_rect_at(&segs, q, theta).expect("q is enclosed");
            prop_assert!(best.area() >= at.area() * (1.0 - 1e-9), "θ={theta}: {} < {}", best.area(), at.area());
        }
        let again = largest_rect(&segs, q, &params).expect("q is enclosed");
        prop_assert_eq!(bits(&best), bits(&again));
    }
}

fn bits(r: &OrientedRect) -> [u64; 6] {
    [
        r.center.x, r.center.y, r.axis.x, r.axis.y, r.half.x, r.half.y,
    ]
    .map(f64::to_bits)
}

// ---------------------------------------------------------------------------------------------
// 2. Known answers
// ---------------------------------------------------------------------------------------------

fn rectangle(centre: DVec2, len: f64, wid: f64, angle: f64) -> Vec<DVec2> {
    [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
        .map(|(x, y)| centre + rotate(DVec2::new(x * len, y * wid), angle))
        .to_vec()
}

#[test]
fn rectangle_is_its_own_answer() {
    for (angle, at_theta) in [(0.0, 0.0), (0.5, 0.5), (1.2, 1.2), (-0.3, FRAC_PI_2 - 0.3)] {
        let poly = rectangle(DVec2::new(2.0, -1.0), 4.0, 1.0, angle);
        let segs = segments_of(&[poly]);
        for (s, t) in [(0.0, 0.0), (0.45, 0.45), (-0.3, 0.1), (0.1, -0.49)] {
            let q = DVec2::new(2.0, -1.0) + rotate(DVec2::new(s * 4.0, t), angle);
            let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
            assert_valid(&r, &segs, q, 1e-12);
            assert!(
                (r.area() - 4.0).abs() < 1e-9,
                "angle {angle}: area {}",
                r.area()
            );
            let r = largest_rect_at(&segs, q, at_theta).unwrap();
            assert!((r.area() - 4.0).abs() < 1e-9, "at θ: area {}", r.area());
        }
    }
}

#[test]
fn square_with_square_hole() {
    let outer = rectangle(DVec2::ZERO, 4.0, 4.0, 0.0);
    let mut hole = rectangle(DVec2::ZERO, 2.0, 2.0, 0.0);
    hole.reverse();
    let segs = segments_of(&[outer, hole]);
    let q = DVec2::new(1.5, 0.3);
    let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
    assert_valid(&r, &segs, q, 1e-12);
    assert!((r.area() - 4.0).abs() < 1e-9, "area {}", r.area());
    assert!((r.center - DVec2::new(1.5, 0.0)).length() < 1e-9, "{r:?}");
    // In a corner of the frame both bands contain q; either is a 1 × 4 rectangle.
    let q = DVec2::new(-1.5, -1.5);
    let r = largest_rect_at(&segs, q, 0.0).unwrap();
    assert!((r.area() - 4.0).abs() < 1e-9);
}

#[test]
fn l_shape() {
    let l = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(3.0, 0.0),
        DVec2::new(3.0, 1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(1.0, 3.0),
        DVec2::new(0.0, 3.0),
    ];
    let segs = segments_of(&[l]);
    let q = DVec2::new(2.5, 0.5);
    let r = largest_rect_at(&segs, q, 0.0).unwrap();
    assert!((r.area() - 3.0).abs() < 1e-12);
    assert!((r.center - DVec2::new(1.5, 0.5)).length() < 1e-12);
    let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
    assert_valid(&r, &segs, q, 1e-12);
    assert!(r.area() >= 3.0 - 1e-9, "area {}", r.area());
    // q at the inner corner region: the arm rectangles both contain it.
    let q = DVec2::new(0.5, 0.5);
    let r = largest_rect_at(&segs, q, 0.0).unwrap();
    assert!((r.area() - 3.0).abs() < 1e-12);
}

/// Dense search over `[y0, y1]` for an axis-aligned rectangle in a convex polygon containing `q`:
/// the x-range is the intersection of the cross-sections at `y0` and `y1` (convexity).
fn dense_convex(poly: &[DVec2], q: DVec2, steps: usize) -> f64 {
    let section = |y: f64| {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a.y - y) * (b.y - y) <= 0.0 && a.y != b.y {
                let x = a.x + (b.x - a.x) * (y - a.y) / (b.y - a.y);
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
        (lo, hi)
    };
    let (ymin, ymax) = poly
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.y), b.max(p.y))
        });
    let mut best = 0.0_f64;
    for i in 0..=steps {
        let y0 = ymin + (q.y - ymin) * i as f64 / steps as f64;
        let s0 = section(y0);
        for j in 0..=steps {
            let y1 = q.y + (ymax - q.y) * j as f64 / steps as f64;
            let s1 = section(y1);
            let (lo, hi) = (s0.0.max(s1.0), s0.1.min(s1.1));
            if lo <= q.x && q.x <= hi {
                best = best.max((y1 - y0) * (hi - lo));
            }
        }
    }
    best
}

#[test]
fn triangle_centroid() {
    for apex in [
        DVec2::new(1.0, 3.0),
        DVec2::new(9.0, 2.0),
        DVec2::new(-2.0, 1.0),
    ] {
        let tri = vec![DVec2::new(0.0, 0.0), DVec2::new(4.0, 0.0), apex];
        let segs = segments_of(std::slice::from_ref(&tri));
        let q = (tri[0] + tri[1] + tri[2]) / 3.0;
        for theta in [0.0, 0.3, 1.1] {
            let r = largest_rect_at(&segs, q, theta).unwrap();
            assert_valid(&r, &segs, q, 1e-12);
            let rotated: Vec<DVec2> = tri.iter().map(|&p| rotate(p - q, -theta)).collect();
            let dense = dense_convex(&rotated, DVec2::ZERO, 400);
            assert!(
                r.area() >= dense * (1.0 - 1e-12),
                "θ={theta}: {} < dense {dense}",
                r.area()
            );
            assert!(
                r.area() <= dense * 1.01,
                "θ={theta}: {} ≫ dense {dense}",
                r.area()
            );
        }
        let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
        assert_valid(&r, &segs, q, 1e-12);
        let half_area = 0.25 * (tri[1] - tri[0]).perp_dot(tri[2] - tri[0]).abs();
        assert!(
            r.area() <= half_area * (1.0 + 1e-9),
            "exceeds the inscribed maximum"
        );
        if apex.x <= 8.0 && apex.x >= -4.0 {
            // The half-height rectangle on the long base contains the centroid: the optimum.
            assert!(
                r.area() >= half_area * (1.0 - 1e-9),
                "{} < {half_area}",
                r.area()
            );
        }
    }
}

#[test]
fn disc_gives_inscribed_square() {
    let radius = 2.0;
    let disc: Vec<DVec2> = (0..64)
        .map(|k| DVec2::from_angle(k as f64 * TAU / 64.0) * radius + DVec2::new(5.0, 7.0))
        .collect();
    let segs = segments_of(&[disc]);
    let q = DVec2::new(5.0, 7.0);
    let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
    assert_valid(&r, &segs, q, 1e-12);
    let square = 2.0 * radius * radius;
    assert!(
        r.area() <= square * (1.0 + 1e-9) && r.area() >= 0.99 * square,
        "area {}",
        r.area()
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// Convex polygons exercise ramps on all four quadrants, including the ridges where an upper and
    /// a lower ramp on the same side meet.
    #[test]
    fn kernel_matches_dense_search_on_convex_polygons(seed in any::<u64>(), theta in 0.0..FRAC_PI_2) {
        let mut rng = Rng(seed);
        let n = 3 + (rng.next() * 10.0) as usize;
        let mut angles: Vec<f64> = (0..n).map(|_| rng.range(0.0, TAU)).collect();
        angles.sort_by(f64::total_cmp);
        let (ax, ay) = (rng.range(0.5, 3.0), rng.range(0.5, 3.0));
        let poly: Vec<DVec2> = angles.iter().map(|&a| DVec2::new(ax * a.cos(), ay * a.sin())).collect();
        let area = 0.5 * (0..n).map(|i| poly[i].perp_dot(poly[(i + 1) % n])).sum::<f64>();
        prop_assume!(area > 0.05);
        let q = poly.iter().sum::<DVec2>() / n as f64 * rng.next();
        let segs = segments_of(std::slice::from_ref(&poly));
        prop_assume!(inside(&segs, q));
        let r = largest_rect_at(&segs, q, theta).expect("q is enclosed");
        assert_valid(&r, &segs, q, 1e-12);
        let rotated: Vec<DVec2> = poly.iter().map(|&p| rotate(p - q, -theta)).collect();
        let dense = dense_convex(&rotated, DVec2::ZERO, 200);
        prop_assert!(r.area() >= dense * (1.0 - 1e-12), "{} < dense {}", r.area(), dense);
        prop_assert!(r.area() <= dense * 1.03 + 1e-9, "{} much above dense {}", r.area(), dense);
    }
}

// ---------------------------------------------------------------------------------------------
// 3. Ruled strips
// ---------------------------------------------------------------------------------------------

/// A strip `length × width` whose long edges zig-zag outward by `depth` with `teeth` teeth each,
/// tilted by `angle` about `centre`, region on the left. The best rectangle is the inner
/// `length × width` one.
fn ruled_strip(
    length: f64,
    width: f64,
    depth: f64,
    teeth: usize,
    angle: f64,
    centre: DVec2,
) -> Vec<DVec2> {
    let (hl, hw) = (0.5 * length, 0.5 * width);
    let pitch = length / teeth as f64;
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
    pts.into_iter().map(|p| centre + rotate(p, angle)).collect()
}

fn strip_ratio(aspect: f64, angle_deg: f64, reverse_some: bool) -> f64 {
    let (length, width) = (10.0, 10.0 / aspect);
    let centre = DVec2::new(3.0, -2.0);
    let angle = angle_deg.to_radians();
    let strip = ruled_strip(length, width, 0.02 * width, 50, angle, centre);
    let mut segs = segments_of(&[strip]);
    if reverse_some {
        for s in segs.iter_mut().step_by(3) {
            std::mem::swap(&mut s.a, &mut s.b);
        }
    }
    let q = centre + rotate(DVec2::new(1.3, 0.2 * width), angle);
    let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
    assert_valid(&r, &segs, q, 1e-12);
    r.area() / (length * width)
}

#[test]
fn ruled_strip_aspect_100_and_10() {
    for aspect in [100.0, 10.0] {
        for angle in [18.4, 7.0, 33.3, 61.0, 0.0, 89.0, 135.0] {
            let ratio = strip_ratio(aspect, angle, false);
            assert!(
                ratio >= 0.97,
                "aspect {aspect}, tilt {angle}°: ratio {ratio}"
            );
            assert!(ratio <= 1.0 + 1e-9);
        }
    }
}

#[test]
fn ruled_strip_with_unknown_orientation() {
    for angle in [18.4, 33.3] {
        let ratio = strip_ratio(100.0, angle, true);
        assert!(ratio >= 0.9, "tilt {angle}°: ratio {ratio}");
    }
}

// ---------------------------------------------------------------------------------------------
// 4. Simplification
// ---------------------------------------------------------------------------------------------

/// Distance from `p` to the closed polygon's boundary.
fn boundary_distance(poly: &[DVec2], p: DVec2) -> f64 {
    (0..poly.len())
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            (a + (b - a) * t - p).length()
        })
        .fold(f64::INFINITY, f64::min)
}

/// The simplification invariants: a subsequence of the input, every input vertex on or outside the
/// result, q strictly inside.
fn assert_conservative(original: &[DVec2], simplified: &[DVec2], q: DVec2) {
    let scale = original
        .iter()
        .fold(0.0_f64, |m, p| m.max(p.abs().max_element()))
        .max(1.0);
    let mut next = 0;
    for p in simplified {
        let at = (0..original.len()).find(|&k| original[(next + k) % original.len()] == *p);
        assert!(at.is_some(), "{p} is not an original vertex");
        next = (next + at.unwrap_or(0) + 1) % original.len();
    }
    let segs = segments_of(&[simplified.to_vec()]);
    for &p in original {
        assert!(
            !inside(&segs, p) || boundary_distance(simplified, p) <= 1e-9 * scale,
            "{p} is inside the simplified loop"
        );
    }
    assert!(
        inside(&segs, q) && boundary_distance(simplified, q) > 0.0,
        "q lost"
    );
}

#[test]
fn box_face_collapses_to_four_points() {
    let mut pts = Vec::new();
    let corners = [
        DVec2::new(0.0, 0.0),
        DVec2::new(3.0, 0.0),
        DVec2::new(3.0, 2.0),
        DVec2::new(0.0, 2.0),
    ];
    for i in 0..4 {
        let (a, b) = (corners[i], corners[(i + 1) % 4]);
        for k in 0..7 {
            pts.push(a + (b - a) * (k as f64 / 7.0));
        }
    }
    // Start the loop mid-edge: the result must not depend on it.
    pts.rotate_left(3);
    let q = DVec2::new(1.0, 1.5);
    let s = simplify_loop(&pts, q, 0.0);
    assert_eq!(s, corners.to_vec());
    assert_conservative(&pts, &s, q);
    // Tilted: collinear up to rounding still collapses.
    let tilted: Vec<DVec2> = pts
        .iter()
        .map(|&p| rotate(p, 0.7) + DVec2::new(1e3, -2e3))
        .collect();
    let s = simplify_loop(&tilted, rotate(q, 0.7) + DVec2::new(1e3, -2e3), 0.0);
    assert_eq!(s.len(), 4);
}

#[test]
fn zig_zag_keeps_inward_vertices() {
    let (width, depth) = (0.1, 0.002);
    let strip = ruled_strip(10.0, width, depth, 50, 0.3, DVec2::new(1.0, 2.0));
    let q = DVec2::new(1.0, 2.0) + rotate(DVec2::new(0.5, 0.01), 0.3);
    let s = simplify_loop(&strip, q, 2.0 * depth);
    assert_conservative(&strip, &s, q);
    for p in &s {
        let local = rotate(*p - DVec2::new(1.0, 2.0), -0.3);
        assert!(
            (local.y.abs() - 0.5 * width).abs() < 1e-9,
            "outward vertex {local} kept"
        );
    }
    assert_eq!(s.len(), 4, "{s:?}");
    // A tolerance below the tooth depth keeps the teeth.
    let s = simplify_loop(&strip, q, 0.5 * depth);
    assert_eq!(s.len(), strip.len());
}

#[test]
fn simplification_keeps_q_and_pinch_vertices() {
    // A thin notch towards q: q lies in the pocket of the chord across the notch... here q is close
    // to the chord across a bump, so the chord must be refused.
    let poly = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(2.0, 0.0),
        DVec2::new(2.0, 1.0),
        DVec2::new(1.0, 1.05),
        DVec2::new(0.0, 1.0),
    ];
    let q = DVec2::new(1.0, 1.02);
    let s = simplify_loop(&poly, q, 0.1);
    assert_eq!(s.len(), 5, "the chord would cut q off: {s:?}");
    let s = simplify_loop(&poly, DVec2::new(1.0, 0.5), 0.1);
    assert_eq!(s.len(), 4);
    // A pinch: the loop visits (1, 1) twice (two squares touching at a corner).
    let pinch = vec![
        DVec2::new(0.0, 0.0),
        DVec2::new(1.0, 0.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(2.0, 1.0),
        DVec2::new(2.0, 2.0),
        DVec2::new(1.0, 2.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(0.0, 1.0),
    ];
    let s = simplify_loop(&pinch, DVec2::new(0.5, 0.5), 10.0);
    assert_eq!(
        s.iter().filter(|p| **p == DVec2::new(1.0, 1.0)).count(),
        2,
        "{s:?}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn simplification_is_conservative(seed in any::<u64>(), tol in 0.0..0.2f64) {
        let (loops, q) = random_region(seed);
        let outer = &loops[0];
        let segs = segments_of(std::slice::from_ref(outer));
        prop_assume!(inside(&segs, q));
        let s = simplify_loop(outer, q, tol);
        assert_conservative(outer, &s, q);
        prop_assert!(s.len() <= outer.len());
    }
}

// ---------------------------------------------------------------------------------------------
// 5. Determinism and degenerate inputs
// ---------------------------------------------------------------------------------------------

#[test]
fn degenerate_inputs_do_not_panic() {
    let square = segments_of(&[rectangle(DVec2::ZERO, 2.0, 2.0, 0.0)]);
    let params = RectSearch::default();
    // Empty input and q outside: unbounded in some direction.
    assert!(largest_rect(&[], DVec2::ZERO, &params).is_none());
    assert!(largest_rect_at(&square, DVec2::new(5.0, 0.0), 0.0).is_none());
    // q on a segment and on a vertex.
    for q in [DVec2::new(1.0, 0.3), DVec2::new(1.0, 1.0)] {
        if let Some(r) = largest_rect(&square, q, &params) {
            assert_valid(&r, &square, q, 1e-12);
        }
    }
    // Segments through q, zero-length and duplicate segments.
    let mut segs = square.clone();
    segs.push(Segment2 {
        a: DVec2::new(-1.0, -1.0),
        b: DVec2::new(1.0, 1.0),
    });
    segs.push(Segment2 {
        a: DVec2::new(0.3, 0.2),
        b: DVec2::new(0.3, 0.2),
    });
    segs.extend_from_slice(&square);
    for q in [DVec2::ZERO, DVec2::new(0.5, -0.2)] {
        if let Some(r) = largest_rect(&segs, q, &params) {
            assert_valid(&r, &segs, q, 1e-12);
        }
    }
    // A diagonal through q leaves the triangles on either side; q off the diagonal gets one.
    let q = DVec2::new(0.5, -0.2);
    let r = largest_rect(&segs, q, &params).unwrap();
    assert!(r.area() > 0.5, "{r:?}");
    // Collinear overlapping segments along the boundary.
    let mut segs = square.clone();
    segs.push(Segment2 {
        a: DVec2::new(-1.0, -1.0),
        b: DVec2::new(0.5, -1.0),
    });
    let r = largest_rect(&segs, DVec2::ZERO, &params).unwrap();
    assert!((r.area() - 4.0).abs() < 1e-9);
}

#[test]
fn huge_offsets_and_extreme_aspect() {
    let offset = DVec2::new(1e6, -3e6);
    let (loops, q) = random_region(7);
    let moved: Vec<Vec<DVec2>> = loops
        .iter()
        .map(|l| l.iter().map(|&p| p * 1e-3 + offset).collect())
        .collect();
    let segs = segments_of(&moved);
    let q = q * 1e-3 + offset;
    let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
    assert_valid(&r, &segs, q, 1e-12 * 3e6);
    assert!(r.area() > 1e-8, "{r:?}");
    // A needle: aspect 1e6.
    let needle = segments_of(&[rectangle(offset, 1.0, 1e-6, 0.4)]);
    let r = largest_rect(&needle, offset, &RectSearch::default()).unwrap();
    assert_valid(&r, &needle, offset, 1e-12 * 3e6);
    assert!(r.area() > 0.5e-6, "needle area {}", r.area());
}

#[test]
fn results_are_bit_identical_and_independent_of_theta_period() {
    let (loops, q) = random_region(99);
    let segs = segments_of(&loops);
    let a = largest_rect_at(&segs, q, 0.4).unwrap();
    let b = largest_rect_at(&segs, q, 0.4 + 2.0 * PI).unwrap();
    assert!((a.area() - b.area()).abs() <= 1e-12 * a.area());
    let c = largest_rect_at(&segs, q, 0.4).unwrap();
    assert_eq!(bits(&a), bits(&c));
}

/// A boundary vertex exactly on an axis through q (here a tooth tip straight above and below q at
/// θ = 0) bounds the extent like a crossing: the direction is not lost as unbounded.
#[test]
fn a_vertex_on_an_axis_through_q_bounds_the_extent() {
    let (length, width) = (10.0, 1.0);
    let centre = DVec2::new(3.0, -2.0);
    let strip = ruled_strip(length, width, 0.02 * width, 50, 0.0, centre);
    let segs = segments_of(&[strip]);
    // Tooth tips are at x = −5 + 0.2k + 0.1 from the centre: k = 31 gives 1.3.
    let q = centre + DVec2::new(1.3, 0.2 * width);
    assert!(
        segs.iter().any(|s| s.a.x - q.x == 0.0),
        "a vertex lies above q"
    );
    for theta in [0.0, FRAC_PI_2] {
        let r = largest_rect_at(&segs, q, theta).expect("q is enclosed at θ = 0");
        assert_valid(&r, &segs, q, 1e-12);
        assert!(
            (r.area() - length * width).abs() < 1e-9,
            "area {}",
            r.area()
        );
    }
    let r = largest_rect(&segs, q, &RectSearch::default()).unwrap();
    assert!(
        (r.area() - length * width).abs() < 1e-9,
        "area {}",
        r.area()
    );
}
