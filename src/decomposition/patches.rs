//! Patches: small connected groups of facets that a flood can accept whole.
//!
//! A patch is a connected component (through shared edges) of the facets of one run of
//! [`PATCH_RANKS`] consecutive Morton ranks ([`MeshOrder`](super::blockset::MeshOrder)), so it is a
//! compact piece of the surface. With each patch go its facets, its distinct vertices, its
//! *rim* (the distinct facets outside it that share an edge with it) and three boxes: of its
//! facets' centroids, of their normals and of their vertices.
//!
//! # Whole acceptance
//! A flood accepts a facet k reached from an accepted neighbour when a predicate P(k) holds. If
//! every facet of a patch p satisfies P and one facet of p is accepted, then every facet of p is
//! accepted (p is connected), and the facets reached from p are exactly p's rim. A flood may
//! therefore, on first reaching p, check P on p's boxes instead (a test that implies P for every
//! facet of p) and, when it passes, accept p's facets at once and test only p's rim. The accepted
//! set, and everything derived from it as a set, is that of the facet-by-facet flood.

use glam::DVec3;

use crate::topology::NO_FACET;

/// Ranks per patch run: one block of [`BlockSet`](super::blockset::BlockSet)s, 64 facets, about an
/// 8 × 8 piece of a regular mesh. (amo construction, callgrind: 16 → 22.98 G instructions, 32 →
/// 22.08, 64 → 21.90, 128 → 22.24; 25.02 G without patches.)
pub const PATCH_RANKS: usize = 64;

/// The patches of a mesh in rank layout (see the module docs). Per-patch lists are stored
/// compressed (CSR): the items of patch p are `items[start[p]..start[p + 1]]`.
#[derive(Clone, Debug, Default)]
pub struct Patches {
    /// The patch of each facet rank.
    pub(crate) of_facet: Vec<u32>,
    facet_start: Vec<u32>,
    facets: Vec<u32>,
    vertex_start: Vec<u32>,
    vertices: Vec<u32>,
    rim_start: Vec<u32>,
    rim: Vec<u32>,
    /// Per patch, from the geometry of the last [`Patches::refresh`]: the boxes of its facets'
    /// centroids and of its vertices in centre–half form ([`Enclosure`]), the box of its
    /// vertices (min, max: the union of its facets' boxes) and the box of its facets' normals.
    pub(crate) centroids: Vec<Enclosure>,
    pub(crate) vertex_enclosure: Vec<Enclosure>,
    pub(crate) vertex_box: Vec<[DVec3; 2]>,
    pub(crate) normal_box: Vec<[DVec3; 2]>,
}

/// A box `center ± half` that contains a given box `[lo, hi]` exactly (the half extents are
/// rounded up), with a bound `norm1` on |p|₁ over it: what
/// [`CoveringFrame::box_within`](crate::metric::corners::CoveringFrame::box_within) reads.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Enclosure {
    pub(crate) center: DVec3,
    pub(crate) half: DVec3,
    pub(crate) norm1: f64,
}

impl Enclosure {
    /// The enclosure of `[lo, hi]`: each computed difference is within a relative 2⁻⁵³ of the
    /// exact one, so the relative 10⁻¹⁵ (plus the smallest normal number) covers it; `norm1`
    /// is rounded up likewise.
    fn of([lo, hi]: [DVec3; 2]) -> Self {
        let center = 0.5 * (lo + hi);
        let half = (hi - center).max(center - lo) * (1.0 + 1e-15) + f64::MIN_POSITIVE;
        let norm1 = lo.abs().max(hi.abs()).element_sum() * (1.0 + 1e-15);
        Enclosure {
            center,
            half,
            norm1,
        }
    }
}

impl Patches {
    /// The patches of the facets with edge neighbours `neighbors` and corners `triangles` (ranks),
    /// without their geometry ([`Patches::refresh`] adds it).
    pub fn new(neighbors: &[[u32; 3]], triangles: &[[u32; 3]]) -> Self {
        let n = neighbors.len();
        let mut of_facet = vec![u32::MAX; n];
        let (mut facet_start, mut facets) = (vec![0u32], Vec::with_capacity(n));
        let (mut vertex_start, mut vertices) = (vec![0u32], Vec::new());
        let (mut rim_start, mut rim) = (vec![0u32], Vec::new());
        let mut stack = Vec::new();
        for run in (0..n).step_by(PATCH_RANKS) {
            let end = (run + PATCH_RANKS).min(n);
            for seed in run..end {
                if of_facet[seed] != u32::MAX {
                    continue;
                }
                let p = (facet_start.len() - 1) as u32;
                let first = facets.len();
                of_facet[seed] = p;
                stack.push(seed as u32);
                while let Some(h) = stack.pop() {
                    facets.push(h);
                    for &k in &neighbors[h as usize] {
                        let inside = (run..end).contains(&(k as usize));
                        if k != NO_FACET && inside && of_facet[k as usize] == u32::MAX {
                            of_facet[k as usize] = p;
                            stack.push(k);
                        }
                    }
                }
                let members = &mut facets[first..];
                members.sort_unstable();
                let (mut vs, mut ks): (Vec<u32>, Vec<u32>) = (Vec::new(), Vec::new());
                for &h in members.iter() {
                    vs.extend(triangles[h as usize]);
                    ks.extend(
                        neighbors[h as usize]
                            .iter()
                            .filter(|&&k| k != NO_FACET && of_facet[k as usize] != p),
                    );
                }
                vs.sort_unstable();
                vs.dedup();
                ks.sort_unstable();
                ks.dedup();
                vertices.extend(vs);
                rim.extend(ks);
                facet_start.push(facets.len() as u32);
                vertex_start.push(vertices.len() as u32);
                rim_start.push(rim.len() as u32);
            }
        }
        Patches {
            of_facet,
            facet_start,
            facets,
            vertex_start,
            vertices,
            rim_start,
            rim,
            ..Default::default()
        }
    }

