//! Candidate generators, their covering sets and their 2·L∞ neighbourhoods (paper §4).
//!
//! Every facet g induces a candidate generator with the metric 𝓜_g. Its covering set is
//! C(g) = the component of g in {h : n_h · n_g ≥ cos ε ∧ d∞(c(h), Γ_g) ≤ 1}, which equals the paper's
//! B(g, ε) ∩ {d∞ ≤ 1} restricted to the component of g (`notes/algorithm.md` §3.2), so no stored B is
//! needed. The vertex neighbourhood V₂(g) is the set of vertices of F₂(g) — the component of g in
//! {h : d∞(c(h), Γ_g) ≤ 2 ∧ n_h · n̄_g > 0} — lying within d∞ ≤ 2, together with the vertices of C(g);
//! N_v = {g placed : v ∈ V₂(g)} is the paper's loose vertex coverage. The front-facing and
//! connectivity guards of F₂ keep the 2-box from leaking to the far side of a thin plate.
//!
//! Facets whose metrics are bit-identical and which lie in each other's covering set induce the
//! same C, V₂ and corners: they are one candidate (a planar box face is one candidate, not N/6).
//! Covering sets are recomputed on demand rather than stored for every candidate, so memory stays
//! O(N) where Σ|C| would be quadratic.

use crate::components::FacetGeometry;
use crate::decomposition::blockset::{BlockBuilder, MeshOrder};
use crate::decomposition::patches::{Enclosure, min_dot};
use crate::epoch::EpochSet;
use crate::metric::FacetMetric;
use crate::metric::corners::{CornerSearch, CoveringFrame};
use crate::topology::{NO_FACET, Topology};
use glam::{DVec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;
use rayon::prelude::*;
use std::collections::HashMap;

/// What the decomposition reads: the mesh, facet geometry, the metrics and ε.
#[derive(Clone, Copy, Debug)]
pub struct DecompositionInput<'a> {
    /// Vertex positions.
    pub positions: &'a [DVec3],
    /// Facet corner triples.
    pub triangles: &'a [[u32; 3]],
    /// Per-facet normal, centroid, area.
    pub geometry: &'a [FacetGeometry],
    /// Per-facet metric 𝓜_f.
    pub metrics: &'a [FacetMetric],
    /// Facet adjacency.
    pub topology: &'a Topology,
    /// cos ε, the tolerance-region threshold shared with the metric stage.
    pub cos_epsilon: f64,
}

impl<'a> DecompositionInput<'a> {
    /// Bundles a mesh with its facet geometry, metrics and topology at tolerance cos ε.
    pub fn new(
        mesh: &'a crate::TriMesh,
        geometry: &'a [FacetGeometry],
        metrics: &'a [FacetMetric],
        topology: &'a Topology,
        cos_epsilon: f64,
    ) -> Self {
        DecompositionInput {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            geometry,
            metrics,
            topology,
            cos_epsilon,
        }
    }
}

/// Reusable flood buffers.
#[derive(Clone, Debug, Default)]
pub struct FloodScratch {
    pub(crate) facets: EpochSet,
    pub(crate) second: EpochSet,
    pub(crate) vertices: EpochSet,
    pub(crate) second_vertices: EpochSet,
    /// Patches met and patches accepted whole by the current flood ([`FloodScratch::whole_patch`]),
    /// sized on first use for `patch_capacity` patches.
    patches_seen: EpochSet,
    patches_whole: EpochSet,
    patch_capacity: usize,
    /// Per-vertex values of a generator being removed (grown on first use). The greedy keys
    /// `second_vertices` and `delta` by vertex rank.
    pub(crate) delta: Vec<f64>,
    /// Buffers that turn flooded lists into block sets.
    pub(crate) blocks: crate::decomposition::blockset::BlockBuilder,
    pub(crate) facet_list: Vec<u32>,
    pub(crate) vertex_list: Vec<u32>,
    /// The vertex ranks of a generator being removed.
    pub(crate) removed_ranks: crate::decomposition::blockset::RankBitmap,
    /// ⌊w⌋ in the state without that generator.
    pub(crate) without_floors: crate::decomposition::greedy::WithoutFloors,
    stack: Vec<u32>,
    /// When set, the floods grow it by every vertex of the facets they accept ([`Candidates`]'
    /// flood extents).
    extent: Option<(DVec3, DVec3)>,
}

impl FloodScratch {
    /// Buffers for a mesh of `facets` facets and `vertices` vertices.
    pub fn new(facets: usize, vertices: usize) -> Self {
        FloodScratch {
            facets: EpochSet::new(facets),
            second: EpochSet::new(facets),
            vertices: EpochSet::new(vertices),
            second_vertices: EpochSet::new(vertices),
            patches_seen: EpochSet::default(),
            patches_whole: EpochSet::default(),
            patch_capacity: 0,
            delta: Vec::new(),
            blocks: Default::default(),
            facet_list: Vec::new(),
            vertex_list: Vec::new(),
            removed_ranks: crate::decomposition::blockset::RankBitmap::new(vertices),
            without_floors: Default::default(),
            stack: Vec::new(),
            extent: None,
        }
    }
}

impl FloodScratch {
    /// Starts tracking the floods' extent: the box of the vertices of every facet they accept.
    pub fn track_extent(&mut self) {
        self.extent = Some((DVec3::INFINITY, DVec3::NEG_INFINITY));
    }

    /// The extent tracked since [`FloodScratch::track_extent`] (min, max), which stops tracking.
    pub fn take_extent(&mut self) -> Option<(DVec3, DVec3)> {
        self.extent.take()
    }
}

/// Which accepted-facet set of [`FloodScratch`] a flood uses.
#[derive(Clone, Copy)]
enum Flood {
    /// `facets`: the covering flood.
    Covering,
    /// `second`: the V₂ flood.
    Second,
}

/// What a flood does with a popped facet ([`FloodScratch::whole_patch`]).
enum PatchStep {
    /// Its patch was accepted whole earlier: nothing left to do.
    Done,
    /// Its patch has just been accepted whole (the patch index): its facets are marked and
    /// reported, the extent grown by its box and its rim tested; the caller adds what else it
    /// derives from the patch.
    Accepted(usize),
    /// Accept it on its own.
    Facet,
}

impl FloodScratch {
    /// Forgets the patches met by the previous flood, with room for `count` patches.
    fn start_patches(&mut self, count: usize) {
        if self.patch_capacity < count {
            self.patches_seen = EpochSet::new(count);
            self.patches_whole = EpochSet::new(count);
            self.patch_capacity = count;
        }
        self.patches_seen.clear();
        self.patches_whole.clear();
    }

