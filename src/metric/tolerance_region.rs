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

/// Compact per-facet arrays read by the hot loops, built once in [`MetricInput::new`], in an
/// internal *locality order*: facets sorted by the Morton code of their centroid, so that a flood
/// (a connected surface patch) touches nearby memory. The intake ids are often far from spatially
/// coherent (on `amo.off` adjacent facets differ by ~50K ids on average), which made every flood
/// step a cache miss.
///
/// Internal ids ("ranks") are used for all floods and stamps; every quantity that depends on ids
/// is computed from the intake ids (`perm`): the canonical origin (smallest intake id), the
/// boundary edge keys (3·intake id + corner) and the output slots. Everything else depends on sets
/// only, so results are bit-identical to a computation in intake order. The arrays are exact
/// copies (or the exact fixed-point terms) of the geometry.
#[derive(Clone, Debug, Default)]
pub(crate) struct Hot {
    /// `perm[r]`: the intake id of rank r.
    pub(crate) perm: Vec<u32>,
    /// `rank[f]`: the rank of intake id f.
    pub(crate) rank: Vec<u32>,
    /// n_f by rank.
    pub(crate) normals: Vec<DVec3>,
    /// c(f) by rank.
    pub(crate) centroids: Vec<DVec3>,
    /// The fixed-point terms |f| n_f · 2ᵏ truncated toward zero (as the i128 conversion would), by
    /// rank. The scale makes |term| ≤ 2⁶², so each fits an i64; the sums are accumulated in i128.
    pub(crate) weights: Vec<[i64; 3]>,
    /// Edge neighbours by rank, as ranks (same corner order as the topology; `NO_FACET` kept).
    pub(crate) neighbors: Vec<[u32; 3]>,
    /// Corner vertices by rank, as *vertex ranks*: vertices are numbered in order of first
    /// appearance in the facets' locality order, so that a flood's vertices are also close in
    /// memory. Vertex ranks only group and index vertices; every id-dependent choice (corner ties,
    /// the reported corners) uses the intake id `vertex_ids`.
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Vertex positions by vertex rank (exact copies).
    pub(crate) vertex_positions: Vec<DVec3>,
    /// By facet rank, the largest distance from c(f) to a corner of f, rounded up by a relative
    /// 10⁻⁹: every vertex of f lies within it of the centroid.
    pub(crate) radii: Vec<f64>,
    /// `vertex_ids[v]`: the intake vertex id of vertex rank v.
    pub(crate) vertex_ids: Vec<u32>,
    /// The largest |p|₁ over the vertex positions and of |c(f)|₁ + 2ρ(f) over the facets: the
    /// scale of the rounding tolerances of the corner search's pre-filters.
    pub(crate) max_norm1: f64,
}