    /// Recomputes the boxes from the geometry by rank (after a vertex edit: the patches, a matter
    /// of topology, stay).
    pub fn refresh(&mut self, normals: &[DVec3], centroids: &[DVec3], positions: &[DVec3]) {
        let boxed = |points: &mut dyn Iterator<Item = DVec3>| {
            points.fold([DVec3::INFINITY, DVec3::NEG_INFINITY], |[lo, hi], p| {
                [lo.min(p), hi.max(p)]
            })
        };
        let count = self.len();
        self.centroids = (0..count)
            .map(|p| {
                Enclosure::of(boxed(
                    &mut self.facets(p).iter().map(|&h| centroids[h as usize]),
                ))
            })
            .collect();
        self.normal_box = (0..count)
            .map(|p| boxed(&mut self.facets(p).iter().map(|&h| normals[h as usize])))
            .collect();
        self.vertex_box = (0..count)
            .map(|p| boxed(&mut self.vertices(p).iter().map(|&v| positions[v as usize])))
            .collect();
        self.vertex_enclosure = self.vertex_box.iter().map(|&b| Enclosure::of(b)).collect();
    }

    /// Number of patches.
    pub fn len(&self) -> usize {
        self.facet_start.len() - 1
    }

    /// Whether there is no patch.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The facet ranks of patch `p`, increasing.
    pub fn facets(&self, p: usize) -> &[u32] {
        &self.facets[self.facet_start[p] as usize..self.facet_start[p + 1] as usize]
    }

    /// The distinct vertex ranks of patch `p`'s facets, increasing.
    pub fn vertices(&self, p: usize) -> &[u32] {
        &self.vertices[self.vertex_start[p] as usize..self.vertex_start[p + 1] as usize]
    }

    /// The distinct facet ranks outside patch `p` that share an edge with it, increasing.
    pub fn rim(&self, p: usize) -> &[u32] {
        &self.rim[self.rim_start[p] as usize..self.rim_start[p + 1] as usize]
    }
}

/// The smallest n · `axis` over the box `[lo, hi]` of normals n, computed with a rounding far
/// below 10⁻¹² for unit vectors: a patch whose value exceeds `c + 1e-12` has n · axis > c, as
/// computed, at every facet.
pub fn min_dot(axis: DVec3, [lo, hi]: [DVec3; 2]) -> f64 {
    (axis * lo).min(axis * hi).element_sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of 160 triangles (two per quad) in a row: patches are runs of 64 ranks, connected,
    /// and together hold every facet once; rims are the outside neighbours.
    #[test]
    fn patches_partition_the_facets_into_connected_runs() {
        let quads = 80u32;
        let (mut neighbors, mut triangles) = (Vec::new(), Vec::new());
        for q in 0..quads {
            let (a, b, c, d) = (2 * q, 2 * q + 1, 2 * q + 2, 2 * q + 3);
            let (lower, upper) = (2 * q, 2 * q + 1);
            triangles.push([a, c, b]);
            triangles.push([b, c, d]);
            let left = if q == 0 { NO_FACET } else { lower - 1 };
            let right = if q + 1 == quads { NO_FACET } else { upper + 1 };
            neighbors.push([NO_FACET, upper, left]);
            neighbors.push([lower, right, NO_FACET]);
        }
        let patches = Patches::new(&neighbors, &triangles);
        assert_eq!(patches.len(), 3);
        let mut all: Vec<u32> = (0..3).flat_map(|p| patches.facets(p).to_vec()).collect();
        all.sort_unstable();
        assert_eq!(all, (0..160).collect::<Vec<u32>>());
        assert_eq!(patches.rim(0), &[64]);
        assert_eq!(patches.rim(1), &[63, 128]);
        assert_eq!(patches.rim(2), &[127]);
        assert_eq!(patches.vertices(1), &(64..130).collect::<Vec<u32>>()[..]);
        for h in 0..160u32 {
            assert!(
                patches
                    .facets(patches.of_facet[h as usize] as usize)
                    .contains(&h)
            );
        }
    }

    /// A run whose facets are not connected splits into one patch per component.
    #[test]
    fn a_disconnected_run_gives_several_patches() {
        let neighbors = vec![[NO_FACET; 3]; 3];
        let triangles = vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]];
        let patches = Patches::new(&neighbors, &triangles);
        assert_eq!(patches.len(), 3);
        assert!((0..3).all(|p| patches.rim(p).is_empty() && patches.facets(p).len() == 1));
    }
}
