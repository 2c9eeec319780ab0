//! Metrics of the orphan area: a second round for facets no generator covers.
//!
//! The greedy can stop with orphans (v(f) = 0) that no candidate can take without an overlap at
//! least as large: on an L-shaped planar face the largest rectangle containing an arm facet's
//! centroid reaches into the part already covered, so every candidate of the arm covers as many
//! covered facets as orphans and ΔE_v ≥ 0 (the built-in CAD part: 736 such facets, their best
//! additions have ΔE_v = 0 and ΔE_f > 0). [`orphan_metrics`] recomputes the metric of each orphan
//! facet on the submesh of the orphans alone, so that its tolerance region and rectangle stay
//! inside the uncovered area; a warm greedy ([`super::Greedy::warm`]) over these metrics can then
//! cover the orphans without overlaps. This is an extension of the paper (its metric is defined on
//! the whole surface); the facets that keep their metric are untouched.

use crate::TriMesh;
use crate::components::FacetGeometry;
use crate::decomposition::DecompositionInput;
use crate::metric::{CornerVertices, FacetMetric, MetricInput, MetricParams, compute_metrics};
use crate::topology::Topology;

/// The metric of every orphan facet (`coverage[f] == 0`) computed on the submesh of the orphan
/// facets (their normals as in `input`, their vertices at the same positions), with corner vertex
/// ids mapped back to the whole mesh. Sorted by facet id; empty when there is no orphan.
///
/// With `planar_within_deg = Some(t)`, only the orphans of planar patches are recomputed:
/// edge-connected orphan facets within t degrees of their patch's first normal, at least
/// [`MIN_PATCH`] of them. Those are the planar faces of CAD parts, where the round pays, and not
/// the curved bands between covered patches, where it does not (decision 0005).
pub fn orphan_metrics(
    input: &DecompositionInput<'_>,
    coverage: &[u32],
    params: &MetricParams,
    planar_within_deg: Option<f64>,
) -> Vec<(u32, FacetMetric)> {
    let mut orphans: Vec<u32> = (0..coverage.len() as u32)
        .filter(|&f| coverage[f as usize] == 0)
        .collect();
    if let Some(t) = planar_within_deg {
        orphans = planar_components(input, coverage, t.to_radians().cos());
    }
    if orphans.is_empty() {
        return Vec::new();
    }
    let mut local = vec![u32::MAX; input.positions.len()];
    let mut global = Vec::new();
    let triangles: Vec<[u32; 3]> = orphans
        .iter()
        .map(|&f| {
            input.triangles[f as usize].map(|v| {
                if local[v as usize] == u32::MAX {
                    local[v as usize] = global.len() as u32;
                    global.push(v);
                }
                local[v as usize]
            })
        })
        .collect();
    let sub = TriMesh {
        positions: global
            .iter()
            .map(|&v| input.positions[v as usize])
            .collect(),
        triangles,
    };
    let topology = Topology::new(&sub);
    let geometry: Vec<FacetGeometry> = orphans
        .iter()
        .map(|&f| input.geometry[f as usize])
        .collect();
    let metric_input = MetricInput::new(&sub.positions, &sub.triangles, &geometry, &topology);
    let mut metrics = vec![FacetMetric::default(); orphans.len()];
    // Their corners are the sub-mesh's: computed here, whatever the caller defers.
    let params = MetricParams {
        corner_vertices: CornerVertices::Computed,
        ..*params
    };
    compute_metrics(&metric_input, &params, &mut metrics, &|_| {});
    orphans
        .into_iter()
        .zip(metrics)
        .map(|(f, mut m)| {
            m.corners = m.corners.map(|v| global[v as usize]);
            (f, m)
        })
        .collect()
}

/// The orphan facets of the planar orphan patches: edge-connected sets of orphan facets whose
/// normals lie within the angle of cosine `cos_t` of the patch's first (smallest) facet, grown
/// greedily in id order; patches of fewer than [`MIN_PATCH`] facets are left out. Sorted.
fn planar_components(input: &DecompositionInput<'_>, coverage: &[u32], cos_t: f64) -> Vec<u32> {
    let n = coverage.len();
    let mut seen = vec![false; n];
    let mut keep = Vec::new();
    let mut patch = Vec::new();
    for seed in 0..n {
        if coverage[seed] != 0 || seen[seed] {
            continue;
        }
        let n0 = input.geometry[seed].normal;
        patch.clear();
        seen[seed] = true;
        let mut stack = vec![seed as u32];
        while let Some(h) = stack.pop() {
            patch.push(h);
            for &k in &input.topology.neighbors[h as usize] {
                if k != crate::topology::NO_FACET
                    && coverage[k as usize] == 0
                    && !seen[k as usize]
                    && input.geometry[k as usize].normal.dot(n0) >= cos_t
                {
                    seen[k as usize] = true;
                    stack.push(k);
                }
            }
        }
        if patch.len() >= MIN_PATCH {
            keep.extend_from_slice(&patch);
        }
    }
    keep.sort_unstable();
    keep
}

/// Planar orphan patches smaller than this keep their own metric: a handful of facets makes a
/// polygon of its own either way.
pub const MIN_PATCH: usize = 16;