impl Hot {
    pub(crate) fn new(
        positions: &[DVec3],
        geometry: &[crate::components::FacetGeometry],
        triangles: &[[u32; 3]],
        neighbors: &[[u32; 3]],
        scale: f64,
    ) -> Self {
        let (lo, hi) = geometry.iter().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), g| (lo.min(g.centroid), hi.max(g.centroid)),
        );
        let extent = (hi - lo).max_element();
        let cell = if extent > 0.0 && extent.is_finite() {
            f64::from((1u32 << 21) - 1) / extent
        } else {
            0.0
        };
        let morton = |p: DVec3| {
            let q = ((p - lo) * cell).to_array().map(|x| {
                if x.is_finite() {
                    x.clamp(0.0, f64::from((1u32 << 21) - 1)) as u64
                } else {
                    0
                }
            });
            spread(q[0]) | (spread(q[1]) << 1) | (spread(q[2]) << 2)
        };
        let mut keyed: Vec<(u64, u32)> = geometry
            .iter()
            .enumerate()
            .map(|(f, g)| (morton(g.centroid), f as u32))
            .collect();
        keyed.sort_unstable();
        let perm: Vec<u32> = keyed.into_iter().map(|(_, f)| f).collect();
        let mut rank = vec![0u32; perm.len()];
        for (r, &f) in perm.iter().enumerate() {
            rank[f as usize] = r as u32;
        }
        let by_rank = |f: &u32| &geometry[*f as usize];
        let mut vertex_rank = vec![NO_FACET; positions.len()];
        let mut vertex_ids = Vec::with_capacity(positions.len());
        let ranked_triangles: Vec<[u32; 3]> = perm
            .iter()
            .map(|&f| {
                triangles[f as usize].map(|v| {
                    if vertex_rank[v as usize] == NO_FACET {
                        vertex_rank[v as usize] = vertex_ids.len() as u32;
                        vertex_ids.push(v);
                    }
                    vertex_rank[v as usize]
                })
            })
            .collect();
        let vertex_positions: Vec<DVec3> =
            vertex_ids.iter().map(|&v| positions[v as usize]).collect();
        let radii: Vec<f64> = perm
            .iter()
            .map(|&f| {
                super::corners::facet_radius(
                    geometry[f as usize].centroid,
                    triangles[f as usize].map(|v| positions[v as usize]),
                )
            })
            .collect();
        let norm1 = |p: DVec3| p.abs().element_sum();
        let max_norm1 = vertex_positions
            .iter()
            .map(|&p| norm1(p))
            .chain(
                perm.iter()
                    .zip(&radii)
                    .map(|(&f, &r)| norm1(geometry[f as usize].centroid) + 2.0 * r),
            )
            .fold(0.0, f64::max);
        Hot {
            max_norm1,
            radii,
            normals: perm.iter().map(|f| by_rank(f).normal).collect(),
            centroids: perm.iter().map(|f| by_rank(f).centroid).collect(),
            weights: perm
                .iter()
                .map(|f| {
                    let g = by_rank(f);
                    (g.normal * g.area).to_array().map(|x| (x * scale) as i64)
                })
                .collect(),
            neighbors: perm
                .iter()
                .map(|&f| {
                    neighbors[f as usize].map(|k| {
                        if k == NO_FACET {
                            NO_FACET
                        } else {
                            rank[k as usize]
                        }
                    })
                })
                .collect(),
            triangles: ranked_triangles,
            vertex_positions,
            vertex_ids,
            rank,
            perm,
        }
    }
}

/// Spreads the low 21 bits of `x` to every third bit (for 3-D Morton codes).
fn spread(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f_0000_0000_ffff;
    x = (x | (x << 16)) & 0x1f_0000_ff00_00ff;
    x = (x | (x << 8)) & 0x100f_00f0_0f00_f00f;
    x = (x | (x << 4)) & 0x10c3_0c30_c30c_30c3;
    (x | (x << 2)) & 0x1249_2492_4924_9249
}

/// Per-thread scratch: epoch-stamped membership so that floods never clear arrays, and buffers
/// reused from flood to flood.
#[derive(Debug)]
pub(crate) struct Scratch {
    stamp: Vec<u32>,
    epoch: u32,
    stack: Vec<u32>,
    /// Boundary edges (key = 3·intake facet id + corner, from, to as vertex ranks) of the last
    /// flood.
    edges: Vec<(u32, u32, u32)>,
    /// A second stamp array for floods nested inside a region (the covering set).
    pub(crate) inner_stamp: Vec<u32>,
    pub(crate) inner_epoch: u32,
    /// The covering-set flood's stack: a facet and its centroid's coordinates (s, t) in the
    /// metric's frame, computed once by the test that admitted it.
    pub(crate) inner_stack: Vec<(u32, f64, f64)>,
    /// Per-vertex stamps: each vertex of a covering set is examined once per corner search.
    pub(crate) vertex_stamp: Vec<u32>,
    /// Membership of the current certified core C⁻ ([`Core`]), and whether the current region is
    /// the core plus the `stamp`-marked band ([`flood_from_core`]) rather than `stamp` alone.
    core_stamp: Vec<u32>,
    core_epoch: u32,
    core_on: bool,
    /// Per-vertex lists of outgoing boundary edges, for chaining the loops.
    chains: Chains,
}

