//! The covering set's d∞ test and the metric's corner vertices (paper §3–4), shared by the metric
//! stage and the decomposition so that both find the same C(g) and the same corners bit for bit.
//!
//! C(g) is the connected component of g in {h ∈ B(g) : d∞(c(h), Γ) ≤ 1}, with d∞ evaluated as
//! [`CoveringFrame::linf`]. The corner vertex of a corner point Γ + σu + τv (σ, τ = ±1) is the
//! vertex of C(g)'s facets nearest to it in the total order (d∞, Euclidean distance², vertex id),
//! d∞ as [`FacetMetric::linf_between`]. "Nearest" is the minimum of a total order, so it does not
//! depend on the order in which candidates are offered nor on how often: a caller may offer a
//! vertex once per incident facet, or skip vertices that provably cannot win.

use super::FacetMetric;
use glam::DVec3;

/// d∞ to Γ with the reciprocal scales folded into the axes: max(|Γp·û|, |Γp·v̂|) with
/// û = u/‖u‖², v̂ = v/‖v‖² (componentwise divisions). It agrees with [`FacetMetric::linf`] to a
/// few ulps; the covering floods of both stages use this one expression. A degenerate axis gives
/// NaN or infinite coordinates, so nothing but g itself is covered.
///
/// # Rounding
/// The computed coordinates of a point p are within tol(p) = tol₀ + tol₁·|p|₁ of the exact
/// Γp·u/‖u‖², Γp·v/‖v‖², with tol₀ = 10⁻¹²·(|Γ|₁ + |u|₁ + |v|₁ + ‖u‖)/‖v‖ + 10⁻⁹ and
/// tol₁ = 10⁻¹²/‖v‖: every rounding (of Γp, of û and v̂, of the dots, of the corner points of
/// [`CornerSearch`]) is below ~10 ulp of (|p|₁ + |Γ|₁ + |u|₁ + |v|₁)/‖v‖, far inside that. The
/// corner search's pre-filters rest on it; they apply only when 1/‖u‖² and 1/‖v‖² are normal.
#[derive(Clone, Copy, Debug)]
pub struct CoveringFrame {
    center: DVec3,
    u_hat: DVec3,
    v_hat: DVec3,
    tol0: f64,
    tol1: f64,
    /// 1/‖u‖ and 1/‖v‖ rounded up by a relative 10⁻⁹, for the coordinate ranges of a ball.
    inv_lengths: (f64, f64),
    /// Whether the pre-filters apply (normal reciprocal scales).
    filtered: bool,
}

impl CoveringFrame {
    /// The frame of metric `m`.
    pub fn new(m: &FacetMetric) -> Self {
        let (uu, vv) = (m.u.length_squared(), m.v.length_squared());
        let norm1 = |x: DVec3| x.abs().element_sum();
        let inv_v = 1.0 / vv.sqrt();
        CoveringFrame {
            center: m.center,
            u_hat: m.u / uu,
            v_hat: m.v / vv,
            // The u·v terms of the corner distances are ≲ 1e-16·max(1, ‖u‖/‖v‖), hence ‖u‖.
            tol0: 1e-12 * (norm1(m.center) + norm1(m.u) + norm1(m.v) + uu.sqrt()) * inv_v + 1e-9,
            tol1: 1e-12 * inv_v,
            inv_lengths: ((1.0 / uu).sqrt() * (1.0 + 1e-9), inv_v * (1.0 + 1e-9)),
            filtered: (1.0 / uu).is_normal() && (1.0 / vv).is_normal(),
        }
    }

    /// tol(p) for a point of |p|₁ at most `norm1` (see the type's docs).
    #[inline]
    fn tolerance(&self, norm1: f64) -> f64 {
        self.tol0 + self.tol1 * norm1
    }

    /// The metric coordinates (s, t) = (Γp·û, Γp·v̂) of p.
    #[inline]
    pub fn coords(&self, p: DVec3) -> (f64, f64) {
        let d = p - self.center;
        (d.dot(self.u_hat), d.dot(self.v_hat))
    }

    /// d∞(p, Γ) = max(|s|, |t|).
    #[inline]
    pub fn linf(&self, p: DVec3) -> f64 {
        let (s, t) = self.coords(p);
        s.abs().max(t.abs())
    }

    /// Whether every point p of the box `center ± half` has [`CoveringFrame::linf`]`(p) ≤ limit`
    /// as computed. Over the box the exact coordinate s(p) = Γp·û is at most
    /// |s(center)| + Σᵢ|ûᵢ|·halfᵢ in absolute value (likewise t), and each computed coordinate is
    /// within tol of the exact one (at |p|₁ ≤ `norm1`, which must bound |·|₁ over the box); so
    /// the computed d∞ of any point of the box is at most the larger of the two computed bounds,
    /// each raised by a relative 10⁻¹² for its own rounding, plus 2·tol. False for NaN.
    pub fn box_within(&self, center: DVec3, half: DVec3, norm1: f64, limit: f64) -> bool {
        let (s, t) = self.coords(center);
        let reach = |axis: DVec3| axis.abs().dot(half) * (1.0 + 1e-12);
        let worst = (s.abs() + reach(self.u_hat)).max(t.abs() + reach(self.v_hat));
        worst + 2.0 * self.tolerance(norm1) <= limit
    }

