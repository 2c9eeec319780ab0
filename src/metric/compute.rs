//! Computing the metric of every facet, sharing floods where tolerance regions coincide (the
//! reuse certificate, `notes/algorithm.md` §1.2) and growing regions from a certified core where
//! they nearly coincide (the normal-cell sandwich, §1.3).

use super::corners::CornerSearch;
use super::largest_rect::{OrientedRect, Segment2, largest_rect};
use super::simplify::simplify_loop;
use super::tolerance_region::{Hot, Region, Scratch, build_core, flood, flood_from_core};
use super::{CornerVertices, FacetMetric, MetricParams, NO_CORNERS};
use crate::components::FacetGeometry;
use crate::topology::{NO_FACET, Topology};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU32, AtomicUsize, Ordering};

/// What the metric stage reads: the mesh, per-facet geometry and the topology, plus compact copies
/// of the per-facet data the floods read (built once here).
#[derive(Clone, Debug)]
pub struct MetricInput<'a> {
    /// Vertex positions.
    pub positions: &'a [DVec3],
    /// Facet corner triples.
    pub triangles: &'a [[u32; 3]],
    /// Per-facet normal, centroid and area.
    pub geometry: &'a [FacetGeometry],
    /// Facet adjacency.
    pub topology: &'a Topology,
    /// 2ᵏ chosen so that |area · n| · 2ᵏ < 2⁶² for every facet: the fixed-point scale of the exact
    /// normal sums. Set by [`MetricInput::new`].
    pub fixed_point_scale: f64,
    /// Compact normals, centroids and fixed-point normal terms for the hot loops.
    pub(crate) hot: Hot,
}

impl<'a> MetricInput<'a> {
    /// Bundles the slices; all per-facet slices must have the same length.
    pub fn new(
        positions: &'a [DVec3],
        triangles: &'a [[u32; 3]],
        geometry: &'a [FacetGeometry],
        topology: &'a Topology,
    ) -> Self {
        assert_eq!(triangles.len(), geometry.len(), "one geometry per facet");
        assert_eq!(
            triangles.len(),
            topology.facet_count(),
            "topology of this mesh"
        );
        let max_area = geometry.iter().fold(0.0f64, |m, g| m.max(g.area));
        // Sums of up to 2²⁴ terms stay below 2⁸⁶, far inside i128.
        let exponent = if max_area > 0.0 {
            62 - max_area.log2().ceil() as i32
        } else {
            0
        };
        let fixed_point_scale = 2f64.powi(exponent);
        MetricInput {
            positions,
            triangles,
            geometry,
            topology,
            fixed_point_scale,
            hot: Hot::new(
                positions,
                geometry,
                triangles,
                &topology.neighbors,
                fixed_point_scale,
            ),
        }
    }
}

/// Counters of one metric computation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct MetricStats {
    /// Tolerance-region floods performed.
    pub floods: usize,
    /// Facets whose region was taken from another facet's flood by the reuse certificate.
    pub shared_facets: usize,
    /// Facets visited by all floods together.
    pub facets_visited: usize,
    /// Facets whose rectangle search failed and fell back to the facet's own triangle.
    pub fallbacks: usize,
    /// Facets whose region was grown from a certified core (normal-cell sandwich,
    /// `notes/algorithm.md` §1.3) instead of being flooded from scratch.
    pub sandwich_facets: usize,
}

/// Regions of at least this many facets seed a sandwich cell: building the core costs about
/// |B(f)|, so small regions, with few followers, are not worth it.
const SANDWICH_MIN_REGION: usize = 512;

/// The metric of one facet, computed from scratch: the reference every shared path must equal.
pub fn compute_facet_metric(input: &MetricInput<'_>, params: &MetricParams, f: u32) -> FacetMetric {
    let mut scratch = Scratch::new(input.geometry.len(), input.positions.len());
    let g = input.hot.rank[f as usize];
    let region = flood(input, params.cos_epsilon(), g, &mut scratch);
    let mut shared = SharedSegments::new(&region, input);
    metric_of_member(input, params, &region, &mut shared, g, &mut scratch).0
}