    /// Whole acceptance ([`crate::decomposition::patches`]) for the popped facet h: the first
    /// time the flood meets h's patch p it checks `whole(p)`, a test on p's boxes implying
    /// `passes` at every facet of p; if it holds, every facet of p is marked accepted and given
    /// to `each` (none of them was popped before, so each is given once), the extent grows by p's
    /// vertex box (the union of its facets' boxes) and the rim facets that pass are pushed.
    fn whole_patch(
        &mut self,
        order: &MeshOrder,
        h: u32,
        flood: Flood,
        whole: impl Fn(usize) -> bool,
        passes: impl Fn(u32) -> bool,
        mut each: impl FnMut(u32),
    ) -> PatchStep {
        let patches = &order.patches;
        let p = patches.of_facet[h as usize];
        if self.patches_whole.contains(p) {
            return PatchStep::Done;
        }
        if !self.patches_seen.insert(p) || !whole(p as usize) {
            return PatchStep::Facet;
        }
        self.patches_whole.insert(p);
        let pu = p as usize;
        let accepted = match flood {
            Flood::Covering => &mut self.facets,
            Flood::Second => &mut self.second,
        };
        for &f in patches.facets(pu) {
            accepted.insert(f);
            each(f);
        }
        if let Some((lo, hi)) = &mut self.extent {
            let [a, b] = patches.vertex_box[pu];
            *lo = lo.min(a);
            *hi = hi.max(b);
        }
        for &k in patches.rim(pu) {
            if !accepted.contains(k) && passes(k) {
                accepted.insert(k);
                self.stack.push(k);
            }
        }
        PatchStep::Accepted(pu)
    }
}

/// Grows `extent` (when tracked) by the vertices of the facet of rank `h`.
#[inline]
fn grow_extent(order: &MeshOrder, h: u32, extent: &mut Option<(DVec3, DVec3)>) {
    if let Some((lo, hi)) = extent {
        let [a, b] = order.boxes[h as usize];
        *lo = lo.min(a);
        *hi = hi.max(b);
    }
}

/// C(g) as facet ranks of `order` into `out`, in a deterministic order, for the candidate of
/// facet `g` (an id): the component of g in {h : n_h · n_g ≥ cos ε, d∞(c(h), Γ) ≤ 1}. The flood
/// runs over `order`'s rank layout, which is what makes it fast, and accepts patches whole where
/// their boxes show that every facet passes ([`crate::decomposition::patches`]): the set is the
/// facet-by-facet flood's.
pub fn covering_ranks(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    g: u32,
    scratch: &mut FloodScratch,
    out: &mut Vec<u32>,
) {
    let m = CoveringFrame::new(&input.metrics[g as usize]);
    let gr = order.facets.rank(g);
    let ng = order.normals[gr as usize];
    let patches = &order.patches;
    let passes = |k: u32| {
        order.normals[k as usize].dot(ng) >= input.cos_epsilon
            && m.linf(order.centroids[k as usize]) <= 1.0
    };
    let whole = |p: usize| {
        let e = &patches.centroids[p];
        min_dot(ng, patches.normal_box[p]) >= input.cos_epsilon + 1e-12
            && m.box_within(e.center, e.half, e.norm1, 1.0)
    };
    out.clear();
    scratch.facets.clear();
    scratch.facets.insert(gr);
    scratch.start_patches(order.patches.len());
    scratch.stack.clear();
    scratch.stack.push(gr);
    while let Some(h) = scratch.stack.pop() {
        match scratch.whole_patch(order, h, Flood::Covering, whole, passes, |f| out.push(f)) {
            PatchStep::Done | PatchStep::Accepted(_) => {}
            PatchStep::Facet => {
                out.push(h);
                grow_extent(order, h, &mut scratch.extent);
                for &k in &order.neighbors[h as usize] {
                    if k != NO_FACET && !scratch.facets.contains(k) && passes(k) {
                        scratch.facets.insert(k);
                        scratch.stack.push(k);
                    }
                }
            }
        }
    }
}

/// C(g) into `out` as facet ids, in a deterministic order, for the candidate of facet `g`.
pub fn covering_set(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    g: u32,
    scratch: &mut FloodScratch,
    out: &mut Vec<u32>,
) {
    covering_ranks(input, order, g, scratch, out);
    for h in out.iter_mut() {
        *h = order.facets.element(*h);
    }
}

/// The corner vertices of the candidate with metric `m` whose covering set is `covering` (facet
/// ranks of `order`): m's own when the metric stage computed them, else found over those facets'
/// vertices ([`CornerSearch`]; the same result, as C(g) is the same set). A facet is examined only
/// when a vertex within its radius of its centroid could win a corner.
pub(crate) fn candidate_corners(order: &MeshOrder, m: &FacetMetric, covering: &[u32]) -> [u32; 4] {
    if m.has_corners() {
        return m.corners;
    }
    let mut search = CornerSearch::new(m);
    for &h in covering {
        let [radius, norm1] = order.radii[h as usize];
        let centre = search.frame().coords(order.centroids[h as usize]);
        if search.may_improve(centre, radius, norm1) {
            for v in order.triangles[h as usize] {
                search.offer(order.positions[v as usize], order.vertices.element(v));
            }
        }
    }
    search.corners()
}

/// The corner vertices of the candidate of facet `g` (an id), as [`candidate_corners`] finds
/// them, flooding C(g) over the facet ids with the buffers `seen` and `stack` when the metric
/// stage deferred them; for callers without a [`MeshOrder`] (the meshing stage's collapse).
pub fn facet_corners(
    input: &DecompositionInput<'_>,
    g: u32,
    seen: &mut EpochSet,
    stack: &mut Vec<u32>,
) -> [u32; 4] {
    let m = &input.metrics[g as usize];
    if m.has_corners() {
        return m.corners;
    }
    let frame = CoveringFrame::new(m);
    let ng = input.geometry[g as usize].normal;
    let mut search = CornerSearch::new(m);
    seen.clear();
    seen.insert(g);
    stack.clear();
    stack.push(g);
    while let Some(h) = stack.pop() {
        for v in input.triangles[h as usize] {
            search.offer(input.positions[v as usize], v);
        }
        for &k in &input.topology.neighbors[h as usize] {
            if k == NO_FACET || seen.contains(k) {
                continue;
            }
            let gk = &input.geometry[k as usize];
            if gk.normal.dot(ng) >= input.cos_epsilon && frame.covers(gk.centroid) {
                seen.insert(k);
                stack.push(k);
            }
        }
    }
    search.corners()
}

