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
        self.polygons[p].iter().map(|&v| self.positions[v as usize])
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
pub fn newell_vector(points: impl IntoIterator<Item = DVec3>) -> DVec3 {
    let mut it = points.into_iter();
    let Some(first) = it.next() else {
        return DVec3::ZERO;
    };
    // Relative to the first point, for precision far from the origin; the terms touching it vanish.
    let (mut sum, mut prev) = (DVec3::ZERO, DVec3::ZERO);
    for p in it {
        let q = p - first;
        sum += prev.cross(q);
        prev = q;
    }
    sum
}

/// Triangulates one polygon loop by ear clipping in the plane ⟂ its Newell normal: `n − 2`
/// triangles of the loop's own vertices, oriented as the loop, none outside a simple polygon (a fan
/// from the first vertex covers the outside of a concave polygon). Loops that are not simple, or
/// degenerate ones, fall back to the fan once no ear is left, so the result always has `n − 2`
/// triangles. O(n³) in the worst case; output polygons have few vertices.
pub fn triangulate(positions: &[DVec3], polygon: &[u32]) -> Vec<[u32; 3]> {
    let n = polygon.len();
    if n < 3 {
        return Vec::new();
    }
    let normal = newell_normal(positions, polygon);
    let (e1, e2) = if normal == DVec3::ZERO {
        (DVec3::X, DVec3::Y)
    } else {
        let e1 = normal.any_orthonormal_vector();
        (e1, normal.cross(e1))
    };
    let flat: Vec<glam::DVec2> = polygon
        .iter()
        .map(|&v| {
            let p = positions[v as usize] - positions[polygon[0] as usize];
            glam::DVec2::new(p.dot(e1), p.dot(e2))
        })
        .collect();
    let cross = |a: glam::DVec2, b: glam::DVec2, c: glam::DVec2| (b - a).perp_dot(c - a);
    let mut ring: Vec<usize> = (0..n).collect();
    let mut out = Vec::with_capacity(n - 2);
    while ring.len() > 3 {
        let m = ring.len();
        let ear = (0..m).find(|&i| {
            let (a, b, c) = (ring[(i + m - 1) % m], ring[i], ring[(i + 1) % m]);
            if cross(flat[a], flat[b], flat[c]) <= 0.0 {
                return false;
            }
            ring.iter().all(|&k| {
                k == a
                    || k == b
                    || k == c
                    || cross(flat[a], flat[b], flat[k]) < 0.0
                    || cross(flat[b], flat[c], flat[k]) < 0.0
                    || cross(flat[c], flat[a], flat[k]) < 0.0
            })
        });
        let i = ear.unwrap_or(1);
        let (a, b, c) = (ring[(i + m - 1) % m], ring[i], ring[(i + 1) % m]);
        out.push([polygon[a], polygon[b], polygon[c]]);
        ring.remove(i);
    }
    out.push([polygon[ring[0]], polygon[ring[1]], polygon[ring[2]]]);
    out
}

/// A way a polygon mesh fails to be a valid oriented 2-manifold polygon mesh.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PolyMeshDefect {
    /// A polygon with fewer than three vertices.
    #[error("polygon {polygon} has {len} vertices (fewer than three)")]
    TooFewVertices {
        /// The polygon.
        polygon: usize,
        /// Its vertex count.
        len: usize,
    },
    /// A vertex id past the positions.
    #[error("polygon {polygon} refers to vertex {vertex}, past the {count} positions")]
    IndexOutOfRange {
        /// The polygon.
        polygon: usize,
        /// The vertex id.
        vertex: u32,
        /// The number of positions.
        count: usize,
    },
    /// A vertex twice in one loop.
    #[error("polygon {polygon} visits vertex {vertex} twice")]
    RepeatedVertex {
        /// The polygon.
        polygon: usize,
        /// The vertex.
        vertex: u32,
    },
    /// A directed edge in two polygons: an edge in more than two polygons, or two polygons
    /// traversing a shared edge in the same direction (inconsistent orientation).
    #[error("edge {from}→{to} is traversed in the same direction by polygons {first} and {second}")]
    DuplicateDirectedEdge {
        /// Edge start.
        from: u32,
        /// Edge end.
        to: u32,
        /// One polygon.
        first: usize,
        /// The other.
        second: usize,
    },
}

impl PolyMesh {
    /// Checks that every polygon has at least three distinct, valid vertices and every directed
    /// edge is in at most one polygon, which together mean each edge is in at most two polygons,
    /// traversed in opposite directions. Returns the first defect found, in polygon order.
    pub fn validate(&self) -> Result<(), PolyMeshDefect> {
        let mut directed: std::collections::HashMap<(u32, u32), usize> =
            std::collections::HashMap::new();
        for (p, poly) in self.polygons.iter().enumerate() {
            if poly.len() < 3 {
                return Err(PolyMeshDefect::TooFewVertices {
                    polygon: p,
                    len: poly.len(),
                });
            }
            let mut sorted = poly.clone();
            sorted.sort_unstable();
            if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
                return Err(PolyMeshDefect::RepeatedVertex {
                    polygon: p,
                    vertex: w[0],
                });
            }
            if let Some(&v) = poly.iter().find(|&&v| v as usize >= self.positions.len()) {
                return Err(PolyMeshDefect::IndexOutOfRange {
                    polygon: p,
                    vertex: v,
                    count: self.positions.len(),
                });
            }
            for i in 0..poly.len() {
                let e = (poly[i], poly[(i + 1) % poly.len()]);
                if let Some(&q) = directed.get(&e) {
                    return Err(PolyMeshDefect::DuplicateDirectedEdge {
                        from: e.0,
                        to: e.1,
                        first: q,
                        second: p,
                    });
                }
                directed.insert(e, p);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ear_clipping_keeps_a_concave_polygon_inside() {
        // An L: a fan from vertex 0 would cover the missing square's corner (1.5, 1.5).
        let positions: Vec<DVec3> = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .iter()
        .map(|&(x, y)| DVec3::new(x, y, 0.0))
        .collect();
        let polygon: Vec<u32> = (0..6).collect();
        let triangles = triangulate(&positions, &polygon);
        assert_eq!(triangles.len(), 4);
        let mut area = 0.0;
        for t in &triangles {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            let z = (b - a).cross(c - a).z;
            assert!(z > 0.0, "orientation kept");
            area += 0.5 * z;
            // The notch's corner region is not covered.
            let centroid = (a + b + c) / 3.0;
            assert!(
                !(centroid.x > 1.0 && centroid.y > 1.0),
                "{t:?} lies in the notch"
            );
        }
        assert!((area - 3.0).abs() < 1e-12);
    }
}
