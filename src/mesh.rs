//! The indexed triangle surface mesh every stage reads.

use glam::DVec3;

/// An indexed triangle surface mesh 𝒮 = (𝒱, ℰ, ℱ).
///
/// Invariant after intake ([`crate::io::load`]): every index is `< positions.len()`, every coordinate is
/// finite, no triangle repeats a vertex. Orientation is consistent per connected component.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Facets as counter-clockwise (outward) vertex triples.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// Number of facets |ℱ|.
    pub fn facet_count(&self) -> usize {
        self.triangles.len()
    }

    /// Number of vertices |𝒱|.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// The three corner positions of facet `f`.
    pub fn facet_points(&self, f: usize) -> [DVec3; 3] {
        let [a, b, c] = self.triangles[f];
        [
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        ]
    }

    /// Area-scaled normal (b − a) × (c − a) / 2 of facet `f`: its length is the facet's area.
    pub fn facet_vector_area(&self, f: usize) -> DVec3 {
        let [a, b, c] = self.facet_points(f);
        (b - a).cross(c - a) * 0.5
    }

    /// Centroid c(f) = (a + b + c) / 3.
    pub fn facet_centroid(&self, f: usize) -> DVec3 {
        let [a, b, c] = self.facet_points(f);
        (a + b + c) / 3.0
    }

    /// Signed enclosed volume Σ_f a·(b × c) / 6: positive for a closed mesh with outward normals.
    pub fn signed_volume(&self) -> f64 {
        (0..self.facet_count())
            .map(|f| {
                let [a, b, c] = self.facet_points(f);
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Axis-aligned bounding box `(min, max)`, or `None` for an empty mesh.
    pub fn bounds(&self) -> Option<(DVec3, DVec3)> {
        let first = *self.positions.first()?;
        Some(
            self.positions
                .iter()
                .fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))),
        )
    }
}
