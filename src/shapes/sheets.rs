//! Open sheets with normals towards +z: saddle, plane with a hole, jagged strip.

use std::f64::consts::TAU;

use glam::{DMat3, DVec2, DVec3};

use super::builder::{Builder, Freedom, Profile, saddle_point};
use crate::mesh::TriMesh;

/// Saddle z = (x² − y²)/2 on an n × n grid over [−1, 1]²: F = 2n².
pub(crate) fn saddle(n: u32, jitter: f64, seed: u64) -> TriMesh {
    let n = n as usize;
    let coord = |i: usize| {
        let t = i as f64 / n as f64;
        -(1.0 - t) + t
    };
    let mut b = Builder::new();
    let v = |b: &mut Builder<(usize, usize)>, i: usize, j: usize| {
        b.vertex((i, j), || {
            let (x_free, y_free) = (0 < i && i < n, 0 < j && j < n);
            let f = if x_free || y_free {
                Freedom::Saddle { x_free, y_free }
            } else {
                Freedom::Fixed
            };
            (saddle_point(coord(i), coord(j)), f)
        })
    };
    for i in 0..n {
        for j in 0..n {
            let q = [
                v(&mut b, i, j),
                v(&mut b, i + 1, j),
                v(&mut b, i + 1, j + 1),
                v(&mut b, i, j + 1),
            ];
            b.quad(q[0], q[1], q[2], q[3]);
        }
    }
    b.finish(jitter, seed)
}

/// Radius of the hole of the plane with a hole.
pub(crate) const HOLE_RADIUS: f64 = 0.3;

/// Ring layout of the plane with a hole at resolution n: `(outer, inner, bands)` vertex counts of
/// the outer square (a multiple of 8, so the corners are vertices) and of the hole, and the number
/// of bands between them.
pub(crate) fn hole_layout(n: u32) -> (usize, usize, usize) {
    let outer = 8 * ((f64::from(n) / 8.0).round() as usize).max(1);
    let h = 8.0 / outer as f64;
    let inner = ((TAU * HOLE_RADIUS / h).round() as usize).max(6);
    let bands = (((1.0 - HOLE_RADIUS) / h).round() as usize).max(1);
    (outer, inner, bands)
}

/// Point at perimeter fraction `t` ∈ [0, 1) of the square [−1, 1]², counter-clockwise from (1, 0).
/// Exact at the corners t = 1/8, 3/8, 5/8, 7/8 when 8t is computed exactly.
fn square_point(t: f64) -> DVec2 {
    let s = 8.0 * t;
    match s {
        s if s < 1.0 => DVec2::new(1.0, s),
        s if s < 3.0 => DVec2::new(2.0 - s, 1.0),
        s if s < 5.0 => DVec2::new(-1.0, 4.0 - s),
        s if s < 7.0 => DVec2::new(s - 6.0, -1.0),
        s => DVec2::new(1.0, s - 8.0),
    }
}