    /// Whether p is covered: d∞(p, Γ) ≤ 1 (false for NaN).
    #[inline]
    pub fn covers(&self, p: DVec3) -> bool {
        self.linf(p) <= 1.0
    }
}

/// The radius of a facet for the corner search's ball pre-filter
/// ([`CornerSearch::may_improve`]): the largest distance from its centroid `c` to its vertices
/// `corners`, rounded up by a relative 10⁻⁹, so that every vertex lies within it of `c`.
pub fn facet_radius(c: DVec3, corners: [DVec3; 3]) -> f64 {
    corners.iter().map(|p| p.distance(c)).fold(0.0, f64::max) * (1.0 + 1e-9)
}

/// The corners (σ, τ) of [`FacetMetric::corners`], in order: −−, +−, ++, −+.
const SIGNS: [(f64, f64); 4] = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];

/// The running search for a metric's four corner vertices among the vertices offered to it.
///
/// # Exact pre-filters
/// With s, t a point's [`CoveringFrame::coords`], the exact d∞ to the corner point Γ + σu + τv is
/// max(|s − σ − τ u·v/‖u‖²|, |t − τ − σ u·v/‖v‖²|) up to rounding. u ⟂ v to rounding, so with
/// the frame's tol(p), max(|s − σ|, |t − τ|) − tol(p) is a lower bound of the computed d∞. A point
/// whose bound exceeds a corner's best d∞ so far cannot win that corner (the order compares d∞
/// first), so skipping its exact evaluation changes nothing; a point that cannot win any corner
/// need not be offered at all ([`CornerSearch::may_improve`] decides that for every point of a
/// ball). NaN or infinite bounds never skip, and nothing is skipped where the frame's
/// pre-filters do not apply (a degenerate rectangle).
#[derive(Clone, Debug)]
pub struct CornerSearch {
    frame: CoveringFrame,
    u: DVec3,
    v: DVec3,
    uu: f64,
    vv: f64,
    targets: [DVec3; 4],
    best: [(f64, f64, u32); 4],
}

impl CornerSearch {
    /// A search for the corners of `m`, nothing offered yet.
    pub fn new(m: &FacetMetric) -> Self {
        CornerSearch {
            frame: CoveringFrame::new(m),
            u: m.u,
            v: m.v,
            uu: m.u.length_squared(),
            vv: m.v.length_squared(),
            targets: m.corner_points(),
            best: [(f64::INFINITY, f64::INFINITY, u32::MAX); 4],
        }
    }

    /// The frame whose coordinates the pre-filters read.
    pub fn frame(&self) -> &CoveringFrame {
        &self.frame
    }

    /// Whether some point within distance `radius` of a point with coordinates `(s, t)`, all of
    /// them of |·|₁ at most `norm1`, could win a corner: false only when none can (each has
    /// |s' − σ| ≥ |s − σ| − radius/‖u‖ and likewise for t, and the rounding of (s, t) is covered
    /// by a second tolerance). Always true when the pre-filters do not apply.
    #[inline]
    pub fn may_improve(&self, (s, t): (f64, f64), radius: f64, norm1: f64) -> bool {
        let frame = &self.frame;
        if !frame.filtered {
            return true;
        }
        let (rs, rt) = (radius * frame.inv_lengths.0, radius * frame.inv_lengths.1);
        let tol = 2.0 * frame.tolerance(norm1);
        !SIGNS.iter().zip(&self.best).all(|(&(sigma, tau), b)| {
            let lower = ((s - sigma).abs() - rs).max((t - tau).abs() - rt) - tol;
            lower > b.0
        })
    }

    /// Offers vertex `id` at `p` for every corner.
    #[inline]
    pub fn offer(&mut self, p: DVec3, id: u32) {
        let (ps, pt) = self.frame.coords(p);
        let tol = self.frame.tolerance(p.abs().element_sum());
        let filtered = self.frame.filtered;
        for (k, t) in self.targets.iter().enumerate() {
            let (sigma, tau) = SIGNS[k];
            let lower = (ps - sigma).abs().max((pt - tau).abs()) - tol;
            if filtered && lower > self.best[k].0 {
                continue;
            }
            // d∞(t, p), as `FacetMetric::linf_between`.
            let d = p - *t;
            let linf = (d.dot(self.u).abs() / self.uu).max(d.dot(self.v).abs() / self.vv);
            let cand = (linf, t.distance_squared(p), id);
            if cand < self.best[k] {
                self.best[k] = cand;
            }
        }
    }