/// The metrics of `facets` only (each from scratch, sharing floods among them where certified);
/// for incremental recomputation. Returns them in the order of `facets`.
pub fn compute_metrics_of(
    input: &MetricInput<'_>,
    params: &MetricParams,
    facets: &[u32],
) -> Vec<FacetMetric> {
    let scratches = ScratchPool::new(input);
    facets
        .par_chunks(CHUNK)
        .flat_map_iter(|chunk| {
            let mut scratch = scratches.take();
            let metrics: Vec<FacetMetric> = chunk
                .iter()
                .map(|&f| {
                    let g = input.hot.rank[f as usize];
                    let region = flood(input, params.cos_epsilon(), g, &mut scratch);
                    let mut shared = SharedSegments::new(&region, input);
                    metric_of_member(input, params, &region, &mut shared, g, &mut scratch).0
                })
                .collect();
            scratches.give_back(scratch);
            metrics
        })
        .collect()
}

/// Computes the metric of every facet into `out` (indexed by facet id), in parallel on the current
/// rayon pool. `progress` is called from worker threads with the number of facets finished so far.
pub fn compute_metrics(
    input: &MetricInput<'_>,
    params: &MetricParams,
    out: &mut [FacetMetric],
    progress: &(dyn Fn(usize) + Sync),
) -> MetricStats {
    let n = input.geometry.len();
    assert_eq!(out.len(), n, "one metric slot per facet");
    let cos_eps = params.cos_epsilon();
    // Facets are processed and claimed by rank (`Hot`, for locality); `by_rank` is scattered to
    // `out` at the end. owner[g]: UNCLAIMED, g itself (it floods its own region) or the facet whose
    // flood certified it, or FOLLOWER (grown from a sandwich core), all ranks.
    const UNCLAIMED: u32 = NO_FACET;
    const FOLLOWER: u32 = NO_FACET - 1;
    let owner: Vec<AtomicU32> = (0..n).map(|_| AtomicU32::new(UNCLAIMED)).collect();
    let done = AtomicUsize::new(0);
    let floods = AtomicUsize::new(0);
    let visited = AtomicUsize::new(0);
    let fallbacks = AtomicUsize::new(0);
    let sandwiched = AtomicUsize::new(0);
    let tick = |k: usize| {
        let before = done.fetch_add(k, Ordering::Relaxed);
        if (before + k) / 4096 != before / 4096 || before + k == n {
            progress(before + k);
        }
    };

    // Phase A: every facet not yet certified by someone else floods its own region and computes its
    // own metric; the region's certified members are claimed for phase B. A large region then seeds
    // a sandwich cell: its unclaimed followers get B exactly from the core plus a band and compute
    // their metrics at once (their results go to `followers`, as they may lie in other chunks).
    let scratches = ScratchPool::new(input);
    let mut by_rank = vec![FacetMetric::default(); n];
    let per_chunk: Vec<ChunkResult> = by_rank
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(chunk_index, chunk)| {
            let mut scratch = scratches.take();
            let mut regions = Vec::new();
            let mut followers = Vec::new();
            for (offset, slot) in chunk.iter_mut().enumerate() {
                let f = (chunk_index * CHUNK + offset) as u32;
                if owner[f as usize]
                    .compare_exchange(UNCLAIMED, f, Ordering::AcqRel, Ordering::Acquire)
                    .is_err()
                {
                    continue;
                }
                let region = flood(input, cos_eps, f, &mut scratch);
                floods.fetch_add(1, Ordering::Relaxed);
                visited.fetch_add(region.members.len(), Ordering::Relaxed);
                let mut shared = SharedSegments::new(&region, input);
                let (metric, fell_back) =
                    metric_of_member(input, params, &region, &mut shared, f, &mut scratch);
                *slot = metric;
                fallbacks.fetch_add(fell_back as usize, Ordering::Relaxed);
                tick(1);
                let normals = &input.hot.normals;
                let nf = normals[f as usize];
                let mut claimed = 0usize;
                // Without a certificate (certified_cos = 2 > any dot product) nobody is claimed.
                let members: &[u32] = if region.certified_cos > 1.0 {
                    &[]
                } else {
                    &region.members
                };
                for &g in members {
                    if g != f
                        && normals[g as usize].dot(nf) > region.certified_cos
                        && owner[g as usize]
                            .compare_exchange(UNCLAIMED, f, Ordering::AcqRel, Ordering::Acquire)
                            .is_ok()
                    {
                        claimed += 1;
                    }
                }
                let seeds_cell = region.members.len() >= SANDWICH_MIN_REGION;
                if claimed > 0 {
                    regions.push((f, region));
                }
                let core = if seeds_cell {
                    build_core(input, cos_eps, f, &mut scratch)
                } else {
                    None
                };
                let Some(core) = core else {
                    continue;
                };
                visited.fetch_add(core.members.len(), Ordering::Relaxed);
                for &g in &core.members {
                    if g == f
                        || normals[g as usize].dot(nf) < core.follower_cos
                        || owner[g as usize]
                            .compare_exchange(
                                UNCLAIMED,
                                FOLLOWER,
                                Ordering::AcqRel,
                                Ordering::Acquire,
                            )
                            .is_err()
                    {
                        continue;
                    }
                    let region = flood_from_core(input, cos_eps, g, &core, &mut scratch);
                    visited.fetch_add(region.members.len(), Ordering::Relaxed);
                    let mut shared = SharedSegments::new(&region, input);
                    let (metric, fell_back) =
                        metric_of_member(input, params, &region, &mut shared, g, &mut scratch);
                    fallbacks.fetch_add(fell_back as usize, Ordering::Relaxed);
                    sandwiched.fetch_add(1, Ordering::Relaxed);
                    followers.push((g, metric));
                    tick(1);
                }
            }
            scratches.give_back(scratch);
            (regions, followers)
        })
        .collect();
    let mut shared_regions: Vec<(u32, Region)> = Vec::new();
    for (regions, followers) in per_chunk {
        shared_regions.extend(regions);
        for (g, metric) in followers {
            by_rank[g as usize] = metric;
        }
    }

    // Phase B: the certified members of each shared region, which takes B from the flood.
    let owner: Vec<u32> = owner.into_iter().map(AtomicU32::into_inner).collect();
    let mut computed: Vec<(u32, FacetMetric, bool)> = Vec::new();
    for (rep, region) in &shared_regions {
        let members: Vec<u32> = region
            .members
            .iter()
            .copied()
            .filter(|&g| g != *rep && owner[g as usize] == *rep)
            .collect();
        let mut scratch = scratches.take();
        // The covering floods of the corner search read the marked region.
        if params.corner_vertices == CornerVertices::Computed {
            scratch.mark_region(&region.members);
        }
        let mut shared = SharedSegments::new(region, input);
        shared.simplified();
        let rects: Vec<(OrientedRect, bool)> = members
            .par_iter()
            .with_min_len(256)
            .map(|&g| {
                let r = rectangle_of_member(input, params, region, &shared, g);
                tick(1);
                r
            })
            .collect();
        // Covering sets and corners, cached per identical 3-D metric within the same component:
        // C(g) is the component of g in a set fixed by (B, Γ, u, v), so g ∈ C(g') with the same
        // metric bits gives C(g) = C(g') and the same corners. (Keying by the 2-D rectangle alone
        // is not exact: Γ is rebuilt from each member's own centroid, so its bits can differ.)
        let mut cache: HashMap<[u64; 9], Vec<CachedCorners>> = HashMap::new();
        for (&g, &(rect, fell_back)) in members.iter().zip(&rects) {
            let metric = metric_from_rect(input, region, g, &rect);
            if params.corner_vertices == CornerVertices::Deferred {
                computed.push((g, metric, fell_back));
                continue;
            }
            let key = metric_key(&metric);
            let entries = cache.entry(key).or_default();
            let corners = match entries
                .iter()
                .find(|(set, _)| set.binary_search(&g).is_ok())
            {
                Some((_, corners)) => *corners,
                None => {
                    let (set, corners) =
                        covering_set_corners(input, &metric, g, &mut scratch, true);
                    entries.push((set, corners));
                    corners
                }
            };
            computed.push((g, FacetMetric { corners, ..metric }, fell_back));
        }
        scratches.give_back(scratch);
    }
    let shared_facets = computed.len();
    for (g, metric, fell_back) in computed {
        by_rank[g as usize] = metric;
        fallbacks.fetch_add(fell_back as usize, Ordering::Relaxed);
    }
    for (&f, metric) in input.hot.perm.iter().zip(by_rank) {
        out[f as usize] = metric;
    }
    MetricStats {
        floods: floods.into_inner(),
        shared_facets,
        facets_visited: visited.into_inner(),
        fallbacks: fallbacks.into_inner(),
        sandwich_facets: sandwiched.into_inner(),
    }
}

