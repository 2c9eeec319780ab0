//! The ε-tolerance region B(f, ε) and what the metric needs of it.
//!
//! B(f) is the connected component containing f of the dual-graph subgraph induced by
//! {g : n_g · n_f ≥ cos ε} (edge adjacency). While flooding we record the reuse certificate of
//! `notes/algorithm.md` §1.2: with m_in = max_{h ∈ B(f)} ∠(n_h, n_f) and m_out the smallest angle of an
//! adjacent facet outside B(f), every member g with ∠(n_g, n_f) < δ_f = min(ε − m_in, m_out − ε) has
//! B(g) = B(f) exactly.

use super::MetricInput;
use crate::topology::NO_FACET;
use glam::{DVec2, DVec3};

/// Safety margin (radians) on the certificate so that floating-point dot products cannot break the
/// triangle inequality the lemma rests on.
const CERTIFICATE_MARGIN: f64 = 1e-9;

/// Per-thread scratch: epoch-stamped membership so that floods never clear arrays.
#[derive(Debug)]
pub(crate) struct Scratch {
    stamp: Vec<u32>,
    epoch: u32,
    stack: Vec<u32>,
    /// A second stamp array for floods nested inside a region (the covering set).
    pub(crate) inner_stamp: Vec<u32>,
    pub(crate) inner_epoch: u32,
    pub(crate) inner_stack: Vec<u32>,
}

impl Scratch {
    pub(crate) fn new(facets: usize) -> Self {
        Scratch {
            stamp: vec![0; facets],
            epoch: 0,
            stack: Vec::new(),
            inner_stamp: vec![0; facets],
            inner_epoch: 0,
            inner_stack: Vec::new(),
        }
    }

    fn next_epoch(&mut self) {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
    }

    pub(crate) fn next_inner_epoch(&mut self) {
        self.inner_epoch = self.inner_epoch.wrapping_add(1);
        if self.inner_epoch == 0 {
            self.inner_stamp.fill(0);
            self.inner_epoch = 1;
        }
    }

    /// Whether `g` belongs to the region most recently flooded or marked in this scratch.
    pub(crate) fn in_region(&self, g: u32) -> bool {
        self.stamp[g as usize] == self.epoch
    }

    /// Marks `members` as the current region (for a region flooded by another thread).
    pub(crate) fn mark_region(&mut self, members: &[u32]) {
        self.next_epoch();
        for &g in members {
            self.stamp[g as usize] = self.epoch;
        }
    }
}

/// A tolerance region and the data every member shares.
#[derive(Clone, Debug)]
pub(crate) struct Region {
    /// The members of B(f) (flood order; only ever used as a set).
    pub(crate) members: Vec<u32>,
    /// n̄: normalised area-weighted normal sum, summed exactly (order-free).
    pub(crate) normal: DVec3,
    /// Orthonormal frame of the projection plane, a function of n̄ only.
    pub(crate) e1: DVec3,
    pub(crate) e2: DVec3,
    /// Canonical projection origin: the centroid of the smallest member id.
    pub(crate) origin: DVec3,
    /// Projected boundary loops, each oriented with the region on its left, canonically ordered.
    pub(crate) loops: Vec<Vec<DVec2>>,
    /// Cosine bounds of the reuse certificate: members g with n_g · n_f > `certified_cos` share B.
    pub(crate) certified_cos: f64,
}

impl Region {
    /// Π(p): coordinates of `p` in the projection frame.
    pub(crate) fn project(&self, p: DVec3) -> DVec2 {
        let d = p - self.origin;
        DVec2::new(d.dot(self.e1), d.dot(self.e2))
    }
}