/// V₂(g) as vertex ranks of `order` into `out` (a deterministic order), given C(g) as the facet
/// ranks `covering` ([`covering_ranks`]): the vertices of C(g), and the vertices w with
/// d∞(w, Γ) ≤ 2 of the facets reached from g through facets k with n_k · n̄ > 0 and
/// d∞(c(k), Γ) ≤ 2 (the flood's extent grows by each reached facet's box).
///
/// The flood accepts a patch ([`crate::decomposition::patches`]) whole when its boxes show that
/// every facet of it passes the test (and, for its vertices, that every vertex is within 2), so
/// the set and the extent are those of the facet-by-facet flood,
/// [`v2_flood`] without patches.
pub fn vertex_cover_ranks(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    g: u32,
    covering: &[u32],
    scratch: &mut FloodScratch,
    out: &mut Vec<u32>,
) {
    v2_flood(input, order, g, covering, scratch, out, true);
}

/// The V₂ flood of [`vertex_cover_ranks`], accepting whole patches when `whole_patches`; without,
/// it is the facet-by-facet flood that [`vertex_cover_ranks`] must equal as a set, with the same
/// extent (the reference of its tests).
pub fn v2_flood(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    g: u32,
    covering: &[u32],
    scratch: &mut FloodScratch,
    out: &mut Vec<u32>,
    whole_patches: bool,
) {
    let m = CoveringFrame::new(&input.metrics[g as usize]);
    let normal = input.metrics[g as usize].normal;
    covering_vertices(order, covering, scratch, out);
    let patches = &order.patches;
    let passes = |k: u32| {
        order.normals[k as usize].dot(normal) > 0.0 && m.linf(order.centroids[k as usize]) <= 2.0
    };
    let within = |e: &Enclosure| m.box_within(e.center, e.half, e.norm1, 2.0);
    let whole =
        |p: usize| min_dot(normal, patches.normal_box[p]) > 1e-12 && within(&patches.centroids[p]);
    let gr = order.facets.rank(g);
    scratch.second.clear();
    scratch.second.insert(gr);
    scratch.start_patches(order.patches.len());
    scratch.stack.clear();
    scratch.stack.push(gr);
    while let Some(h) = scratch.stack.pop() {
        let step = if whole_patches {
            scratch.whole_patch(order, h, Flood::Second, whole, passes, |_| {})
        } else {
            PatchStep::Facet
        };
        match step {
            PatchStep::Done => {}
            PatchStep::Accepted(p) => {
                let all_within = within(&patches.vertex_enclosure[p]);
                for &v in patches.vertices(p) {
                    if !scratch.vertices.contains(v)
                        && (all_within || m.linf(order.positions[v as usize]) <= 2.0)
                    {
                        scratch.vertices.insert(v);
                        out.push(v);
                    }
                }
            }
            PatchStep::Facet => accept_facet(order, h, &m, scratch, out, &passes),
        }
    }
}

/// The vertices of the facets `covering` into `out`, marked in `scratch.vertices`.
fn covering_vertices(
    order: &MeshOrder,
    covering: &[u32],
    scratch: &mut FloodScratch,
    out: &mut Vec<u32>,
) {
    out.clear();
    scratch.vertices.clear();
    for &h in covering {
        for v in order.triangles[h as usize] {
            if scratch.vertices.insert(v) {
                out.push(v);
            }
        }
    }
}

/// One accepted facet h of the V₂ flood: the extent grows by its box, its vertices within 2 join
/// `out`, and its neighbours that `passes` are accepted and pushed.
#[inline]
fn accept_facet(
    order: &MeshOrder,
    h: u32,
    m: &CoveringFrame,
    scratch: &mut FloodScratch,
    out: &mut Vec<u32>,
    passes: &impl Fn(u32) -> bool,
) {
    grow_extent(order, h, &mut scratch.extent);
    for v in order.triangles[h as usize] {
        if !scratch.vertices.contains(v) && m.linf(order.positions[v as usize]) <= 2.0 {
            scratch.vertices.insert(v);
            out.push(v);
        }
    }
    for &k in &order.neighbors[h as usize] {
        if k != NO_FACET && !scratch.second.contains(k) && passes(k) {
            scratch.second.insert(k);
            scratch.stack.push(k);
        }
    }
}

/// Which facets induce candidate generators.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum CandidateSelection {
    /// Every facet, with facets whose metrics are bit-identical and which lie in each other's
    /// covering set merged into one candidate (lossless; the paper's candidate set).
    #[default]
    All,
    /// [`CandidateSelection::All`] unless the covering floods would be too much work, then the
    /// ε-net with [`CandidateSelection::AUTO_NET_METRIC_TOLERANCE`]: resolved by
    /// [`CandidateSelection::resolve`] when the candidates are built.
    Auto,
    /// A metric ε-net (`notes/algorithm.md` §3.3), near-lossless (what [`CandidateSelection::Auto`]
    /// takes on large meshes, or asked for explicitly): facets are taken in
    /// decreasing rectangle area (then increasing id); a facet that is not yet represented becomes
    /// a candidate k and represents every unrepresented facet h of C(k) whose rectangle matches
    /// k's: each corner Γ ± u ± v of either lies within `metric_tolerance` (L∞, in the other's
    /// metric) of a corner of the other, and ∠(n̄_h, n̄_k) ≤ `normal_tolerance_deg`. On smooth
    /// surfaces with large rectangles, where neighbouring facets have nearly the same metric,
    /// this removes most candidates, and with them most of the decomposition's work.
    Net {
        /// τ_m, in metric units (the rectangle is 2 × 2). 0.2 in the notes.
        metric_tolerance: f64,
        /// τ_n in degrees.
        normal_tolerance_deg: f64,
    },
}

impl CandidateSelection {
    /// Above this estimated Σ_f |C(f)| (facets visited by the candidates' covering floods),
    /// [`CandidateSelection::Auto`] takes the ε-net. Every-facet candidates cost that many flood
    /// visits to build and about as many set entries to hold, and the greedy's work per applied
    /// operator grows with |C| too: at 1.3M (rocker-arm, 20K facets) the whole decomposition takes
    /// ≈ 11 s; at ≈ 30M (the 50K-facet built-in sphere) ≈ 30 s; amo (180K facets, |C| ≈ 1,300,
    /// ≈ 230M) did not finish in 45 minutes. (`docs/decisions/0010-automatic-candidate-net.md`.)
    pub const AUTO_LIMIT: f64 = 50e6;

