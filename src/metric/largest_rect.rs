//! Largest inscribed rectangle containing the query point: the anisotropic rectangular metric of
//! Pellenard, Morvan & Alliez (paper §3; algorithm.md §2).
//!
//! The input is the set S of segments bounding a region (the projected boundary edges of the
//! ε-tolerance region B(f), oriented with the region on their left where known) and the query point
//! q = Π(c(f)). The output is the largest-area rectangle, over all orientations, that contains q
//! (closed) and whose open interior meets no segment. It lies in the face of the arrangement of S that
//! contains q, so holes, overlapping projections (extra segments act as conservative obstacles) and
//! pinch vertices need no special treatment (§2.1).
//!
//! * [`largest_rect_at`] solves one direction exactly with the query-point staircase and exact ramps
//!   (§2.3, §2.3b; see the `staircase` module).
//! * [`largest_rect`] searches orientations (§2.4): edge-flush and principal-axis candidates, a
//!   coarse uniform scan under branch and bound, and golden-section refinement. Long thin rectangles
//!   need the candidates and the refinement: uniform sampling loses about `r·Δ/2` of the area for
//!   aspect ratio `r` and spacing `Δ`.
//!
//! All computations run in coordinates relative to q, for precision with large offsets. Results are
//! pure functions of the inputs (bit-identical for identical inputs).

mod staircase;

use std::f64::consts::FRAC_PI_2;

use glam::DVec2;

use staircase::{Solution, Workspace, best_at};

/// A segment of the (projected) region boundary, from `a` to `b`; the region is on its left where
/// the orientation is known.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment2 {
    pub a: DVec2,
    pub b: DVec2,
}

/// Rectangle with centre, unit axis direction at angle θ ∈ [0, π/2) and half extents along `axis`
/// and along `axis.perp()`.
///
/// In the paper's terms the centre is Γ(f) and the half-extent vectors are `u = half.x·axis`,
/// `v = half.y·axis.perp()`; the metric's L∞ distance of a point is the maximum of its two
/// [`local`](Self::local) coordinates in absolute value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrientedRect {
    pub center: DVec2,
    pub axis: DVec2,
    pub half: DVec2,
}

impl OrientedRect {
    pub fn area(&self) -> f64 {
        4.0 * self.half.x * self.half.y
    }

    /// Corners counter-clockwise, starting at `center − u − v`.
    pub fn corners(&self) -> [DVec2; 4] {
        let u = self.axis * self.half.x;
        let v = self.axis.perp() * self.half.y;
        let c = self.center;
        [c - u - v, c + u - v, c + u + v, c - u + v]
    }

    /// Coordinates `(s, t)` of `p` in units of the half extents, so the rectangle is
    /// `max(|s|, |t|) ≤ 1` and the paper's `d∞(p, Γ) = max(|s|, |t|)`. A zero half extent gives
    /// `0` for a point on the centre line and `±∞` off it (never NaN).
    pub fn local(&self, p: DVec2) -> DVec2 {
        let d = p - self.center;
        let scaled = |x: f64, h: f64| {
            if h > 0.0 {
                x / h
            } else if x == 0.0 {
                0.0
            } else {
                x.signum() * f64::INFINITY
            }
        };
        DVec2::new(
            scaled(d.dot(self.axis), self.half.x),
            scaled(d.dot(self.axis.perp()), self.half.y),
        )
    }

    /// Whether `p` lies in the closed rectangle grown by the distance `tol` on every side.
    pub fn contains(&self, p: DVec2, tol: f64) -> bool {
        let d = p - self.center;
        d.dot(self.axis).abs() <= self.half.x + tol
            && d.dot(self.axis.perp()).abs() <= self.half.y + tol
    }

