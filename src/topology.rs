//! Facet–facet adjacency and vertex–facet incidence of a [`TriMesh`].
//!
//! After intake every undirected edge has at most two facets, so the dual graph is stored as
//! `neighbors[f][i]`: the facet across edge `i` of `f` (from corner `i` to corner `i + 1`), or
//! [`NO_FACET`] on the mesh boundary. Vertex–facet incidence is in CSR form.

use crate::mesh::TriMesh;
use bevy_ecs::resource::Resource;
use std::collections::HashMap;

/// Marks "no facet" in [`Topology::neighbors`]: the edge lies on the mesh boundary.
pub const NO_FACET: u32 = u32::MAX;

/// Adjacency and incidence of one mesh; a resource of the engine's World.
#[derive(Clone, Debug, Default, PartialEq, Eq, Resource)]
pub struct Topology {
    /// `neighbors[f][i]` is the facet sharing edge (corner i, corner i+1) of `f`, or [`NO_FACET`].
    pub neighbors: Vec<[u32; 3]>,
    /// CSR offsets into [`Topology::vertex_facet_ids`]: vertex `v`'s facets are
    /// `vertex_facet_ids[vertex_facet_offsets[v]..vertex_facet_offsets[v + 1]]`, in increasing id order.
    pub vertex_facet_offsets: Vec<u32>,
    /// Concatenated incident facet lists.
    pub vertex_facet_ids: Vec<u32>,
    /// `true` for vertices on the mesh boundary (an incident edge with one facet).
    pub vertex_on_boundary: Vec<bool>,
}

impl Topology {
    /// Builds the adjacency of `mesh`. Edges with more than two facets (which intake removes) are
    /// treated as boundary for the extra facets: only the first two facets of an edge are linked.
    pub fn new(mesh: &TriMesh) -> Self {
        let nf = mesh.triangles.len();
        let nv = mesh.positions.len();
        let mut neighbors = vec![[NO_FACET; 3]; nf];
        let mut open: HashMap<(u32, u32), (u32, u8)> = HashMap::with_capacity(nf * 2);
        for (f, tri) in mesh.triangles.iter().enumerate() {
            for i in 0..3 {
                let (a, b) = (tri[i], tri[(i + 1) % 3]);
                let key = (a.min(b), a.max(b));
                match open.remove(&key) {
                    Some((g, j)) if neighbors[g as usize][j as usize] == NO_FACET => {
                        neighbors[g as usize][j as usize] = f as u32;
                        neighbors[f][i] = g;
                    }
                    Some(_) => {}
                    None => {
                        open.insert(key, (f as u32, i as u8));
                    }
                }
            }
        }
        let mut counts = vec![0u32; nv + 1];
        for tri in &mesh.triangles {
            for &v in tri {
                counts[v as usize + 1] += 1;
            }
        }
        for v in 0..nv {
            counts[v + 1] += counts[v];
        }
        let offsets = counts;
        let mut cursor = offsets.clone();
        let mut ids = vec![0u32; offsets[nv] as usize];
        for (f, tri) in mesh.triangles.iter().enumerate() {
            for &v in tri {
                ids[cursor[v as usize] as usize] = f as u32;
                cursor[v as usize] += 1;
            }
        }
        let mut on_boundary = vec![false; nv];
        for (f, tri) in mesh.triangles.iter().enumerate() {
            for i in 0..3 {
                if neighbors[f][i] == NO_FACET {
                    on_boundary[tri[i] as usize] = true;
                    on_boundary[tri[(i + 1) % 3] as usize] = true;
                }
            }
        }
        Topology {
            neighbors,
            vertex_facet_offsets: offsets,
            vertex_facet_ids: ids,
            vertex_on_boundary: on_boundary,
        }
    }

    /// The facets incident to vertex `v`, in increasing id order.
    pub fn vertex_facets(&self, v: u32) -> &[u32] {
        let lo = self.vertex_facet_offsets[v as usize] as usize;
        let hi = self.vertex_facet_offsets[v as usize + 1] as usize;
        &self.vertex_facet_ids[lo..hi]
    }

    /// Number of facets.
    pub fn facet_count(&self) -> usize {
        self.neighbors.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn two_triangles_share_one_edge() {
        let mesh = TriMesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)],
            triangles: vec![[0, 1, 2], [1, 3, 2]],
        };
        let t = Topology::new(&mesh);
        assert_eq!(t.neighbors[0], [NO_FACET, 1, NO_FACET]);
        assert_eq!(t.neighbors[1], [NO_FACET, NO_FACET, 0]);
        assert_eq!(t.vertex_facets(1), &[0, 1]);
        assert_eq!(t.vertex_facets(3), &[1]);
        assert!(t.vertex_on_boundary.iter().all(|&b| b));
    }
}
