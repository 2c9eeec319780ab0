//! Repair of a parsed mesh into a clean [`TriMesh`].
//!
//! The steps run in a fixed order, each counted in [`Repairs`]:
//! 1. weld vertices with bit-identical positions (`-0.0` taken as `0.0`);
//! 2. drop facets with a repeated vertex, then facets of zero area
//!    (`|(b − a) × (c − a)| ≤ 1e-14 · diagonal²` of the bounding box);
//! 3. drop repeated facets (same vertex set in any order), keeping the first;
//! 4. on every edge with more than two facets keep two (the first and the first one traversing it the
//!    other way, else the first two) and detach the others with fresh copies of the edge's vertices;
//! 5. give every vertex one copy per edge-connected fan of facets beyond the first;
//! 6. orient every edge-connected component like its first facet, and turn closed components with
//!    negative volume inside out; a component that cannot be oriented (Möbius) is left as it was;
//! 7. drop unused vertices, keeping the others in their relative order (copies made by steps 4 and 5
//!    come after the file's vertices).
//!
//! Facets are never reordered, only dropped, so `facet_origin` is increasing. Everything is linear
//! apart from one sort of the half-edges (`O(N log N)`).

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;
use serde::Serialize;

use super::{MeshError, RawMesh};
use crate::mesh::TriMesh;

/// What repair changed (the first nine fields) and found (the last three).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Repairs {
    /// Vertices welded onto an earlier vertex with the same position.
    pub merged_vertices: usize,
    /// Facets dropped because a vertex repeats (after welding).
    pub degenerate_facets: usize,
    /// Facets dropped because their area is zero.
    pub zero_area_facets: usize,
    /// Facets dropped because an earlier facet has the same vertices.
    pub duplicate_facets: usize,
    /// Edges that had more than two facets.
    pub non_manifold_edges: usize,
    /// Vertices split because their facets formed more than one fan.
    pub non_manifold_vertices: usize,
    /// Facets whose orientation was reversed.
    pub flipped_facets: usize,
    /// Components left as they were because they cannot be oriented.
    pub non_orientable_components: usize,
    /// File vertices (not welded ones) used by no kept facet.
    pub isolated_vertices: usize,
    /// Edge-connected components of the result.
    pub components: usize,
    /// Components without boundary edges.
    pub closed_components: usize,
    /// Edges with a single facet in the result.
    pub boundary_edges: usize,
}

impl Repairs {
    /// The number of changes made (the findings `components`, `closed_components` and
    /// `boundary_edges` not counted): zero for a clean file.
    pub fn changes(&self) -> usize {
        self.merged_vertices
            + self.degenerate_facets
            + self.zero_area_facets
            + self.duplicate_facets
            + self.non_manifold_edges
            + self.non_manifold_vertices
            + self.flipped_facets
            + self.non_orientable_components
            + self.isolated_vertices
    }
}

/// Repairs a parsed mesh; returns the mesh, `facet_origin` (for each kept facet, its index in
/// `raw.triangles`) and what was done.
///
/// Fails with `NonFinite` or `IndexOutOfRange` (no line) on a `RawMesh` that breaks [`crate::io::read_raw`]'s
/// guarantees, with `Empty` when there are no vertices, no facets or no facets left.
pub fn repair(raw: RawMesh) -> Result<(TriMesh, Vec<u32>, Repairs), MeshError> {
    let RawMesh {
        mut positions,
        triangles,
        path,
        ..
    } = raw;
    let empty = |reason: String| MeshError::Empty {
        path: path.clone(),
        reason,
    };
    if positions.is_empty() {
        return Err(empty("the file has no vertices".to_string()));
    }
    if triangles.is_empty() {
        return Err(empty("the file has no facets".to_string()));
    }
    validate(&positions, &triangles, &path)?;

    let mut repairs = Repairs::default();
    let welded = weld(&positions, &mut repairs);
    let (mut tris, origin) = clean_facets(&positions, &triangles, &welded, &mut repairs);
    if tris.is_empty() {
        return Err(empty(format!(
            "no facets left after repair ({} degenerate, {} zero-area, {} duplicates)",
            repairs.degenerate_facets, repairs.zero_area_facets, repairs.duplicate_facets
        )));
    }
    let file_vertices = positions.len();

    let mut edges = half_edges(&tris);
    if detach_non_manifold_edges(&mut positions, &mut tris, &edges, &mut repairs) {
        edges = half_edges(&tris);
    }
    let twin = twins(&edges, tris.len());
    drop(edges);
    split_non_manifold_vertices(&mut positions, &mut tris, &twin, &mut repairs);
    orient(&positions, &mut tris, &twin, &mut repairs);
    let mesh = compact(positions, tris, &welded, file_vertices, &mut repairs);
    Ok((mesh, origin, repairs))
}