    /// Whether the segment meets the open interior: a Liang–Barsky clip in the rectangle's frame
    /// against the open slabs `|u| < half.x`, `|v| < half.y`.
    pub fn interior_meets(&self, s: &Segment2) -> bool {
        let perp = self.axis.perp();
        let (a, b) = (s.a - self.center, s.b - self.center);
        let p0 = DVec2::new(a.dot(self.axis), a.dot(perp));
        let d = DVec2::new(b.dot(self.axis), b.dot(perp)) - p0;
        // Parameters t ∈ [0, 1] of the segment; the open slabs give open intervals (lo, hi).
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (x0, dx, h) in [(p0.x, d.x, self.half.x), (p0.y, d.y, self.half.y)] {
            if dx == 0.0 {
                if x0.abs() >= h {
                    return false;
                }
            } else {
                let (ta, tb) = ((-h - x0) / dx, (h - x0) / dx);
                lo = lo.max(ta.min(tb));
                hi = hi.min(ta.max(tb));
            }
        }
        lo < hi && lo < 1.0 && hi > 0.0
    }
}

/// `x.rem_euclid(π/2)` bit for bit, without the library remainder on `(−π/2, π)`, where the search
/// takes its angles: on `[0, π/2)` it is `x`; on `[π/2, π)` it is `x − π/2`, which is exact
/// (Sterbenz), as the remainder is; on `(−π/2, 0)` `rem_euclid` itself returns the rounded `x + π/2`.
fn rem_quarter_turn(x: f64) -> f64 {
    if (0.0..FRAC_PI_2).contains(&x) {
        x
    } else if (FRAC_PI_2..2.0 * FRAC_PI_2).contains(&x) {
        x - FRAC_PI_2
    } else if x < 0.0 && x > -FRAC_PI_2 {
        x + FRAC_PI_2
    } else {
        x.rem_euclid(FRAC_PI_2)
    }
}

/// Normalises an angle to `[0, π/2)`, the range in which rectangle orientations are distinct.
fn normalise(theta: f64) -> f64 {
    let t = rem_quarter_turn(theta);
    if t < FRAC_PI_2 { t } else { 0.0 }
}

/// Angular distance between two orientations modulo π/2.
fn orientation_gap(a: f64, b: f64) -> f64 {
    let d = rem_quarter_turn(a - b);
    d.min(FRAC_PI_2 - d)
}

fn relative(segments: &[Segment2], q: DVec2) -> Vec<Segment2> {
    let mut rel = Vec::with_capacity(segments.len());
    relative_into(segments, q, &mut rel);
    rel
}

/// The segments relative to q, into a reused buffer.
fn relative_into(segments: &[Segment2], q: DVec2, rel: &mut Vec<Segment2>) {
    rel.clear();
    rel.extend(segments.iter().map(|s| Segment2 {
        a: s.a - q,
        b: s.b - q,
    }));
}

thread_local! {
    /// Per-thread buffers of [`largest_rect`] (the relative segments and the kernel's workspace), so
    /// that the orientation searches of a metric computation allocate only while the buffers grow.
    static SEARCH_BUFFERS: std::cell::RefCell<(Vec<Segment2>, Workspace)> =
        std::cell::RefCell::new((Vec::new(), Workspace::new(0)));
}

/// Evaluates one direction; `theta` must already be normalised.
fn evaluate(
    ws: &mut Workspace,
    rel: &[Segment2],
    q: DVec2,
    theta: f64,
    at_least: f64,
) -> Option<OrientedRect> {
    let (sin, cos) = theta.sin_cos();
    let Solution { x0, x1, y0, y1, .. } = best_at(ws, rel, cos, sin, at_least)?;
    let axis = DVec2::new(cos, sin);
    let local = DVec2::new(0.5 * (x0 + x1), 0.5 * (y0 + y1));
    Some(OrientedRect {
        center: q + axis * local.x + axis.perp() * local.y,
        axis,
        half: DVec2::new(0.5 * (x1 - x0), 0.5 * (y1 - y0)),
    })
}

