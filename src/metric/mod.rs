//! The anisotropic rectangular metric 𝓜_{f,ε} of every facet (paper §3).
//!
//! For a facet f:
//! 1. the ε-tolerance region B(f, ε): the facets edge-connected to f whose normal is within ε of n_f
//!    (`tolerance_region`);
//! 2. n̄, the area-weighted average normal of B(f), and the plane ⟂ n̄ through c(f);
//! 3. the largest rectangle inside the projection of B(f) that contains Π(c(f)), over all
//!    orientations ([`largest_rect`]);
//! 4. its centre Γ(f), half-axis vectors u, v (‖u‖ ≥ ‖v‖, u × v ∥ n̄) and the four corner vertices.
//!
//! A facet's metric is a pure function of the mesh, ε and f: facets whose tolerance regions coincide
//! share the flood (the exact reuse certificate of `notes/algorithm.md` §1.2), but every shared
//! quantity is computed from the region *as a set* (exact, order-free sums; canonical boundary loops;
//! a canonical projection origin), so the result is bit-identical whatever the thread count, the
//! processing order or whether the region was shared.
//!
//! On smooth surfaces, where the certificate rarely applies, a large region B(f) also seeds a
//! normal-cell sandwich (§1.3): the facets g within δ_c = ε/8 of n_f inside the certified core
//! C⁻ ⊆ B(g) get B(g) exactly by growing the core through a thin band with g's own predicate, which
//! visits the core's rim and the band instead of all of B(g). `tests/metric.rs` checks that such
//! shared metrics equal the per-facet reference bit for bit (when this scheme landed, the metrics of
//! rocker-arm, fandisk, elephant and amo hashed identically to the plain floods' as well).

mod compute;
pub mod corners;
pub mod dirty;
pub mod largest_rect;
pub mod simplify;
mod tolerance_region;

pub use compute::{
    MetricInput, MetricStats, compute_facet_metric, compute_metrics, compute_metrics_of,
};
pub use dirty::{metric_dirty_set, regions_meeting};
pub use largest_rect::{OrientedRect, RectSearch, Segment2};

use glam::{DVec2, DVec3};

/// The anisotropic rectangular metric of one facet: a rectangle with centre Γ and half-axis vectors
/// u, v in the plane ⟂ n̄, and its corner vertices.
///
/// The L∞ distance of a point p in this metric is
/// d∞(p, Γ) = max(|Γp · u| / ‖u‖², |Γp · v| / ‖v‖²), so the rectangle is the unit ball d∞ ≤ 1.
#[derive(Clone, Copy, Debug, Default, PartialEq, bevy_ecs::component::Component)]
pub struct FacetMetric {
    /// Γ(f): the rectangle centre, in the plane ⟂ n̄ through c(f) (in general not inside f).
    pub center: DVec3,
    /// Half-axis vector along the long side: ‖u‖ ≥ ‖v‖.
    pub u: DVec3,
    /// Half-axis vector along the short side, with u × v pointing along n̄.
    pub v: DVec3,
    /// n̄: the area-weighted average unit normal of the tolerance region.
    pub normal: DVec3,
    /// Corner vertices: the vertices of the covering set's facets nearest (d∞, then Euclidean, then
    /// smaller id) to Γ − u − v, Γ + u − v, Γ + u + v and Γ − u + v, in that (counter-clockwise) order
    /// ([`corners`]); [`NO_CORNERS`] when the metric stage deferred them.
    pub corners: [u32; 4],
}

impl FacetMetric {
    /// Metric coordinates (s, t) = (Γp · u / ‖u‖², Γp · v / ‖v‖²) of `p`; the corners are (±1, ±1).
    pub fn local(&self, p: DVec3) -> DVec2 {
        let d = p - self.center;
        DVec2::new(
            d.dot(self.u) / self.u.length_squared(),
            d.dot(self.v) / self.v.length_squared(),
        )
    }