/// What a phase-A work item returns: its regions with certified members claimed for phase B, and
/// the metrics of the sandwich followers it computed (by rank).
type ChunkResult = (Vec<(u32, Region)>, Vec<(u32, FacetMetric)>);

/// Facets per parallel work item.
const CHUNK: usize = 256;

/// Flood scratch buffers (two stamps per facet each) shared by the workers: at most one per
/// concurrently running work item is ever allocated.
struct ScratchPool {
    facets: usize,
    vertices: usize,
    free: Mutex<Vec<Scratch>>,
}

impl ScratchPool {
    fn new(input: &MetricInput<'_>) -> Self {
        ScratchPool {
            facets: input.geometry.len(),
            vertices: input.positions.len(),
            free: Mutex::new(Vec::new()),
        }
    }

    fn take(&self) -> Scratch {
        let reused = self.free.lock().map(|mut v| v.pop()).unwrap_or(None);
        reused.unwrap_or_else(|| Scratch::new(self.facets, self.vertices))
    }

    fn give_back(&self, scratch: Scratch) {
        if let Ok(mut v) = self.free.lock() {
            v.push(scratch);
        }
    }
}

/// A covering set (sorted ranks) and its corner vertices.
type CachedCorners = (Vec<u32>, [u32; 4]);

/// Exact bit pattern of a metric's Γ, u and v (n̄ is the region's), for grouping members with
/// identical metrics.
fn metric_key(m: &FacetMetric) -> [u64; 9] {
    let [a, b, c] = [m.center, m.u, m.v].map(|x| x.to_array().map(f64::to_bits));
    [a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]]
}

