//! The edit of the unit sphere, shared by `tests/session.rs` and
//! `examples/incremental_session.rs` (which includes this file by path).

use glam::DVec3;
use rectmesh::TriMesh;
use rectmesh::components::VertexId;

/// Moves of a geodesic disc covering 1% of the unit sphere's area (cap cos θ = 0.98, around the
/// first vertex), each vertex displaced by 2% of the disc radius θ along its normal.
pub fn sphere_disc_moves(mesh: &TriMesh) -> Vec<(VertexId, DVec3)> {
    let centre = mesh.positions[0].normalize();
    let radius = 0.98f64.acos();
    mesh.positions
        .iter()
        .enumerate()
        .filter(|(_, p)| p.normalize().dot(centre) >= 0.98)
        .map(|(v, p)| (VertexId(v as u32), *p + p.normalize() * (0.02 * radius)))
        .collect()
}