    /// The ε-net [`CandidateSelection::Auto`] takes past [`CandidateSelection::AUTO_LIMIT`]:
    /// τ_m = 0.5, τ_n = ε/3 (amo: 28,415 candidates instead of 180,220, converged in ≈ 90 s).
    pub const AUTO_NET_METRIC_TOLERANCE: f64 = 0.5;

    /// Σ_f |C(f)| estimated from the metrics: N rectangles of mean area R̄ over facets of mean area
    /// A/N, N²R̄/A (the rectangle 4‖u‖‖v‖ is the covering set's extent in the tangent plane).
    pub fn covering_work(input: &DecompositionInput<'_>) -> f64 {
        let n = input.metrics.len() as f64;
        let area: f64 = input.geometry.iter().map(|g| g.area).sum();
        let rectangles: f64 = input.metrics.iter().map(FacetMetric::area).sum();
        if area > 0.0 {
            n * rectangles / area
        } else {
            0.0
        }
    }

    /// The selection to build: `self`, with [`CandidateSelection::Auto`] replaced by
    /// [`CandidateSelection::All`] or the ε-net (τ_n = ε/3 of the input's ε).
    pub fn resolve(self, input: &DecompositionInput<'_>) -> CandidateSelection {
        self.resolve_with_limit(input, Self::AUTO_LIMIT)
    }

    /// [`CandidateSelection::resolve`] with another limit of the estimated covering work.
    pub fn resolve_with_limit(
        self,
        input: &DecompositionInput<'_>,
        limit: f64,
    ) -> CandidateSelection {
        match self {
            CandidateSelection::Auto if Self::covering_work(input) > limit => {
                let epsilon_deg = input.cos_epsilon.clamp(-1.0, 1.0).acos().to_degrees();
                CandidateSelection::Net {
                    metric_tolerance: Self::AUTO_NET_METRIC_TOLERANCE,
                    normal_tolerance_deg: epsilon_deg / 3.0,
                }
            }
            CandidateSelection::Auto => CandidateSelection::All,
            other => other,
        }
    }
}

/// What the ε-net's rectangle comparison reads of one metric, computed once per facet rather than
/// per comparison: its corner points, u, v and their squared lengths (the divisors of
/// [`FacetMetric::linf_between`], bit for bit) and reciprocals.
#[derive(Clone, Copy, Debug)]
struct MatchFrame {
    normal: DVec3,
    corners: [DVec3; 4],
    u: DVec3,
    v: DVec3,
    uu: f64,
    vv: f64,
    inv_uu: f64,
    inv_vv: f64,
}

impl MatchFrame {
    fn new(m: &FacetMetric) -> Self {
        let (uu, vv) = (m.u.length_squared(), m.v.length_squared());
        MatchFrame {
            normal: m.normal,
            corners: m.corner_points(),
            u: m.u,
            v: m.v,
            uu,
            vv,
            inv_uu: 1.0 / uu,
            inv_vv: 1.0 / vv,
        }
    }

    /// `linf_between(q, p) <= tol` in this metric, with the same result bit for bit: the products
    /// with the reciprocals decide outside the band of [`crate::metric::reciprocal_decides`];
    /// inside it, or with a degenerate metric, the quotients are computed.
    #[inline]
    fn within(&self, q: DVec3, p: DVec3, tol: f64) -> bool {
        let d = p - q;
        let (du, dv) = (d.dot(self.u).abs(), d.dot(self.v).abs());
        if self.inv_uu.is_normal()
            && self.inv_vv.is_normal()
            && let Some(inside) =
                crate::metric::reciprocal_decides((du * self.inv_uu).max(dv * self.inv_vv), tol)
        {
            return inside;
        }
        (du / self.uu).max(dv / self.vv) <= tol
    }
}

/// Whether rectangle `h` is within `tol` of rectangle `k` corner for corner: each corner of either
/// within L∞ `tol`, in the other's metric, of some corner of the other. (The ε-net also asks
/// their average normals to be within its normal tolerance, tested first: [`net_pass`].)
fn corners_match(k: &MatchFrame, h: &MatchFrame, tol: f64) -> bool {
    // Each corner of b near some corner of a. Corners run around both rectangles the same way
    // when their frames turn alike, so the search for corner i starts at the corner of a that
    // corner i − 1 found, advanced by one: the answer does not depend on the order tried.
    let near = |a: &MatchFrame, b: &MatchFrame| {
        let mut shift = 0;
        b.corners.iter().enumerate().all(|(i, &p)| {
            (0..4)
                .map(|j| (i + shift + j) % 4)
                .find(|&k| a.within(a.corners[k], p, tol))
                .inspect(|&k| shift = (k + 4 - i) % 4)
                .is_some()
        })
    };
    near(k, h) && near(h, k)
}

/// What [`Candidates::select_with`] keeps of each candidate:
/// `keep(candidate, C(g), V₂(g), builder)`, C(g) and V₂(g) as ranks of the [`MeshOrder`] the
/// candidates are built with.
pub type KeepSets<'a, T> = dyn Fn(Candidate, &[u32], &[u32], &mut BlockBuilder) -> T + Sync + 'a;

/// One candidate generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Candidate {
    /// Its generator facet: the smallest facet id inducing it.
    pub facet: u32,
    /// |C|, the size of its covering set.
    pub covering_size: u32,
    /// Its corner vertices ([`FacetMetric::corners`]): the metric stage's, or found over C when
    /// they were deferred ([`candidate_corners`]).
    pub corners: [u32; 4],
}

/// The candidate generators of a surface and a BVH over their V₂ bounding boxes.
#[derive(Clone)]
pub struct Candidates {
    /// Candidates in increasing generator-facet order.
    pub list: Vec<Candidate>,
    /// The candidate of each facet.
    pub of_facet: Vec<u32>,
    /// Axis-aligned bounds of each candidate's V₂, rounded outward to f32.
    pub bounds: Vec<Aabb>,
    /// max_{w ∈ V₂} d∞(w, Γ) of each candidate (≤ 2 but for vertices of large covering facets): V₂
    /// lies in the prism {p : |Γp·u|/‖u‖² ≤ reach, |Γp·v|/‖v‖² ≤ reach}.
    pub reach: Vec<f64>,
    /// The flood extent of each facet: the box (f32, rounded outward) of every vertex of the
    /// facets its construction floods accepted (C, and F₂ for a representative), which an edit
    /// elsewhere cannot change ([`super::edit`]). A facet an ε-net represents by another has its
    /// candidate's extent.
    pub extent: Vec<Aabb>,
    /// The prism of each candidate in the form [`Candidates::prism_meets`] tests it.
    prisms: Vec<Prism>,
    /// `bounds` in the form the prism test reads.
    centred_bounds: Vec<CentredBox>,
    bvh: Bvh2,
}

