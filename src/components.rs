//! Components carried by facet and vertex entities, shared by the kernels and the engine.
//!
//! Facets and vertices are spawned once per mesh, each kind in one archetype in dense-id order, so
//! that a query's contiguous slices are indexed by the id (see `rectmesh-systems`). These types are
//! plain data: the kernels take slices of them and never need a World. The metric component is
//! [`crate::metric::FacetMetric`] itself.

use bevy_ecs::component::Component;
use glam::DVec3;

/// Dense facet id: the facet's row in the mesh after intake (0‥|ℱ|).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Component)]
pub struct FacetId(pub u32);

/// Dense vertex id: the vertex's row in the mesh after intake (0‥|𝒱|).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Component)]
pub struct VertexId(pub u32);

/// Per-facet geometry: unit normal n_f (the smoothed one when normal smoothing is on), centroid c(f)
/// and area.
#[derive(Clone, Copy, Debug, Default, PartialEq, Component)]
pub struct FacetGeometry {
    /// Unit normal n_f used by the tolerance region.
    pub normal: DVec3,
    /// Centroid c(f).
    pub centroid: DVec3,
    /// Area |f|.
    pub area: f64,
}

/// Coverage count v(f): the number of placed generators whose covering set holds the facet.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Component)]
pub struct Coverage(pub u32);

/// Vertex position.
#[derive(Clone, Copy, Debug, Default, PartialEq, Component)]
pub struct VertexPosition(pub DVec3);

/// Per-vertex conformity contribution E_f(v).
#[derive(Clone, Copy, Debug, Default, PartialEq, Component)]
pub struct Conformity(pub f64);

impl FacetGeometry {
    /// The geometry of every facet of `mesh`. A facet too small to have a normal (its vector area
    /// vanishes) gets the normal of its largest-area edge neighbour, or +z if it has none.
    pub fn of_mesh(
        mesh: &crate::TriMesh,
        topology: &crate::topology::Topology,
    ) -> Vec<FacetGeometry> {
        let mut out: Vec<FacetGeometry> = (0..mesh.facet_count())
            .map(|f| {
                let a = mesh.facet_vector_area(f);
                FacetGeometry {
                    normal: a.normalize_or_zero(),
                    centroid: mesh.facet_centroid(f),
                    area: a.length(),
                }
            })
            .collect();
        for f in 0..out.len() {
            if out[f].normal == DVec3::ZERO {
                let best = topology.neighbors[f]
                    .iter()
                    .filter(|&&g| g != crate::topology::NO_FACET)
                    .map(|&g| &out[g as usize])
                    .filter(|g| g.normal != DVec3::ZERO)
                    .max_by(|a, b| a.area.total_cmp(&b.area))
                    .map_or(DVec3::Z, |g| g.normal);
                out[f].normal = best;
            }
        }
        out
    }
}

impl From<FacetId> for u32 {
    fn from(id: FacetId) -> u32 {
        id.0
    }
}

impl From<VertexId> for u32 {
    fn from(id: VertexId) -> u32 {
        id.0
    }
}