    /// d∞(p, Γ) in this metric.
    pub fn linf(&self, p: DVec3) -> f64 {
        let s = self.local(p);
        s.x.abs().max(s.y.abs())
    }

    /// d∞(q, p) in this metric, between any two points.
    pub fn linf_between(&self, p: DVec3, q: DVec3) -> f64 {
        let d = q - p;
        (d.dot(self.u).abs() / self.u.length_squared())
            .max(d.dot(self.v).abs() / self.v.length_squared())
    }

    /// The corner points Γ ± u ± v, in the order of [`FacetMetric::corners`].
    pub fn corner_points(&self) -> [DVec3; 4] {
        let (c, u, v) = (self.center, self.u, self.v);
        [c - u - v, c + u - v, c + u + v, c - u + v]
    }

    /// Whether the corner vertices are set (not [`NO_CORNERS`]).
    pub fn has_corners(&self) -> bool {
        self.corners != NO_CORNERS
    }

    /// Aspect ratio ‖u‖ / ‖v‖ ≥ 1.
    pub fn aspect_ratio(&self) -> f64 {
        self.u.length() / self.v.length()
    }

    /// Rectangle area 4‖u‖‖v‖.
    pub fn area(&self) -> f64 {
        4.0 * self.u.length() * self.v.length()
    }
}

/// Parameters of the metric stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MetricParams {
    /// ε, the normal-deviation tolerance in degrees, in (0, 90). Default 15.
    pub epsilon_deg: f64,
    /// The orientation search of the largest rectangle.
    pub search: RectSearch,
    /// Whether the corner vertices are computed here or left to whoever needs them.
    pub corner_vertices: CornerVertices,
}

/// Which facets the metric stage computes the corner vertices of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum CornerVertices {
    /// Every facet's: the metric as the paper defines it.
    #[default]
    Computed,
    /// None: [`FacetMetric::corners`] is [`NO_CORNERS`], and whoever needs a facet's corners finds
    /// them over its covering set with [`corners::CornerSearch`], with the same result. The
    /// decomposition does so for its candidates only, which saves the metric stage's covering
    /// floods (decision 0020).
    Deferred,
}

/// [`FacetMetric::corners`] of a metric whose corners were deferred ([`CornerVertices::Deferred`]).
pub const NO_CORNERS: [u32; 4] = [u32::MAX; 4];

/// Decides `q ≤ bound` for a quotient q = x / y from `m`, x times the rounded reciprocal of y:
/// for a normal reciprocal m is within a relative 3·2⁻⁵³ of q, so outside a band of 10⁻¹² around
/// `bound` the answer is m's (`Some`); inside it (`None`) the caller computes the quotient. NaN
/// gives `None`. Used where the ε-net compares d∞ against a tolerance without dividing.
#[inline]
pub(crate) fn reciprocal_decides(m: f64, bound: f64) -> Option<bool> {
    if m < bound * (1.0 - 1e-12) {
        Some(true)
    } else if m > bound * (1.0 + 1e-12) {
        Some(false)
    } else {
        None
    }
}

impl Default for MetricParams {
    fn default() -> Self {
        MetricParams {
            epsilon_deg: 15.0,
            search: RectSearch::default(),
            corner_vertices: CornerVertices::default(),
        }
    }
}

/// ε outside (0°, 90°): the tolerance region would be empty or reach back-facing sheets.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("epsilon must lie strictly between 0 and 90 degrees, got {0}")]
pub struct InvalidEpsilon(pub f64);

impl MetricParams {
    /// Checks ε ∈ (0, 90).
    pub fn validate(&self) -> Result<(), InvalidEpsilon> {
        if self.epsilon_deg > 0.0 && self.epsilon_deg < 90.0 {
            Ok(())
        } else {
            Err(InvalidEpsilon(self.epsilon_deg))
        }
    }

    /// cos ε: the one threshold every tolerance test shares (`n_g · n_f ≥ cos ε`).
    pub fn cos_epsilon(&self) -> f64 {
        self.epsilon_deg.to_radians().cos()
    }
}