impl std::fmt::Debug for Candidates {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Candidates")
            .field("count", &self.list.len())
            .finish_non_exhaustive()
    }
}

/// An f32 box as centre and half extents in f64, as the prism test reads it (computed once per
/// box: the same bits as converting it at every test).
#[derive(Clone, Copy, Debug)]
pub(crate) struct CentredBox {
    center: DVec3,
    half: DVec3,
}

impl CentredBox {
    pub(crate) fn of(b: &Aabb) -> Self {
        let lo = DVec3::new(b.min.x as f64, b.min.y as f64, b.min.z as f64);
        let hi = DVec3::new(b.max.x as f64, b.max.y as f64, b.max.z as f64);
        CentredBox {
            center: 0.5 * (lo + hi),
            half: 0.5 * (hi - lo),
        }
    }
}

/// The prism {p : |Γp·u|/‖u‖² ≤ r, |Γp·v|/‖v‖² ≤ r} of a candidate with reach r, as the unit
/// axes û, v̂ and the half widths r(1 + 10⁻⁹)·‖u‖, r(1 + 10⁻⁹)·‖v‖ along them (the relative 10⁻⁹
/// covers the rounding of the test), precomputed once per candidate.
#[derive(Clone, Copy, Debug)]
struct Prism {
    center: DVec3,
    directions: [DVec3; 2],
    half_widths: [f64; 2],
}

impl Prism {
    fn new(m: &FacetMetric, reach: f64) -> Self {
        let reach = reach * (1.0 + 1e-9);
        let (lu, lv) = (m.u.length(), m.v.length());
        Prism {
            center: m.center,
            directions: [m.u / lu, m.v / lv],
            half_widths: [reach * lu, reach * lv],
        }
    }
}

/// The f32 bounding box of the vertices `v2` (ranks of `order`, rounded outward) and their reach
/// max d∞(w, Γ) in the metric `m`.
fn v2_bounds(order: &MeshOrder, m: &FacetMetric, v2: &[u32]) -> (Aabb, f64) {
    let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
    let mut reach = 0.0f64;
    for &v in v2 {
        let p = order.positions[v as usize];
        lo = lo.min(p);
        hi = hi.max(p);
        reach = reach.max(m.linf(p));
    }
    (outward_aabb(lo, hi), reach)
}

/// Rounds an f64 box outward to the nearest enclosing f32 box, so f32 overlap tests never miss.
pub(crate) fn outward_aabb(lo: DVec3, hi: DVec3) -> Aabb {
    let down = |x: f64| {
        let y = x as f32;
        if (y as f64) > x { y.next_down() } else { y }
    };
    let up = |x: f64| {
        let y = x as f32;
        if (y as f64) < x { y.next_up() } else { y }
    };
    Aabb::new(
        Vec3A::new(down(lo.x), down(lo.y), down(lo.z)),
        Vec3A::new(up(hi.x), up(hi.y), up(hi.z)),
    )
}

/// What the construction flood of one facet g finds: its representative (the smallest facet of
/// C(g) with a bit-identical metric, g itself when none is smaller), its flood extent and, when g
/// represents itself, the candidate it induces ([`Kept`]).
struct FacetFlood<T> {
    rep: u32,
    extent: Aabb,
    kept: Option<Kept<T>>,
}

/// A candidate as its construction flood found it: the candidate (with |C| and its corners), the
/// bounds and reach of V₂ and what `keep` kept of its sets.
type Kept<T> = (Candidate, Aabb, f64, T);

/// The construction flood of facet `g` ([`FacetFlood`]); with `merge` false (an ε-net's kept
/// candidate) g represents itself.
#[allow(clippy::too_many_arguments)]
fn flood_facet<T>(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    g: u32,
    merge: bool,
    scratch: &mut FloodScratch,
    cov: &mut Vec<u32>,
    verts: &mut Vec<u32>,
    keep: &KeepSets<'_, T>,
) -> FacetFlood<T> {
    scratch.track_extent();
    covering_ranks(input, order, g, scratch, cov);
    flood_rest(input, order, g, merge, scratch, cov, verts, keep)
}

/// [`flood_facet`] after C(g) (facet ranks, in flood order) is in `cov` and the extent tracked in
/// `scratch` holds its facets.
#[allow(clippy::too_many_arguments)]
fn flood_rest<T>(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    g: u32,
    merge: bool,
    scratch: &mut FloodScratch,
    cov: &[u32],
    verts: &mut Vec<u32>,
    keep: &KeepSets<'_, T>,
) -> FacetFlood<T> {
    let mine = &input.metrics[g as usize];
    let rep = if merge {
        cov.iter()
            .map(|&h| order.facets.element(h))
            .filter(|&h| input.metrics[h as usize] == *mine)
            .min()
            .unwrap_or(g)
    } else {
        g
    };
    let kept = (rep == g).then(|| {
        vertex_cover_ranks(input, order, g, cov, scratch, verts);
        let (bounds, reach) = v2_bounds(order, mine, verts);
        let candidate = Candidate {
            facet: g,
            covering_size: cov.len() as u32,
            corners: candidate_corners(order, mine, cov),
        };
        let sets = keep(candidate, cov, verts, &mut scratch.blocks);
        (candidate, bounds, reach, sets)
    });
    let (lo, hi) = scratch.take_extent().expect("tracked");
    FacetFlood {
        rep,
        extent: outward_aabb(lo, hi),
        kept,
    }
}

