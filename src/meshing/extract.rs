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
//! the mesh is conforming. Each region (a disk, see [`super::partition`](mod@super::partition))
//! gives one polygon: its boundary loop, walked in the facets' orientation, reduced to its
//! anchors. Polygon `r` is region `r`.
//!
//! [`extract_after_change`] gives the same result after a change of the partition or of some
//! vertex positions, walking again only the regions whose facets changed.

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
    /// The boundary loop of every region, as walked (what [`extract_after_change`] keeps for the
    /// regions a change leaves alone).
    pub loops: Vec<RegionLoop>,
    /// The border degree of every input vertex.
    pub border_degree: Vec<u32>,
    /// The input vertices that are mesh-boundary corners (turning by more than
    /// [`BOUNDARY_CORNER_DEG`]).
    pub boundary_corner: Vec<bool>,
    /// Counts of what the extraction did.
    pub stats: ExtractionStats,
}

/// The boundary loop of one region.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RegionLoop {
    /// Input vertices in the facets' orientation, starting at the smallest vertex any border
    /// half-edge of the region leaves from.
    pub vertices: Vec<u32>,
    /// The region's border has half-edges this loop does not walk (more than one loop; only this
    /// one becomes the polygon).
    pub partial: bool,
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
    // Border degree, counting a region border once (from its smaller facet), a mesh border once.
    let mut degree = vec![0u32; nv];
    for (f, t) in triangles.iter().enumerate() {
        for i in 0..3 {
            let k = topology.neighbors[f][i];
            let counted = k == NO_FACET || (f as u32) < k;
            if counted && (k == NO_FACET || region[k as usize] != region[f]) {
                degree[t[i] as usize] += 1;
                degree[t[(i + 1) % 3] as usize] += 1;
            }
        }
    }
    let all = 0..triangles.len() as u32;
    let loops = region_loops(triangles, topology, region, partition.region_count(), all);
    let boundary_corner = (0..nv as u32)
        .map(|v| is_boundary_corner(positions, triangles, topology, v))
        .collect();
    finish(positions, topology, loops, degree, boundary_corner)
}

/// [`extract`] of `partition` given the extraction `previous` of a partition with facet labels
/// `previous_region`, over a mesh whose vertices outside `moved` kept their positions (and whose
/// topology is unchanged): equal to `extract(positions, triangles, topology, partition)`.
///
/// A region of `partition` is *kept* when some region of the previous partition has exactly its
/// facets (whatever its id): its boundary loop is that region's. Only the other regions are walked
/// again, the border degree is recounted only at their vertices (an edge between two kept regions
/// is a border exactly when it was one, since kept regions map one to one), and the boundary
/// corners only at `moved` vertices and their mesh-boundary neighbours. The anchor rules then run
/// over the loops as in [`extract`]: they are linear in the loops' length, and the rules that pick
/// extra anchors depend on the order of the regions, so they are not replayed piecemeal.
pub fn extract_after_change(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    partition: &Partition,
    previous_region: &[u32],
    previous: &Extraction,
    moved: &[u32],
) -> Extraction {
    let region = &partition.region_of_facet;
    let nr = partition.region_count();
    let nv = positions.len();
    if previous_region.len() != region.len() || previous.border_degree.len() != nv {
        return extract(positions, triangles, topology, partition);
    }
    // kept_as[r]: the previous region with the facets of r, if any.
    const NONE: u32 = u32::MAX;
    let mut kept_as = vec![NONE; nr];
    let mut consistent = vec![true; nr];
    let mut size = vec![0u32; nr];
    for (&r, &s) in region.iter().zip(previous_region) {
        let r = r as usize;
        size[r] += 1;
        if kept_as[r] == NONE && size[r] == 1 {
            kept_as[r] = s;
        } else if kept_as[r] != s {
            consistent[r] = false;
        }
    }
    let mut previous_size = vec![0u32; previous.loops.len()];
    for &s in previous_region {
        if let Some(n) = previous_size.get_mut(s as usize) {
            *n += 1;
        }
    }
    for r in 0..nr {
        let s = kept_as[r] as usize;
        if !consistent[r] || s >= previous_size.len() || previous_size[s] != size[r] {
            kept_as[r] = NONE;
        }
    }
    let changed_facets =
        (0..triangles.len() as u32).filter(|&f| kept_as[region[f as usize] as usize] == NONE);

    let mut degree = previous.border_degree.clone();
    let mut boundary_corner = previous.boundary_corner.clone();
    let mut seen = vec![false; nv];
    for f in changed_facets.clone() {
        for &v in &triangles[f as usize] {
            if !std::mem::replace(&mut seen[v as usize], true) {
                degree[v as usize] = border_degree(triangles, topology, region, v);
            }
        }
    }
    for &m in moved {
        let around = std::iter::once(m).chain(boundary_neighbors(triangles, topology, m));
        for v in around {
            boundary_corner[v as usize] = is_boundary_corner(positions, triangles, topology, v);
        }
    }

    let mut loops = region_loops(triangles, topology, region, nr, changed_facets);
    for (r, l) in loops.iter_mut().enumerate() {
        if let Some(kept) = previous.loops.get(kept_as[r] as usize) {
            *l = kept.clone();
        }
    }
    finish(positions, topology, loops, degree, boundary_corner)
}

