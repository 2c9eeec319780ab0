//! Geodesic (class I) icosphere and the ellipsoid as its affine image.
//!
//! Each of the 20 icosahedron faces is cut into ν² triangles on the barycentric lattice
//! (i, j, k), i + j + k = ν, and every lattice point is projected radially onto the unit sphere:
//! F = 20ν², V = 10ν² + 2, E = 30ν². A lattice point is keyed by its canonical barycentric
//! weights over the icosahedron's vertex ids, so points on icosahedron edges and corners are shared
//! by the faces meeting there and evaluated from the same sum.

use glam::DVec3;

use super::builder::{Builder, Freedom};
use crate::mesh::TriMesh;

/// Icosahedron vertices (unnormalised; φ = golden ratio).
fn icosahedron() -> ([DVec3; 12], [[usize; 3]; 20]) {
    let p = (1.0 + 5f64.sqrt()) / 2.0;
    let v = [
        DVec3::new(-1.0, p, 0.0),
        DVec3::new(1.0, p, 0.0),
        DVec3::new(-1.0, -p, 0.0),
        DVec3::new(1.0, -p, 0.0),
        DVec3::new(0.0, -1.0, p),
        DVec3::new(0.0, 1.0, p),
        DVec3::new(0.0, -1.0, -p),
        DVec3::new(0.0, 1.0, -p),
        DVec3::new(p, 0.0, -1.0),
        DVec3::new(p, 0.0, 1.0),
        DVec3::new(-p, 0.0, -1.0),
        DVec3::new(-p, 0.0, 1.0),
    ];
    // Counter-clockwise seen from outside.
    let f = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (v, f)
}

/// Canonical key of a lattice point: its nonzero (icosahedron vertex, weight) pairs sorted by
/// vertex id, padded with `(usize::MAX, 0)`.
type Key = [(usize, usize); 3];

/// Unit icosphere of frequency `nu` (≥ 1), jittered on the sphere; `scale` then maps it
/// (component-wise) onto an ellipsoid, which keeps every vertex on that ellipsoid exactly and every
/// facet's orientation.
pub(crate) fn icosphere(nu: u32, scale: DVec3, jitter: f64, seed: u64) -> TriMesh {
    let nu = nu as usize;
    let (corners, faces) = icosahedron();
    let mut b: Builder<Key> = Builder::new();
    let mut ids = Vec::with_capacity((nu + 1) * (nu + 2) / 2);
    for face in faces {
        ids.clear();
        // Row-major over (i, j) with i + j ≤ ν: weight ν−i−j on face[0], i on face[1], j on face[2].
        for i in 0..=nu {
            for j in 0..=nu - i {
                let mut key: Key = [(usize::MAX, 0); 3];
                let mut n = 0;
                for (vid, w) in [(face[0], nu - i - j), (face[1], i), (face[2], j)] {
                    if w > 0 {
                        key[n] = (vid, w);
                        n += 1;
                    }
                }
                key.sort_unstable();
                ids.push(b.vertex(key, || {
                    let p = key
                        .iter()
                        .filter(|(_, w)| *w > 0)
                        .fold(DVec3::ZERO, |acc, &(vid, w)| acc + corners[vid] * w as f64);
                    let freedom = Freedom::Sphere {
                        center: DVec3::ZERO,
                        radius: 1.0,
                    };
                    (p.normalize(), freedom)
                }));
            }
        }
        // Index of lattice point (i, j) in the row-major list above.
        let at = |i: usize, j: usize| i * (nu + 1) - i * (i.saturating_sub(1)) / 2 + j;
        for i in 0..nu {
            for j in 0..nu - i {
                b.triangle([ids[at(i, j)], ids[at(i + 1, j)], ids[at(i, j + 1)]]);
                if i + j + 1 < nu {
                    b.triangle([ids[at(i + 1, j)], ids[at(i + 1, j + 1)], ids[at(i, j + 1)]]);
                }
            }
        }
    }
    let mut mesh = b.finish(jitter, seed);
    if scale != DVec3::ONE {
        for p in &mut mesh.positions {
            *p *= scale;
        }
    }
    mesh
}