/// The ε-net rule over `facets` (taken in decreasing rectangle area, then increasing
/// id): a facet f with `represented[f] == u32::MAX` becomes the next kept candidate k (its index in
/// the returned list of generator facets) and represents every such facet h of C(f) whose
/// rectangle matches f's; other values of `represented` are left alone (facets that keep a
/// candidate of their own).
///
/// Speculatively in parallel, chunk by chunk: the covering flood of every facet of the chunk not
/// represented when the chunk starts, with the facets of its C whose rectangles match (a property
/// of the two metrics alone); then, in order, exactly the sequential rule. A facet represented by
/// an earlier one of its own chunk wastes its flood, which [`net_chunk_end`] keeps rare.
fn net_pass(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    facets: &[u32],
    represented: &mut [u32],
    tol: f64,
    cos_normal: f64,
) -> (Vec<u32>, Vec<Vec<u32>>) {
    let n = input.geometry.len();
    let nv = input.positions.len();
    let mut facets = facets.to_vec();
    facets.sort_by(|&a, &b| {
        let (ma, mb) = (&input.metrics[a as usize], &input.metrics[b as usize]);
        mb.area().total_cmp(&ma.area()).then(a.cmp(&b))
    });
    let mut kept: Vec<u32> = Vec::new();
    let mut covering: Vec<Vec<u32>> = Vec::new();
    // Every facet's frame by rank, computed once, when the pass compares most facets (the whole
    // surface; amo: its covering sets hold 1.9K facets each), else per comparison (the few freed
    // facets of an edit). Read in C's rank order, the table is walked nearly in sequence.
    let frames: Option<Vec<MatchFrame>> = (8 * facets.len() >= n).then(|| {
        (0..n as u32)
            .into_par_iter()
            .map(|r| MatchFrame::new(&input.metrics[order.facets.element(r) as usize]))
            .collect()
    });
    let frames = frames.as_deref();
    let pool = std::sync::Mutex::new(Vec::new());
    let mut start = 0;
    while start < facets.len() {
        let chunk = &facets[start..net_chunk_end(input, &facets, start, represented)];
        start += chunk.len();
        let free = &*represented;
        let part_len = chunk.len().div_ceil(8);
        let floods: Vec<(u32, Vec<u32>, Vec<u32>)> = chunk
            .par_chunks(part_len)
            .flat_map_iter(|part| {
                let taken = pool.lock().expect("scratch pool").pop();
                let (mut scratch, mut cov) =
                    taken.unwrap_or_else(|| (FloodScratch::new(n, nv), Vec::new()));
                let out: Vec<(u32, Vec<u32>, Vec<u32>)> = part
                    .iter()
                    .filter(|&&f| free[f as usize] == u32::MAX)
                    .map(|&f| {
                        let mine = MatchFrame::new(&input.metrics[f as usize]);
                        covering_ranks(input, order, f, &mut scratch, &mut cov);
                        let matches = cov
                            .iter()
                            .filter_map(|&r| {
                                let h = order.facets.element(r);
                                let free = h != f && free[h as usize] == u32::MAX;
                                let normal = || match frames {
                                    Some(frames) => frames[r as usize].normal,
                                    None => input.metrics[h as usize].normal,
                                };
                                // The normals first, before a frame is built, and only for free
                                // facets.
                                let matched = free
                                    && mine.normal.dot(normal()) >= cos_normal
                                    && match frames {
                                        Some(frames) => {
                                            corners_match(&mine, &frames[r as usize], tol)
                                        }
                                        None => corners_match(
                                            &mine,
                                            &MatchFrame::new(&input.metrics[h as usize]),
                                            tol,
                                        ),
                                    };
                                matched.then_some(h)
                            })
                            .collect();
                        (f, matches, cov.clone())
                    })
                    .collect();
                pool.lock().expect("scratch pool").push((scratch, cov));
                out
            })
            .collect();
        for (f, matches, cov) in floods {
            if represented[f as usize] != u32::MAX {
                continue;
            }
            let c = kept.len() as u32;
            represented[f as usize] = c;
            for h in matches {
                if represented[h as usize] == u32::MAX {
                    represented[h as usize] = c;
                }
            }
            kept.push(f);
            covering.push(cov);
        }
    }
    (kept, covering)
}

/// The end of the [`net_pass`] chunk that starts at `start` in `facets`: the facets up to the
/// first where the free ones' estimated covering sizes (rectangle area over facet area) reach 2%
/// of the mesh's facets, at most 512.
///
/// A facet that an earlier one of its own chunk represents wastes its flood. Two free facets of a
/// chunk of k conflict with a probability of at least |C|/N (more, as facets of similar area are
/// often neighbours), so the floods wasted grow as k²|C| against the k|C| of the chunk's work:
/// a budget on the volume k|C| gives the first facets, with the largest rectangles, chunks of a
/// few facets and the last ones chunks of dozens. On amo, with chunks of 512 facets 9,000 of the
/// 37,104 floods were wasted; with 128, 4,251 of 32,356 (6.5M of their 16.7M facets); with these
/// budgets, 3,021 of 31,126 (0.55M of 10.8M facets; a budget of 0.1 wastes 2.2M, of 0.01 0.33M,
/// in more chunks). The result does not depend on the chunks.
fn net_chunk_end(
    input: &DecompositionInput<'_>,
    facets: &[u32],
    start: usize,
    represented: &[u32],
) -> usize {
    const MAX_CHUNK: usize = 512;
    let budget = 0.02 * input.geometry.len() as f64;
    let mut volume = 0.0;
    let mut end = start;
    while end < facets.len() && end - start < MAX_CHUNK && (end == start || volume < budget) {
        let f = facets[end] as usize;
        if represented[f] == u32::MAX {
            let area = input.geometry[f].area;
            volume += if area > 0.0 {
                (input.metrics[f].area() / area).max(1.0)
            } else {
                1.0
            };
        }
        end += 1;
    }
    end
}

/// The construction floods of an ε-net's kept candidates (generator facets), in parallel, in
/// increasing facet order, from their covering sets `covering` (facet ranks in flood order, as
/// [`net_pass`] found them; each is dropped once used).
fn net_floods<T: Send>(
    input: &DecompositionInput<'_>,
    order: &MeshOrder,
    kept: &[u32],
    covering: Vec<Vec<u32>>,
    keep: &KeepSets<'_, T>,
) -> Vec<(u32, FacetFlood<T>)> {
    let n = input.geometry.len();
    let nv = input.positions.len();
    // In rank order, so that consecutive floods of a worker overlap in memory (the facet ids of
    // a scan are far from spatially coherent); the result is put back in facet order.
    let mut facets: Vec<(u32, Vec<u32>)> = kept.iter().copied().zip(covering).collect();
    facets.sort_unstable_by_key(|&(g, _)| order.facets.rank(g));
    let mut floods: Vec<(u32, FacetFlood<T>)> = facets
        .into_par_iter()
        .map_init(
            || (FloodScratch::new(n, nv), Vec::new()),
            |(scratch, verts), (g, cov)| {
                scratch.track_extent();
                for &h in &cov {
                    grow_extent(order, h, &mut scratch.extent);
                }
                (
                    g,
                    flood_rest(input, order, g, false, scratch, &cov, verts, keep),
                )
            },
        )
        .collect();
    floods.sort_unstable_by_key(|&(g, _)| g);
    floods
}