/// The number of border edges (mesh boundary or between two regions) at vertex `v`.
///
/// Counted as [`extract`]'s facet pass counts it, also on facets that repeat a vertex (a facet
/// listed twice around `v` is read once; an edge from `v` to itself counts twice).
fn border_degree(triangles: &[[u32; 3]], topology: &Topology, region: &[u32], v: u32) -> u32 {
    let mut degree = 0;
    let mut last = NO_FACET;
    for f in facets_around(topology, v) {
        if std::mem::replace(&mut last, f) == f {
            continue;
        }
        let t = &triangles[f as usize];
        for i in 0..3 {
            let k = topology.neighbors[f as usize][i];
            let ends = u32::from(t[i] == v) + u32::from(t[(i + 1) % 3] == v);
            let counted = k == NO_FACET || f < k;
            if counted && (k == NO_FACET || region[k as usize] != region[f as usize]) {
                degree += ends;
            }
        }
    }
    degree
}

/// The facets incident to vertex `v`.
fn facets_around(topology: &Topology, v: u32) -> impl Iterator<Item = u32> + '_ {
    let (lo, hi) = (
        topology.vertex_facet_offsets[v as usize] as usize,
        topology.vertex_facet_offsets[v as usize + 1] as usize,
    );
    topology.vertex_facet_ids[lo..hi].iter().copied()
}

/// The mesh-boundary half-edges entering and leaving `v`, as (start, end) pairs.
fn boundary_half_edges<'a>(
    triangles: &'a [[u32; 3]],
    topology: &'a Topology,
    v: u32,
) -> impl Iterator<Item = (u32, u32)> + 'a {
    facets_around(topology, v).flat_map(move |f| {
        let t = triangles[f as usize];
        (0..3).filter_map(move |i| {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            let open = topology.neighbors[f as usize][i] == NO_FACET;
            (open && (a == v || b == v)).then_some((a, b))
        })
    })
}

/// The vertices joined to `v` by a mesh-boundary edge.
fn boundary_neighbors<'a>(
    triangles: &'a [[u32; 3]],
    topology: &'a Topology,
    v: u32,
) -> impl Iterator<Item = u32> + 'a {
    boundary_half_edges(triangles, topology, v).map(move |(a, b)| if a == v { b } else { a })
}

/// Whether the mesh boundary turns by more than [`BOUNDARY_CORNER_DEG`] at `b`: for some
/// boundary half-edge (a, b) entering it, against the half-edge (b, c) leaving it with the
/// smallest c.
fn is_boundary_corner(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    topology: &Topology,
    b: u32,
) -> bool {
    if !topology.vertex_on_boundary[b as usize] {
        return false;
    }
    let Some(c) = boundary_half_edges(triangles, topology, b)
        .filter(|e| e.0 == b)
        .map(|e| e.1)
        .min()
    else {
        return false;
    };
    let cos_corner = BOUNDARY_CORNER_DEG.to_radians().cos();
    let p = |v: u32| positions[v as usize];
    boundary_half_edges(triangles, topology, b)
        .filter(|e| e.1 == b)
        .any(|(a, _)| {
            let (d0, d1) = (p(b) - p(a), p(c) - p(b));
            d0.normalize_or_zero().dot(d1.normalize_or_zero()) < cos_corner
        })
}

/// The boundary loops of the regions of the facets `facets` (the others' loops are left empty),
/// each walked in the facets' orientation from the smallest vertex a border half-edge leaves.
fn region_loops(
    triangles: &[[u32; 3]],
    topology: &Topology,
    region: &[u32],
    region_count: usize,
    facets: impl Iterator<Item = u32>,
) -> Vec<RegionLoop> {
    let mut half_edges: Vec<(u32, u32, u32)> = Vec::new();
    for f in facets {
        let (t, r) = (triangles[f as usize], region[f as usize]);
        for i in 0..3 {
            let k = topology.neighbors[f as usize][i];
            if k == NO_FACET || region[k as usize] != r {
                half_edges.push((r, t[i], t[(i + 1) % 3]));
            }
        }
    }
    half_edges.sort_unstable();
    let mut loops = vec![RegionLoop::default(); region_count];
    for slice in half_edges.chunk_by(|a, b| a.0 == b.0) {
        let first = slice[0].1;
        let mut walk = Vec::new();
        let mut v = first;
        loop {
            walk.push(v);
            match region_successor(slice, v) {
                Some(next) if next != first && walk.len() <= slice.len() => v = next,
                _ => break,
            }
        }
        loops[slice[0].0 as usize] = RegionLoop {
            partial: walk.len() < slice.len(),
            vertices: walk,
        };
    }
    loops
}

/// The anchors and polygons of the region `loops`, given every input vertex's border degree and
/// mesh-boundary corner flag (the rules of the module doc).
fn finish(
    positions: &[DVec3],
    topology: &Topology,
    loops: Vec<RegionLoop>,
    border_degree: Vec<u32>,
    boundary_corner: Vec<bool>,
) -> Extraction {
    let nv = positions.len();
    let mut stats = ExtractionStats {
        multi_loop_regions: loops.iter().filter(|l| l.partial).count(),
        ..ExtractionStats::default()
    };
    let mut anchor = vec![false; nv];
    for v in 0..nv {
        if border_degree[v] >= 3 {
            anchor[v] = true;
            stats.meta_vertices += 1;
        } else if boundary_corner[v] {
            anchor[v] = true;
            stats.boundary_corners += 1;
        }
    }
    let walks = || loops.iter().map(|l| l.vertices.as_slice());

    // At least three anchors on every loop.
    for walk in walks() {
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
        for walk in walks() {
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
    let mut polygons = Vec::with_capacity(loops.len());
    let mut chains = Vec::with_capacity(loops.len());
    for walk in walks() {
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
        locked: mesh_vertex
            .iter()
            .map(|&v| boundary_corner[v as usize])
            .collect(),
        mesh_vertex,
        chains,
        loops,
        border_degree,
        boundary_corner,
        stats,
    }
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
