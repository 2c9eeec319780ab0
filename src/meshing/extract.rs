//! The polygon mesh induced by a partition and its meta-vertices (paper §5).
//!
//! At a vertex, the *border degree* counts the incident edges that lie on the mesh boundary or
//! separate two regions. A vertex is a **meta-vertex** when its border degree is ≥ 3: an interior
//! vertex where three or more regions meet, or a boundary vertex where two or more regions meet (two
//! boundary edges plus one region border), the paper's "degree ≥ 3 inside, ≥ 2 on the boundary".
//!
//! The output vertices (*anchors*) are the meta-vertices, plus:
//! - mesh-boundary corners, where the boundary turns by more than 30° (they are *locked*: the
//!   short-edge collapse never moves them);
//! - on a region loop with fewer than three anchors (a region bounded by one other region, or
//!   whose boundary is a single mesh-boundary loop), the loop vertices farthest from the anchors
//!   already there, until it has three;
//! - where two distinct border chains join the same two anchors (which would give two polygon
//!   edges on one vertex pair), the middle vertex of each such chain.
//!
//! Every anchor lies on each region loop through it, so adjacent polygons share their corners and
//! the mesh is conforming. Each region (a disk, see [`super::partition`]) gives one polygon: its
//! boundary loop, walked in the facets' orientation, reduced to its anchors. Polygon `r` is region
//! `r`.

use glam::DVec3;

use super::partition::Partition;
use crate::PolyMesh;
use crate::topology::{NO_FACET, Topology};

/// Mesh-boundary turning angle above which a boundary vertex is a locked corner anchor.
pub const BOUNDARY_CORNER_DEG: f64 = 30.0;

/// The extracted polygon mesh and what its vertices are.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Extraction {
    /// The polygon mesh; polygon `r` is region `r` of the partition.
    pub mesh: PolyMesh,
    /// The input vertex of each output vertex.
    pub mesh_vertex: Vec<u32>,
    /// Output vertices on the mesh boundary.
    pub on_boundary: Vec<bool>,
    /// Output vertices the collapse must not move (mesh-boundary corners).
    pub locked: Vec<bool>,
    /// The border chain of every polygon edge: `chains[r][i]` holds the input vertices from corner
    /// `i` to corner `i + 1` of polygon `r`, both included.
    pub chains: Vec<Vec<Vec<u32>>>,
    /// Counts of what the extraction did.
    pub stats: ExtractionStats,
}

/// What the extraction added beyond the meta-vertices.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ExtractionStats {
    /// Meta-vertices (border degree ≥ 3).
    pub meta_vertices: usize,
    /// Mesh-boundary corners anchored.
    pub boundary_corners: usize,
    /// Anchors added so that every loop has at least three.
    pub loop_anchors: usize,
    /// Anchors added to separate chains with the same two ends.
    pub chain_anchors: usize,
    /// Regions whose boundary had more than one loop (0 after a successful repair; only the first
    /// loop becomes the polygon).
    pub multi_loop_regions: usize,
}

