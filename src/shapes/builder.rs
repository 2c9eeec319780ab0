//! Shared machinery: keyed vertex welding, ring zipping, and surface-preserving jitter.
//!
//! Every generator first builds the *regular* tessellation. Each vertex is created once under an
//! exact combinatorial key (lattice index, ring/slot, barycentric weights…), so shared vertices are
//! welded by construction, never by comparing floats. With each vertex the generator records its
//! [`Freedom`]: the set of moves that keep it on the exact surface (and on its crease or boundary).
//! Jitter is then a pure per-vertex function of `(seed, vertex id)` applied to that freedom.

use std::collections::HashMap;
use std::f64::consts::TAU;
use std::hash::Hash;

use glam::{DVec2, DVec3};
use rayon::prelude::*;

use crate::mesh::TriMesh;
use crate::rng::{Rng, mix};

/// A curve in the meridian half-plane (x = ρ ≥ 0, y = z), parametrised by t ∈ [0, 1]
/// proportionally to arc length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Profile {
    /// The straight segment from `a` (t = 0) to `b` (t = 1).
    Segment { a: DVec2, b: DVec2 },
    /// The circular arc `center + radius·(cos φ, sin φ)`, φ = φ0 + (φ1 − φ0)·t.
    Arc {
        center: DVec2,
        radius: f64,
        phi0: f64,
        phi1: f64,
    },
}

impl Profile {
    pub(crate) fn length(&self) -> f64 {
        match *self {
            Profile::Segment { a, b } => a.distance(b),
            Profile::Arc {
                radius, phi0, phi1, ..
            } => radius * (phi1 - phi0).abs(),
        }
    }

    /// Point at parameter `t`; exact at the segment endpoints (t = 0 and t = 1).
    pub(crate) fn at(&self, t: f64) -> DVec2 {
        match *self {
            Profile::Segment { a, b } => a * (1.0 - t) + b * t,
            Profile::Arc {
                center,
                radius,
                phi0,
                phi1,
            } => {
                let phi = phi0 + (phi1 - phi0) * t;
                center + radius * DVec2::new(phi.cos(), phi.sin())
            }
        }
    }
}

/// Point of the surface of revolution about z swept by `curve`, at parameter `t` and angle `theta`.
pub(crate) fn revolve(curve: &Profile, t: f64, theta: f64) -> DVec3 {
    let q = curve.at(t);
    DVec3::new(q.x * theta.cos(), q.x * theta.sin(), q.y)
}

/// How a vertex may move while staying on the exact surface (and on its crease / boundary).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Freedom {
    /// Corner, apex or boundary corner: never moves.
    Fixed,
    /// On a straight crease or straight boundary with unit direction `dir`: p + s·dir.
    Line { dir: DVec3 },
    /// Inside a planar face spanned by the orthonormal `u`, `v`: p + a·u + b·v.
    Plane { u: DVec3, v: DVec3 },
    /// On a surface of revolution, at `revolve(curve, t, theta)`. The angle always moves (by arc
    /// length a/ρ); `t` moves (by arc length b/|curve|) only when `along`, i.e. away from profile
    /// junctions, which are creases, boundaries or changes of surface type.
    Revolution {
        curve: Profile,
        t: f64,
        theta: f64,
        along: bool,
    },
    /// On the sphere |p − center| = radius: tangent move, then radial projection.
    Sphere { center: DVec3, radius: f64 },
    /// On the saddle z = (x² − y²)/2: move (x, y) where free, then re-evaluate z.
    Saddle { x_free: bool, y_free: bool },
}

impl Freedom {
    /// Number of degrees of freedom (0, 1 or 2).
    fn dofs(&self) -> usize {
        match *self {
            Freedom::Fixed => 0,
            Freedom::Line { .. } => 1,
            Freedom::Plane { .. } | Freedom::Sphere { .. } => 2,
            Freedom::Revolution { along, .. } => 1 + usize::from(along),
            Freedom::Saddle { x_free, y_free } => usize::from(x_free) + usize::from(y_free),
        }
    }

    /// The point in the chart in which moves are measured. Identity except for the saddle, whose
    /// moves happen in the (x, y) parameter plane: measuring sizes there keeps the no-fold bound
    /// of [`Builder::finish`] exact despite the surface's slope.
    fn chart(&self, p: DVec3) -> DVec3 {
        match self {
            Freedom::Saddle { .. } => DVec3::new(p.x, p.y, 0.0),
            _ => p,
        }
    }

    /// The moved point for the tangential offset `d` (its first `dofs()` components are used).
    fn apply(&self, p: DVec3, d: DVec2) -> DVec3 {
        match *self {
            Freedom::Fixed => p,
            Freedom::Line { dir } => p + d.x * dir,
            Freedom::Plane { u, v } => p + d.x * u + d.y * v,
            Freedom::Revolution {
                curve,
                t,
                theta,
                along,
            } => {
                let rho = curve.at(t).x;
                let t = if along { t + d.y / curve.length() } else { t };
                revolve(&curve, t, theta + d.x / rho)
            }
            Freedom::Sphere { center, radius } => {
                let n = (p - center) / radius;
                let (u, v) = n.any_orthonormal_pair();
                center + radius * (n + (d.x * u + d.y * v) / radius).normalize()
            }
            Freedom::Saddle { x_free, y_free } => {
                // A single free coordinate takes the first offset component.
                let (dx, dy) = match (x_free, y_free) {
                    (true, true) => (d.x, d.y),
                    (true, false) => (d.x, 0.0),
                    (false, true) => (0.0, d.x),
                    (false, false) => (0.0, 0.0),
                };
                saddle_point(p.x + dx, p.y + dy)
            }
        }
    }
}