/// The square [−1, 1]² minus the disc of radius 0.3, as `bands` + 1 nested closed rings blending
/// the hole circle (blend 0) into the outer square (blend 1), both parametrised by the fraction
/// t of a turn. Ring k has round(inner + (outer − inner)·k/bands) vertices, so
/// F = Σₖ (cₖ + cₖ₊₁) over the bands.
pub(crate) fn plane_with_hole(n: u32, jitter: f64, seed: u64) -> TriMesh {
    let (outer, inner, bands) = hole_layout(n);
    let hole_curve = Profile::Segment {
        a: DVec2::new(HOLE_RADIUS, 0.0),
        b: DVec2::new(1.0, 0.0),
    };
    let mut b: Builder<(usize, usize)> = Builder::new();
    let rings: Vec<Vec<u32>> = (0..=bands)
        .map(|k| {
            let s = k as f64 / bands as f64;
            let count = if k == bands {
                outer
            } else {
                (inner as f64 + (outer - inner) as f64 * s).round() as usize
            };
            (0..count)
                .map(|j| {
                    b.vertex((k, j), || {
                        let t = j as f64 / count as f64;
                        let theta = TAU * t;
                        if k == 0 {
                            let f = Freedom::Revolution {
                                curve: hole_curve,
                                t: 0.0,
                                theta,
                                along: false,
                            };
                            let p = HOLE_RADIUS * DVec2::new(theta.cos(), theta.sin());
                            return (p.extend(0.0), f);
                        }
                        // 8j/outer is an integer at the corners, so the square point is exact.
                        let sq = square_point(t);
                        if k == bands {
                            let f = if (8 * j) % outer == 0 && (8 * j / outer) % 2 == 1 {
                                Freedom::Fixed
                            } else if sq.x.abs() == 1.0 {
                                Freedom::Line { dir: DVec3::Y }
                            } else {
                                Freedom::Line { dir: DVec3::X }
                            };
                            return (sq.extend(0.0), f);
                        }
                        let c = HOLE_RADIUS * DVec2::new(theta.cos(), theta.sin());
                        let f = Freedom::Plane {
                            u: DVec3::X,
                            v: DVec3::Y,
                        };
                        ((c * (1.0 - s) + sq * s).extend(0.0), f)
                    })
                })
                .collect()
        })
        .collect();
    // Zipping outward-to-inward makes ∂θ × τ = +z.
    for w in rings.windows(2) {
        b.zip(&w[1], &w[0]);
    }
    b.finish(jitter, seed)
}

/// Strip length and width.
pub(crate) const STRIP_LENGTH: f64 = 10.0;
pub(crate) const STRIP_WIDTH: f64 = 0.1;
/// Depth of the zig-zag of the long edges: 2 % of the width.
pub(crate) const STRIP_JAG: f64 = 0.02 * STRIP_WIDTH;
/// In-plane rotation of the strip about z.
pub(crate) const STRIP_ANGLE_DEG: f64 = 18.4;

/// Segments `(along, across)` of the strip at resolution n: 4n along the length (cells ≈ the
/// width at the default n = 32) and max(1, round(along/100)) across, so cells stay near square.
pub(crate) fn strip_cells(n: u32) -> (usize, usize) {
    let along = 4 * n as usize;
    (along, ((along as f64 / 100.0).round() as usize).max(1))
}

/// The strip as an `along × across` grid in its own frame (x along the length, y across), with
/// the odd vertices of both long edges pulled inwards by [`STRIP_JAG`], then rotated about z.
pub(crate) fn strip(n: u32, jitter: f64, seed: u64) -> TriMesh {
    let (along, across) = strip_cells(n);
    let rot = DMat3::from_rotation_z(STRIP_ANGLE_DEG.to_radians());
    let (ex, ey) = (rot * DVec3::X, rot * DVec3::Y);
    let mut b = Builder::new();
    let v = |b: &mut Builder<(usize, usize)>, i: usize, j: usize| {
        b.vertex((i, j), || {
            let s = i as f64 / along as f64;
            let x = STRIP_LENGTH * (s - 0.5);
            let r = j as f64 / across as f64;
            let mut y = STRIP_WIDTH * (r - 0.5);
            let odd = i % 2 == 1;
            if j == 0 && odd {
                y += STRIP_JAG;
            } else if j == across && odd {
                y -= STRIP_JAG;
            }
            let (end, side) = (i == 0 || i == along, j == 0 || j == across);
            let f = match (end, side) {
                (true, true) => Freedom::Fixed,
                // Short straight ends slide across, jagged long edges slide along the strip,
                // which keeps every zig-zag offset.
                (true, false) => Freedom::Line { dir: ey },
                (false, true) => Freedom::Line { dir: ex },
                (false, false) => Freedom::Plane { u: ex, v: ey },
            };
            (x * ex + y * ey, f)
        })
    };
    for i in 0..along {
        for j in 0..across {
            let q = [
                v(&mut b, i, j),
                v(&mut b, i + 1, j),
                v(&mut b, i + 1, j + 1),
                v(&mut b, i, j + 1),
            ];
            b.quad(q[0], q[1], q[2], q[3]);
        }
    }
    b.finish(jitter, seed)
}