/// Outgoing boundary edges per vertex as singly linked lists in key order: `head[v]` (valid where
/// `stamp[v] == epoch`) is the first edge leaving vertex rank v, `next[e]` the one after edge e.
#[derive(Debug)]
struct Chains {
    head: Vec<u32>,
    stamp: Vec<u32>,
    epoch: u32,
    next: Vec<u32>,
    used: Vec<bool>,
}

impl Chains {
    fn new(vertices: usize) -> Self {
        Chains {
            head: vec![0; vertices],
            stamp: vec![0; vertices],
            epoch: 0,
            next: Vec::new(),
            used: Vec::new(),
        }
    }

    /// Files `edges` (sorted by key) into the lists, each list in key order.
    fn build(&mut self, edges: &[(u32, u32, u32)]) {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
        self.next.clear();
        self.next.resize(edges.len(), NO_EDGE);
        self.used.clear();
        self.used.resize(edges.len(), false);
        for (i, &(_, from, _)) in edges.iter().enumerate().rev() {
            let v = from as usize;
            if self.stamp[v] == self.epoch {
                self.next[i] = self.head[v];
            }
            self.stamp[v] = self.epoch;
            self.head[v] = i as u32;
        }
    }

    /// The unused edge of smallest key leaving vertex rank `v`.
    fn first_unused(&self, v: u32) -> Option<usize> {
        if self.stamp[v as usize] != self.epoch {
            return None;
        }
        let mut e = self.head[v as usize];
        while e != NO_EDGE {
            if !self.used[e as usize] {
                return Some(e as usize);
            }
            e = self.next[e as usize];
        }
        None
    }
}

/// End of a [`Chains`] list.
const NO_EDGE: u32 = u32::MAX;

impl Scratch {
    pub(crate) fn new(facets: usize, vertices: usize) -> Self {
        Scratch {
            stamp: vec![0; facets],
            epoch: 0,
            stack: Vec::new(),
            edges: Vec::new(),
            inner_stamp: vec![0; facets],
            inner_epoch: 0,
            inner_stack: Vec::new(),
            vertex_stamp: vec![0; vertices],
            core_stamp: vec![0; facets],
            core_epoch: 0,
            core_on: false,
            chains: Chains::new(vertices),
        }
    }

    /// Starts a new region marked by `stamp` alone.
    fn next_epoch(&mut self) {
        self.core_on = false;
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
    }

    /// Advances the covering-set epoch (shared by the facet and the vertex stamps).
    pub(crate) fn next_inner_epoch(&mut self) {
        self.inner_epoch = self.inner_epoch.wrapping_add(1);
        if self.inner_epoch == 0 {
            self.inner_stamp.fill(0);
            self.vertex_stamp.fill(0);
            self.inner_epoch = 1;
        }
    }