/// The saddle z = (x² − y²)/2 at (x, y).
pub(crate) fn saddle_point(x: f64, y: f64) -> DVec3 {
    DVec3::new(x, y, 0.5 * (x * x - y * y))
}

/// Indexed mesh under construction; vertices are welded by an exact key `K`.
#[derive(Debug)]
pub(crate) struct Builder<K> {
    positions: Vec<DVec3>,
    freedoms: Vec<Freedom>,
    triangles: Vec<[u32; 3]>,
    index: HashMap<K, u32>,
}

impl<K: Hash + Eq> Builder<K> {
    pub(crate) fn new() -> Self {
        Self {
            positions: Vec::new(),
            freedoms: Vec::new(),
            triangles: Vec::new(),
            index: HashMap::new(),
        }
    }

    /// Id of the vertex with `key`, creating it from `make()` on first use. Ids follow first-use
    /// order, so output is deterministic.
    pub(crate) fn vertex(&mut self, key: K, make: impl FnOnce() -> (DVec3, Freedom)) -> u32 {
        *self.index.entry(key).or_insert_with(|| {
            let (p, f) = make();
            self.positions.push(p);
            self.freedoms.push(f);
            (self.positions.len() - 1) as u32
        })
    }

    /// Appends the counter-clockwise (outward) triangle `t`.
    pub(crate) fn triangle(&mut self, t: [u32; 3]) {
        self.triangles.push(t);
    }

    /// Appends the counter-clockwise quad `a b c d` as the triangles (a, b, c) and (a, c, d).
    pub(crate) fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.triangles.push([a, b, c]);
        self.triangles.push([a, c, d]);
    }

    /// Triangulates the band between two closed rings `a` and `b` whose vertices sit at the
    /// uniformly spaced angles 2π·i/|ring| (a ring of one vertex is a pole). The two rings are
    /// merged in angular order, comparing the fractions (i+1)/|a| and (j+1)/|b| exactly in
    /// integers, which yields |a| + |b| triangles (|b| if `a` is a pole, |a| if `b` is).
    /// Orientation: for rings around z, advancing from ring `a` to ring `b` along the profile
    /// direction τ, facet normals point along ∂θ × τ.
    pub(crate) fn zip(&mut self, a: &[u32], b: &[u32]) {
        let (na, nb) = (a.len(), b.len());
        if na == 1 {
            for j in 0..nb {
                self.triangle([a[0], b[(j + 1) % nb], b[j]]);
            }
            return;
        }
        if nb == 1 {
            for i in 0..na {
                self.triangle([a[i], a[(i + 1) % na], b[0]]);
            }
            return;
        }
        let (mut i, mut j) = (0, 0);
        while i < na || j < nb {
            let advance_a = j == nb || (i < na && (i + 1) * nb <= (j + 1) * na);
            if advance_a {
                self.triangle([a[i], a[(i + 1) % na], b[j % nb]]);
                i += 1;
            } else {
                self.triangle([a[i % na], b[(j + 1) % nb], b[j]]);
                j += 1;
            }
        }
    }

    /// The final mesh, with every free vertex displaced by at most `jitter`·hᵥ within its
    /// freedom, where hᵥ is the smallest altitude of the regular triangles around v (measured in
    /// the freedom's chart). Since `jitter` ≤ 0.45 < 1/2, a vertex's distance to the line of its
    /// opposite edge changes by less than one altitude, so no triangle folds or degenerates (in
    /// the chart). The offset is uniform in the disc (2 dofs) or interval (1 dof) of that radius,
    /// drawn from `Rng::new(mix(seed, v))`: independent of processing order.
    pub(crate) fn finish(self, jitter: f64, seed: u64) -> TriMesh {
        let Builder {
            positions,
            freedoms,
            triangles,
            ..
        } = self;
        let jitter = if jitter.is_finite() {
            jitter.clamp(0.0, 0.45)
        } else {
            0.0
        };
        if jitter == 0.0 {
            return TriMesh {
                positions,
                triangles,
            };
        }
        let mut size = vec![f64::INFINITY; positions.len()];
        for t in &triangles {
            let [a, b, c] = t.map(|v| freedoms[v as usize].chart(positions[v as usize]));
            let longest = a.distance(b).max(b.distance(c)).max(c.distance(a));
            let altitude = (b - a).cross(c - a).length() / longest;
            for &v in t {
                size[v as usize] = size[v as usize].min(altitude);
            }
        }
        let moved = (0..positions.len())
            .into_par_iter()
            .map(|v| {
                let f = &freedoms[v];
                let radius = jitter * size[v];
                let mut rng = Rng::new(mix(seed, v as u64));
                let d = match f.dofs() {
                    0 => return positions[v],
                    1 => DVec2::new(rng.range_f64(-radius, radius), 0.0),
                    _ => {
                        let r = radius * rng.next_f64().sqrt();
                        let phi = TAU * rng.next_f64();
                        DVec2::new(r * phi.cos(), r * phi.sin())
                    }
                };
                f.apply(positions[v], d)
            })
            .collect();
        TriMesh {
            positions: moved,
            triangles,
        }
    }
}