const NONE: u32 = u32::MAX;

fn validate(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    path: &std::path::Path,
) -> Result<(), MeshError> {
    if positions.len() >= NONE as usize || triangles.len() >= (NONE / 3) as usize {
        return Err(MeshError::TooLarge {
            path: path.to_path_buf(),
            message: format!(
                "{} vertices and {} facets exceed what u32 ids address",
                positions.len(),
                triangles.len()
            ),
        });
    }
    if let Some(vertex) = positions.iter().position(|p| !p.is_finite()) {
        return Err(MeshError::NonFinite {
            path: path.to_path_buf(),
            vertex,
            line: None,
        });
    }
    for (facet, t) in triangles.iter().enumerate() {
        if let Some(&index) = t.iter().find(|&&v| v as usize >= positions.len()) {
            return Err(MeshError::IndexOutOfRange {
                path: path.to_path_buf(),
                facet,
                index: i64::from(index),
                vertices: positions.len(),
                line: None,
            });
        }
    }
    Ok(())
}

/// Step 1: for every vertex, the first vertex with the same position.
fn weld(positions: &[DVec3], repairs: &mut Repairs) -> Vec<u32> {
    let mut first: FastMap<[u64; 3], u32> =
        HashMap::with_capacity_and_hasher(positions.len(), Default::default());
    positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let key = p
                .to_array()
                .map(|c| if c == 0.0 { 0.0f64 } else { c }.to_bits());
            let rep = *first.entry(key).or_insert(i as u32);
            repairs.merged_vertices += usize::from(rep != i as u32);
            rep
        })
        .collect()
}

/// Steps 2 and 3: the surviving facets on welded vertices, and their indices in `triangles`.
fn clean_facets(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    welded: &[u32],
    repairs: &mut Repairs,
) -> (Vec<[u32; 3]>, Vec<u32>) {
    let (lo, hi) = positions
        .iter()
        .fold((positions[0], positions[0]), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let tolerance = 1e-14 * (hi - lo).length_squared();
    let mut seen: FastSet<[u32; 3]> =
        HashSet::with_capacity_and_hasher(triangles.len(), Default::default());
    let mut tris = Vec::with_capacity(triangles.len());
    let mut origin = Vec::with_capacity(triangles.len());
    for (f, t) in triangles.iter().enumerate() {
        let t = t.map(|v| welded[v as usize]);
        if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
            repairs.degenerate_facets += 1;
            continue;
        }
        let [a, b, c] = t.map(|v| positions[v as usize]);
        if (b - a).cross(c - a).length() <= tolerance {
            repairs.zero_area_facets += 1;
            continue;
        }
        let mut key = t;
        key.sort_unstable();
        if !seen.insert(key) {
            repairs.duplicate_facets += 1;
            continue;
        }
        tris.push(t);
        origin.push(f as u32);
    }
    (tris, origin)
}

