//! Surfaces of revolution about z: cylinder, capped cylinder, cone, capsule, torus.
//!
//! A shape is a meridian profile (a chain of [`Profile`] pieces, ρ ≥ 0). Each piece of length L is
//! cut into max(1, round(L/h)) steps; every cut is a ring of vertices at the uniform angles
//! 2π·j/c. Rings are joined by [`Builder::zip`]. Between two rings of c₁ and c₂ vertices the band
//! has c₁ + c₂ facets (c₂ when the first is a pole, c₁ when the second is), so the facet count of
//! an open profile is F = Σₖ (cₖ + cₖ₊₁) − (number of poles), and of a closed one Σₖ (cₖ + cₖ₊₁)
//! with the sum wrapping around. Profiles run so that ∂θ × τ (τ the profile direction) is the
//! outward normal: bottom to top, outward along bottom discs, inward along top discs.

use std::f64::consts::{FRAC_PI_2, TAU};

use glam::{DVec2, DVec3};

use super::builder::{Builder, Freedom, Profile, revolve};
use crate::mesh::TriMesh;

/// A profile and how to tessellate it.
struct Revolution {
    pieces: Vec<Profile>,
    /// Freedom of the vertex at the profile start / end when it lies on the axis (ρ = 0).
    start_pole: Freedom,
    end_pole: Freedom,
    /// The profile is a closed loop (the last piece ends where the first starts).
    closed: bool,
    /// Target step length along the profile.
    step: f64,
}

/// A ring: its profile piece and parameter, whether it may slide along the profile, and its
/// vertex count (1 for a pole).
struct Ring {
    piece: usize,
    t: f64,
    along: bool,
    count: usize,
}

/// Number of steps for a length `len` at target step `step`: max(1, round(len/step)).
pub(crate) fn steps(len: f64, step: f64) -> usize {
    ((len / step).round() as usize).max(1)
}

impl Revolution {
    /// Builds the mesh; `count(ρ)` gives the vertex count of a ring of radius ρ > 0.
    fn build(&self, count: impl Fn(f64) -> usize) -> Builder<(usize, usize)> {
        let mut rings = Vec::new();
        for (k, piece) in self.pieces.iter().enumerate() {
            let n = steps(piece.length(), self.step);
            for i in 0..n {
                // A piece's first ring is a junction (crease, boundary or change of surface) and
                // must not slide off its circle, unless the profile is a single closed loop.
                let along = i > 0 || (self.closed && self.pieces.len() == 1);
                rings.push((k, i as f64 / n as f64, along));
            }
        }
        if !self.closed {
            rings.push((self.pieces.len() - 1, 1.0, false));
        }
        let last = rings.len() - 1;
        let rings: Vec<Ring> = rings
            .into_iter()
            .enumerate()
            .map(|(r, (piece, t, along))| {
                let rho = self.pieces[piece].at(t).x;
                let pole = !self.closed && (r == 0 || r == last) && rho.abs() < 1e-12;
                Ring {
                    piece,
                    t,
                    along,
                    count: if pole { 1 } else { count(rho) },
                }
            })
            .collect();

        let mut b = Builder::new();
        let ids: Vec<Vec<u32>> = rings
            .iter()
            .enumerate()
            .map(|(r, ring)| {
                let curve = self.pieces[ring.piece];
                (0..ring.count)
                    .map(|j| {
                        b.vertex((r, j), || {
                            if ring.count == 1 {
                                let z = curve.at(ring.t).y;
                                let f = if r == 0 {
                                    self.start_pole
                                } else {
                                    self.end_pole
                                };
                                return (DVec3::new(0.0, 0.0, z), f);
                            }
                            let theta = TAU * j as f64 / ring.count as f64;
                            let f = Freedom::Revolution {
                                curve,
                                t: ring.t,
                                theta,
                                along: ring.along,
                            };
                            (revolve(&curve, ring.t, theta), f)
                        })
                    })
                    .collect()
            })
            .collect();
        for w in ids.windows(2) {
            b.zip(&w[0], &w[1]);
        }
        if self.closed {
            b.zip(&ids[last], &ids[0]);
        }
        b
    }
}

fn seg(a: (f64, f64), b: (f64, f64)) -> Profile {
    Profile::Segment {
        a: DVec2::new(a.0, a.1),
        b: DVec2::new(b.0, b.1),
    }
}

