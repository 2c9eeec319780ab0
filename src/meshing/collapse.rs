//! Short-edge collapse (paper §5, "local operators"; `notes/algorithm.md` §4.4).
//!
//! The length of a polygon edge (a, b) in the local metric is
//! ℓ(a, b) = max over its polygons P of max(|ab·u_P| / ‖u_P‖², |ab·v_P| / ‖v_P‖²), with 𝓜_P the
//! metric of P's generator: the metric unit is the rectangle's half-side, so β = 0.25 is an eighth
//! of a side, and taking the maximum over both sides collapses an edge only if it is short in both
//! metrics. Edges with ℓ < β are collapsed by increasing ℓ (a lazy heap re-keyed after each
//! collapse); the removed endpoint merges into the kept one, which keeps its position (a vertex of
//! the input surface).
//!
//! The kept endpoint is, in order: the locked one (a mesh-boundary corner), the one on the mesh
//! boundary, the one that is a corner vertex of more of its polygons' metrics, the one in more
//! polygons, the smaller id. A collapse is rejected when
//! - both endpoints are locked, or both lie on the mesh boundary but the edge does not;
//! - a polygon would fall below three vertices;
//! - a polygon holds both endpoints without the edge (the link condition);
//! - a directed edge would appear twice (an edge in more than two polygons or an orientation clash);
//! - a changed polygon's Newell normal would vanish or turn by 90° or more (a flip);
//! - the largest normal deviation of a changed polygon's facets would exceed max(ε, what it was).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::DVec3;

use super::OrdF64;
use crate::PolyMesh;
use crate::components::FacetGeometry;
use crate::metric::FacetMetric;
use crate::polymesh::newell_normal;

/// What the collapse reads besides the mesh.
#[derive(Clone, Copy, Debug)]
pub struct CollapseInput<'a> {
    /// The metric of each polygon's generator.
    pub polygon_metric: &'a [FacetMetric],
    /// The input vertex of each output vertex (to recognise metric corner vertices).
    pub mesh_vertex: &'a [u32],
    /// Output vertices on the mesh boundary.
    pub on_boundary: &'a [bool],
    /// Output vertices that must not move.
    pub locked: &'a [bool],
    /// The input facets of each polygon (CSR offsets and ids), for the deviation check.
    pub facet_offsets: &'a [u32],
    /// See [`CollapseInput::facet_offsets`].
    pub facet_ids: &'a [u32],
    /// Input facet geometry.
    pub geometry: &'a [FacetGeometry],
    /// cos ε.
    pub cos_epsilon: f64,
}

/// What the collapse did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct CollapseStats {
    /// Edges shorter than β at the start.
    pub short_edges: usize,
    /// Collapses applied.
    pub collapsed: usize,
    /// Collapses rejected by a validity rule.
    pub rejected: usize,
}

/// The result: the collapsed mesh and, for each of its vertices, the output vertex it was.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Collapsed {
    /// The mesh after collapse, unused vertices removed; polygon ids are unchanged.
    pub mesh: PolyMesh,
    /// The pre-collapse vertex of each remaining vertex.
    pub kept: Vec<u32>,
    /// What was done.
    pub stats: CollapseStats,
}

/// ℓ(a, b) over the polygons holding the edge.
fn edge_length(mesh: &PolyMesh, input: &CollapseInput<'_>, polys: &[u32], a: u32, b: u32) -> f64 {
    let d = mesh.positions[b as usize] - mesh.positions[a as usize];
    polys
        .iter()
        .filter(|&&p| has_edge(&mesh.polygons[p as usize], a, b))
        .map(|&p| input.polygon_metric[p as usize].linf_between(DVec3::ZERO, d))
        .fold(0.0, f64::max)
}

/// Whether `a` and `b` are consecutive (in either order) in `polygon`.
fn has_edge(polygon: &[u32], a: u32, b: u32) -> bool {
    let n = polygon.len();
    (0..n).any(|i| {
        let (x, y) = (polygon[i], polygon[(i + 1) % n]);
        (x == a && y == b) || (x == b && y == a)
    })
}

/// Collapses the edges of `mesh` shorter than `beta` in the local metric.
pub fn collapse_short_edges(mesh: &PolyMesh, input: &CollapseInput<'_>, beta: f64) -> Collapsed {
    let mut mesh = mesh.clone();
    let nv = mesh.positions.len();
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); nv];
    for (p, poly) in mesh.polygons.iter().enumerate() {
        for &v in poly {
            incident[v as usize].push(p as u32);
        }
    }
    let mut stats = CollapseStats::default();
    let mut heap: BinaryHeap<Reverse<(OrdF64, u32, u32)>> = BinaryHeap::new();
    let push_edges_of = |mesh: &PolyMesh,
                         incident: &[Vec<u32>],
                         heap: &mut BinaryHeap<Reverse<(OrdF64, u32, u32)>>,
                         v: u32| {
        let mut seen: Vec<u32> = Vec::new();
        for &p in &incident[v as usize] {
            let poly = &mesh.polygons[p as usize];
            let n = poly.len();
            for i in 0..n {
                if poly[i] == v {
                    for w in [poly[(i + 1) % n], poly[(i + n - 1) % n]] {
                        if !seen.contains(&w) {
                            seen.push(w);
                            let l = edge_length(mesh, input, &incident[v as usize], v, w);
                            if l < beta {
                                heap.push(Reverse((OrdF64(l), v.min(w), v.max(w))));
                            }
                        }
                    }
                }
            }
        }
    };
    for v in 0..nv as u32 {
        push_edges_of(&mesh, &incident, &mut heap, v);
    }
    heap = {
        let mut v: Vec<_> = heap.into_vec();
        v.sort_unstable();
        v.dedup();
        stats.short_edges = v.len();
        v.into()
    };
    let mut alive = vec![true; nv];
    while let Some(Reverse((OrdF64(l), a, b))) = heap.pop() {
        if !alive[a as usize] || !alive[b as usize] {
            continue;
        }
        let exists = incident[a as usize]
            .iter()
            .any(|&p| has_edge(&mesh.polygons[p as usize], a, b));
        if !exists {
            continue;
        }
        let current = edge_length(&mesh, input, &incident[a as usize], a, b);
        if current != l {
            if current < beta {
                heap.push(Reverse((OrdF64(current), a, b)));
            }
            continue;
        }
        match try_collapse(&mut mesh, input, &mut incident, a, b) {
            Some(kept) => {
                let removed = if kept == a { b } else { a };
                alive[removed as usize] = false;
                stats.collapsed += 1;
                push_edges_of(&mesh, &incident, &mut heap, kept);
            }
            None => stats.rejected += 1,
        }
    }
    // Drop unused vertices.
    let mut index = vec![u32::MAX; nv];
    let mut kept = Vec::new();
    for v in 0..nv {
        if alive[v] && !incident[v].is_empty() {
            index[v] = kept.len() as u32;
            kept.push(v as u32);
        }
    }
    let positions = kept.iter().map(|&v| mesh.positions[v as usize]).collect();
    let polygons = mesh
        .polygons
        .iter()
        .map(|poly| poly.iter().map(|&v| index[v as usize]).collect())
        .collect();
    Collapsed {
        mesh: PolyMesh {
            positions,
            polygons,
        },
        kept,
        stats,
    }
}