/// Per-direction kernel: the largest rectangle with sides at angle θ containing q whose interior
/// meets no segment. None when q is not enclosed in some direction (unbounded) or the best area is
/// zero.
///
/// θ is taken modulo π/2. The result is exact up to rounding (steps and ramps are both treated
/// exactly, §2.3b) and conservative: the interior avoids every segment.
pub fn largest_rect_at(segments: &[Segment2], q: DVec2, theta: f64) -> Option<OrientedRect> {
    let rel = relative(segments, q);
    evaluate(
        &mut Workspace::new(rel.len()),
        &rel,
        q,
        normalise(theta),
        0.0,
    )
}

/// Parameters of the orientation search (algorithm.md §2.4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RectSearch {
    /// Uniformly spaced directions over [0, π/2) (M₀ in §2.4).
    pub coarse_directions: usize,
    /// Longest segments whose directions (mod π/2) are tried as edge-flush candidates.
    pub edge_directions: usize,
    /// Golden-section evaluations per refined candidate.
    pub refine_evaluations: usize,
    /// Best distinct candidates that are refined.
    pub refined_candidates: usize,
}

/// 8 coarse directions, 4 edge-flush candidates, 6 golden-section probes around the best
/// direction: about 19 evaluations per facet (decision 0011). Against the previous 12/8/8 (29
/// evaluations on amo) at ε = 15° the mean rectangle area falls by 0.15% on fandisk, 0.24% on
/// bunny, 0.33% on elephant and 0.37% on rocker-arm, for a third fewer evaluations; the ruled
/// strips of aspect 100 are still found (edge-flush and principal-axis candidates, then refinement).
impl Default for RectSearch {
    fn default() -> Self {
        Self {
            coarse_directions: 8,
            edge_directions: 4,
            refine_evaluations: 6,
            refined_candidates: 1,
        }
    }
}

/// One evaluated direction: its angle and result.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    theta: f64,
    rect: OrientedRect,
}

/// Deterministic order of results: larger area, then smaller θ, then smaller centre coordinates.
fn better(a: &Candidate, b: &Candidate) -> bool {
    let (fa, fb) = (a.rect.area(), b.rect.area());
    if fa != fb {
        return fa > fb;
    }
    if a.theta != b.theta {
        return a.theta < b.theta;
    }
    (a.rect.center.x, a.rect.center.y) < (b.rect.center.x, b.rect.center.y)
}

/// State of one orientation search.
struct Search<'a> {
    ws: &'a mut Workspace,
    rel: &'a [Segment2],
    q: DVec2,
    /// Best distinct candidates (pairwise further apart than `separation`), best first.
    top: Vec<Candidate>,
    keep: usize,
    separation: f64,
}

impl Search<'_> {
    /// Pruning threshold while collecting candidates: the area of the `keep`-th best so far.
    fn threshold(&self) -> f64 {
        if self.top.len() < self.keep {
            0.0
        } else {
            self.top.last().map_or(0.0, |c| c.rect.area())
        }
    }

    fn evaluate(&mut self, theta: f64, at_least: f64) -> Option<Candidate> {
        let theta = normalise(theta);
        let rect = evaluate(self.ws, self.rel, self.q, theta, at_least)?;
        let c = Candidate { theta, rect };
        self.note(c);
        Some(c)
    }

    /// Records a result among the best distinct candidates.
    fn note(&mut self, c: Candidate) {
        if let Some(k) = self
            .top
            .iter()
            .position(|o| orientation_gap(o.theta, c.theta) < self.separation)
        {
            if !better(&c, &self.top[k]) {
                return;
            }
            self.top.remove(k);
        }
        let at = self.top.iter().position(|o| better(&c, o));
        self.top.insert(at.unwrap_or(self.top.len()), c);
        self.top.truncate(self.keep);
    }

    /// Golden-section search on `[θ − Δ, θ + Δ]` in the incumbent form (the golden steps of Brent's
    /// method): each probe only has to decide whether it beats the incumbent, so it can use the
    /// incumbent's area as branch-and-bound threshold.
    fn refine(&mut self, start: Candidate, half_width: f64, evaluations: usize) {
        const GOLDEN: f64 = 0.381_966_011_250_105_1; // (3 − √5) / 2
        let (mut lo, mut hi) = (start.theta - half_width, start.theta + half_width);
        let (mut x, mut fx) = (start.theta, start.rect.area());
        for _ in 0..evaluations {
            let right = hi - x >= x - lo;
            let probe = if right {
                x + GOLDEN * (hi - x)
            } else {
                x - GOLDEN * (x - lo)
            };
            let gain = self
                .evaluate(probe, fx)
                .map(|c| c.rect.area())
                .filter(|&f| f > fx);
            match (gain, right) {
                (Some(f), true) => (lo, x, fx) = (x, probe, f),
                (Some(f), false) => (hi, x, fx) = (x, probe, f),
                (None, true) => hi = probe,
                (None, false) => lo = probe,
            }
        }
    }
}

