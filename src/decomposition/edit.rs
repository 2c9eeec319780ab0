//! What a vertex edit can change in the decomposition's candidates (`notes/algorithm.md` §7).
//!
//! A facet g's construction flood reads: its own geometry and metric 𝓜_g, the geometry of the
//! facets of F₂(g) (which contains C(g)) and of their edge neighbours ∂F₂(g) (the facets the flood
//! tests and rejects), the positions of V₂(g), the metrics of C(g) (for the merge of bit-identical
//! metrics into one candidate), and the positions of 𝓜_g's corner vertices (its view of a vertex).
//! If none of those changed, C(g), V₂(g), its representative and its candidate's corner frame are
//! what they were: an edit re-floods only the facets for which one of them may have changed
//! ([`reflood_set`]).
//!
//! The geometric test is conservative and exact in the sense that matters: F₂(g) ⊂ the prism
//! {p : |Γp·û| ≤ 2‖u‖, |Γp·v̂| ≤ 2‖v‖} (û, v̂ unit) in the centroids, and every vertex of a facet of
//! F₂(g) ∪ ∂F₂(g) lies within δ = the longest edge of the mesh (before or after the edit) of a
//! centroid of F₂(g). A flood can only change where it first meets a facet whose geometry changed
//! (every earlier accepted facet is unchanged, so accepted as before), and that facet lies in the
//! old F₂(g) ∪ ∂F₂(g) or, if the flood grew, is adjacent to an unchanged accepted facet: either
//! way one of its vertices (at its old or new position) lies in the prism dilated by δ.

use super::candidates::{Candidates, DecompositionInput};
use crate::decomposition::blockset::SpatialOrder;
use glam::DVec3;
use rayon::prelude::*;
use std::collections::HashSet;

/// What an edit of the surface changed, as the decomposition needs it to bound what it redoes.
/// The topology (facets, vertices, adjacency) is unchanged.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SurfaceEdit {
    /// Facets whose geometry (normal, centroid or area) changed.
    pub geometry: Vec<u32>,
    /// Facets whose metric changed.
    pub metrics: Vec<u32>,
    /// Moved vertices, each with its position before the edit.
    pub moved: Vec<(u32, DVec3)>,
}

/// Facets per box of the edited region (consecutive in a Morton order of their centroids).
const BOX_FACETS: usize = 32;

/// An axis-aligned box of the edited region: the vertices of some edited facets, at their
/// positions before and after the edit.
#[derive(Clone, Copy, Debug)]
struct EditBox {
    center: DVec3,
    half: DVec3,
}

/// The facets whose construction flood (C, V₂, representative) or candidate frame an edit may
/// have changed, sorted: with `candidates` built before the edit and `input` after it,
/// - the facets whose metric changed, and those whose representative's metric did;
/// - the facets with a metric bit-identical in Γ to a changed metric (they may merge with it);
/// - the facets whose dilated prism (module doc) meets a box of the edited region;
/// - the facets whose metric has a moved corner vertex;
/// - every facet of a candidate that has one of the above (its candidate is rebuilt whole).
pub fn reflood_set(
    candidates: &Candidates,
    input: &DecompositionInput<'_>,
    edit: &SurfaceEdit,
) -> Vec<u32> {
    let n = input.geometry.len();
    let nv = input.positions.len();
    let mut metric_changed = vec![false; n];
    for &f in &edit.metrics {
        metric_changed[f as usize] = true;
    }
    let mut moved = vec![false; nv];
    let mut old_position = input.positions.to_vec();
    for &(v, p) in &edit.moved {
        moved[v as usize] = true;
        old_position[v as usize] = p;
    }
    // δ: the longest edge before or after the edit.
    let longest = |positions: &[DVec3]| {
        input
            .triangles
            .par_iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                a.distance_squared(b)
                    .max(b.distance_squared(c))
                    .max(c.distance_squared(a))
            })
            .reduce(|| 0.0, f64::max)
            .sqrt()
    };
    let delta = if edit.moved.is_empty() {
        longest(input.positions)
    } else {
        longest(input.positions).max(longest(&old_position))
    };
    let boxes = edit_boxes(input, &old_position, &edit.geometry);
    let changed_centers: HashSet<[u64; 3]> = edit
        .metrics
        .iter()
        .map(|&f| input.metrics[f as usize].center.to_array().map(f64::to_bits))
        .collect();
    let direct: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|g| {
            let m = &input.metrics[g];
            let rep = candidates.list[candidates.of_facet[g] as usize].facet;
            metric_changed[g]
                || metric_changed[rep as usize]
                || m.corners.iter().any(|&c| moved[c as usize])
                || changed_centers.contains(&m.center.to_array().map(f64::to_bits))
                || boxes.iter().any(|b| dilated_prism_meets(m, delta, b))
        })
        .collect();
    let mut affected = vec![false; candidates.len()];
    for (g, &d) in direct.iter().enumerate() {
        if d {
            affected[candidates.of_facet[g] as usize] = true;
        }
    }
    (0..n as u32)
        .filter(|&g| affected[candidates.of_facet[g as usize] as usize])
        .collect()
}

/// Boxes around the vertices (old and new positions) of the edited facets, [`BOX_FACETS`] facets
/// each, grouped along a Morton order of their centroids so that each box stays small.
fn edit_boxes(
    input: &DecompositionInput<'_>,
    old_position: &[DVec3],
    edited: &[u32],
) -> Vec<EditBox> {
    if edited.is_empty() {
        return Vec::new();
    }
    let order = SpatialOrder::morton(edited.iter().map(|&f| input.geometry[f as usize].centroid));
    let sorted: Vec<u32> = (0..edited.len() as u32)
        .map(|r| edited[order.element(r) as usize])
        .collect();
    sorted
        .chunks(BOX_FACETS)
        .map(|chunk| {
            let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
            for &f in chunk {
                for v in input.triangles[f as usize] {
                    for p in [input.positions[v as usize], old_position[v as usize]] {
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                }
            }
            EditBox {
                center: 0.5 * (lo + hi),
                half: 0.5 * (hi - lo),
            }
        })
        .collect()
}

/// Whether box `b` meets the prism {p : |Γp·û| ≤ 2‖u‖ + δ, |Γp·v̂| ≤ 2‖v‖ + δ} of metric `m`
/// (separating axes û and v̂; a relative slack of 10⁻⁹ covers the floods' rounding).
fn dilated_prism_meets(m: &crate::metric::FacetMetric, delta: f64, b: &EditBox) -> bool {
    [m.u, m.v].iter().all(|axis| {
        let len = axis.length();
        let dir = *axis / len;
        let offset = (b.center - m.center).dot(dir).abs();
        offset - dir.abs().dot(b.half) <= (2.0 * len + delta) * (1.0 + 1e-9)
    })
}