impl Candidates {
    /// Builds the candidates that `selection` asks for.
    pub fn select(input: &DecompositionInput<'_>, selection: CandidateSelection) -> Self {
        Candidates::select_with(input, &MeshOrder::of(input), selection, &|_, _, _, _| ()).0
    }

    /// [`Candidates::select`], also returning `keep(candidate, C(g), V₂(g), builder)` for each
    /// candidate (in candidate order) from the lists its construction floods anyway, so that
    /// callers that store the sets do not flood them again.
    pub fn select_with<T: Send>(
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        selection: CandidateSelection,
        keep: &KeepSets<'_, T>,
    ) -> (Self, Vec<T>) {
        match selection.resolve(input) {
            CandidateSelection::All | CandidateSelection::Auto => {
                Candidates::all(input, order, keep)
            }
            CandidateSelection::Net {
                metric_tolerance,
                normal_tolerance_deg,
            } => Candidates::net(
                input,
                order,
                metric_tolerance,
                normal_tolerance_deg.to_radians().cos(),
                keep,
            ),
        }
    }

    /// The metric ε-net of [`CandidateSelection::Net`] over every facet ([`net_pass`]), then the
    /// kept candidates' construction floods in parallel. A represented facet's flood extent is
    /// its candidate's: what it depends on is that flood and the two metrics.
    fn net<T: Send>(
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        tol: f64,
        cos_normal: f64,
        keep: &KeepSets<'_, T>,
    ) -> (Self, Vec<T>) {
        let n = input.geometry.len();
        let mut represented = vec![u32::MAX; n];
        let all: Vec<u32> = (0..n as u32).collect();
        let (kept, covering) = net_pass(input, order, &all, &mut represented, tol, cos_normal);
        let floods = net_floods(input, order, &kept, covering, keep);
        let empty = Candidates {
            list: Vec::new(),
            of_facet: vec![u32::MAX; n],
            bounds: Vec::new(),
            reach: Vec::new(),
            extent: vec![Aabb::empty(); n],
            prisms: Vec::new(),
            centred_bounds: Vec::new(),
            bvh: Bvh2::default(),
        };
        let reps: Vec<u32> = represented.iter().map(|&k| kept[k as usize]).collect();
        let (candidates, _, made) = empty.merged(input, &all, &reps, floods);
        (candidates, made.into_iter().map(|(_, t)| t).collect())
    }

    /// The candidates with a BVH over their V₂ bounds and their prisms.
    fn assemble(
        input: &DecompositionInput<'_>,
        list: Vec<Candidate>,
        of_facet: Vec<u32>,
        bounds: Vec<Aabb>,
        reach: Vec<f64>,
        extent: Vec<Aabb>,
    ) -> Self {
        let bvh = build_bvh2(
            &bounds,
            BvhBuildParams::fast_build(),
            &mut Default::default(),
        );
        let prisms = list
            .iter()
            .zip(&reach)
            .map(|(c, &r)| Prism::new(&input.metrics[c.facet as usize], r))
            .collect();
        let centred_bounds = bounds.iter().map(CentredBox::of).collect();
        Candidates {
            list,
            of_facet,
            bounds,
            reach,
            extent,
            prisms,
            centred_bounds,
            bvh,
        }
    }

    /// Builds the candidates of every facet (in parallel on the current rayon pool).
    pub fn new(input: &DecompositionInput<'_>) -> Self {
        Candidates::all(input, &MeshOrder::of(input), &|_, _, _, _| ()).0
    }

    /// [`Candidates::new`] with the `keep` of [`Candidates::select_with`].
    fn all<T: Send>(
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        keep: &KeepSets<T>,
    ) -> (Self, Vec<T>) {
        let n = input.geometry.len();
        let nv = input.positions.len();
        // Each facet's representative: the smallest facet of its covering set with a bit-identical
        // metric (its own id when none is smaller).
        // Flooded in rank order (consecutive floods of a worker overlap in memory), then put
        // back in facet order.
        let by_rank: Vec<FacetFlood<T>> = (0..n as u32)
            .into_par_iter()
            .map_init(
                || (FloodScratch::new(n, nv), Vec::new(), Vec::new()),
                |(scratch, cov, verts), rank| {
                    let g = order.facets.element(rank);
                    flood_facet(input, order, g, true, scratch, cov, verts, keep)
                },
            )
            .collect();
        let mut per_facet: Vec<Option<FacetFlood<T>>> = (0..n).map(|_| None).collect();
        for (rank, flood) in by_rank.into_iter().enumerate() {
            per_facet[order.facets.element(rank as u32) as usize] = Some(flood);
        }
        let per_facet = per_facet
            .into_iter()
            .map(|f| f.expect("every facet flooded"));
        let mut list = Vec::new();
        let mut bounds = Vec::new();
        let mut reaches = Vec::new();
        let mut index_of_facet = vec![u32::MAX; n];
        let mut kept = Vec::new();
        let mut reps = Vec::with_capacity(n);
        let mut extent = Vec::with_capacity(n);
        for (g, flood) in per_facet.into_iter().enumerate() {
            reps.push(flood.rep);
            extent.push(flood.extent);
            if let Some((candidate, aabb, reach, t)) = flood.kept {
                kept.push(t);
                index_of_facet[g] = list.len() as u32;
                list.push(candidate);
                bounds.push(aabb);
                reaches.push(reach);
            }
        }
        // A representative's own representative is itself, so one hop resolves every facet.
        let of_facet = reps
            .iter()
            .map(|&rep| index_of_facet[rep as usize])
            .collect();
        (
            Candidates::assemble(input, list, of_facet, bounds, reaches, extent),
            kept,
        )
    }

