//! The decomposition energy E = E_v + α·E_f (paper §4) and its exact local deltas.
//!
//! Coverage: v(f) = #{g ∈ 𝒢 : f ∈ C(g)} and E_v = Σ_f (v(f) − 1)².
//!
//! Conformity, per vertex w with N_w = {g ∈ 𝒢 : w ∈ V₂(g)} and n = |N_w|:
//! - n = 0: E_f(w) = 0;
//! - n = 1: E_f(w) = ι(w), the isolated-subdomain rule ([`Isolation`]);
//! - n ≥ 2: E_f(w) = κ / C(n, 2) · Σ_{g₁ < g₂} ‖χ_{w,g₁} − χ_{w,g₂}‖ (Φ_{g₁}(χ_{w,g₁}, w)/ḡ₁ + Φ_{g₂}(χ_{w,g₂}, w)/ḡ₂),
//!
//! where χ_{w,g} is g's corner vertex in the quadrant of w's metric coordinates, ḡ = (‖u_g‖ + ‖v_g‖)/2 and
//! Φ_g(p, q) = 4·𝟙[d∞(p, q) ≤ ½]·(½ − |pq·u|/‖u‖²)(½ − |pq·v|/‖v‖²) is 1 at the corner and 0 at L∞ distance ½.
//! The paper sums over g₁ ≠ g₂ (ordered pairs) and divides by C(n, 2), "the number of oriented pairs";
//! κ = 2 is that literal reading, κ = 1 averages unordered pairs.

use super::candidates::DecompositionInput;
use crate::metric::FacetMetric;
use glam::DVec3;

/// The isolated-subdomain rule: E_f(w) when exactly one placed generator covers w.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Isolation {
    /// ι(w) = 1 where w lies in a corner zone of its lone generator (Φ > 0), 0 elsewhere. The
    /// default: applied at every vertex, the rule makes the first addition cost about as much as it
    /// gains and the greedy stalls (`notes/algorithm.md` §3.7), contrary to the paper's behaviour.
    #[default]
    CornerZones,
    /// ι(w) = 1 at every vertex covered by one generator only (the most literal reading).
    AllVertices,
    /// No isolation penalty.
    Off,
}

/// Parameters of the energy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergyParams {
    /// α, the weight of conformity against coverage. Default 0.5 (the paper's).
    pub alpha: f64,
    /// κ, the pair normalisation (2: the paper's literal ordered-pair sum over C(n, 2)).
    pub kappa: f64,
    /// The isolated-subdomain rule.
    pub isolation: Isolation,
}

impl Default for EnergyParams {
    fn default() -> Self {
        EnergyParams {
            alpha: 0.5,
            kappa: 2.0,
            isolation: Isolation::CornerZones,
        }
    }
}

/// What a candidate's view of a vertex needs of its metric, precomputed once per candidate: Γ,
/// u and v, 1/‖u‖², 1/‖v‖², 1/ḡ with ḡ = (‖u‖ + ‖v‖)/2, and its corner positions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CornerFrame {
    center: DVec3,
    u: DVec3,
    v: DVec3,
    inv_u2: f64,
    inv_v2: f64,
    inv_gbar: f64,
    /// The positions of the corner vertices, in [`FacetMetric::corners`] order (−−, +−, ++, −+).
    pub corners: [DVec3; 4],
}

impl CornerFrame {
    /// The frame of metric `m` with the corner vertices `corners` (m's own, or found over the
    /// candidate's covering set when the metric stage deferred them) on the mesh of `input`.
    pub fn new(input: &DecompositionInput<'_>, m: &FacetMetric, corners: [u32; 4]) -> Self {
        CornerFrame {
            center: m.center,
            u: m.u,
            v: m.v,
            inv_u2: 1.0 / m.u.length_squared(),
            inv_v2: 1.0 / m.v.length_squared(),
            inv_gbar: 2.0 / (m.u.length() + m.v.length()),
            corners: corners.map(|c| input.positions[c as usize]),
        }
    }