/// Every half-edge `3·f + k` (from corner `k` of facet `f` to the next) keyed by its undirected edge,
/// sorted by key and then half-edge, so each edge's facets are together and in facet order.
fn half_edges(tris: &[[u32; 3]]) -> Vec<(u64, u32)> {
    let mut edges: Vec<(u64, u32)> = tris
        .iter()
        .enumerate()
        .flat_map(|(f, t)| {
            (0..3).map(move |k| {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                (
                    (u64::from(a.min(b)) << 32) | u64::from(a.max(b)),
                    (3 * f + k) as u32,
                )
            })
        })
        .collect();
    edges.sort_unstable();
    edges
}

/// Start and end vertex of half-edge `h`.
fn ends(tris: &[[u32; 3]], h: u32) -> (u32, u32) {
    let (f, k) = ((h / 3) as usize, (h % 3) as usize);
    (tris[f][k], tris[f][(k + 1) % 3])
}

/// Step 4. Returns whether any facet was detached. Choices are made on the mesh as it was, then
/// applied; a facet detached from several edges gets each vertex copied at most once.
fn detach_non_manifold_edges(
    positions: &mut Vec<DVec3>,
    tris: &mut [[u32; 3]],
    edges: &[(u64, u32)],
    repairs: &mut Repairs,
) -> bool {
    let mut detach = Vec::new();
    for run in edges
        .chunk_by(|a, b| a.0 == b.0)
        .filter(|run| run.len() > 2)
    {
        repairs.non_manifold_edges += 1;
        let forward = |h: u32| {
            let (a, b) = ends(tris, h);
            a < b
        };
        let first = run[0].1;
        let partner = run[1..]
            .iter()
            .map(|e| e.1)
            .find(|&h| forward(h) != forward(first))
            .unwrap_or(run[1].1);
        detach.extend(
            run.iter()
                .map(|e| e.1)
                .filter(|&h| h != first && h != partner),
        );
    }
    if detach.is_empty() {
        return false;
    }
    let mut fresh = vec![false; 3 * tris.len()];
    for h in detach {
        let (f, k) = ((h / 3) as usize, (h % 3) as usize);
        for corner in [k, (k + 1) % 3] {
            if !std::mem::replace(&mut fresh[3 * f + corner], true) {
                let v = tris[f][corner];
                tris[f][corner] = positions.len() as u32;
                positions.push(positions[v as usize]);
            }
        }
    }
    true
}

/// For every half-edge, the other half-edge of its edge, or `NONE` on the boundary. Every edge has at
/// most two facets here.
fn twins(edges: &[(u64, u32)], facets: usize) -> Vec<u32> {
    let mut twin = vec![NONE; 3 * facets];
    for run in edges.chunk_by(|a, b| a.0 == b.0) {
        if let [(_, a), (_, b)] = *run {
            twin[a as usize] = b;
            twin[b as usize] = a;
        }
    }
    twin
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let grand = parent[parent[x as usize] as usize];
        parent[x as usize] = grand;
        x = grand;
    }
    x
}

fn union(parent: &mut [u32], a: u32, b: u32) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    parent[ra.max(rb) as usize] = ra.min(rb);
}

/// Step 5: corners are joined into fans across shared edges; each fan of a vertex but the first gets a
/// copy of it. Edges keep their twins, since both facets of an edge are in the same fan at each end.
fn split_non_manifold_vertices(
    positions: &mut Vec<DVec3>,
    tris: &mut [[u32; 3]],
    twin: &[u32],
    repairs: &mut Repairs,
) {
    let mut parent: Vec<u32> = (0..twin.len() as u32).collect();
    for (h, &t) in twin.iter().enumerate() {
        let h = h as u32;
        if t == NONE || t < h {
            continue;
        }
        let (a, _) = ends(tris, h);
        let (x, _) = ends(tris, t);
        let corner = |e: u32, next: bool| 3 * (e / 3) + (e % 3 + u32::from(next)) % 3;
        // Corner of `h` at a, at b; corners of `t` at a, at b.
        let (ha, hb) = (corner(h, false), corner(h, true));
        let (ta, tb) = if x == a {
            (corner(t, false), corner(t, true))
        } else {
            (corner(t, true), corner(t, false))
        };
        union(&mut parent, ha, ta);
        union(&mut parent, hb, tb);
    }
    let vertices = positions.len();
    let mut first_fan = vec![NONE; vertices];
    let mut split = vec![false; vertices];
    let mut fan_vertex = vec![NONE; twin.len()];
    for c in 0..twin.len() {
        let (f, k) = (c / 3, c % 3);
        let v = tris[f][k] as usize;
        let fan = find(&mut parent, c as u32);
        if first_fan[v] == NONE {
            first_fan[v] = fan;
        } else if first_fan[v] != fan {
            if fan_vertex[fan as usize] == NONE {
                fan_vertex[fan as usize] = positions.len() as u32;
                positions.push(positions[v]);
                if !std::mem::replace(&mut split[v], true) {
                    repairs.non_manifold_vertices += 1;
                }
            }
            tris[f][k] = fan_vertex[fan as usize];
        }
    }
}