/// Extracts the polygon mesh of `partition` over the triangle mesh (`positions`, `triangles`).
pub fn extract(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    partition: &Partition,
) -> Extraction {
    let nv = positions.len();
    let region = &partition.region_of_facet;
    let nr = partition.region_count();
    let mut stats = ExtractionStats::default();

    // Border degree and the boundary half-edges of every region and of the mesh.
    let mut degree = vec![0u32; nv];
    let mut region_half_edges: Vec<(u32, u32, u32)> = Vec::new();
    let mut mesh_border: Vec<(u32, u32)> = Vec::new();
    for (f, t) in triangles.iter().enumerate() {
        let r = region[f];
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            let k = topology.neighbors[f][i];
            if k == NO_FACET {
                mesh_border.push((a, b));
            }
            let border = k == NO_FACET || region[k as usize] != r;
            if border {
                region_half_edges.push((r, a, b));
                // Count a region border once (from its smaller facet), a mesh border once.
                if k == NO_FACET || (f as u32) < k {
                    degree[a as usize] += 1;
                    degree[b as usize] += 1;
                }
            }
        }
    }
    region_half_edges.sort_unstable();
    mesh_border.sort_unstable();

    let mut anchor = vec![false; nv];
    let mut locked = vec![false; nv];
    for v in 0..nv {
        if degree[v] >= 3 {
            anchor[v] = true;
            stats.meta_vertices += 1;
        }
    }
    let cos_corner = BOUNDARY_CORNER_DEG.to_radians().cos();
    for &(a, b) in &mesh_border {
        let Some(c) = successor(&mesh_border, b) else {
            continue;
        };
        let (d0, d1) = (
            positions[b as usize] - positions[a as usize],
            positions[c as usize] - positions[b as usize],
        );
        let turn = d0.normalize_or_zero().dot(d1.normalize_or_zero());
        if turn < cos_corner {
            locked[b as usize] = true;
            if !anchor[b as usize] {
                anchor[b as usize] = true;
                stats.boundary_corners += 1;
            }
        }
    }

    // One boundary loop per region, in the facets' orientation.
    let mut loops: Vec<Vec<u32>> = Vec::with_capacity(nr);
    let mut start = 0;
    for r in 0..nr as u32 {
        let end = start + region_half_edges[start..].partition_point(|e| e.0 == r);
        let slice = &region_half_edges[start..end];
        let mut walk = Vec::new();
        if let Some(&(_, first, _)) = slice.first() {
            let mut v = first;
            loop {
                walk.push(v);
                match region_successor(slice, v) {
                    Some(next) if next != first && walk.len() <= slice.len() => v = next,
                    _ => break,
                }
            }
        }
        if walk.len() < slice.len() {
            stats.multi_loop_regions += 1;
        }
        loops.push(walk);
        start = end;
    }

    // At least three anchors on every loop.
    for walk in &loops {
        loop {
            let present: Vec<DVec3> = walk
                .iter()
                .filter(|&&v| anchor[v as usize])
                .map(|&v| positions[v as usize])
                .collect();
            if present.len() >= 3 || walk.len() < 3 {
                break;
            }
            // The loop vertex farthest from the anchors present (the first vertex when none is).
            let pick = if present.is_empty() {
                *walk.iter().min().unwrap_or(&walk[0])
            } else {
                let score = |v: u32| {
                    let p = positions[v as usize];
                    present
                        .iter()
                        .map(|q| (p - *q).length_squared())
                        .fold(f64::INFINITY, f64::min)
                };
                let mut best = walk[0];
                for &v in walk {
                    if !anchor[v as usize] && (anchor[best as usize] || score(v) > score(best)) {
                        best = v;
                    }
                }
                best
            };
            anchor[pick as usize] = true;
            stats.loop_anchors += 1;
        }
    }

    // Chains with the same two ends get their middle vertices anchored, until all are distinct.
    loop {
        let mut ends: Vec<((u32, u32), Vec<u32>)> = Vec::new();
        for walk in &loops {
            for chain in chains_of(walk, &anchor) {
                let (a, b) = (chain[0], chain[chain.len() - 1]);
                let canonical = if a <= b {
                    chain
                } else {
                    chain.into_iter().rev().collect()
                };
                ends.push(((a.min(b), a.max(b)), canonical));
            }
        }
        ends.sort_unstable();
        ends.dedup();
        let mut added = 0;
        for w in 0..ends.len() {
            let same_before = w > 0 && ends[w - 1].0 == ends[w].0;
            let same_after = w + 1 < ends.len() && ends[w + 1].0 == ends[w].0;
            let chain = &ends[w].1;
            if (same_before || same_after) && chain.len() > 2 {
                let mid = chain[chain.len() / 2];
                if !anchor[mid as usize] {
                    anchor[mid as usize] = true;
                    added += 1;
                }
            }
        }
        stats.chain_anchors += added;
        if added == 0 {
            break;
        }
    }

    // Compact the anchors into the output vertices.
    let mut index = vec![u32::MAX; nv];
    let mut mesh_vertex = Vec::new();
    for v in 0..nv {
        if anchor[v] {
            index[v] = mesh_vertex.len() as u32;
            mesh_vertex.push(v as u32);
        }
    }
    let mut polygons = Vec::with_capacity(nr);
    let mut chains = Vec::with_capacity(nr);
    for walk in &loops {
        let polygon_chains = chains_of(walk, &anchor);
        polygons.push(
            polygon_chains
                .iter()
                .map(|c| index[c[0] as usize])
                .collect(),
        );
        chains.push(polygon_chains);
    }
    Extraction {
        mesh: PolyMesh {
            positions: mesh_vertex.iter().map(|&v| positions[v as usize]).collect(),
            polygons,
        },
        on_boundary: mesh_vertex
            .iter()
            .map(|&v| topology.vertex_on_boundary[v as usize])
            .collect(),
        locked: mesh_vertex.iter().map(|&v| locked[v as usize]).collect(),
        mesh_vertex,
        chains,
        stats,
    }
}

/// The end of the unique half-edge leaving `a` in a sorted (start, end) list.
fn successor(half_edges: &[(u32, u32)], a: u32) -> Option<u32> {
    let i = half_edges.partition_point(|e| e.0 < a);
    half_edges.get(i).filter(|e| e.0 == a).map(|e| e.1)
}

/// The end of the region boundary half-edge leaving `a` in one region's sorted slice.
fn region_successor(half_edges: &[(u32, u32, u32)], a: u32) -> Option<u32> {
    let i = half_edges.partition_point(|e| e.1 < a);
    half_edges.get(i).filter(|e| e.1 == a).map(|e| e.2)
}

/// The chains of a loop between consecutive anchors, starting at its first anchor; each chain holds
/// its two ends. Empty when the loop has no anchor.
fn chains_of(walk: &[u32], anchor: &[bool]) -> Vec<Vec<u32>> {
    let Some(first) = walk.iter().position(|&v| anchor[v as usize]) else {
        return Vec::new();
    };
    let n = walk.len();
    let mut chains = Vec::new();
    let mut current = vec![walk[first]];
    for step in 1..=n {
        let v = walk[(first + step) % n];
        current.push(v);
        if anchor[v as usize] {
            chains.push(std::mem::replace(&mut current, vec![v]));
        }
    }
    chains
}
