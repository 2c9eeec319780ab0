//! What a vertex edit can change in the decomposition's candidates (`notes/algorithm.md` §7).
//!
//! A facet g's construction flood reads: its own geometry and metric 𝓜_g, the geometry of the
//! facets it tests (C(g), and F₂(g) for a representative, with their edge neighbours, which it
//! tests and rejects), the positions of V₂(g), the metrics of C(g) (for the merge of bit-identical
//! metrics into one candidate), and the positions of 𝓜_g's corner vertices (its view of a vertex).
//! If none of those changed, C(g), V₂(g), its representative and its candidate's corner frame are
//! what they were: an edit re-floods only the facets for which one of them may have changed
//! (`reflood_set`).
//!
//! The geometric test is exact in the sense that matters. A flood can only change where it first
//! tests a facet whose geometry changed (every facet accepted before that is unchanged, so accepted
//! as before, and so is the order), and every tested facet is accepted or shares an edge with an
//! accepted facet of the old flood. So some vertex of that changed facet, at its old position, is a
//! vertex of an accepted facet: it lies in g's flood extent ([`Candidates::extent`], the box of
//! every vertex of the accepted facets, kept from the construction) and in the box of the edited
//! facets' old and new vertex positions. Facets whose extent meets no such box keep their flood.

use super::candidates::{Candidates, DecompositionInput, outward_aabb};
use crate::decomposition::blockset::SpatialOrder;
use glam::DVec3;
use obvhs::aabb::Aabb;
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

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

/// The facets whose construction flood (C, V₂, representative) or candidate frame an edit may
/// have changed, sorted: with `candidates` built before the edit (with every facet's extent, as
/// [`super::CandidateSelection::All`] builds them) and `input` after it,
/// - the facets whose metric changed, and those whose representative's metric did;
/// - the facets whose metric has a Γ bit-identical to a changed metric's (they may merge with it);
/// - the facets whose flood extent meets a box of the edited facets' vertices, old and new;
/// - the facets whose metric has a moved corner vertex;
/// - every facet of a candidate that has one of the above (its candidate is rebuilt whole).
pub(crate) fn reflood_set(
    candidates: &Candidates,
    input: &DecompositionInput<'_>,
    edit: &SurfaceEdit,
) -> Vec<u32> {
    let n = input.geometry.len();
    let nv = input.positions.len();
    assert_eq!(candidates.extent.len(), n, "every facet's flood extent");
    let mut metric_changed = vec![false; n];
    for &f in &edit.metrics {
        metric_changed[f as usize] = true;
    }
    let mut moved = vec![false; nv];
    for &(v, _) in &edit.moved {
        moved[v as usize] = true;
    }
    let old_position: HashMap<u32, DVec3> = edit.moved.iter().copied().collect();
    let boxes = edit_boxes(input, &old_position, &edit.geometry);
    let changed_centers: HashSet<[u64; 3]> = edit
        .metrics
        .iter()
        .map(|&f| {
            input.metrics[f as usize]
                .center
                .to_array()
                .map(f64::to_bits)
        })
        .collect();
    let direct: Vec<bool> = (0..n)
        .into_par_iter()
        .map(|g| {
            let m = &input.metrics[g];
            let rep = candidates.list[candidates.of_facet[g] as usize].facet;
            let extent = &candidates.extent[g];
            metric_changed[g]
                || metric_changed[rep as usize]
                // Deferred corners are vertices of C(g)'s facets, inside the extent tested below.
                || (m.has_corners() && m.corners.iter().any(|&c| moved[c as usize]))
                || changed_centers.contains(&m.center.to_array().map(f64::to_bits))
                || boxes.iter().any(|b| b.intersect_aabb(extent))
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

/// Boxes (f32, rounded outward) around the vertices, at their old and new positions, of the
/// edited facets, [`BOX_FACETS`] facets each, grouped along a Morton order of their centroids so
/// that each box stays small.
fn edit_boxes(
    input: &DecompositionInput<'_>,
    old_position: &HashMap<u32, DVec3>,
    edited: &[u32],
) -> Vec<Aabb> {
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
                    let now = input.positions[v as usize];
                    for p in [now, old_position.get(&v).copied().unwrap_or(now)] {
                        lo = lo.min(p);
                        hi = hi.max(p);
                    }
                }
            }
            outward_aabb(lo, hi)
        })
        .collect()
}