/// Step 6, and the counts of components, closed components and boundary edges.
fn orient(positions: &[DVec3], tris: &mut [[u32; 3]], twin: &[u32], repairs: &mut Repairs) {
    let facets = tris.len();
    let mut component = vec![NONE; facets];
    let mut flip = vec![false; facets];
    let mut queue: Vec<usize> = Vec::new();
    let centre = positions
        .iter()
        .fold((positions[0], positions[0]), |(lo, hi), p| {
            (lo.min(*p), hi.max(*p))
        });
    let centre = (centre.0 + centre.1) * 0.5;
    for seed in 0..facets {
        if component[seed] != NONE {
            continue;
        }
        let id = repairs.components as u32;
        repairs.components += 1;
        component[seed] = id;
        queue.clear();
        queue.push(seed);
        let (mut closed, mut orientable) = (true, true);
        let mut head = 0;
        while let Some(&f) = queue.get(head) {
            head += 1;
            for k in 0..3 {
                let t = twin[3 * f + k];
                if t == NONE {
                    closed = false;
                    repairs.boundary_edges += 1;
                    continue;
                }
                let g = (t / 3) as usize;
                // Both half-edges start at the same vertex: the facets disagree.
                let disagree = tris[f][k] == tris[g][(t % 3) as usize];
                let want = flip[f] ^ disagree;
                if component[g] == NONE {
                    component[g] = id;
                    flip[g] = want;
                    queue.push(g);
                } else if flip[g] != want {
                    orientable = false;
                }
            }
        }
        repairs.closed_components += usize::from(closed);
        if !orientable {
            repairs.non_orientable_components += 1;
            queue.iter().for_each(|&f| flip[f] = false);
        } else if closed {
            let volume: f64 = queue
                .iter()
                .map(|&f| {
                    let [a, b, c] = tris[f].map(|v| positions[v as usize] - centre);
                    let v = a.dot(b.cross(c));
                    if flip[f] { -v } else { v }
                })
                .sum();
            if volume < 0.0 {
                queue.iter().for_each(|&f| flip[f] = !flip[f]);
            }
        }
    }
    for (t, _) in tris.iter_mut().zip(&flip).filter(|(_, flip)| **flip) {
        t.swap(1, 2);
        repairs.flipped_facets += 1;
    }
}

/// Step 7: drops unused vertices and renumbers the rest in order.
fn compact(
    positions: Vec<DVec3>,
    mut tris: Vec<[u32; 3]>,
    welded: &[u32],
    file_vertices: usize,
    repairs: &mut Repairs,
) -> TriMesh {
    let mut new_id = vec![NONE; positions.len()];
    for &v in tris.iter().flatten() {
        new_id[v as usize] = 0;
    }
    let mut kept = Vec::with_capacity(positions.len());
    for (i, p) in positions.into_iter().enumerate() {
        if new_id[i] == NONE {
            // Welded vertices are counted as merged, not as isolated.
            repairs.isolated_vertices += usize::from(i < file_vertices && welded[i] == i as u32);
        } else {
            new_id[i] = kept.len() as u32;
            kept.push(p);
        }
    }
    for v in tris.iter_mut().flatten() {
        *v = new_id[*v as usize];
    }
    TriMesh {
        positions: kept,
        triangles: tris,
    }
}

