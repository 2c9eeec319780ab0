//! A polygon surface mesh: the output of the meshing stage and the input of `rectmesh inspect`.

use glam::DVec3;

/// A polygon mesh: vertex positions and polygons as loops of vertex ids, counter-clockwise seen
/// from the side the input surface's normals point to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PolyMesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Polygons, each a loop of at least three distinct vertex ids.
    pub polygons: Vec<Vec<u32>>,
}

impl PolyMesh {
    /// The positions of polygon `p`'s vertices, in loop order.
    pub fn polygon_points(&self, p: usize) -> impl Iterator<Item = DVec3> + '_ {
        self.polygons[p]
            .iter()
            .map(|&v| self.positions[v as usize])
    }

    /// The Newell normal of polygon `p` (unit, or zero for a degenerate polygon).
    pub fn newell_normal(&self, p: usize) -> DVec3 {
        newell_normal(&self.positions, &self.polygons[p])
    }
}

/// The Newell normal Σ (p_i × p_{i+1}) of a loop of positions, normalised (zero when degenerate).
/// Its length before normalisation is twice the area of the loop's projection on its best plane.
pub fn newell_normal(positions: &[DVec3], polygon: &[u32]) -> DVec3 {
    newell_vector(polygon.iter().map(|&v| positions[v as usize])).normalize_or_zero()
}

/// Σ (p_i × p_{i+1}) over a closed loop of points (twice the vector area).
pub fn newell_vector(points: impl Iterator<Item = DVec3> + Clone) -> DVec3 {
    let mut sum = DVec3::ZERO;
    let mut it = points.clone();
    let Some(first) = it.next() else {
        return sum;
    };
    // Relative to the first point, for precision far from the origin; the closing term is zero.
    let mut prev = DVec3::ZERO;
    for p in points {
        let q = p - first;
        sum += prev.cross(q);
        prev = q;
    }
    sum
}