    /// The corner in the quadrant of p's metric coordinates (the signs of Γp·u and Γp·v), as an
    /// index into `corners`.
    #[inline]
    pub fn quadrant(&self, p: DVec3) -> usize {
        let d = p - self.center;
        match (d.dot(self.u) >= 0.0, d.dot(self.v) >= 0.0) {
            (false, false) => 0,
            (true, false) => 1,
            (true, true) => 2,
            (false, true) => 3,
        }
    }

    /// Φ(χ, p)/ḡ, with Φ(χ, p) = 4·(½ − |s|)(½ − |t|) inside the L∞ ball of radius ½ around the
    /// corner χ (s, t: the metric coordinates of p − χ) and 0 outside.
    #[inline]
    pub fn weight(&self, corner: DVec3, p: DVec3) -> f64 {
        let d = p - corner;
        let s = d.dot(self.u).abs() * self.inv_u2;
        let t = d.dot(self.v).abs() * self.inv_v2;
        if s <= 0.5 && t <= 0.5 {
            4.0 * (0.5 - s) * (0.5 - t) * self.inv_gbar
        } else {
            0.0
        }
    }

    /// The view of the vertex at `p` by generator `generator` with this frame.
    #[inline]
    pub fn view(&self, generator: u32, p: DVec3) -> CornerView {
        let corner = self.corners[self.quadrant(p)];
        CornerView {
            generator,
            corner,
            weight: self.weight(corner, p),
        }
    }
}

/// What the conformity of one vertex needs of one covering generator: cached per (vertex, placed
/// generator) while the generator stays placed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerView {
    /// The candidate (or any id the caller uses for the generator).
    pub generator: u32,
    /// χ_{w,g}: its corner vertex position in w's quadrant.
    pub corner: DVec3,
    /// Φ_g(χ_{w,g}, w) / ḡ.
    pub weight: f64,
}

impl CornerView {
    /// Φ > 0: the vertex lies in the generator's corner zone.
    pub fn in_zone(&self) -> bool {
        self.weight > 0.0
    }
}

/// One unordered pair's term ‖χ₁ − χ₂‖ (Φ₁/ḡ₁ + Φ₂/ḡ₂).
///
/// Branch-free: the weights are ≥ 0 and the distance finite, so a zero weight sum gives +0.0
/// exactly, as a test would; the branch it replaces was unpredictable (most views have weight 0).
#[inline]
pub fn pair_term(a: &CornerView, b: &CornerView) -> f64 {
    a.corner.distance(b.corner) * (a.weight + b.weight)
}

impl EnergyParams {
    /// E_f(w) from the number n of covering generators, the pair sum P = Σ_{pairs} term and, for
    /// n = 1, the lone generator's view.
    pub fn vertex_energy_from(&self, n: usize, pair_sum: f64, lone: Option<&CornerView>) -> f64 {
        match n {
            0 => 0.0,
            1 => match self.isolation {
                Isolation::Off => 0.0,
                Isolation::AllVertices => 1.0,
                Isolation::CornerZones => {
                    if lone.is_some_and(CornerView::in_zone) {
                        1.0
                    } else {
                        0.0
                    }
                }
            },
            _ => {
                let n = n as f64;
                self.kappa * pair_sum / (n * (n - 1.0) / 2.0)
            }
        }
    }
}

/// E_f(w) from scratch for the generators (given as (id, frame)) covering vertex `w`.
pub fn vertex_energy(
    input: &DecompositionInput<'_>,
    params: &EnergyParams,
    w: u32,
    covering: &[(u32, &CornerFrame)],
) -> f64 {
    let p = input.positions[w as usize];
    let views: Vec<CornerView> = covering
        .iter()
        .map(|&(id, frame)| frame.view(id, p))
        .collect();
    let mut sum = 0.0;
    for i in 0..views.len() {
        for j in i + 1..views.len() {
            sum += pair_term(&views[i], &views[j]);
        }
    }
    params.vertex_energy_from(views.len(), sum, views.first())
}