    /// Whether `g` belongs to the region most recently flooded or marked in this scratch.
    pub(crate) fn in_region(&self, g: u32) -> bool {
        self.stamp[g as usize] == self.epoch
            || (self.core_on && self.core_stamp[g as usize] == self.core_epoch)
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
    /// The members of B(f) as ranks ([`Hot`]; flood order; only ever used as a set).
    pub(crate) members: Vec<u32>,
    /// n̄: normalised area-weighted normal sum, summed exactly (order-free).
    pub(crate) normal: DVec3,
    /// Orthonormal frame of the projection plane, a function of n̄ only.
    pub(crate) e1: DVec3,
    pub(crate) e2: DVec3,
    /// Canonical projection origin: the centroid of the smallest member (intake) id.
    pub(crate) origin: DVec3,
    /// The smallest member's intake id.
    pub(crate) smallest: u32,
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

/// Floods B(f) into `scratch` and summarises it, in one pass over the members: membership, the
/// certificate bounds (§1.2), the exact fixed-point normal sum, the smallest member id and the
/// boundary edges (an edge of a member is on the boundary iff its other side is missing or was
/// rejected by the predicate: accepted neighbours are stamped before they are expanded, and the
/// predicate depends on the neighbour only, so a rejected facet is never a member).
pub(crate) fn flood(
    input: &MetricInput<'_>,
    cos_eps: f64,
    f: u32,
    scratch: &mut Scratch,
) -> Region {
    let hot = &input.hot;
    let normals = &hot.normals[..];
    let neighbors = &hot.neighbors[..];
    let tris = &hot.triangles[..];
    let perm = &hot.perm[..];
    let nf = normals[f as usize];
    scratch.next_epoch();
    let epoch = scratch.epoch;
    let mut members = Vec::new();
    let mut min_dot_in = 1.0f64.min(nf.dot(nf));
    let mut max_dot_out = -1.0f64;
    let mut any_out = false;
    let mut acc = [0i128; 3];
    let mut smallest = perm[f as usize];
    scratch.edges.clear();
    scratch.stamp[f as usize] = epoch;
    scratch.stack.clear();
    scratch.stack.push(f);
    while let Some(h) = scratch.stack.pop() {
        members.push(h);
        smallest = smallest.min(perm[h as usize]);
        let w = hot.weights[h as usize];
        for (a, x) in acc.iter_mut().zip(w) {
            *a += i128::from(x);
        }
        for (i, &k) in neighbors[h as usize].iter().enumerate() {
            if k != NO_FACET {
                if scratch.stamp[k as usize] == epoch {
                    continue;
                }
                let d = normals[k as usize].dot(nf);
                if d >= cos_eps {
                    scratch.stamp[k as usize] = epoch;
                    scratch.stack.push(k);
                    min_dot_in = min_dot_in.min(d);
                    continue;
                }
                any_out = true;
                max_dot_out = max_dot_out.max(d);
            }
            let t = tris[h as usize];
            scratch
                .edges
                .push((3 * perm[h as usize] + i as u32, t[i], t[(i + 1) % 3]));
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
    summarise(input, nf, members, acc, smallest, certified_cos, scratch)
}

/// The region data derived from B as a set: n̄ from the exact fixed-point sum `acc` (n_f if the sum
/// vanishes), the frame, the canonical origin and the boundary loops from `scratch.edges`.
fn summarise(
    input: &MetricInput<'_>,
    nf: DVec3,
    members: Vec<u32>,
    acc: [i128; 3],
    smallest: u32,
    certified_cos: f64,
    scratch: &mut Scratch,
) -> Region {
    // n̄ = normalize(Σ_{h ∈ B} |h| n_h), summed exactly in 2⁻ᵏ fixed point, hence independent of
    // the members' order; n_f if the sum vanishes.
    let sum = DVec3::new(acc[0] as f64, acc[1] as f64, acc[2] as f64);
    let n = sum.normalize_or_zero();
    let normal = if n == DVec3::ZERO { nf } else { n };
    let (e1, e2) = orthonormal_frame(normal);
    let origin = input.geometry[smallest as usize].centroid;
    let mut region = Region {
        members,
        normal,
        e1,
        e2,
        origin,
        smallest,
        loops: Vec::new(),
        certified_cos,
    };
    region.loops = boundary_loops(input, &region, &mut scratch.edges, &mut scratch.chains);
    region
}

/// Width of a sandwich cell relative to ε: followers are within δ_c = ε / `CELL_FRACTION` of the
/// seed's normal. `notes/algorithm.md` §1.3 suggests δ = ε/16; on `amo.off` ε/8 visits fewer facets
/// (82M instead of 106M; 383M without the sandwich), as more followers share each core.
const CELL_FRACTION: f64 = 8.0;

/// Angular margin (radians) of the core inclusion C⁻ ⊆ B(g): far above the rounding of the dot
/// products and cosines involved (≲ 1e-12 rad for ε ≥ [`MIN_SANDWICH_EPS`]), negligible for sharing.
const CORE_MARGIN: f64 = 1e-6;

/// Below this ε (radians) no sandwich cells are built: the margin would dominate.
const MIN_SANDWICH_EPS: f64 = 1e-3;

/// A certified core for the normal-cell sandwich (`notes/algorithm.md` §1.3), around a seed f:
/// C⁻ is the component of f in {h : n_h · n_f ≥ cos(ε − δ_c − μ)} (μ = [`CORE_MARGIN`]), and the
/// *followers* are the g ∈ C⁻ with n_g · n_f ≥ cos δ_c.
///
/// **Lemma.** For a follower g, C⁻ ⊆ B(g). *Proof.* For h ∈ C⁻, ∠(n_h, n_g) ≤ ∠(n_h, n_f) +
/// ∠(n_f, n_g) ≤ ε − μ (up to rounding ≪ μ; the normals are unit, as [`FacetGeometry`] makes
/// them and the certificate of §1.2 assumes), so n_h · n_g ≥ cos ε holds in floating point:
/// C⁻ ⊆ P_g. C⁻ is connected and contains g, hence lies in g's component B(g). ∎
///
/// So B(g) is exactly the union of C⁻ and the facets reached from C⁻ through non-core facets
/// satisfying g's predicate ([`flood_from_core`]): only the rim of C⁻ and the band B(g) \ C⁻ are
/// visited, and the core's normal sum and smallest id are reused. (No outer flood C⁺ is needed:
/// the band flood stops by itself at g's predicate.)
///
/// [`FacetGeometry`]: crate::components::FacetGeometry
#[derive(Clone, Debug)]
pub(crate) struct Core {
    /// C⁻ (ranks, flood order).
    pub(crate) members: Vec<u32>,
    /// Followers satisfy n_g · n_f ≥ `follower_cos` (and g ∈ C⁻).
    pub(crate) follower_cos: f64,
    /// Core members with an edge whose other side is missing or outside C⁻.
    rim: Vec<u32>,
    /// Σ over C⁻ of the fixed-point terms.
    acc: [i128; 3],
    /// The smallest intake id in C⁻.
    smallest: u32,
}

/// Builds the core C⁻ of the cell seeded at `f` into `scratch` (its membership stays marked until the
/// next call), or `None` when ε is too small for the margin. A pure function of the mesh, ε and f.
pub(crate) fn build_core(
    input: &MetricInput<'_>,
    cos_eps: f64,
    f: u32,
    scratch: &mut Scratch,
) -> Option<Core> {
    let eps = cos_eps.clamp(-1.0, 1.0).acos();
    if eps.is_nan() || eps < MIN_SANDWICH_EPS {
        return None;
    }
    let delta_c = eps / CELL_FRACTION;
    let core_cos = (eps - delta_c - CORE_MARGIN).cos();
    let hot = &input.hot;
    let normals = &hot.normals[..];
    let neighbors = &hot.neighbors[..];
    let nf = normals[f as usize];
    scratch.core_on = false;
    scratch.core_epoch = scratch.core_epoch.wrapping_add(1);
    if scratch.core_epoch == 0 {
        scratch.core_stamp.fill(0);
        scratch.core_epoch = 1;
    }
    let epoch = scratch.core_epoch;
    let stamp = &mut scratch.core_stamp;
    let mut members = Vec::new();
    let mut acc = [0i128; 3];
    let mut smallest = hot.perm[f as usize];
    // f itself is always in its core: n_f · n_f rounds to 1 ≥ core_cos.
    stamp[f as usize] = epoch;
    scratch.stack.clear();
    scratch.stack.push(f);
    while let Some(h) = scratch.stack.pop() {
        members.push(h);
        smallest = smallest.min(hot.perm[h as usize]);
        for (a, x) in acc.iter_mut().zip(hot.weights[h as usize]) {
            *a += i128::from(x);
        }
        for &k in &neighbors[h as usize] {
            if k != NO_FACET
                && stamp[k as usize] != epoch
                && normals[k as usize].dot(nf) >= core_cos
            {
                stamp[k as usize] = epoch;
                scratch.stack.push(k);
            }
        }
    }
    let rim = members
        .iter()
        .copied()
        .filter(|&h| {
            neighbors[h as usize]
                .iter()
                .any(|&k| k == NO_FACET || stamp[k as usize] != epoch)
        })
        .collect();
    Some(Core {
        members,
        follower_cos: delta_c.cos(),
        rim,
        acc,
        smallest,
    })
}

/// B(g) for a follower g of `core` (the core most recently built in `scratch`), grown from the core
/// through the band with g's own predicate (`notes/algorithm.md` §1.3); `scratch` then marks
/// C⁻ ∪ band as the region. Equal to [`flood`] of g as a set, hence in n̄ (exact sum: core sum +
/// band terms), smallest id, origin, frame and boundary loops (every boundary edge of B(g) has its
/// inner facet in the rim or the band, and its outer side missing or rejected by g's predicate).
///
/// `members` holds only the band B(g) \ C⁻, and no certificate is computed (`certified_cos` = 2):
/// such a region is never shared.
pub(crate) fn flood_from_core(
    input: &MetricInput<'_>,
    cos_eps: f64,
    g: u32,
    core: &Core,
    scratch: &mut Scratch,
) -> Region {
    let hot = &input.hot;
    let normals = &hot.normals[..];
    let neighbors = &hot.neighbors[..];
    let tris = &hot.triangles[..];
    let perm = &hot.perm[..];
    let ng = normals[g as usize];
    scratch.next_epoch();
    scratch.core_on = true;
    let (epoch, core_epoch) = (scratch.epoch, scratch.core_epoch);
    let mut band = Vec::new();
    let mut acc = core.acc;
    let mut smallest = core.smallest;
    scratch.edges.clear();
    scratch.stack.clear();
    let mut rim = core.rim.iter();
    loop {
        // The rim facets (already counted in the core sums) first, then the band facets.
        let h = if let Some(&h) = rim.next() {
            h
        } else if let Some(h) = scratch.stack.pop() {
            band.push(h);
            smallest = smallest.min(perm[h as usize]);
            for (a, x) in acc.iter_mut().zip(hot.weights[h as usize]) {
                *a += i128::from(x);
            }
            h
        } else {
            break;
        };
        for (i, &k) in neighbors[h as usize].iter().enumerate() {
            if k != NO_FACET {
                if scratch.core_stamp[k as usize] == core_epoch
                    || scratch.stamp[k as usize] == epoch
                {
                    continue;
                }
                if normals[k as usize].dot(ng) >= cos_eps {
                    scratch.stamp[k as usize] = epoch;
                    scratch.stack.push(k);
                    continue;
                }
            }
            let t = tris[h as usize];
            scratch
                .edges
                .push((3 * perm[h as usize] + i as u32, t[i], t[(i + 1) % 3]));
        }
    }
    summarise(input, ng, band, acc, smallest, 2.0, scratch)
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
/// result depends on B as a set only. `edges` are the boundary edges (key, from, to) in any order;
/// `from`/`to` are vertex ranks ([`Hot::triangles`]), which only identify vertices (edges leaving a
/// vertex are still taken in key order), so the loops are those of the intake ids.
fn boundary_loops(
    input: &MetricInput<'_>,
    region: &Region,
    edges: &mut [(u32, u32, u32)],
    chains: &mut Chains,
) -> Vec<Vec<DVec2>> {
    edges.sort_unstable_by_key(|e| e.0);
    chains.build(edges);
    let mut loops = Vec::new();
    for start in 0..edges.len() {
        if chains.used[start] {
            continue;
        }
        let mut points = Vec::new();
        let mut e = start;
        loop {
            chains.used[e] = true;
            let (_, from, to) = edges[e];
            points.push(region.project(input.hot.vertex_positions[from as usize]));
            match chains.first_unused(to) {
                Some(n) => e = n,
                None => break,
            }
        }
        loops.push(points);
    }
    loops
}