/// The obstacle segments of a region: its boundary loops simplified once with the canonical query
/// point (the projected centroid of the region's smallest member), so that every member whose own
/// query point lies inside the simplified region can reuse them.
struct SharedSegments {
    loops: Vec<Vec<DVec2>>,
    tolerance: f64,
    canonical_q: DVec2,
    simplified: Option<Vec<Vec<DVec2>>>,
}

impl SharedSegments {
    fn new(region: &Region, input: &MetricInput<'_>) -> Self {
        let (mut total, mut count) = (0.0, 0usize);
        for l in &region.loops {
            for i in 0..l.len() {
                total += l[i].distance(l[(i + 1) % l.len()]);
                count += 1;
            }
        }
        let tolerance = if count > 0 {
            0.5 * total / count as f64
        } else {
            0.0
        };
        let smallest = region.smallest;
        SharedSegments {
            loops: region.loops.clone(),
            tolerance,
            canonical_q: region.project(input.geometry[smallest as usize].centroid),
            simplified: None,
        }
    }

    fn simplified(&mut self) -> &[Vec<DVec2>] {
        if self.simplified.is_none() {
            let q = self.canonical_q;
            let tol = self.tolerance;
            self.simplified = Some(
                self.loops
                    .iter()
                    .map(|l| simplify_loop(l, q, tol))
                    .collect(),
            );
        }
        self.simplified.as_deref().expect("just set")
    }
}

fn segments_of(loops: &[Vec<DVec2>]) -> Vec<Segment2> {
    let mut segments = Vec::with_capacity(loops.iter().map(Vec::len).sum());
    for l in loops {
        for i in 0..l.len() {
            segments.push(Segment2 {
                a: l[i],
                b: l[(i + 1) % l.len()],
            });
        }
    }
    segments
}

/// Even–odd point-in-region test over closed loops.
fn inside_loops(loops: &[Vec<DVec2>], q: DVec2) -> bool {
    let mut inside = false;
    for l in loops {
        for i in 0..l.len() {
            let (a, b) = (l[i], l[(i + 1) % l.len()]);
            if (a.y > q.y) != (b.y > q.y) {
                let x = a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x);
                if x > q.x {
                    inside = !inside;
                }
            }
        }
    }
    inside
}

/// The rectangle of member `g` (in region coordinates) and whether the facet-triangle fallback was
/// needed. Uses the shared simplified loops when Π(c(g)) lies strictly inside them, else simplifies
/// with g's own query point.
fn rectangle_of_member(
    input: &MetricInput<'_>,
    params: &MetricParams,
    region: &Region,
    shared: &SharedSegments,
    g: u32,
) -> (OrientedRect, bool) {
    let q = region.project(input.hot.centroids[g as usize]);
    let simplified = shared
        .simplified
        .as_deref()
        .expect("simplified before members are evaluated");
    let segments = if inside_loops(simplified, q) {
        segments_of(simplified)
    } else {
        let own: Vec<Vec<DVec2>> = shared
            .loops
            .iter()
            .map(|l| simplify_loop(l, q, shared.tolerance))
            .collect();
        segments_of(&own)
    };
    if let Some(r) = largest_rect(&segments, q, &params.search) {
        return (r, false);
    }
    // The region search failed (q on an obstacle of an overlapping sheet, say): the facet's own
    // projected triangle always contains its centroid.
    let t = input.hot.triangles[g as usize]
        .map(|v| region.project(input.hot.vertex_positions[v as usize]));
    let own = [t.to_vec()];
    let rect = largest_rect(&segments_of(&own), q, &params.search).unwrap_or(OrientedRect {
        center: q,
        axis: DVec2::X,
        half: DVec2::splat(
            1e-9 * input.geometry[input.hot.perm[g as usize] as usize]
                .area
                .sqrt()
                .max(f64::MIN_POSITIVE),
        ),
    });
    (rect, true)
}