/// Floods B(f) into `scratch` and summarises it.
pub(crate) fn flood(
    input: &MetricInput<'_>,
    cos_eps: f64,
    f: u32,
    scratch: &mut Scratch,
) -> Region {
    let geometry = input.geometry;
    let neighbors = &input.topology.neighbors;
    let nf = geometry[f as usize].normal;
    scratch.next_epoch();
    let epoch = scratch.epoch;
    let mut members = Vec::new();
    let mut min_dot_in = 1.0f64;
    let mut max_dot_out = -1.0f64;
    let mut any_out = false;
    scratch.stamp[f as usize] = epoch;
    scratch.stack.clear();
    scratch.stack.push(f);
    while let Some(h) = scratch.stack.pop() {
        members.push(h);
        min_dot_in = min_dot_in.min(geometry[h as usize].normal.dot(nf));
        for &k in &neighbors[h as usize] {
            if k == NO_FACET || scratch.stamp[k as usize] == epoch {
                continue;
            }
            let d = geometry[k as usize].normal.dot(nf);
            if d >= cos_eps {
                scratch.stamp[k as usize] = epoch;
                scratch.stack.push(k);
            } else {
                any_out = true;
                max_dot_out = max_dot_out.max(d);
            }
        }
    }
    // Rejected facets were never stamped, so `in_region` is exactly membership of B(f).

    let eps = cos_eps.clamp(-1.0, 1.0).acos();
    let m_in = min_dot_in.clamp(-1.0, 1.0).acos();
    let m_out = if any_out {
        max_dot_out.clamp(-1.0, 1.0).acos()
    } else {
        f64::INFINITY
    };
    let delta = (eps - m_in).min(m_out - eps) - CERTIFICATE_MARGIN;
    let certified_cos = if delta > 0.0 { delta.cos() } else { 2.0 };

    let normal = exact_area_weighted_normal(input, &members, nf);
    let (e1, e2) = orthonormal_frame(normal);
    let smallest = *members.iter().min().expect("f is a member");
    let origin = geometry[smallest as usize].centroid;
    let mut region = Region {
        members,
        normal,
        e1,
        e2,
        origin,
        loops: Vec::new(),
        certified_cos,
    };
    region.loops = boundary_loops(input, &region, scratch);
    region
}

/// n̄ = normalize(Σ_{h ∈ B} |h| n_h), summed in 2⁻ᵏ fixed point in i128 so that the sum is exact and
/// therefore independent of the members' order. Falls back to `fallback` if the sum vanishes.
fn exact_area_weighted_normal(input: &MetricInput<'_>, members: &[u32], fallback: DVec3) -> DVec3 {
    let scale = input.fixed_point_scale;
    let mut acc = [0i128; 3];
    for &h in members {
        let g = &input.geometry[h as usize];
        let w = g.normal * g.area;
        for (a, x) in acc.iter_mut().zip(w.to_array()) {
            *a += (x * scale) as i128;
        }
    }
    let sum = DVec3::new(acc[0] as f64, acc[1] as f64, acc[2] as f64);
    let n = sum.normalize_or_zero();
    if n == DVec3::ZERO { fallback } else { n }
}

/// A right-handed orthonormal basis (e1, e2) of the plane ⟂ n, a continuous function of n except at
/// n.z = −0 (Duff et al. 2017, "Building an orthonormal basis, revisited").
pub(crate) fn orthonormal_frame(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let e1 = DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let e2 = DVec3::new(b, sign + n.y * n.y * a, -n.y);
    (e1, e2)
}

/// The boundary edges of B (edges whose other side is outside B or missing), chained into closed loops
/// and projected. Canonical: edges are keyed by (facet, corner); each loop starts at its smallest key,
/// loops are sorted by it, and at pinch vertices the continuation with the smallest key is taken. The
/// result depends on B as a set only.
fn boundary_loops(input: &MetricInput<'_>, region: &Region, scratch: &Scratch) -> Vec<Vec<DVec2>> {
    let tris = input.triangles;
    let neighbors = &input.topology.neighbors;
    // (key, from, to) with key = 3·facet + corner.
    let mut edges: Vec<(u32, u32, u32)> = Vec::new();
    for &h in &region.members {
        for i in 0..3 {
            let k = neighbors[h as usize][i];
            if k == NO_FACET || !scratch.in_region(k) {
                let t = tris[h as usize];
                edges.push((3 * h + i as u32, t[i], t[(i + 1) % 3]));
            }
        }
    }
    edges.sort_unstable_by_key(|e| e.0);
    // Outgoing edges per start vertex, in key order (edges are sorted by key).
    let mut by_from: Vec<(u32, usize)> = edges.iter().enumerate().map(|(i, e)| (e.1, i)).collect();
    by_from.sort_unstable();
    let mut used = vec![false; edges.len()];
    let mut loops = Vec::new();
    for start in 0..edges.len() {
        if used[start] {
            continue;
        }
        let mut points = Vec::new();
        let mut e = start;
        loop {
            used[e] = true;
            let (_, from, to) = edges[e];
            points.push(region.project(input.positions[from as usize]));
            let lo = by_from.partition_point(|&(v, _)| v < to);
            let next = by_from[lo..]
                .iter()
                .take_while(|&&(v, _)| v == to)
                .map(|&(_, i)| i)
                .find(|&i| !used[i]);
            match next {
                Some(n) => e = n,
                None => break,
            }
        }
        loops.push(points);
    }
    loops
}