/// Orientation search (algorithm.md §2.4), a pure function of `(segments, q, params)`:
/// 1. candidate directions: the principal axis of the region's area moments (Green's theorem on the
///    oriented segments, or the boundary's own moments when the orientation is unknown or
///    inconsistent), then the directions (mod π/2) of the `edge_directions` longest segments;
/// 2. a coarse uniform scan of `coarse_directions` angles over [0, π/2), every evaluation under
///    branch and bound against the `refined_candidates`-th best area so far;
/// 3. golden-section refinement, `refine_evaluations` probes over ± one coarse spacing around each of
///    the `refined_candidates` best distinct directions.
///
/// Ties are broken by the smaller θ, then the smaller centre coordinates.
pub fn largest_rect(segments: &[Segment2], q: DVec2, params: &RectSearch) -> Option<OrientedRect> {
    SEARCH_BUFFERS.with_borrow_mut(|(rel, ws)| {
        relative_into(segments, q, rel);
        search_orientations(rel, q, params, ws)
    })
}

/// [`largest_rect`] on the segments `rel`, already relative to q.
fn search_orientations(
    rel: &[Segment2],
    q: DVec2,
    params: &RectSearch,
    ws: &mut Workspace,
) -> Option<OrientedRect> {
    let spacing = FRAC_PI_2 / params.coarse_directions.max(1) as f64;
    let mut search = Search {
        ws,
        rel,
        q,
        top: Vec::with_capacity(params.refined_candidates.max(1) + 1),
        keep: params.refined_candidates.max(1),
        separation: 0.5 * spacing,
    };

    let mut tried: Vec<f64> =
        Vec::with_capacity(params.coarse_directions + params.edge_directions + 1);
    let seeds = principal_axis(rel)
        .into_iter()
        .chain(longest_directions(rel, params.edge_directions))
        .chain((0..params.coarse_directions).map(|k| k as f64 * spacing));
    for theta in seeds {
        let theta = normalise(theta);
        // Identical directions (parallel edges, an edge along a coarse angle) are evaluated once.
        if tried.iter().any(|&t| orientation_gap(t, theta) <= 1e-12) {
            continue;
        }
        tried.push(theta);
        let at_least = search.threshold();
        search.evaluate(theta, at_least);
    }

    if params.refine_evaluations > 0 {
        for start in search.top.clone() {
            search.refine(start, spacing, params.refine_evaluations);
        }
    }
    search.top.first().map(|c| c.rect)
}

/// Directions (mod π/2) of the `count` longest segments, longest first (ties: earlier segment).
fn longest_directions(rel: &[Segment2], count: usize) -> Vec<f64> {
    let mut longest: Vec<(f64, usize)> = Vec::with_capacity(count + 1);
    for (i, s) in rel.iter().enumerate() {
        let len = (s.b - s.a).length_squared();
        if len == 0.0 {
            continue;
        }
        let at = longest.iter().position(|&(l, _)| len > l);
        let at = at.unwrap_or(longest.len());
        if at < count {
            longest.insert(at, (len, i));
            longest.truncate(count);
        }
    }
    longest
        .into_iter()
        .map(|(_, i)| {
            let d = rel[i].b - rel[i].a;
            d.y.atan2(d.x)
        })
        .collect()
}

