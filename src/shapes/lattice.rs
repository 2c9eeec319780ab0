//! Axis-aligned polycubes on a rectilinear lattice: the box and the CAD part.
//!
//! The solid is a set of occupied lattice cells; its surface is every cell face between an
//! occupied and an empty (or outside) cell, emitted as a quad split along one diagonal. Vertices
//! are welded by lattice index, so the result is watertight whenever the solid is a manifold
//! polycube (no two cells touching only along an edge or at a corner). A vertex's freedom follows
//! from the axes of the face normals around it: one axis → inside a planar face, two → on a
//! crease along the third axis, three → a corner (fixed).

use glam::DVec3;

use super::builder::{Builder, Freedom};
use crate::mesh::TriMesh;

/// Surface of the polycube on the lattice with vertex coordinates `coords[axis][i]`, whose cell
/// `[i, j, k]` (between lattice planes i and i+1 along x, …) is solid when `solid(cell)`.
fn polycube(coords: &[Vec<f64>; 3], solid: impl Fn([usize; 3]) -> bool) -> Builder<[usize; 3]> {
    let cells = coords.each_ref().map(|c| c.len() - 1);
    let mut quads: Vec<([[usize; 3]; 4], usize)> = Vec::new();
    for i in 0..cells[0] {
        for j in 0..cells[1] {
            for k in 0..cells[2] {
                let c = [i, j, k];
                if !solid(c) {
                    continue;
                }
                for axis in 0..3 {
                    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                    for positive in [false, true] {
                        let mut nb = c;
                        let outside = if positive {
                            nb[axis] += 1;
                            nb[axis] == cells[axis]
                        } else if c[axis] == 0 {
                            true
                        } else {
                            nb[axis] -= 1;
                            false
                        };
                        if !outside && solid(nb) {
                            continue;
                        }
                        let mut p0 = c;
                        p0[axis] += usize::from(positive);
                        let mut pu = p0;
                        pu[u] += 1;
                        let mut pv = p0;
                        pv[v] += 1;
                        let mut puv = pu;
                        puv[v] += 1;
                        // e_u × e_v = e_axis: (p0, pu, puv, pv) is counter-clockwise seen from +axis.
                        let corners = if positive {
                            [p0, pu, puv, pv]
                        } else {
                            [p0, pv, puv, pu]
                        };
                        quads.push((corners, axis));
                    }
                }
            }
        }
    }
    // Bit `axis` set when a face with a normal along `axis` touches the lattice point.
    let mut axes = std::collections::HashMap::<[usize; 3], u8>::new();
    for (corners, axis) in &quads {
        for p in corners {
            *axes.entry(*p).or_default() |= 1 << axis;
        }
    }
    let unit = [DVec3::X, DVec3::Y, DVec3::Z];
    let mut b = Builder::new();
    for (corners, _) in &quads {
        let [a, bb, c, d] = corners.map(|p| {
            b.vertex(p, || {
                let pos = DVec3::new(coords[0][p[0]], coords[1][p[1]], coords[2][p[2]]);
                let mask = axes[&p];
                let f = match mask.count_ones() {
                    1 => {
                        let axis = mask.trailing_zeros() as usize;
                        Freedom::Plane {
                            u: unit[(axis + 1) % 3],
                            v: unit[(axis + 2) % 3],
                        }
                    }
                    2 => Freedom::Line {
                        dir: unit[(!mask & 0b111).trailing_zeros() as usize],
                    },
                    _ => Freedom::Fixed,
                };
                (pos, f)
            })
        });
        b.quad(a, bb, c, d);
    }
    b
}

/// `cells + 1` lattice coordinates from `lo` to `hi`, exact at both ends.
fn ticks(lo: f64, hi: f64, cells: usize) -> Vec<f64> {
    (0..=cells)
        .map(|i| {
            let t = i as f64 / cells as f64;
            lo * (1.0 - t) + hi * t
        })
        .collect()
}

/// Box half extents.
pub(crate) const BOX_HALF: [f64; 3] = [1.0, 0.75, 0.5];

/// Segments along each box axis: n along x (the longest side), round(n·side/2) ≥ 1 along y, z.
pub(crate) fn box_cells(n: u32) -> [usize; 3] {
    BOX_HALF.map(|h| ((f64::from(n) * h).round() as usize).max(1))
}

pub(crate) fn cuboid(n: u32, jitter: f64, seed: u64) -> TriMesh {
    let cells = box_cells(n);
    let coords = [0, 1, 2].map(|a| ticks(-BOX_HALF[a], BOX_HALF[a], cells[a]));
    polycube(&coords, |_| true).finish(jitter, seed)
}

/// The CAD part as a union of boxes `[min, max]`, before centring: an L-section block (base slab
/// plus a full-depth upright wall) with a half-depth step in the inner corner of the L.
pub const CAD_BLOCKS: [([f64; 3], [f64; 3]); 3] = [
    ([0.0, 0.0, 0.0], [4.0, 3.0, 1.0]),
    ([0.0, 0.0, 1.0], [1.5, 3.0, 2.0]),
    ([1.5, 0.0, 1.0], [2.5, 1.5, 1.5]),
];
/// Translation applied to [`CAD_BLOCKS`] so the part's bounding box is centred at the origin.
pub const CAD_OFFSET: [f64; 3] = [-2.0, -1.5, -1.0];

/// Cells per 0.5 length unit of the CAD part: max(1, round(n/8)), so n ≈ segments along its 4-unit side.
pub(crate) fn cad_cells_per_half_unit(n: u32) -> usize {
    ((f64::from(n) / 8.0).round() as usize).max(1)
}

pub(crate) fn cad_part(n: u32, jitter: f64, seed: u64) -> TriMesh {
    let k = cad_cells_per_half_unit(n);
    let size = [4.0, 3.0, 2.0];
    let coords = [0, 1, 2].map(|a| {
        let cells = (size[a] * 2.0) as usize * k;
        ticks(CAD_OFFSET[a], CAD_OFFSET[a] + size[a], cells)
    });
    // Every block face lies on a lattice plane (multiples of 0.5), so testing the cell centre
    // classifies each cell exactly.
    let h = 0.5 / k as f64;
    polycube(&coords, |c| {
        let centre = [0, 1, 2].map(|a| (c[a] as f64 + 0.5) * h);
        CAD_BLOCKS
            .iter()
            .any(|(lo, hi)| (0..3).all(|a| lo[a] < centre[a] && centre[a] < hi[a]))
    })
    .finish(jitter, seed)
}