type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<FastHasher>>;
type FastSet<K> = HashSet<K, BuildHasherDefault<FastHasher>>;

/// A fast, non-cryptographic hasher for the weld and duplicate maps (inputs are not adversarial
/// enough to need SipHash; the worst case is slower, never wrong).
///
/// Words are folded FxHash-style and the result is finished with the murmur3 mixer: float bit
/// patterns of single-precision data have many zero low bits, which plain FxHash maps to few buckets.
#[derive(Default)]
struct FastHasher(u64);

impl Hasher for FastHasher {
    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.write_u64(u64::from_le_bytes(word));
        }
    }

    fn write_u64(&mut self, i: u64) {
        self.0 = (self.0.rotate_left(5) ^ i).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }

    fn write_u32(&mut self, i: u32) {
        self.write_u64(u64::from(i));
    }

    fn write_usize(&mut self, i: usize) {
        self.write_u64(i as u64);
    }

    fn finish(&self) -> u64 {
        let mut h = self.0;
        h ^= h >> 33;
        h = h.wrapping_mul(0xff51_afd7_ed55_8ccd);
        h ^= h >> 33;
        h = h.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
        h ^ (h >> 33)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;
    use std::path::PathBuf;

    use glam::DVec3;

    use super::{Repairs, repair};
    use crate::io::{MeshError, RawMesh};
    use crate::mesh::TriMesh;

    fn raw(positions: &[[f64; 3]], triangles: &[[u32; 3]]) -> RawMesh {
        RawMesh {
            positions: positions.iter().copied().map(DVec3::from_array).collect(),
            triangles: triangles.to_vec(),
            polygons_triangulated: 0,
            face_offsets: (0..triangles.len() as u32).collect(),
            path: PathBuf::from("test.obj"),
        }
    }

    /// Asserts the output invariants: ids in range, no repeated vertex, every undirected edge in at
    /// most two facets, and those two traversing it in opposite directions.
    fn assert_clean(mesh: &TriMesh) {
        let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
        for t in &mesh.triangles {
            assert!(
                t.iter().all(|&v| (v as usize) < mesh.positions.len()),
                "{t:?}"
            );
            assert!(t[0] != t[1] && t[1] != t[2] && t[0] != t[2], "{t:?}");
            for k in 0..3 {
                *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &n) in &directed {
            assert_eq!(
                n, 1,
                "edge {a}->{b} traversed {n} times in the same direction"
            );
        }
    }

    const CUBE_POINTS: [[f64; 3]; 8] = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [1.0, 1.0, 1.0],
    ];
    /// The unit cube, outward.
    const CUBE: [[u32; 3]; 12] = [
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];

    #[test]
    fn a_clean_cube_is_unchanged() {
        let (mesh, origin, repairs) = repair(raw(&CUBE_POINTS, &CUBE)).unwrap();
        assert_eq!(mesh.triangles, CUBE.to_vec());
        assert_eq!(origin, (0..12).collect::<Vec<u32>>());
        assert_eq!(repairs.changes(), 0);
        assert_eq!(
            (
                repairs.components,
                repairs.closed_components,
                repairs.boundary_edges
            ),
            (1, 1, 0)
        );
        assert!((mesh.signed_volume() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn welds_a_soup_of_two_triangles() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [-0.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let (mesh, _, repairs) = repair(raw(&points, &[[0, 1, 2], [3, 4, 5]])).unwrap();
        assert_eq!(repairs.merged_vertices, 2);
        assert_eq!(repairs.isolated_vertices, 0);
        assert_eq!(mesh.vertex_count(), 4);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [0, 2, 3]]);
        assert_eq!((repairs.components, repairs.boundary_edges), (1, 4));
        assert_clean(&mesh);
    }

    #[test]
    fn drops_duplicated_facets_keeping_the_first() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let (mesh, origin, repairs) =
            repair(raw(&points, &[[0, 1, 2], [2, 1, 0], [1, 3, 2], [1, 2, 0]])).unwrap();
        assert_eq!(repairs.duplicate_facets, 2);
        assert_eq!(origin, vec![0, 2]);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [1, 3, 2]]);
        assert_clean(&mesh);
    }

    #[test]
    fn drops_degenerate_and_zero_area_facets() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 0.0, 0.0],
        ];
        let triangles = [[0, 1, 2], [0, 1, 3], [0, 0, 3], [0, 4, 3], [1, 4, 3]];
        let (mesh, origin, repairs) = repair(raw(&points, &triangles)).unwrap();
        assert_eq!(repairs.zero_area_facets, 1);
        assert_eq!(repairs.degenerate_facets, 2);
        assert_eq!(repairs.duplicate_facets, 1);
        assert_eq!(origin, vec![1]);
        // Vertex 2 was used only by the zero-area facet.
        assert_eq!(repairs.isolated_vertices, 1);
        assert_eq!(mesh.positions.len(), 3);
    }

    #[test]
    fn detaches_the_third_page_of_a_book() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, 0.0, 1.0],
            [0.5, -1.0, 0.3],
        ];
        // Facets 0 and 1 run 0 -> 1, facet 2 runs 1 -> 0: 0 and 2 are kept together.
        let (mesh, origin, repairs) =
            repair(raw(&points, &[[0, 1, 2], [0, 1, 3], [1, 0, 4]])).unwrap();
        assert_eq!(repairs.non_manifold_edges, 1);
        assert_eq!(origin, vec![0, 1, 2]);
        assert_eq!(mesh.vertex_count(), 7);
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [5, 6, 3], [1, 0, 4]]);
        assert_eq!(mesh.positions[5], mesh.positions[0]);
        assert_eq!(mesh.positions[6], mesh.positions[1]);
        assert_eq!(repairs.components, 2);
        assert_clean(&mesh);
    }

    #[test]
    fn book_without_compatible_pages_keeps_the_first_two() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 1.0, 0.0],
            [0.5, 0.0, 1.0],
            [0.5, -1.0, 0.3],
        ];
        let (mesh, _, repairs) = repair(raw(&points, &[[0, 1, 2], [0, 1, 3], [0, 1, 4]])).unwrap();
        assert_eq!(repairs.non_manifold_edges, 1);
        assert_eq!(mesh.triangles[2], [5, 6, 4]);
        // The first two now agree: one of them was flipped.
        assert_eq!(repairs.flipped_facets, 1);
        assert_clean(&mesh);
    }

    #[test]
    fn splits_the_apex_of_two_cones_touching_at_a_vertex() {
        let mut points = vec![[0.0, 0.0, 0.0]];
        for z in [1.0, -1.0] {
            points.extend([[1.0, 0.0, z], [0.0, 1.0, z], [-1.0, 0.0, z], [0.0, -1.0, z]]);
        }
        let mut triangles = Vec::new();
        for ring in [1u32, 5] {
            for i in 0..4 {
                triangles.push([0, ring + i, ring + (i + 1) % 4]);
            }
        }
        let (mesh, _, repairs) = repair(raw(&points, &triangles)).unwrap();
        assert_eq!(repairs.non_manifold_vertices, 1);
        assert_eq!(mesh.vertex_count(), 10);
        assert!(mesh.triangles[..4].iter().all(|t| t[0] == 0));
        assert!(mesh.triangles[4..].iter().all(|t| t[0] == 9));
        assert_eq!(mesh.positions[9], DVec3::ZERO);
        assert_eq!((repairs.components, repairs.boundary_edges), (2, 8));
        assert_clean(&mesh);
    }

    #[test]
    fn orients_a_cube_with_half_its_facets_flipped() {
        let flipped: Vec<[u32; 3]> = CUBE
            .iter()
            .enumerate()
            .map(|(f, &[a, b, c])| if f % 2 == 0 { [a, c, b] } else { [a, b, c] })
            .collect();
        let (mesh, _, repairs) = repair(raw(&CUBE_POINTS, &flipped)).unwrap();
        assert_eq!(repairs.flipped_facets, 6);
        assert_eq!(mesh.triangles, CUBE.to_vec());
        assert!(mesh.signed_volume() > 0.0);
        assert_clean(&mesh);
    }

    #[test]
    fn turns_an_inside_out_cube_outward() {
        let inside_out: Vec<[u32; 3]> = CUBE.iter().map(|&[a, b, c]| [a, c, b]).collect();
        let (mesh, _, repairs) = repair(raw(&CUBE_POINTS, &inside_out)).unwrap();
        assert_eq!(repairs.flipped_facets, 12);
        assert!((mesh.signed_volume() - 1.0).abs() < 1e-12);
        assert_clean(&mesh);
    }

    #[test]
    fn leaves_a_moebius_strip_as_it_was() {
        let n = 8;
        let point = |i: usize, w: f64| {
            let t = std::f64::consts::TAU * i as f64 / n as f64;
            let r = 1.0 + w * (t / 2.0).cos();
            [r * t.cos(), r * t.sin(), w * (t / 2.0).sin()]
        };
        // Vertex 2i is the top of column i, 2i + 1 its bottom; the last column joins the first twisted.
        let points: Vec<[f64; 3]> = (0..n)
            .flat_map(|i| [point(i, 0.3), point(i, -0.3)])
            .collect();
        let mut triangles = Vec::new();
        for i in 0..n as u32 {
            let (t, b) = (2 * i, 2 * i + 1);
            let (t1, b1) = if i + 1 < n as u32 {
                (t + 2, b + 2)
            } else {
                (1, 0)
            };
            triangles.push([t, b, b1]);
            triangles.push([t, b1, t1]);
        }
        // Scramble some orientations: repair must not touch them either.
        triangles[3].swap(0, 1);
        triangles[8].swap(1, 2);
        let (mesh, _, repairs) = repair(raw(&points, &triangles)).unwrap();
        assert_eq!(repairs.non_orientable_components, 1);
        assert_eq!(repairs.flipped_facets, 0);
        assert_eq!(mesh.triangles, triangles);
        assert_eq!((repairs.components, repairs.closed_components), (1, 0));
    }

    #[test]
    fn drops_an_isolated_vertex_keeping_the_order() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [9.0, 9.0, 9.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let (mesh, _, repairs) = repair(raw(&points, &[[0, 1, 3], [1, 4, 3]])).unwrap();
        assert_eq!(
            repairs,
            Repairs {
                isolated_vertices: 1,
                components: 1,
                boundary_edges: 4,
                ..Repairs::default()
            }
        );
        assert_eq!(
            mesh.positions,
            [0, 1, 3, 4].map(|i| DVec3::from_array(points[i])).to_vec()
        );
        assert_eq!(mesh.triangles, vec![[0, 1, 2], [1, 3, 2]]);
    }

    #[test]
    fn refuses_empty_and_invalid_meshes() {
        let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        for bad in [
            raw(&[], &[]),
            raw(&points, &[]),
            raw(&points, &[[0, 1, 1], [2, 2, 2]]),
        ] {
            let error = repair(bad).unwrap_err();
            assert!(matches!(error, MeshError::Empty { .. }), "{error:?}");
        }
        let error = repair(raw(&points, &[[0, 1, 3]])).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::IndexOutOfRange {
                    facet: 0,
                    index: 3,
                    vertices: 3,
                    line: None,
                    ..
                }
            ),
            "{error:?}"
        );
        let error =
            repair(raw(&[[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0]], &[[0, 1, 0]])).unwrap_err();
        assert!(
            matches!(
                error,
                MeshError::NonFinite {
                    vertex: 1,
                    line: None,
                    ..
                }
            ),
            "{error:?}"
        );
    }
}