/// How many of `v`'s polygons have v's input vertex as a corner vertex of their metric.
fn corner_votes(input: &CollapseInput<'_>, incident: &[Vec<u32>], v: u32) -> usize {
    let mv = input.mesh_vertex[v as usize];
    incident[v as usize]
        .iter()
        .filter(|&&p| input.polygon_metric[p as usize].corners.contains(&mv))
        .count()
}

/// Largest deviation (as a cosine: the smallest n_f · n) of polygon `p`'s facets against `n`.
fn min_cos(input: &CollapseInput<'_>, p: u32, n: DVec3) -> f64 {
    let lo = input.facet_offsets[p as usize] as usize;
    let hi = input.facet_offsets[p as usize + 1] as usize;
    input.facet_ids[lo..hi]
        .iter()
        .map(|&f| input.geometry[f as usize].normal.dot(n))
        .fold(1.0, f64::min)
}

/// Collapses edge (a, b) if every rule allows it; returns the kept vertex.
fn try_collapse(
    mesh: &mut PolyMesh,
    input: &CollapseInput<'_>,
    incident: &mut [Vec<u32>],
    a: u32,
    b: u32,
) -> Option<u32> {
    let (la, lb) = (input.locked[a as usize], input.locked[b as usize]);
    let (ba, bb) = (input.on_boundary[a as usize], input.on_boundary[b as usize]);
    let edge_polys: Vec<u32> = incident[a as usize]
        .iter()
        .copied()
        .filter(|&p| has_edge(&mesh.polygons[p as usize], a, b))
        .collect();
    if la && lb || (ba && bb && edge_polys.len() != 1) {
        return None;
    }
    let rank = |v: u32| {
        (
            input.locked[v as usize],
            input.on_boundary[v as usize],
            corner_votes(input, incident, v),
            incident[v as usize].len(),
            Reverse(v),
        )
    };
    let (keep, gone) = if rank(a) >= rank(b) { (a, b) } else { (b, a) };
    // Link condition: every polygon holding both holds the edge.
    let shared = incident[gone as usize]
        .iter()
        .filter(|p| incident[keep as usize].contains(p))
        .count();
    if shared != edge_polys.len() {
        return None;
    }
    // The new loops of the polygons around the removed vertex.
    let mut changed: Vec<(u32, Vec<u32>)> = Vec::new();
    for &p in &incident[gone as usize] {
        let poly = &mesh.polygons[p as usize];
        let new: Vec<u32> = if edge_polys.contains(&p) {
            poly.iter().copied().filter(|&v| v != gone).collect()
        } else {
            poly.iter()
                .map(|&v| if v == gone { keep } else { v })
                .collect()
        };
        if new.len() < 3 {
            return None;
        }
        changed.push((p, new));
    }
    // Directed edges at the kept vertex stay unique.
    let mut directed: Vec<(u32, u32)> = Vec::new();
    let mut around: Vec<u32> = incident[keep as usize].clone();
    for &(p, _) in &changed {
        if !around.contains(&p) {
            around.push(p);
        }
    }
    for &p in &around {
        let poly = changed
            .iter()
            .find(|c| c.0 == p)
            .map(|c| c.1.as_slice())
            .unwrap_or(&mesh.polygons[p as usize]);
        let n = poly.len();
        for i in 0..n {
            let (x, y) = (poly[i], poly[(i + 1) % n]);
            if x == keep || y == keep {
                if directed.contains(&(x, y)) {
                    return None;
                }
                directed.push((x, y));
            }
        }
    }
    // No flip, no extra deviation.
    for (p, new) in &changed {
        let before = mesh.newell_normal(*p as usize);
        let after = newell_normal(&mesh.positions, new);
        if after == DVec3::ZERO || after.dot(before) <= 0.0 {
            return None;
        }
        let limit = input.cos_epsilon.min(min_cos(input, *p, before));
        if min_cos(input, *p, after) < limit {
            return None;
        }
    }
    for (p, new) in changed {
        mesh.polygons[p as usize] = new;
        if !incident[keep as usize].contains(&p) {
            incident[keep as usize].push(p);
        }
    }
    incident[gone as usize].clear();
    Some(keep)
}