/// Direction of the major principal axis of the region, from its area moments computed from the
/// oriented boundary by Green's theorem. The normalised moments (moments / area) do not depend on
/// the global orientation; when the signed area is negligible or the covariance is not positive
/// semi-definite (inconsistent orientations), the length-weighted moments of the segments themselves
/// are used instead. `None` for an empty or degenerate input.
fn principal_axis(rel: &[Segment2]) -> Option<f64> {
    let (mut area, mut mx, mut my, mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let (mut len, mut lx, mut ly, mut lxx, mut lyy, mut lxy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut extent = 0.0_f64;
    for s in rel {
        let (a, b) = (s.a, s.b);
        extent = extent.max(a.abs().max_element()).max(b.abs().max_element());
        let cross = a.perp_dot(b);
        area += 0.5 * cross;
        mx += cross * (a.x + b.x) / 6.0;
        my += cross * (a.y + b.y) / 6.0;
        sxx += cross * (a.x * a.x + a.x * b.x + b.x * b.x) / 12.0;
        syy += cross * (a.y * a.y + a.y * b.y + b.y * b.y) / 12.0;
        sxy += cross * (2.0 * a.x * a.y + a.x * b.y + b.x * a.y + 2.0 * b.x * b.y) / 24.0;
        let l = (b - a).length();
        len += l;
        lx += l * (a.x + b.x) / 2.0;
        ly += l * (a.y + b.y) / 2.0;
        lxx += l * (a.x * a.x + a.x * b.x + b.x * b.x) / 3.0;
        lyy += l * (a.y * a.y + a.y * b.y + b.y * b.y) / 3.0;
        lxy += l * (2.0 * a.x * a.y + a.x * b.y + b.x * a.y + 2.0 * b.x * b.y) / 6.0;
    }
    let covariance = |w: f64, x: f64, y: f64, xx: f64, yy: f64, xy: f64| {
        let (cx, cy) = (x / w, y / w);
        (xx / w - cx * cx, yy / w - cy * cy, xy / w - cx * cy)
    };
    let psd = |(a, b, c): (f64, f64, f64)| a >= 0.0 && b >= 0.0 && a * b >= c * c;
    let area_cov = covariance(area, mx, my, sxx, syy, sxy);
    let (cxx, cyy, cxy) = if area.abs() > 1e-9 * extent * extent && psd(area_cov) {
        area_cov
    } else if len > 0.0 {
        covariance(len, lx, ly, lxx, lyy, lxy)
    } else {
        return None;
    };
    let theta = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
    theta.is_finite().then_some(theta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use std::f64::consts::PI;

    /// The fast remainder equals the library's bit for bit, on the search's range and beyond,
    /// including the ends of its fast intervals, signed zeros and values next to them.
    #[test]
    fn rem_quarter_turn_is_rem_euclid() {
        let mut values = vec![
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            -f64::INFINITY,
            1e-300,
            -1e-300,
        ];
        for edge in [
            0.0,
            FRAC_PI_2,
            -FRAC_PI_2,
            PI,
            -PI,
            2.0 * PI,
            3.0 * FRAC_PI_2,
        ] {
            let mut up = edge;
            let mut down = edge;
            for _ in 0..4 {
                values.extend([up, down]);
                up = up.next_up();
                down = down.next_down();
            }
        }
        let mut rng = Rng::new(11);
        for _ in 0..100_000 {
            values.push((rng.next_f64() - 0.5) * 4.0 * PI);
        }
        for x in values {
            assert_eq!(
                rem_quarter_turn(x).to_bits(),
                x.rem_euclid(FRAC_PI_2).to_bits(),
                "{x:e}"
            );
        }
    }
}