/// Ring vertex count max(3, round(n·ρ/ρ_ref)): keeps facets near-isotropic as rings shrink.
fn graded(n: u32, rho_ref: f64) -> impl Fn(f64) -> usize {
    move |rho| ((f64::from(n) * rho / rho_ref).round() as usize).max(3)
}

/// Half height of the cylinders.
const CYL_HALF: f64 = 2.6;

pub(crate) fn cylinder(n: u32, capped: bool, jitter: f64, seed: u64) -> TriMesh {
    let step = TAU / f64::from(n);
    let side = seg((1.0, -CYL_HALF), (1.0, CYL_HALF));
    let disc = Freedom::Plane {
        u: DVec3::X,
        v: DVec3::Y,
    };
    let rev = if capped {
        Revolution {
            pieces: vec![
                seg((0.0, -CYL_HALF), (1.0, -CYL_HALF)),
                side,
                seg((1.0, CYL_HALF), (0.0, CYL_HALF)),
            ],
            start_pole: disc,
            end_pole: disc,
            closed: false,
            step,
        }
    } else {
        Revolution {
            pieces: vec![side],
            start_pole: Freedom::Fixed,
            end_pole: Freedom::Fixed,
            closed: false,
            step,
        }
    };
    rev.build(graded(n, 1.0)).finish(jitter, seed)
}

pub(crate) fn cone(n: u32, jitter: f64, seed: u64) -> TriMesh {
    Revolution {
        pieces: vec![seg((0.0, -1.0), (1.0, -1.0)), seg((1.0, -1.0), (0.0, 1.0))],
        start_pole: Freedom::Plane {
            u: DVec3::X,
            v: DVec3::Y,
        },
        end_pole: Freedom::Fixed,
        closed: false,
        step: TAU / f64::from(n),
    }
    .build(graded(n, 1.0))
    .finish(jitter, seed)
}

pub(crate) fn capsule(n: u32, jitter: f64, seed: u64) -> TriMesh {
    let r = 0.5;
    let arc = |cz: f64, phi0: f64, phi1: f64| Profile::Arc {
        center: DVec2::new(0.0, cz),
        radius: r,
        phi0,
        phi1,
    };
    let cap = |cz: f64| Freedom::Sphere {
        center: DVec3::new(0.0, 0.0, cz),
        radius: r,
    };
    Revolution {
        pieces: vec![
            arc(-1.0, -FRAC_PI_2, 0.0),
            seg((r, -1.0), (r, 1.0)),
            arc(1.0, 0.0, FRAC_PI_2),
        ],
        start_pole: cap(-1.0),
        end_pole: cap(1.0),
        closed: false,
        step: TAU * r / f64::from(n),
    }
    .build(graded(n, r))
    .finish(jitter, seed)
}

/// Torus major radius R.
pub(crate) const TORUS_R: f64 = 2.0;
/// Torus minor radius r.
pub(crate) const TORUS_MINOR: f64 = 0.7;

pub(crate) fn torus(n: u32, jitter: f64, seed: u64) -> TriMesh {
    // n segments around the major circle, round(n·r/R) (≥ 3) around the tube: near-square
    // cells on the circle ρ = R.
    let m = ((f64::from(n) * TORUS_MINOR / TORUS_R).round() as usize).max(3);
    let tube = Profile::Arc {
        center: DVec2::new(TORUS_R, 0.0),
        radius: TORUS_MINOR,
        phi0: 0.0,
        phi1: TAU,
    };
    Revolution {
        pieces: vec![tube],
        start_pole: Freedom::Fixed,
        end_pole: Freedom::Fixed,
        closed: true,
        step: tube.length() / m as f64,
    }
    .build(|_| n as usize)
    .finish(jitter, seed)
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use super::*;

    #[test]
    fn steps_rounds_and_never_returns_zero() {
        assert_eq!(steps(1.0, 10.0), 1);
        assert_eq!(steps(5.2, TAU / 32.0), 26);
        assert_eq!(steps(PI, PI / 3.0), 3);
    }

    #[test]
    fn arc_profile_endpoints() {
        let a = Profile::Arc {
            center: DVec2::new(0.0, 1.0),
            radius: 0.5,
            phi0: 0.0,
            phi1: FRAC_PI_2,
        };
        assert_eq!(a.at(0.0), DVec2::new(0.5, 1.0));
        assert!((a.at(1.0) - DVec2::new(0.0, 1.5)).length() < 1e-15);
        assert!((a.length() - PI / 4.0).abs() < 1e-15);
    }
}