    /// The candidates of `input` after an edit, from `self` (the candidates before it) and
    /// `reflood`, the sorted facets whose flood may have changed, made of whole candidates
    /// ([`super::edit::reflood_set`]): the other candidates are kept as they are and those facets
    /// are flooded again, so the result equals [`Candidates::new`] on `input`. Also returns the
    /// new index of each old candidate (`u32::MAX`: rebuilt) and, for each new or rebuilt
    /// candidate, its index and what `keep` keeps of its sets.
    pub(crate) fn rebuilt<T: Send>(
        &self,
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        selection: CandidateSelection,
        reflood: &[u32],
        keep: &KeepSets<'_, T>,
    ) -> (Self, Vec<u32>, Vec<(u32, T)>) {
        let n = input.geometry.len();
        let nv = input.positions.len();
        match selection.resolve(input) {
            CandidateSelection::Net {
                metric_tolerance,
                normal_tolerance_deg,
            } => {
                // The net rule again over the freed facets only, in the net's order; facets
                // outside keep their candidates (their floods and metrics did not change).
                const TAKEN: u32 = u32::MAX - 1;
                let mut represented = vec![TAKEN; n];
                for &f in reflood {
                    represented[f as usize] = u32::MAX;
                }
                let cos_normal = normal_tolerance_deg.to_radians().cos();
                let (kept, covering) = net_pass(
                    input,
                    order,
                    reflood,
                    &mut represented,
                    metric_tolerance,
                    cos_normal,
                );
                let floods = net_floods(input, order, &kept, covering, keep);
                let reps: Vec<u32> = reflood
                    .iter()
                    .map(|&g| kept[represented[g as usize] as usize])
                    .collect();
                self.merged(input, reflood, &reps, floods)
            }
            _ => {
                let floods: Vec<(u32, FacetFlood<T>)> = reflood
                    .par_iter()
                    .map_init(
                        || (FloodScratch::new(n, nv), Vec::new(), Vec::new()),
                        |(scratch, cov, verts), &g| {
                            (
                                g,
                                flood_facet(input, order, g, true, scratch, cov, verts, keep),
                            )
                        },
                    )
                    .collect();
                let reps: Vec<u32> = floods.iter().map(|(_, f)| f.rep).collect();
                self.merged(input, reflood, &reps, floods)
            }
        }
    }

    /// `self` with the facets `reflood` (sorted, whole candidates) taken by the floods `floods`
    /// (in increasing facet order; those with a kept part are the new candidates) and the facet
    /// `reps[i]` representing `reflood[i]`: the other candidates are kept, all merged in
    /// generator-facet order. A facet of `reflood` takes the
    /// extent of its representative's flood. Returns the candidates, the new index of each old
    /// candidate (`u32::MAX`: rebuilt) and each new candidate's index with what `keep` kept.
    fn merged<T>(
        &self,
        input: &DecompositionInput<'_>,
        reflood: &[u32],
        reps: &[u32],
        floods: Vec<(u32, FacetFlood<T>)>,
    ) -> (Self, Vec<u32>, Vec<(u32, T)>) {
        let n = input.geometry.len();
        let mut again = vec![false; n];
        for &f in reflood {
            again[f as usize] = true;
        }
        let mut extent = self.extent.clone();
        let mut flood_extent = HashMap::with_capacity(floods.len());
        let mut fresh: Vec<Kept<T>> = Vec::new();
        for (g, flood) in floods {
            flood_extent.insert(g, flood.extent);
            fresh.extend(flood.kept);
        }
        for (i, &g) in reflood.iter().enumerate() {
            // All-facet floods give every re-flooded facet its own extent; a net's represented
            // facet has its candidate's.
            extent[g as usize] = flood_extent
                .get(&g)
                .or_else(|| flood_extent.get(&reps[i]))
                .copied()
                .expect("a flood of the facet or of its representative");
        }
        let capacity = self.len() + fresh.len();
        let mut list = Vec::with_capacity(capacity);
        let mut bounds = Vec::with_capacity(capacity);
        let mut reaches = Vec::with_capacity(capacity);
        let mut remap = vec![u32::MAX; self.len()];
        let mut made = Vec::with_capacity(fresh.len());
        let mut index_of_facet = vec![u32::MAX; n];
        let mut fresh = fresh.into_iter().peekable();
        let mut old = (0..self.len())
            .filter(|&c| !again[self.list[c].facet as usize])
            .peekable();
        loop {
            let take_old = match (old.peek(), fresh.peek()) {
                (Some(&c), Some(f)) => self.list[c].facet < f.0.facet,
                (Some(_), None) => true,
                (None, Some(_)) => false,
                (None, None) => break,
            };
            let at = list.len() as u32;
            if take_old {
                let c = old.next().expect("peeked");
                remap[c] = at;
                list.push(self.list[c]);
                bounds.push(self.bounds[c]);
                reaches.push(self.reach[c]);
            } else {
                let (candidate, aabb, reach, t) = fresh.next().expect("peeked");
                list.push(candidate);
                bounds.push(aabb);
                reaches.push(reach);
                made.push((at, t));
            }
            index_of_facet[list[at as usize].facet as usize] = at;
        }
        let mut of_facet: Vec<u32> = self
            .of_facet
            .iter()
            .map(|&c| remap.get(c as usize).copied().unwrap_or(u32::MAX))
            .collect();
        for (i, &g) in reflood.iter().enumerate() {
            of_facet[g as usize] = index_of_facet[reps[i] as usize];
        }
        (
            Candidates::assemble(input, list, of_facet, bounds, reaches, extent),
            remap,
            made,
        )
    }

    /// Candidates whose V₂ bounds overlap `query`, appended to `out` (unsorted, no duplicates).
    pub fn overlapping(&self, query: &Aabb, out: &mut Vec<u32>) {
        self.bvh.aabb_traverse(*query, |bvh, node| {
            let node = &bvh.nodes[node as usize];
            for slot in node.first_index..node.first_index + node.prim_count {
                let c = bvh.primitive_indices[slot as usize];
                if self.bounds[c as usize].intersect_aabb(query) {
                    out.push(c);
                }
            }
            true
        });
    }

    /// Whether the box `b` can meet the prism of candidate `c` that holds its V₂ (separating axes
    /// u and v of its metric): a necessary condition for V₂(c) to meet anything inside `b`.
    pub fn prism_meets(&self, c: u32, b: &Aabb) -> bool {
        self.prism_meets_box(c, &CentredBox::of(b))
    }

    /// [`Candidates::prism_meets`] with V₂ bounds of candidate `o` as the box.
    pub(crate) fn prism_meets_bounds_of(&self, c: u32, o: u32) -> bool {
        self.prism_meets_box(c, &self.centred_bounds[o as usize])
    }

    /// [`Candidates::prism_meets`] for a box in centre–half-extent form.
    pub(crate) fn prism_meets_box(&self, c: u32, b: &CentredBox) -> bool {
        let prism = &self.prisms[c as usize];
        let (center, half) = (b.center, b.half);
        (0..2).all(|k| {
            let dir = prism.directions[k];
            let offset = (center - prism.center).dot(dir).abs();
            offset - dir.abs().dot(half) <= prism.half_widths[k]
        })
    }

    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.list.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.list.is_empty()
    }
}