    /// The corner vertices found, in [`FacetMetric::corners`] order (`u32::MAX` where nothing
    /// was offered).
    pub fn corners(&self) -> [u32; 4] {
        self.best.map(|b| b.2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// A metric with a tilted, anisotropic rectangle far from the origin.
    fn metric() -> FacetMetric {
        let normal = DVec3::new(0.2, -0.3, 1.0).normalize();
        let u = DVec3::new(1.0, 0.4, 0.0).cross(normal).normalize() * 3.0;
        let v = normal.cross(u).normalize() * 0.5;
        FacetMetric {
            center: DVec3::new(1e3, -2e3, 5e2),
            u,
            v,
            normal,
            corners: crate::metric::NO_CORNERS,
        }
    }

    /// The corners by brute force: for each corner point, the minimum of (d∞, distance², id).
    fn brute_force(m: &FacetMetric, points: &[(DVec3, u32)]) -> [u32; 4] {
        m.corner_points().map(|t| {
            points
                .iter()
                .map(|&(p, id)| (m.linf_between(t, p), t.distance_squared(p), id))
                .min_by(|a, b| a.partial_cmp(b).expect("finite"))
                .map_or(u32::MAX, |b| b.2)
        })
    }

    #[test]
    fn the_search_finds_the_brute_force_corners_in_any_order_and_multiplicity() {
        let m = metric();
        let mut rng = Rng::new(7);
        for round in 0..20 {
            // Points around the rectangle, some of them repeated (a vertex shared by facets),
            // some exactly at a corner point, with ids that do not follow the positions.
            let mut points: Vec<(DVec3, u32)> = (0..200)
                .map(|i| {
                    let (s, t) = (rng.range_f64(-2.5, 2.5), rng.range_f64(-2.5, 2.5));
                    let lift = rng.range_f64(-0.1, 0.1);
                    (
                        m.center + m.u * s + m.v * t + m.normal * lift,
                        7919 * i % 1000,
                    )
                })
                .collect();
            points.push((m.corner_points()[round % 4], 5000 + round as u32));
            let expected = brute_force(&m, &points);
            let mut order: Vec<usize> = (0..points.len()).collect();
            for k in (1..order.len()).rev() {
                order.swap(k, rng.below(k as u64 + 1) as usize);
            }
            let mut search = CornerSearch::new(&m);
            for &k in order.iter().chain(order.iter().step_by(3)) {
                search.offer(points[k].0, points[k].1);
            }
            assert_eq!(search.corners(), expected, "round {round}");
        }
    }

    #[test]
    fn a_ball_that_may_not_improve_holds_no_winner() {
        let m = metric();
        let frame = CoveringFrame::new(&m);
        let mut rng = Rng::new(11);
        let mut search = CornerSearch::new(&m);
        for i in 0..300 {
            let (s, t) = (rng.range_f64(-2.0, 2.0), rng.range_f64(-2.0, 2.0));
            search.offer(m.center + m.u * s + m.v * t, i);
        }
        let before = search.corners();
        let mut skipped = 0;
        for i in 0..2000 {
            let (s, t) = (rng.range_f64(-2.0, 2.0), rng.range_f64(-2.0, 2.0));
            let centre = m.center + m.u * s + m.v * t;
            let radius = rng.range_f64(0.0, 0.3);
            let norm1 = centre.abs().element_sum() + 2.0 * radius;
            if search.may_improve(frame.coords(centre), radius, norm1) {
                continue;
            }
            skipped += 1;
            // No point of the ball would change the corners: offer some to a copy.
            let mut copy = search.clone();
            for k in 0..8 {
                let dir = DVec3::new(rng.range_f64(-1.0, 1.0), rng.range_f64(-1.0, 1.0), 0.3);
                copy.offer(centre + dir.normalize() * radius, 10_000 + 8 * i + k);
            }
            assert_eq!(copy.corners(), before, "ball {i}");
        }
        assert!(
            skipped > 1000,
            "the pre-filter skips most balls ({skipped})"
        );
    }

    #[test]
    fn covering_frame_agrees_with_the_metric_distance() {
        let m = metric();
        let frame = CoveringFrame::new(&m);
        let mut rng = Rng::new(3);
        for _ in 0..1000 {
            let (s, t) = (rng.range_f64(-3.0, 3.0), rng.range_f64(-3.0, 3.0));
            let p = m.center + m.u * s + m.v * t + m.normal * rng.range_f64(-1.0, 1.0);
            let (a, b) = (frame.linf(p), m.linf(p));
            assert!((a - b).abs() <= 1e-12 * b.max(1.0), "{a} vs {b}");
        }
    }
}