/// The 3-D metric of member `g` from its 2-D rectangle (corners [`NO_CORNERS`]).
fn metric_from_rect(
    input: &MetricInput<'_>,
    region: &Region,
    g: u32,
    rect: &OrientedRect,
) -> FacetMetric {
    let c = input.hot.centroids[g as usize];
    let q = region.project(c);
    let to3 = |d: DVec2| region.e1 * d.x + region.e2 * d.y;
    let center = c + to3(rect.center - q);
    let mut u = to3(rect.axis * rect.half.x);
    let mut v = to3(rect.axis.perp() * rect.half.y);
    if v.length_squared() > u.length_squared() {
        // Keep ‖u‖ ≥ ‖v‖ and u × v along n̄: (u, v) → (v, −u) is a quarter turn.
        (u, v) = (v, -u);
    }
    FacetMetric {
        center,
        u,
        v,
        normal: region.normal,
        corners: NO_CORNERS,
    }
}

/// Metric of member `g` of `region` whose region is marked in `scratch`.
fn metric_of_member(
    input: &MetricInput<'_>,
    params: &MetricParams,
    region: &Region,
    shared: &mut SharedSegments,
    g: u32,
    scratch: &mut Scratch,
) -> (FacetMetric, bool) {
    shared.simplified();
    let (rect, fell_back) = rectangle_of_member(input, params, region, shared, g);
    let metric = metric_from_rect(input, region, g, &rect);
    if params.corner_vertices == CornerVertices::Deferred {
        return (metric, fell_back);
    }
    let (_, corners) = covering_set_corners(input, &metric, g, scratch, false);
    (FacetMetric { corners, ..metric }, fell_back)
}

/// The covering set C(g) — the component of g in {h ∈ B(g) : d∞(c(h), Γ) ≤ 1}, with B(g) marked in
/// `scratch` and d∞ as [`super::corners::CoveringFrame::linf`] — and the metric corner vertices
/// ([`CornerSearch`]). With `keep_set`, C(g) is also returned as sorted facet ranks.
///
/// The corners are found during the flood: each vertex of a member facet is offered once (vertex
/// stamps), and a facet whose vertices provably cannot win a corner (its centroid's coordinates
/// and radius, [`CornerSearch::may_improve`]) is not examined; both are exact.
fn covering_set_corners(
    input: &MetricInput<'_>,
    metric: &FacetMetric,
    g: u32,
    scratch: &mut Scratch,
    keep_set: bool,
) -> (Vec<u32>, [u32; 4]) {
    let centroids = &input.hot.centroids[..];
    let neighbors = &input.hot.neighbors[..];
    let mut search = CornerSearch::new(metric);
    let frame = *search.frame();
    let norm1 = input.hot.max_norm1;
    scratch.next_inner_epoch();
    let epoch = scratch.inner_epoch;
    let mut set = Vec::new();
    scratch.inner_stack.clear();
    let (gs, gt) = frame.coords(centroids[g as usize]);
    scratch.inner_stack.push((g, gs, gt));
    scratch.inner_stamp[g as usize] = epoch;
    while let Some((h, hs, ht)) = scratch.inner_stack.pop() {
        if keep_set {
            set.push(h);
        }
        if search.may_improve((hs, ht), input.hot.radii[h as usize], norm1) {
            for &vertex in &input.hot.triangles[h as usize] {
                if scratch.vertex_stamp[vertex as usize] == epoch {
                    continue;
                }
                scratch.vertex_stamp[vertex as usize] = epoch;
                search.offer(
                    input.hot.vertex_positions[vertex as usize],
                    input.hot.vertex_ids[vertex as usize],
                );
            }
        }
        for &k in &neighbors[h as usize] {
            if k == NO_FACET || scratch.inner_stamp[k as usize] == epoch || !scratch.in_region(k) {
                continue;
            }
            let (s, t) = frame.coords(centroids[k as usize]);
            if s.abs().max(t.abs()) <= 1.0 {
                scratch.inner_stamp[k as usize] = epoch;
                scratch.inner_stack.push((k, s, t));
            }
        }
    }
    set.sort_unstable();
    (set, search.corners())
}
