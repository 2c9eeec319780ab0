//! Greedy generator placement (paper §4, Algorithm 2) with a version-stamped priority queue whose
//! entries are re-costed only where an applied operator changed the energy.
//!
//! Operators: add(o) for an unplaced candidate, delete(g) for a placed one, relocate(g → t) for a
//! placed g and an unplaced t among g's relocation targets (a seeded `relocate_fraction` sample of
//! the candidates covered by g: a pure function of (seed, g, t)). Each operator's cost is its exact
//! energy change ΔE = ΔE_v + α·ΔE_f. The queue pops the cheapest operator (ties: delete, relocate,
//! add, then ids); it is applied only if ΔE < −τ with τ = 10⁻⁹·max(1, E), else the run has
//! converged. After an application the dirty set — every candidate whose V₂ meets V₂ of the
//! generators just removed or added, read from an index of the V₂ sets by vertex block (or, where
//! the sets do not all fit in memory, narrowed by a BVH query on their bounds first) — is
//! re-costed before the next pop: toggles of dirty candidates, relocations from dirty placed
//! generators, and relocations onto dirty targets through the reverse target → sources map. Any
//! other operator's cost depends only on coverage and vertex coverage the application did not touch.
//! Re-costing is exact (eager mode, the paper's semantics) or, by default, a lower bound that is
//! replaced by the exact cost when it reaches the top ([`Recosting`]): the same operators either way.
//!
//! Sets and sums (decision 0008). Every candidate's C and V₂ are kept as block bitmasks over Morton
//! orders ([`super::blockset`]), handed over by the floods that build the candidates. An addition's
//! ΔE_f is summed block by block of V₂ (64 consecutive vertex ranks); each block's sum is kept with
//! the block's application stamp and reused while no vertex of the block has changed state, which
//! gives the same bits as a fresh evaluation. Lower bounds take the fresh block sums as they are and
//! ⌊w⌋ on the changed blocks only. A placed generator's deletion keeps its per-vertex changes the
//! same way; its exact deletion cost, its relocation bounds and the deletion side of its exact
//! relocation evaluations read them.

use super::blockset::{
    Bits, BlockBuilder, BlockIndex, BlockSet, CountPlanes, MeshOrder, RankBitmap,
};
use super::candidates::{
    Candidate, CandidateSelection, Candidates, DecompositionInput, FloodScratch, covering_ranks,
    vertex_cover_ranks,
};
use super::edit::{SurfaceEdit, reflood_set};
use super::energy::{CornerFrame, CornerView, EnergyParams, Isolation, pair_term, vertex_energy};
use crate::rng::mix;
use glam::DVec3;
use rayon::prelude::*;
use smallvec::SmallVec;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicUsize, Ordering as AtomicOrdering};
use std::sync::{Arc, Mutex, OnceLock};

/// Parameters of the decomposition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DecompositionParams {
    /// The energy (α, κ, isolation rule).
    pub energy: EnergyParams,
    /// Fraction of the candidates covered by a generator that are its relocation targets. Default
    /// 0.2 (the paper's 20%).
    pub relocate_fraction: f64,
    /// Seed of the relocation samples.
    pub seed: u64,
    /// When dirty operators are re-costed. Default [`Recosting::Lazy`].
    pub recosting: Recosting,
    /// Which facets induce candidates. Default [`CandidateSelection::Auto`]: every facet unless
    /// that is too much work, then the ε-net.
    pub candidates: CandidateSelection,
}

/// When the operators an application made dirty are re-costed.
///
/// Both modes apply the same operators in the same order and end in the same state, bit for bit;
/// they differ in how many exact evaluations that takes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Recosting {
    /// Every dirty operator is evaluated exactly right after each application, before the next
    /// pop (the paper's semantics: every key in the queue is exact). The reference.
    Eager,
    /// A dirty addition is pushed with a cheap lower bound of its new cost
    /// ([`Greedy::add_bound`]) and evaluated exactly only when that bound reaches the top of the
    /// queue; deletions and relocations are evaluated at once. No operator whose cost can have
    /// dropped stays under a stale key: every key in the queue is exact or a lower bound of the
    /// exact cost, so an exact key at the top is the cheapest operator, as in eager mode (ties
    /// included: they are broken by kind and ids either way). Bounds are used only when α, κ ≥ 0.
    #[default]
    Lazy,
}

impl Default for DecompositionParams {
    fn default() -> Self {
        DecompositionParams {
            energy: EnergyParams::default(),
            relocate_fraction: 0.2,
            seed: 1,
            recosting: Recosting::default(),
            candidates: CandidateSelection::Auto,
        }
    }
}

/// An operator on the generator set, by candidate index.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Operator {
    /// Place candidate `o`.
    Add(u32),
    /// Remove placed generator `g`.
    Delete(u32),
    /// Replace placed generator `g` by candidate `t`.
    Relocate(u32, u32),
}

impl Operator {
    /// `add`, `delete` or `relocate`, as in the energy log.
    pub fn name(self) -> &'static str {
        match self {
            Operator::Add(_) => "add",
            Operator::Delete(_) => "delete",
            Operator::Relocate(..) => "relocate",
        }
    }

    fn rank(self) -> u8 {
        match self {
            Operator::Delete(_) => 0,
            Operator::Relocate(..) => 1,
            Operator::Add(_) => 2,
        }
    }

    fn ids(self) -> (u32, u32) {
        match self {
            Operator::Add(o) | Operator::Delete(o) => (o, u32::MAX),
            Operator::Relocate(g, t) => (g, t),
        }
    }

    /// (removed, added) candidates.
    fn effect(self) -> (Option<u32>, Option<u32>) {
        match self {
            Operator::Add(o) => (None, Some(o)),
            Operator::Delete(g) => (Some(g), None),
            Operator::Relocate(g, t) => (Some(g), Some(t)),
        }
    }
}

/// An operator's exact cost, split into its coverage and conformity parts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    /// ΔE_v (an integer).
    pub coverage: i64,
    /// ΔE_f (not multiplied by α).
    pub conformity: f64,
}

impl Cost {
    /// ΔE = ΔE_v + α·ΔE_f.
    pub fn total(&self, alpha: f64) -> f64 {
        self.coverage as f64 + alpha * self.conformity
    }
}

/// One applied operator, as logged.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogEntry {
    /// 1-based index of the application.
    pub step: usize,
    /// The operator.
    pub operator: Operator,
    /// Its ΔE.
    pub delta: f64,
    /// E_v after it.
    pub coverage_energy: u64,
    /// E_f after it (not multiplied by α).
    pub conformity_energy: f64,
}

/// What one generator application changed, for the engine's messages.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Change {
    /// The candidate removed, if any.
    pub removed: Option<u32>,
    /// The candidate added, if any.
    pub added: Option<u32>,
    /// Facets whose coverage v(f) changed.
    pub facets: Vec<u32>,
    /// Vertices whose conformity E_f(w) may have changed.
    pub vertices: Vec<u32>,
}

/// Applied-operator counts by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct OperatorCounts {
    /// Additions.
    pub add: usize,
    /// Deletions.
    pub delete: usize,
    /// Relocations.
    pub relocate: usize,
}

#[derive(Clone, Copy, Debug)]
struct Entry {
    key: f64,
    op: Operator,
    versions: (u32, u32),
    /// What the key is.
    kind: KeyKind,
}

/// What a queue key is: the exact cost, or a lower bound of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum KeyKind {
    /// The exact cost.
    Exact,
    /// A lower bound computed in the current state ([`Greedy::add_bound`],
    /// [`Greedy::relocation_bounds`]).
    Bound,
    /// A pure addition bound of an earlier state lowered by what the applications since could
    /// have taken off it ([`Greedy::dirty_operators`]): a looser bound, recomputed as a `Bound`
    /// when it reaches the top.
    Deferred,
}

impl Entry {
    fn order(&self, other: &Self) -> Ordering {
        let (a, b) = (self.op.ids(), other.op.ids());
        self.key
            .total_cmp(&other.key)
            .then(self.op.rank().cmp(&other.op.rank()))
            .then(a.cmp(&b))
    }
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.order(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Reversed so that `BinaryHeap` (a max-heap) pops the cheapest operator first.
    fn cmp(&self, other: &Self) -> Ordering {
        other.order(self)
    }
}

/// The covering set C and vertex neighbourhood V₂ of a candidate as block sets over the mesh's
/// spatial orders ([`MeshOrder`]), with what its view of a vertex of V₂ needs ([`CornerFrame`]):
/// views are computed as the sets are read, equal to [`CornerFrame::view`].
#[derive(Clone, Debug, Default)]
struct CandidateSets {
    /// The candidate.
    id: u32,
    /// C, as facet ranks.
    facets: BlockSet,
    /// V₂, as vertex ranks.
    vertices: BlockSet,
    /// What its views of vertices need.
    frame: CornerFrame,
}

impl CandidateSets {
    /// C and V₂ of candidate `c` (generator facet `g`).
    fn compute(
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        c: u32,
        candidate: Candidate,
        scratch: &mut FloodScratch,
    ) -> Self {
        let mut facets = std::mem::take(&mut scratch.facet_list);
        let mut vertices = std::mem::take(&mut scratch.vertex_list);
        let g = candidate.facet;
        covering_ranks(input, order, g, scratch, &mut facets);
        vertex_cover_ranks(input, order, g, &facets, scratch, &mut vertices);
        let sets = Self::from_lists(
            input,
            order,
            c,
            candidate,
            &facets,
            &vertices,
            &mut scratch.blocks,
        );
        scratch.facet_list = facets;
        scratch.vertex_list = vertices;
        sets
    }

    /// The sets of candidate `c` from its flooded lists C and V₂ (ranks of `order`).
    fn from_lists(
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        c: u32,
        candidate: Candidate,
        facets: &[u32],
        vertices: &[u32],
        builder: &mut BlockBuilder,
    ) -> Self {
        CandidateSets {
            id: c,
            facets: builder.build_ranks(order.facets.blocks(), facets.iter().copied()),
            vertices: builder.build_ranks(order.vertices.blocks(), vertices.iter().copied()),
            frame: CornerFrame::new(
                input,
                &input.metrics[candidate.facet as usize],
                candidate.corners,
            ),
        }
    }

    /// The facets of C, in increasing rank.
    fn facet_ids<'a>(&'a self, order: &'a MeshOrder) -> impl Iterator<Item = u32> + 'a {
        self.facets.ids(&order.facets)
    }

    /// The vertices of V₂, in increasing rank.
    fn vertex_ids<'a>(&'a self, order: &'a MeshOrder) -> impl Iterator<Item = u32> + 'a {
        self.vertices.ids(&order.vertices)
    }

    /// The rank of each vertex of V₂ with the candidate's view of it (its quadrant corner χ and
    /// the weight Φ(χ, w)/ḡ, as [`CornerFrame::view`] computes them), in increasing rank;
    /// `positions` holds the vertex positions by rank.
    fn views<'a>(&'a self, positions: &'a [DVec3]) -> impl Iterator<Item = (u32, CornerView)> + 'a {
        self.vertices
            .ranks()
            .map(move |r| (r, self.frame.view(self.id, positions[r as usize])))
    }

    /// Bytes held by the sets.
    fn bytes(&self) -> usize {
        std::mem::size_of::<Self>() + self.facets.bytes() + self.vertices.bytes()
    }
}

/// Bytes of candidate sets the cache may hold between applications: beyond it the cache is
/// emptied after the application's re-costing and refills with what the next ones touch (the
/// greedy's working set moves with its front), so memory stays bounded on surfaces where
/// Σ(|C| + |V₂|) is large.
const CACHE_CAPACITY: usize = 1 << 28;

/// Candidate sets computed once and reused by later evaluations until the cache is emptied
/// ([`CACHE_CAPACITY`]).
#[derive(Debug, Default)]
struct SetCache {
    sets: Vec<OnceLock<Arc<CandidateSets>>>,
    held: AtomicUsize,
}

impl Clone for SetCache {
    fn clone(&self) -> Self {
        SetCache {
            sets: self.sets.clone(),
            held: AtomicUsize::new(self.held.load(AtomicOrdering::Relaxed)),
        }
    }
}

impl SetCache {
    /// A cache holding `sets` (one per candidate, in order) while they fit in
    /// [`CACHE_CAPACITY`]; the rest are computed on demand.
    fn filled(sets: Vec<CandidateSets>) -> Self {
        let mut held = 0;
        let sets = sets
            .into_iter()
            .map(|s| {
                let cell = OnceLock::new();
                if held + s.bytes() <= CACHE_CAPACITY {
                    held += s.bytes();
                    let _ = cell.set(Arc::new(s));
                }
                cell
            })
            .collect();
        SetCache {
            sets,
            held: AtomicUsize::new(held),
        }
    }

    /// C and V₂ of candidate `c` (`candidate`): the same lists whether cached or not. Cached
    /// sets are lent, not reference-counted, so that hot evaluations stay free of atomics.
    fn get(
        &self,
        input: &DecompositionInput<'_>,
        order: &MeshOrder,
        c: u32,
        candidate: Candidate,
        scratch: &mut FloodScratch,
    ) -> SetsRef<'_> {
        if let Some(sets) = self.sets[c as usize].get() {
            return SetsRef::Cached(sets);
        }
        let sets = Arc::new(CandidateSets::compute(input, order, c, candidate, scratch));
        if self.sets[c as usize].set(sets.clone()).is_ok() {
            self.held.fetch_add(sets.bytes(), AtomicOrdering::Relaxed);
        }
        SetsRef::Computed(sets)
    }

    /// The index of every candidate's V₂ over `blocks` vertex blocks ([`BlockIndex`]), if the
    /// cache holds every candidate's sets (so the index, no larger than their V₂, fits too).
    fn vertex_index(&self, blocks: usize) -> Option<BlockIndex> {
        BlockIndex::build(
            blocks,
            self.sets.iter().map(|s| s.get().map(|s| &s.vertices)),
            CACHE_CAPACITY / 12,
        )
    }

    /// Empties the cache if it holds more than [`CACHE_CAPACITY`] bytes.
    fn trim(&mut self) {
        if *self.held.get_mut() > CACHE_CAPACITY {
            self.sets.iter_mut().for_each(|s| drop(s.take()));
            *self.held.get_mut() = 0;
        }
    }
}

/// Candidate sets from [`SetCache::get`]: lent from the cache, or computed for the caller.
enum SetsRef<'a> {
    Cached(&'a Arc<CandidateSets>),
    Computed(Arc<CandidateSets>),
}

impl SetsRef<'_> {
    /// The sets as a shared handle (for a generator being placed).
    fn into_arc(self) -> Arc<CandidateSets> {
        match self {
            SetsRef::Cached(sets) => sets.clone(),
            SetsRef::Computed(sets) => sets,
        }
    }
}

impl std::ops::Deref for SetsRef<'_> {
    type Target = CandidateSets;

    fn deref(&self) -> &CandidateSets {
        match self {
            SetsRef::Cached(sets) => sets,
            SetsRef::Computed(sets) => sets,
        }
    }
}

/// ΔE_f of a candidate's addition split over the blocks of its V₂: `blocks[i].sum` is the sum of
/// the vertex changes over the vertices of V₂ in its i-th block, computed when that block's stamp
/// was `blocks[i].stamp`. A vertex's change depends only on its own state and the candidate, so
/// while the block's stamp is unchanged the sum is what a fresh evaluation would compute, bit for
/// bit. `blocks[i].floor_sum`, taken at `blocks[i].floor_stamp`, is likewise the block's Σ ⌊w⌋ of
/// [`Greedy::add_bound`]: ⌊w⌋ changes only where a block's stamp moves, so a bound reuses the
/// sums of the blocks the applied operators left alone and equals a fresh walk bit for bit.
///
/// The four values of a block sit together ([`BlockSums`]): a bound reads them for every block of
/// V₂, and mostly finds a floor sum still valid.
#[derive(Clone, Debug)]
struct AdditionSums {
    blocks: Box<[BlockSums]>,
    /// The vertex changes behind the exact sums, one per vertex of V₂ in block order (allocated
    /// by the second exact evaluation, empty before): a block whose stamp moved recomputes only
    /// its vertices whose own stamp moved ([`Greedy::block_addition`]).
    changes: Box<[f64]>,
}

/// One block's entry of [`AdditionSums`]: the exact sum of the vertex changes taken at `stamp`
/// and the Σ ⌊w⌋ taken at `floor_stamp` (u64::MAX: never).
#[derive(Clone, Copy, Debug)]
struct BlockSums {
    stamp: u64,
    sum: f64,
    floor_stamp: u64,
    floor_sum: f64,
}

impl AdditionSums {
    /// Sums for `blocks` blocks, none valid yet.
    fn new(blocks: usize) -> Self {
        let none = BlockSums {
            stamp: u64::MAX,
            sum: 0.0,
            floor_stamp: u64::MAX,
            floor_sum: 0.0,
        };
        AdditionSums {
            blocks: vec![none; blocks].into(),
            changes: Box::new([]),
        }
    }
}

/// ΔE_f of a placed generator's deletion per vertex of its V₂ (in rank order), with per-block
/// stamps and sums as in [`AdditionSums`]: a vertex's change depends only on its own state and the
/// generator, so a block's values hold while its stamp does, and where it moved, the values of
/// the vertices whose own stamp did not.
#[derive(Clone, Debug)]
struct DeletionChanges {
    stamps: Box<[u64]>,
    sums: Box<[f64]>,
    changes: Box<[f64]>,
    /// ⌊w⌋ without the generator over the blocks of its V₂, for its relocation bounds (allocated
    /// by the first of them).
    floors: Option<FloorsWithout>,
}

/// The prefix sums of ⌊w⌋ in the state without a placed generator g ([`WithoutFloors`]) for each
/// block of V₂(g), [`PREFIX`] per block, with |P[64]| and the block stamp they were computed at
/// (u64::MAX: never). A block's sums read ⌊w⌋ at its 64 ranks and g's deletion changes at its
/// ranks of V₂(g), which move only with the block's stamp: while it holds, they are what a
/// fresh computation would give, bit for bit.
#[derive(Clone, Debug)]
struct FloorsWithout {
    stamps: Box<[u64]>,
    prefix: Box<[f64]>,
    scale: Box<[f64]>,
}

/// The vertex changes of a relocation g → t over V₂(t) (in rank order), E_f(w) with g removed and
/// t added minus E_f(w) now (0 where t's view is out of zone and w zone-free), with per-block
/// stamps as in [`AdditionSums`]: a vertex's change depends only on its own state, g and t, so a
/// block's values hold while its stamp does, and where it moved, those of the vertices whose own
/// stamp did not. (rocker-arm: 47,000 exact relocation evaluations of
/// only 1,248 distinct pairs.)
#[derive(Clone, Debug)]
struct RelocationChanges {
    stamps: Box<[u64]>,
    changes: Box<[f64]>,
}

impl RelocationChanges {
    fn new(vertices: &BlockSet) -> Self {
        RelocationChanges {
            stamps: vec![u64::MAX; vertices.block_count()].into(),
            changes: vec![0.0; vertices.len()].into(),
        }
    }
}

/// Index entries of the touched blocks above which [`Greedy::dirty_from_index`] scans two halves
/// of the candidates in parallel (a scan costs a few ns per entry, waking a thread some µs).
const PARALLEL_SCAN_ENTRIES: usize = 4096;

/// Per-candidate buffers of [`Greedy::dirty_from_index`], one record per candidate so that an
/// index entry reads one place.
#[derive(Clone, Debug, Default)]
struct DirtyScan {
    epoch: u64,
    met: Vec<Met>,
}

/// A candidate in the current scan (`epoch` equal to the scan's): whether it reads the lowered
/// ranks only (`pure`), whether it is kept, and its Σ of ⌊w⌋ drops.
#[derive(Clone, Copy, Debug, Default)]
struct Met {
    epoch: u64,
    drop: f64,
    pure: bool,
    keep: bool,
}

impl DirtyScan {
    fn new(candidates: usize) -> Self {
        DirtyScan {
            epoch: 0,
            met: vec![Met::default(); candidates],
        }
    }
}

/// Per-candidate cached sums ([`AdditionSums`], [`DeletionChanges`]), refreshed by the parallel
/// evaluations: each candidate is evaluated by one work item at a time, so its lock is never
/// contended.
#[derive(Debug)]
struct SumCache<T>(Vec<Mutex<Option<T>>>);

impl<T> SumCache<T> {
    fn new(len: usize) -> Self {
        SumCache((0..len).map(|_| Mutex::new(None)).collect())
    }
}

impl<T: Clone> Clone for SumCache<T> {
    fn clone(&self) -> Self {
        SumCache(
            self.0
                .iter()
                .map(|m| Mutex::new(m.lock().expect("sum cache").clone()))
                .collect(),
        )
    }
}

/// The conformity state of one vertex w.
#[derive(Clone, Debug, Default)]
struct VertexState {
    /// N_w with each generator's view of w (inline up to six generators, the common case).
    cover: SmallVec<[CornerView; 6]>,
    /// P(w) = Σ over unordered pairs of N_w of the pair term.
    pair_sum: f64,
    /// #{h ∈ N_w : w lies in a corner zone of h}. Where it is 0, E_f(w) = 0 exactly (P(w) is reset
    /// to 0) under the corner-zone and no-isolation rules, and an operator whose generator has no
    /// zone at w cannot change E_f(w): evaluations skip such vertices.
    zones: u32,
    /// E_f(w).
    energy: f64,
}

/// What the bounds and the zone tests read of a vertex's [`VertexState`], packed apart from the
/// generator lists (16 bytes by rank, where a state is 272): E_f(w), |N_w| and the zone count.
/// Brought up to date with the state by [`Greedy::settle`].
#[derive(Clone, Copy, Debug, Default)]
struct VertexBrief {
    energy: f64,
    covering: u32,
    zones: u32,
}

/// ⌊w⌋ of [`Greedy::add_bound`] at a vertex with E_f(w) = `energy` and n = `covering` generators:
/// −2E_f/(n + 1) for n ≥ 2, −E_f otherwise.
fn addition_floor(energy: f64, covering: usize) -> f64 {
    if covering >= 2 {
        -2.0 * energy / (covering as f64 + 1.0)
    } else {
        -energy
    }
}

/// Entries per block in a prefix-sum array: P[0] = 0 and P[k] = Σ_{j<k} run[j], k ≤ 64.
const PREFIX: usize = 65;

/// Writes into `out` ([`PREFIX`] entries) the prefix sums of a block's `run` of ⌊w⌋ (shorter
/// than 64 for the last block: the missing ranks count 0), and returns |P[64]|. As every ⌊w⌋ is
/// ≤ 0 the prefix sums decrease, so |P[64]| bounds every |P[k]|.
fn prefix_sums(run: &[f64], out: &mut [f64]) -> f64 {
    out[0] = 0.0;
    for k in 0..64 {
        out[k + 1] = out[k] + run.get(k).copied().unwrap_or(0.0);
    }
    out[64].abs()
}

/// Σ of a block's values over the bits of `mask`, from its prefix sums `prefix`: one difference
/// per run of consecutive bits (V₂ sets are spatially coherent, so a mask has a few runs), where a
/// walk would add each value. The result differs from a walk's by rounding only, at most
/// 10⁻¹² × |P[64]| ([`PREFIX_ROUNDING`]); bounds subtract that.
fn masked_sum(prefix: &[f64], mask: u64) -> f64 {
    let prefix = &prefix[..PREFIX];
    let mut sum = 0.0;
    let mut m = mask;
    while m != 0 {
        let start = m.trailing_zeros();
        let end = start + (!(m >> start)).trailing_zeros();
        sum += prefix[end as usize] - prefix[start as usize];
        m = if end == 64 { 0 } else { m & (!0u64 << end) };
    }
    sum
}

/// A bound on the rounding of one [`masked_sum`] relative to |P[64]|: each prefix sum is 64
/// additions of terms of one sign (error ≤ 64u·|P[64]|, u = 2⁻⁵³), and a mask has at most 32 runs,
/// each a difference of two of them: 32·(2·64 + 1)·u < 5·10⁻¹³.
const PREFIX_ROUNDING: f64 = 1e-12;

/// Where the relocation bounds of a generator g being removed read ⌊w⌋ of the state without g:
/// for each block of V₂(g), by block number, its position in g's [`FloorsWithout`] prefix sums
/// (other entries are stale), and the largest |P[64]| among those blocks.
#[derive(Clone, Debug, Default)]
pub(crate) struct WithoutFloors {
    position: Vec<u32>,
    scale: f64,
}

/// What a relocation bound g → o reads for the blocks of V₂(o) that meet V₂(g): the ranks of
/// V₂(g), ⌊w⌋ without g, the vertex changes of the last exact evaluation of g → o (if any) and the
/// deletion's change per rank of V₂(g).
#[derive(Clone, Copy)]
struct Without<'a> {
    ranks: &'a RankBitmap,
    floors: &'a WithoutFloors,
    /// The prefix sums of [`FloorsWithout`], [`PREFIX`] per block of V₂(g).
    prefix: &'a [f64],
    exact: Option<&'a RelocationChanges>,
    delta: &'a [f64],
}

/// A lower bound lowered by a relative 10⁻¹⁰, which covers the rounding of the sums behind it.
fn with_slack(bound: f64) -> f64 {
    bound - 1e-10 * (1.0 + bound.abs())
}

/// Outcome of [`Greedy::step`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// Operators applied in this step.
    pub applied: usize,
    /// No operator lowers E any more.
    pub converged: bool,
    /// What each application changed.
    pub changes: Vec<Change>,
    /// Operators re-costed in this step.
    pub recosted: usize,
}

/// What [`Greedy::edit`] did.
#[derive(Clone, Debug, Default)]
pub struct EditOutcome {
    /// Facets flooded again.
    pub reflooded: usize,
    /// Candidates built anew (rebuilt or new).
    pub rebuilt: usize,
    /// The placed generators removed because their candidate was rebuilt, by their indices
    /// before the edit.
    pub removed: Vec<u32>,
    /// The candidates (indices after the edit) placed again in their place: those the removed
    /// generators' facets induce after the edit.
    pub readded: Vec<u32>,
    /// The index after the edit of each candidate before it (`u32::MAX`: rebuilt).
    pub remap: Vec<u32>,
    /// The facets whose coverage and the vertices whose conformity the removals and re-additions
    /// changed.
    pub change: Change,
}

/// The greedy optimisation state: generators, coverage, vertex coverage, energies and the queue.
#[derive(Clone, Debug)]
pub struct Greedy {
    params: DecompositionParams,
    candidates: Candidates,
    placed: Vec<bool>,
    /// Number of placed generators.
    placed_count: usize,
    /// C and V₂ of the placed generators.
    sets: Vec<Option<Arc<CandidateSets>>>,
    cache: SetCache,
    /// The spatial orders the candidate sets are stored in, with the geometry by rank (refreshed
    /// by [`Greedy::edit`]; the candidates' views read the vertex positions by rank).
    order: MeshOrder,
    /// Per candidate, the block sums of its last exact addition evaluation ([`AdditionSums`]).
    addition_sums: SumCache<AdditionSums>,
    /// Per placed generator, the per-vertex changes of its deletion ([`DeletionChanges`]).
    deletion_changes: SumCache<DeletionChanges>,
    /// Per unplaced candidate t, the vertex changes of the relocations g → t evaluated exactly,
    /// by source g ([`RelocationChanges`]).
    relocation_changes: SumCache<Vec<(u32, RelocationChanges)>>,
    /// Per block of 64 vertex ranks, the number of applications when a vertex of it last changed
    /// state (0: never).
    block_stamp: Vec<u64>,
    /// Applications so far.
    applications: u64,
    /// v(f) per facet id ...
    coverage: Vec<u32>,
    /// ... and the same counts as bit planes over facet ranks, for the coverage sums over C.
    coverage_planes: CountPlanes,
    /// N_w, P(w), the zone count and E_f(w) of every vertex, packed so that an evaluation reads
    /// one record per vertex, by vertex *rank* so that the walks over V₂'s blocks read
    /// neighbouring records.
    vertex_state: Vec<VertexState>,
    /// E_f(w), |N_w| and the zone count of every vertex by rank, as in `vertex_state`.
    brief: Vec<VertexBrief>,
    /// E_f(w) per vertex: the same values as `vertex_state`, as a slice for the callers.
    vertex_energy: Vec<f64>,
    coverage_energy: u64,
    conformity_energy: f64,
    version: Vec<u32>,
    /// Per candidate o: every current queue entry that names o as the candidate added (add(o),
    /// relocations onto o) holds a lower bound computed from ⌊w⌋ sums alone, no exact block sum.
    /// Such keys stay lower bounds after an addition that lowers no ⌊w⌋ on V₂(o) (see
    /// [`Greedy::dirty_operators`]). Reset to true with o's version.
    pure: Vec<bool>,
    /// The vertex ranks whose ⌊w⌋ the last application lowered ...
    lowered: RankBitmap,
    /// ... and by how much, per rank (0 elsewhere).
    floor_drop: Vec<f64>,
    /// The ranks with a nonzero `floor_drop`.
    dropped: Vec<u32>,
    /// Per vertex rank, the number of applications when its state last changed (0: never); a
    /// block's stamp is the largest of its ranks'.
    vertex_stamp: Vec<u64>,
    /// Per unplaced candidate o with `pure[o]`, the key of its current add(o) entry.
    add_key: Vec<f64>,
    targets: Vec<Vec<u32>>,
    sources: Vec<Vec<u32>>,
    heap: BinaryHeap<Entry>,
    /// The heap's length after the last compaction (it is compacted when it doubles).
    compacted_len: usize,
    log: Vec<LogEntry>,
    counts: OperatorCounts,
    converged: bool,
    /// Exact evaluations so far.
    recosted: usize,
    /// Lower bounds pushed instead of exact evaluations so far (lazy mode).
    bounded: usize,
    /// Deferred bounds pushed so far (lazy mode).
    deferred: usize,
    /// (`recosted`, `bounded`) when the constructor had filled the queue.
    fill: (usize, usize),
    /// ⌊w⌋ per vertex *rank*: a lower bound of E_f(w; N_w ∪ {o}) − E_f(w) for any added candidate
    /// o ([`Greedy::add_bound`]). Indexed by rank so that a bound's walk over a block of V₂ reads
    /// one contiguous run instead of scattered vertex records.
    add_floor: Vec<f64>,
    /// Per block of 64 ranks, the prefix sums of its ⌊w⌋ ([`prefix_sums`], [`PREFIX`] per block):
    /// a bound reads a block of V₂ as a few differences ([`masked_sum`]) ...
    add_floor_prefix: Vec<f64>,
    /// ... and the largest |P[64]| they have had, which scales their rounding.
    floor_scale: f64,
    /// The vertex ranks the last application touched (V₂ of the generators it removed and added).
    touched: RankBitmap,
    /// V₂ of every candidate transposed over the vertex blocks, when every candidate's sets were
    /// at hand and fit the cache (decision 0022): the dirty set is read from it exactly. Without
    /// it, the BVH and the prisms narrow the candidates first ([`Greedy::dirty_operators`]).
    vertex_index: Option<BlockIndex>,
    /// Per-candidate buffers of the dirty scan over `vertex_index`.
    scan: DirtyScan,
    /// Flood buffers of the sequential part of [`Greedy::step`], kept across calls so that small
    /// budgets do not reallocate them.
    scratch: FloodScratch,
    /// Flood buffers of the parallel evaluations, reused across re-costings.
    pool: ScratchPool,
}

/// Flood buffers shared by parallel evaluations: at most one per concurrently running work item is
/// ever allocated. A clone starts empty.
#[derive(Debug, Default)]
struct ScratchPool(Mutex<Vec<FloodScratch>>);

impl Clone for ScratchPool {
    fn clone(&self) -> Self {
        ScratchPool::default()
    }
}

impl ScratchPool {
    fn take(&self, input: &DecompositionInput<'_>) -> FloodScratch {
        let reused = self.0.lock().map(|mut v| v.pop()).unwrap_or(None);
        reused.unwrap_or_else(|| FloodScratch::new(input.geometry.len(), input.positions.len()))
    }

    fn give_back(&self, scratch: FloodScratch) {
        if let Ok(mut v) = self.0.lock() {
            v.push(scratch);
        }
    }
}

impl Greedy {
    /// Candidates of `input`, an empty generator set, and the queue filled with every addition.
    pub fn new(input: &DecompositionInput<'_>, params: DecompositionParams) -> Self {
        let mut greedy = Self::empty(input, params);
        let all: Vec<Operator> = (0..greedy.placed.len() as u32).map(Operator::Add).collect();
        greedy.recost(input, &all, true);
        greedy.fill = (greedy.recosted, greedy.bounded);
        greedy
    }

    /// A warm start: candidates of `input`, then the candidates of the facets `generator_facets`
    /// placed (each facet's candidate once, whatever the order or repeats), then the queue filled
    /// with every feasible operator of that state. The energies are those of the placed set,
    /// exactly as if the greedy had reached it; the log starts empty.
    ///
    /// Used after an edit: the previous generators, by facet, seed the new run. Facet ids out of
    /// range are ignored.
    pub fn warm(
        input: &DecompositionInput<'_>,
        params: DecompositionParams,
        generator_facets: &[u32],
    ) -> Self {
        let mut greedy = Self::empty(input, params);
        let mut scratch = std::mem::take(&mut greedy.scratch);
        let mut seeds: Vec<u32> = generator_facets
            .iter()
            .filter(|&&f| (f as usize) < greedy.candidates.of_facet.len())
            .map(|&f| greedy.candidates.of_facet[f as usize])
            .collect();
        seeds.sort_unstable();
        seeds.dedup();
        for c in seeds {
            greedy.apply(input, Operator::Add(c), &mut scratch);
        }
        greedy.scratch = scratch;
        let ops = greedy.all_operators();
        greedy.recost(input, &ops, true);
        greedy.fill = (greedy.recosted, greedy.bounded);
        greedy
    }

    /// Changes α and resumes from the current generators. The candidates, their sets, v(f), N_w,
    /// E_v and E_f do not depend on α; every operator key does, so every feasible operator is
    /// re-evaluated (stale entries are invalidated by a version bump) and convergence is cleared.
    /// The log and counts are kept. After the next run to convergence no single operator lowers
    /// E = E_v + α·E_f, as after a cold run.
    pub fn set_alpha(&mut self, input: &DecompositionInput<'_>, alpha: f64) {
        self.params.energy.alpha = alpha;
        self.version.iter_mut().for_each(|v| *v = v.wrapping_add(1));
        self.pure.iter_mut().for_each(|p| *p = true);
        self.heap.clear();
        self.converged = false;
        let ops = self.all_operators();
        self.recost(input, &ops, true);
    }

    /// Brings the state up to date with an edit of the surface (`notes/algorithm.md` §7) and
    /// resumes: `input` is the surface after the edit, `edit` says what changed.
    ///
    /// Only the facets whose construction flood may have changed are flooded again
    /// (`reflood_set`); the candidates they induce are rebuilt and every other candidate keeps
    /// its sets, sums and queue entries, so the candidates equal those of a fresh start on `input`.
    /// Placed generators of rebuilt candidates are removed on their old sets (a moved vertex is
    /// covered by rebuilt candidates only, so every remaining view is current) and re-added as the
    /// candidates their generator facets induce now (not logged: they are not the greedy's
    /// choices). Then only the operators whose cost can have changed are re-costed: the rebuilt
    /// candidates' toggles, the operators of candidates whose V₂ meets V₂ of a removed or re-added
    /// generator, of placed generators whose relocation sample changed, and relocations onto any of
    /// them. Candidate indices are renumbered (the returned [`EditOutcome::remap`]); the log keeps
    /// the indices of its time. Convergence is cleared.
    ///
    /// With a [`CandidateSelection::Net`] the freed facets (those of the rebuilt candidates) go
    /// through the net rule again among themselves, in the net's order, while every other facet
    /// keeps its candidate: the result is an ε-net of the edited surface (every facet represented
    /// by a candidate whose C holds it and whose rectangle matches its own), not necessarily the
    /// one a fresh start would pick, which depends on the whole surface's order of rectangle areas.
    pub fn edit(&mut self, input: &DecompositionInput<'_>, edit: &SurfaceEdit) -> EditOutcome {
        self.order.refresh(input);
        let reflood = reflood_set(&self.candidates, input, edit);
        // The placed generators of rebuilt candidates leave first, on their old sets.
        let rebuilt = self.candidates_of(&reflood);
        let mut change = Change::default();
        let mut removed = Vec::new();
        let mut touched_bounds = Vec::new();
        let mut removed_facets = Vec::new();
        for &c in &rebuilt {
            if self.placed[c as usize] {
                self.unplace(c, &mut change);
                removed.push(c);
                removed_facets.push(self.candidates.list[c as usize].facet);
                touched_bounds.push(self.candidates.bounds[c as usize]);
            }
        }
        if !removed.is_empty() {
            self.settle(&mut change);
        }
        let order = &self.order;
        let (candidates, remap, made) = self.candidates.rebuilt(
            input,
            order,
            self.params.candidates,
            &reflood,
            &|candidate, facets, vertices, builder| {
                CandidateSets::from_lists(
                    input,
                    order,
                    u32::MAX,
                    candidate,
                    facets,
                    vertices,
                    builder,
                )
            },
        );
        // The candidates built anew have no queue entries yet.
        let fresh: Vec<u32> = made.iter().map(|&(at, _)| at).collect();
        self.renumber(candidates, &remap, made);
        // The removed generators come back as the candidates their facets induce now.
        let readded = self.candidates_of(&removed_facets);
        let mut scratch = std::mem::take(&mut self.scratch);
        for &c in &readded {
            let added = self.apply(input, Operator::Add(c), &mut scratch);
            change.facets.extend(added.facets);
            change.vertices.extend(added.vertices);
            touched_bounds.push(self.candidates.bounds[c as usize]);
        }
        self.scratch = scratch;
        change.facets.sort_unstable();
        change.facets.dedup();
        change.vertices.sort_unstable();
        change.vertices.dedup();
        // Relocation samples read the candidates of C(g): refresh them all (cheap next to a flood).
        let mut dirty = Vec::new();
        for g in 0..self.candidates.len() as u32 {
            if let Some(sets) = self.sets[g as usize].clone() {
                let targets = self.sample_targets(g, sets.facet_ids(&self.order));
                if targets != self.targets[g as usize] {
                    self.targets[g as usize] = targets;
                    dirty.push(g);
                }
            }
        }
        for s in &mut self.sources {
            s.clear();
        }
        for g in 0..self.candidates.len() {
            for &t in &self.targets[g] {
                self.sources[t as usize].push(g as u32);
            }
        }
        // Candidates whose V₂ meets V₂ of a removed generator: from the vertex index, or BVH hits
        // on the old boxes (whose unmoved vertices are where they were), then the exact filter.
        if self.vertex_index.is_some() {
            dirty.extend(self.dirty_from_index(&change.vertices, false).0);
        } else {
            let mut near = Vec::new();
            for b in &touched_bounds {
                self.candidates.overlapping(b, &mut near);
            }
            near.sort_unstable();
            near.dedup();
            self.retain_touching(input, &change.vertices, false, &mut near);
            dirty.extend(near);
        }
        let rebuilt_count = fresh.len();
        dirty.extend(fresh);
        dirty.sort_unstable();
        dirty.dedup();
        let ops = self.operators_of(&dirty, None);
        self.recost(input, &ops, true);
        self.converged = false;
        EditOutcome {
            reflooded: reflood.len(),
            rebuilt: rebuilt_count,
            removed,
            readded,
            remap,
            change,
        }
    }

    /// The candidates of `facets`, sorted, without repeats.
    fn candidates_of(&self, facets: &[u32]) -> Vec<u32> {
        let mut candidates: Vec<u32> = facets
            .iter()
            .map(|&f| self.candidates.of_facet[f as usize])
            .collect();
        candidates.sort_unstable();
        candidates.dedup();
        candidates
    }

    /// Replaces the candidates by `candidates` after an edit: `remap` gives the new index of each
    /// old candidate (`u32::MAX`: gone, and unplaced), `made` the sets of the new ones. Every
    /// per-candidate array, the views in the vertex states and the queue entries follow.
    fn renumber(&mut self, candidates: Candidates, remap: &[u32], made: Vec<(u32, CandidateSets)>) {
        let nc = candidates.len();
        let mut placed = vec![false; nc];
        let mut sets: Vec<Option<Arc<CandidateSets>>> = vec![None; nc];
        let cells: Vec<OnceLock<Arc<CandidateSets>>> = (0..nc).map(|_| OnceLock::new()).collect();
        let mut addition_sums = SumCache::new(nc);
        let mut deletion_changes = SumCache::new(nc);
        let mut version = vec![0u32; nc];
        let mut add_key = vec![0.0; nc];
        let mut targets = vec![Vec::new(); nc];
        let old_cells = std::mem::take(&mut self.cache.sets);
        let mut old_sums = std::mem::take(&mut self.addition_sums.0).into_iter();
        let mut old_deletions = std::mem::take(&mut self.deletion_changes.0).into_iter();
        for (c, mut cell) in old_cells.into_iter().enumerate() {
            let sums = old_sums.next().and_then(|m| m.into_inner().ok()).flatten();
            let deletion = old_deletions
                .next()
                .and_then(|m| m.into_inner().ok())
                .flatten();
            let to = remap[c];
            let placed_sets = self.sets[c].take();
            if to == u32::MAX {
                if let Some(s) = cell.take() {
                    let held = self.cache.held.get_mut();
                    *held = held.saturating_sub(s.bytes());
                }
                continue;
            }
            // One handle at a time, so the id is set in place.
            let cached = cell.take();
            if cached.is_none()
                && let Some(p) = &placed_sets
            {
                *self.cache.held.get_mut() += p.bytes();
            }
            let mut handle = cached.or(placed_sets.clone());
            drop(placed_sets);
            if let Some(h) = &mut handle {
                Arc::make_mut(h).id = to;
            }
            let to = to as usize;
            if self.placed[c] {
                sets[to] = handle.clone();
            }
            if let Some(h) = handle {
                let _ = cells[to].set(h);
            }
            placed[to] = self.placed[c];
            *addition_sums.0[to].get_mut().expect("sum cache") = sums;
            *deletion_changes.0[to].get_mut().expect("sum cache") = deletion;
            version[to] = self.version[c];
            add_key[to] = self.add_key[c];
            targets[to] = std::mem::take(&mut self.targets[c])
                .into_iter()
                .map(|t| remap[t as usize])
                .filter(|&t| t != u32::MAX)
                .collect();
        }
        for (at, mut s) in made {
            s.id = at;
            *self.cache.held.get_mut() += s.bytes();
            let _ = cells[at as usize].set(Arc::new(s));
        }
        for state in &mut self.vertex_state {
            for view in &mut state.cover {
                view.generator = remap[view.generator as usize];
            }
        }
        let heap = std::mem::take(&mut self.heap);
        // Entries naming a rebuilt candidate are dropped (it has no entries until re-costed).
        let map = |c: u32| Some(remap[c as usize]).filter(|&c| c != u32::MAX);
        self.heap = heap
            .into_iter()
            .filter_map(|mut e| {
                let op = match e.op {
                    Operator::Add(o) => Operator::Add(map(o)?),
                    Operator::Delete(g) => Operator::Delete(map(g)?),
                    Operator::Relocate(g, t) => Operator::Relocate(map(g)?, map(t)?),
                };
                e.op = op;
                Some(e)
            })
            .collect();
        self.compacted_len = self.heap.len();
        self.cache.sets = cells;
        self.addition_sums = addition_sums;
        self.deletion_changes = deletion_changes;
        // Relocation changes are not carried over (their sources are renumbered too).
        self.relocation_changes = SumCache::new(nc);
        self.placed = placed;
        self.sets = sets;
        self.version = version;
        // The keys of the entries kept above (a rebuilt candidate has none until re-costed).
        self.add_key = add_key;
        // Conservative: every candidate's entries count as impure until its next version bump.
        self.pure = vec![false; nc];
        self.targets = targets;
        self.sources = vec![Vec::new(); nc];
        self.candidates = candidates;
        if self.vertex_index.is_some() {
            self.vertex_index = self.cache.vertex_index(self.order.vertices.blocks());
        }
        self.scan = DirtyScan::new(nc);
    }

    /// Candidates of `input` and an empty generator set; the queue is empty.
    /// [`CandidateSelection::Auto`] is resolved here, once: [`Greedy::params`] holds the
    /// selection built, which later edits keep.
    fn empty(input: &DecompositionInput<'_>, mut params: DecompositionParams) -> Self {
        params.candidates = params.candidates.resolve(input);
        let order = MeshOrder::of(input);
        // The sets of every candidate, from the floods that build the candidates.
        let (candidates, mut sets) = Candidates::select_with(
            input,
            &order,
            params.candidates,
            &|candidate, facets, vertices, builder| {
                CandidateSets::from_lists(
                    input,
                    &order,
                    u32::MAX,
                    candidate,
                    facets,
                    vertices,
                    builder,
                )
            },
        );
        for (c, s) in sets.iter_mut().enumerate() {
            s.id = c as u32;
        }
        let nc = candidates.len();
        let nf = input.geometry.len();
        let nv = input.positions.len();
        let touched = RankBitmap::new(nv);
        let blocks = order.vertices.blocks();
        let cache = SetCache::filled(sets);
        let vertex_index = cache.vertex_index(blocks);
        Greedy {
            params,
            placed: vec![false; nc],
            placed_count: 0,
            sets: vec![None; nc],
            cache,
            addition_sums: SumCache::new(nc),
            deletion_changes: SumCache::new(nc),
            relocation_changes: SumCache::new(nc),
            block_stamp: vec![0; blocks],
            applications: 0,
            order,
            coverage: vec![0; nf],
            coverage_planes: CountPlanes::new(nf),
            vertex_state: vec![VertexState::default(); nv],
            brief: vec![VertexBrief::default(); nv],
            vertex_energy: vec![0.0; nv],
            coverage_energy: nf as u64,
            conformity_energy: 0.0,
            version: vec![0; nc],
            pure: vec![true; nc],
            lowered: RankBitmap::new(nv),
            floor_drop: vec![0.0; nv],
            dropped: Vec::new(),
            vertex_stamp: vec![0; nv],
            add_key: vec![0.0; nc],
            targets: vec![Vec::new(); nc],
            sources: vec![Vec::new(); nc],
            heap: BinaryHeap::new(),
            compacted_len: 0,
            log: Vec::new(),
            counts: OperatorCounts::default(),
            converged: false,
            recosted: 0,
            bounded: 0,
            deferred: 0,
            fill: (0, 0),
            add_floor: vec![0.0; nv],
            add_floor_prefix: vec![0.0; blocks * PREFIX],
            floor_scale: 0.0,
            touched,
            vertex_index,
            scan: DirtyScan::new(nc),
            scratch: FloodScratch::new(nf, nv),
            pool: ScratchPool::default(),
            candidates,
        }
    }

    /// The candidates.
    pub fn candidates(&self) -> &Candidates {
        &self.candidates
    }

    /// Placed generators (candidate indices), in increasing order.
    pub fn generators(&self) -> Vec<u32> {
        (0..self.placed.len() as u32)
            .filter(|&c| self.placed[c as usize])
            .collect()
    }

    /// The generator facet of each placed generator, in the order of [`Greedy::generators`]: what
    /// the partition, the pictures and [`Greedy::warm`] take.
    pub fn generator_facets(&self) -> Vec<u32> {
        self.generators()
            .iter()
            .map(|&c| self.candidates.list[c as usize].facet)
            .collect()
    }

    /// v(f) per facet.
    pub fn coverage(&self) -> &[u32] {
        &self.coverage
    }

    /// E_f(w) per vertex.
    pub fn vertex_energies(&self) -> &[f64] {
        &self.vertex_energy
    }

    /// E_v, tracked incrementally.
    pub fn coverage_energy(&self) -> u64 {
        self.coverage_energy
    }

    /// E_f, tracked incrementally (not multiplied by α).
    pub fn conformity_energy(&self) -> f64 {
        self.conformity_energy
    }

    /// E = E_v + α·E_f.
    pub fn energy(&self) -> f64 {
        self.coverage_energy as f64 + self.params.energy.alpha * self.conformity_energy
    }

    /// The energy log, one entry per applied operator.
    pub fn log(&self) -> &[LogEntry] {
        &self.log
    }

    /// Applied operators by kind.
    pub fn counts(&self) -> OperatorCounts {
        self.counts
    }

    /// Whether no operator lowers the energy any more.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// Exact operator evaluations so far (the initial fill included).
    pub fn recosted(&self) -> usize {
        self.recosted
    }

    /// Lower bounds pushed in place of exact evaluations so far (lazy mode; 0 in eager mode).
    pub fn bounded(&self) -> usize {
        self.bounded
    }

    /// Deferred bounds pushed so far (lazy mode; 0 in eager mode): addition keys lowered by what
    /// an application could have taken off them instead of being recomputed.
    pub fn deferred(&self) -> usize {
        self.deferred
    }

    /// Exact evaluations since the constructor filled the queue.
    pub fn recosted_after_fill(&self) -> usize {
        self.recosted - self.fill.0
    }

    /// Lower bounds pushed since the constructor filled the queue.
    pub fn bounded_after_fill(&self) -> usize {
        self.bounded - self.fill.1
    }

    /// The relocation targets of placed generator `g` (empty when g is not placed).
    pub fn relocation_targets(&self, g: u32) -> &[u32] {
        &self.targets[g as usize]
    }

    /// The parameters.
    pub fn params(&self) -> &DecompositionParams {
        &self.params
    }

    /// Whether dirty sets are read from the vertex index (every candidate's V₂ transposed over the
    /// vertex blocks, built when every candidate's sets fit the set cache) rather than narrowed
    /// by the BVH and the candidates' prisms first. Either way they are the same sets.
    pub fn has_vertex_index(&self) -> bool {
        self.vertex_index.is_some()
    }

    /// Drops the vertex index for good (its memory, about that of every candidate's V₂): dirty
    /// sets then come from the BVH and the prisms, the same sets more slowly.
    pub fn drop_vertex_index(&mut self) {
        self.vertex_index = None;
    }

    /// Relocation targets of candidate `g`: the sampled candidates covered by g, t kept when
    /// mix(mix(seed, facet(g)), facet(t)) falls below the fraction (a pure function of the seed,
    /// g's covering set and the generator facets, which an edit elsewhere does not renumber).
    fn sample_targets(&self, g: u32, covering: impl Iterator<Item = u32>) -> Vec<u32> {
        let threshold = (self.params.relocate_fraction.clamp(0.0, 1.0) * u64::MAX as f64) as u64;
        let list = &self.candidates.list;
        let from = mix(self.params.seed, list[g as usize].facet as u64);
        let mut targets: Vec<u32> = covering
            .map(|f| self.candidates.of_facet[f as usize])
            .filter(|&t| t != g && mix(from, list[t as usize].facet as u64) < threshold)
            .collect();
        targets.sort_unstable();
        targets.dedup();
        targets
    }

    /// Whether `op` can be applied in the current state.
    fn feasible(&self, op: Operator) -> bool {
        match op {
            Operator::Add(o) => !self.placed[o as usize],
            Operator::Delete(g) => self.placed[g as usize],
            Operator::Relocate(g, t) => self.placed[g as usize] && !self.placed[t as usize],
        }
    }

    /// ΔE_v of adding the candidate with sets `a`: Σ_{f ∈ C} (2v(f) − 1) = 2·Σ_C v − |C|.
    fn addition_coverage(&self, a: &CandidateSets) -> i64 {
        let (sum, len) = self.coverage_planes.sum_over(&a.facets);
        2 * sum as i64 - len as i64
    }

    /// ΔE_v of deleting the placed generator with sets `r`: Σ_{f ∈ C} (3 − 2v(f)) = 3|C| − 2·Σ_C v.
    fn deletion_coverage(&self, r: &CandidateSets) -> i64 {
        let (sum, len) = self.coverage_planes.sum_over(&r.facets);
        3 * len as i64 - 2 * sum as i64
    }

    /// ΔE_v of replacing the generator with sets `r` by the candidate with sets `a`: +(2v − 1) on
    /// C(a) \ C(r), +(3 − 2v) on C(r) \ C(a), the differences taken block by block.
    fn replacement_coverage(&self, r: &CandidateSets, a: &CandidateSets) -> i64 {
        let planes = &self.coverage_planes;
        let (mut added_sum, mut added_len, mut removed_sum, mut removed_len) = (0, 0, 0, 0);
        r.facets.differences(&a.facets, |b, only_r, only_a| {
            if only_a != 0 {
                added_sum += planes.sum(b, only_a) as i64;
                added_len += only_a.count_ones() as i64;
            }
            if only_r != 0 {
                removed_sum += planes.sum(b, only_r) as i64;
                removed_len += only_r.count_ones() as i64;
            }
        });
        2 * added_sum - added_len + 3 * removed_len - 2 * removed_sum
    }

    /// E_f(w) after removing `removed` and adding the candidate whose view of w is `view` (None
    /// where w is not in V₂ of an added candidate), minus E_f(w) now; w is given by its rank.
    fn vertex_change(&self, rank: u32, removed: Option<u32>, view: Option<CornerView>) -> f64 {
        let state = &self.vertex_state[rank as usize];
        let list = &state.cover;
        let kept = |h: &&CornerView| Some(h.generator) != removed;
        let mut pair_sum = state.pair_sum;
        let mut n = list.len();
        let removed_view = removed.and_then(|r| list.iter().find(|v| v.generator == r));
        if let Some(rv) = removed_view {
            pair_sum -= list
                .iter()
                .filter(kept)
                .map(|h| pair_term(rv, h))
                .sum::<f64>();
            n -= 1;
        }
        if let Some(av) = &view {
            pair_sum += list
                .iter()
                .filter(kept)
                .map(|h| pair_term(av, h))
                .sum::<f64>();
            n += 1;
        }
        let lone = match n {
            1 => view.or_else(|| list.iter().find(kept).copied()),
            _ => None,
        };
        let zones = state.zones as i64 - removed_view.is_some_and(CornerView::in_zone) as i64
            + view.is_some_and(|v| v.in_zone()) as i64;
        // As `apply` does: with fewer than two generators or no zone left there are no pairs.
        let pair_sum = if n >= 2 && zones > 0 { pair_sum } else { 0.0 };
        self.params
            .energy
            .vertex_energy_from(n, pair_sum, lone.as_ref())
            - state.energy
    }

    /// Whether the state of the vertex of rank `rank` may differ from when a kept vertex change
    /// was computed at the block stamp `old` (`u64::MAX`: never computed).
    #[inline]
    fn changed_since(&self, rank: u32, old: u64) -> bool {
        old == u64::MAX || self.vertex_stamp[rank as usize] > old
    }

    /// Whether no operator can change E_f(w) unless its added generator has a corner zone at w:
    /// no covering generator has one, and the isolation rule does not count plain coverage. w is
    /// given by its rank.
    fn zone_free(&self, rank: u32) -> bool {
        self.params.energy.isolation != Isolation::AllVertices
            && self.brief[rank as usize].zones == 0
    }

    /// The exact cost of a feasible operator, from the current state (read-only).
    pub fn evaluate(
        &self,
        input: &DecompositionInput<'_>,
        op: Operator,
        scratch: &mut FloodScratch,
    ) -> Cost {
        let (removed, added) = op.effect();
        let add = added.map(|a| {
            self.cache.get(
                input,
                &self.order,
                a,
                self.candidates.list[a as usize],
                scratch,
            )
        });
        let rem = removed.map(|r| self.sets[r as usize].as_deref().expect("placed"));
        let add = add.as_deref();

        let coverage = match (rem, add) {
            (None, Some(a)) => self.addition_coverage(a),
            (Some(r), None) => self.deletion_coverage(r),
            (Some(r), Some(a)) => self.replacement_coverage(r, a),
            (None, None) => 0,
        };

        let zone_free = |w: u32| self.zone_free(w);
        let mut conformity = 0.0;
        if let (None, Some(a)) = (rem, add) {
            return Cost {
                coverage,
                conformity: self.addition_conformity(a),
            };
        }
        if let (Some(a), Some(g)) = (add, removed) {
            // A relocation: the vertices of V₂(t) change with g removed and t added. Their
            // changes are kept per (g, t) and per block ([`RelocationChanges`]); they are summed
            // in rank order whether reused or not (a zone-free vertex adds +0.0, which leaves the
            // sum, never −0.0, as it was), so the cost has the same bits as a fresh walk.
            scratch.second_vertices.clear();
            let mut slot = self.relocation_changes.0[a.id as usize]
                .lock()
                .expect("sum cache");
            let list = slot.get_or_insert_with(Vec::new);
            let at = match list.iter().position(|(source, _)| *source == g) {
                Some(at) => at,
                None => {
                    list.push((g, RelocationChanges::new(&a.vertices)));
                    list.len() - 1
                }
            };
            let cached = &mut list[at].1;
            let mut at = 0;
            for (i, (b, mask)) in a.vertices.blocks().enumerate() {
                let changes = &mut cached.changes[at..at + mask.count_ones() as usize];
                at += changes.len();
                let stamp = self.block_stamp[b as usize];
                let old = cached.stamps[i];
                for (c, bit) in changes.iter_mut().zip(Bits(mask)) {
                    let rank = b << 6 | bit;
                    scratch.second_vertices.insert(rank);
                    if old != stamp && self.changed_since(rank, old) {
                        *c = self.added_view_change(a, rank, removed);
                    }
                    conformity += *c;
                }
                cached.stamps[i] = stamp;
            }
        }
        if let (Some(g), Some(r)) = (removed, rem) {
            if add.is_none() {
                conformity = self.deletion_conformity(g, r, |_, _| {});
            } else {
                // Outside V₂ of the added candidate a vertex changes as in the deletion alone.
                let second = &scratch.second_vertices;
                self.deletion_conformity(g, r, |rank, change| {
                    if !second.contains(rank) && !zone_free(rank) {
                        conformity += change;
                    }
                });
            }
        }
        Cost {
            coverage,
            conformity,
        }
    }

    /// ΔE_f of adding the candidate with sets `a`: the sum over the blocks of V₂, in rank order,
    /// of each block's vertex changes, reusing the candidate's [`AdditionSums`] for blocks whose
    /// stamp has not moved (the result does not depend on what was reused).
    fn addition_conformity(&self, a: &CandidateSets) -> f64 {
        let mut slot = self.addition_sums.0[a.id as usize]
            .lock()
            .expect("sum cache");
        let sums = slot.get_or_insert_with(|| AdditionSums::new(a.vertices.block_count()));
        // The vertex changes are kept from a candidate's second exact evaluation on (its first
        // keeps block sums only): on a large mesh most candidates are evaluated once (amo: 15.6M
        // vertex changes of first evaluations against 2.4M of later ones), and keeping theirs would
        // cost memory for nothing. The second evaluation starts over, with the same bits.
        let n = a.vertices.len();
        if sums.changes.len() != n && sums.blocks.iter().any(|e| e.stamp != u64::MAX) {
            sums.changes = vec![0.0; n].into();
            sums.blocks.iter_mut().for_each(|e| e.stamp = u64::MAX);
        }
        let kept = sums.changes.len() == n;
        let mut total = 0.0;
        let mut at = 0;
        for (i, (b, mask)) in a.vertices.blocks().enumerate() {
            let len = mask.count_ones() as usize;
            let stamp = self.block_stamp[b as usize];
            let old = sums.blocks[i].stamp;
            if old != stamp {
                sums.blocks[i].sum = if kept {
                    let changes = &mut sums.changes[at..at + len];
                    self.block_addition(a, b, mask, old, changes)
                } else {
                    self.block_addition_walk(a, b, mask)
                };
                sums.blocks[i].stamp = stamp;
            }
            at += len;
            total += sums.blocks[i].sum;
        }
        total
    }

    /// [`Greedy::block_addition`] without kept changes: every rank of `mask` where adding `a` can
    /// change E_f(w), in rank order (the same bits).
    fn block_addition_walk(&self, a: &CandidateSets, b: u32, mask: u64) -> f64 {
        Bits(mask)
            .map(|bit| self.added_view_change(a, b << 6 | bit, None))
            .fold(0.0, |sum, c| sum + c)
    }

    /// The change of E_f(w) at rank `rank` when `a` is added (and `removed` removed): +0.0 where
    /// a's view of w is out of zone and w zone-free, which leaves any sum (never −0.0) as a walk
    /// skipping the vertex would.
    #[inline]
    fn added_view_change(&self, a: &CandidateSets, rank: u32, removed: Option<u32>) -> f64 {
        let view = a.frame.view(a.id, self.order.positions[rank as usize]);
        if view.in_zone() || !self.zone_free(rank) {
            self.vertex_change(rank, removed, Some(view))
        } else {
            0.0
        }
    }

    /// ΔE_f of deleting the placed generator `g` (sets `r`): the sum over the blocks of V₂, in rank
    /// order, of each block's vertex changes (0 where the vertex is zone-free), reusing g's
    /// [`DeletionChanges`] for blocks whose stamp has not moved. `each(w, change)` sees every vertex
    /// of V₂ in rank order.
    fn deletion_conformity(
        &self,
        g: u32,
        r: &CandidateSets,
        mut each: impl FnMut(u32, f64),
    ) -> f64 {
        let mut slot = self.deletion_changes.0[g as usize]
            .lock()
            .expect("sum cache");
        let d = slot.get_or_insert_with(|| DeletionChanges {
            stamps: vec![u64::MAX; r.vertices.block_count()].into(),
            sums: vec![0.0; r.vertices.block_count()].into(),
            changes: vec![0.0; r.vertices.len()].into(),
            floors: None,
        });
        let mut total = 0.0;
        let mut at = 0;
        for (i, (b, mask)) in r.vertices.blocks().enumerate() {
            let stamp = self.block_stamp[b as usize];
            let changes = &mut d.changes[at..at + mask.count_ones() as usize];
            let old = d.stamps[i];
            if old != stamp {
                let mut sum = 0.0;
                for (c, bit) in changes.iter_mut().zip(Bits(mask)) {
                    let rank = b << 6 | bit;
                    if self.changed_since(rank, old) {
                        *c = if self.zone_free(rank) {
                            0.0
                        } else {
                            self.vertex_change(rank, Some(g), None)
                        };
                    }
                    // A zone-free vertex adds +0.0: the sum, never −0.0, is as a walk skipping it.
                    sum += *c;
                }
                d.sums[i] = sum;
                d.stamps[i] = stamp;
            }
            for (&c, bit) in changes.iter().zip(Bits(mask)) {
                each(b << 6 | bit, c);
            }
            total += d.sums[i];
            at += changes.len();
        }
        total
    }

    /// Σ of the vertex changes of adding `a` over the ranks of block `b` in `mask`, in rank order,
    /// with `changes` (one per rank of `mask`) holding them as computed when the block's stamp was
    /// `old` (u64::MAX: never): only the ranks whose own stamp moved since are recomputed, and a
    /// zone-free vertex out of a's zones counts +0.0 (which leaves the sum, never −0.0, as it
    /// was), so the sum has the bits of a fresh walk.
    fn block_addition(
        &self,
        a: &CandidateSets,
        b: u32,
        mask: u64,
        old: u64,
        changes: &mut [f64],
    ) -> f64 {
        let mut sum = 0.0;
        for (c, bit) in changes.iter_mut().zip(Bits(mask)) {
            let rank = b << 6 | bit;
            if self.changed_since(rank, old) {
                *c = self.added_view_change(a, rank, None);
            }
            sum += *c;
        }
        sum
    }

    /// Σ of ⌊w⌋ over V₂ of `o` (sets `sets`), with the exact block sums of its last evaluation
    /// where they are still valid, and otherwise its own Σ ⌊w⌋ of a block from an earlier bound
    /// where that block's stamp has not moved (on amo 92% of the block sums are reused so), and
    /// whether any exact block sum was used. `removed` serves relocations: blocks meeting the V₂
    /// ranks of the generator being removed always sum ⌊w⌋ of the state without it, from its
    /// [`FloorsWithout`] (found through [`WithoutFloors`]). Other blocks are in the current state
    /// and read ⌊w⌋ by rank from `add_floor`.
    fn addition_floor_sum(
        &self,
        o: u32,
        sets: &CandidateSets,
        removed: Option<Without<'_>>,
    ) -> (f64, bool) {
        let mut slot = self.addition_sums.0[o as usize].lock().expect("sum cache");
        let s = slot.get_or_insert_with(|| AdditionSums::new(sets.vertices.block_count()));
        debug_assert_eq!(s.blocks.len(), sets.vertices.block_count());
        let mut total = 0.0;
        let mut rounding = 0.0;
        let mut used_exact = false;
        let Some(removed) = removed else {
            // The plain bound, the same sums as the loop below takes without a removed generator,
            // in a loop of its own: one helper serving both costs this one 17% more instructions
            // (rocker-arm decomposition bench: 0.92 → 1.08 G in this function).
            for (e, (b, mask)) in s.blocks.iter_mut().zip(sets.vertices.blocks()) {
                let stamp = self.block_stamp[b as usize];
                if e.stamp == stamp {
                    total += e.sum;
                    used_exact = true;
                    continue;
                }
                if e.floor_stamp != stamp {
                    e.floor_sum = masked_sum(&self.add_floor_prefix[b as usize * PREFIX..], mask);
                    e.floor_stamp = stamp;
                }
                total += e.floor_sum;
                rounding += PREFIX_ROUNDING * self.floor_scale;
            }
            return (total - rounding, used_exact);
        };
        let mut at = 0;
        for (i, (b, mask)) in sets.vertices.blocks().enumerate() {
            let start = at;
            at += mask.count_ones() as usize;
            let Without {
                ranks,
                floors: without,
                prefix,
                exact,
                delta,
            } = removed;
            if ranks.word(b) & mask != 0 {
                if let Some(exact) = exact
                    && exact.stamps[i] == self.block_stamp[b as usize]
                {
                    // The relocation's own vertex changes, still valid: E_f(w; N_w \ {g} ∪ {o})
                    // − E_f(w) minus the deletion's E_f(w; N_w \ {g}) − E_f(w) on V₂(g).
                    let of_g = ranks.word(b);
                    let mut sum = 0.0;
                    for (&c, bit) in exact.changes[start..at].iter().zip(Bits(mask)) {
                        sum += c;
                        if of_g >> bit & 1 != 0 {
                            sum -= delta[(b << 6 | bit) as usize];
                        }
                    }
                    total += sum;
                    used_exact = true;
                    continue;
                }
                let at = without.position[b as usize] as usize * PREFIX;
                total += masked_sum(&prefix[at..], mask);
                rounding += PREFIX_ROUNDING * without.scale;
                continue;
            }
            let stamp = self.block_stamp[b as usize];
            let e = &mut s.blocks[i];
            if e.stamp == stamp {
                total += e.sum;
                used_exact = true;
                continue;
            }
            if e.floor_stamp != stamp {
                e.floor_sum = masked_sum(&self.add_floor_prefix[b as usize * PREFIX..], mask);
                e.floor_stamp = stamp;
            }
            total += e.floor_sum;
            rounding += PREFIX_ROUNDING * self.floor_scale;
        }
        (total - rounding, used_exact)
    }

    /// A lower bound of the cost of add(o) in the current state, valid for α, κ ≥ 0.
    ///
    /// ΔE_v is exact. For ΔE_f, adding o at a vertex w of V₂(o) adds non-negative pair terms to
    /// P(w) while the normalisation goes from C(n, 2) to C(n + 1, 2), so for n = |N_w| ≥ 2
    /// E_f(w; N_w ∪ {o}) ≥ κP(w)/C(n + 1, 2) = E_f(w)·(n − 1)/(n + 1): the vertex's change is at
    /// least ⌊w⌋ = −2E_f(w)/(n + 1); for n ≤ 1 it is at least ⌊w⌋ = −E_f(w), as E_f ≥ 0. So
    /// ΔE ≥ ΔE_v + α·Σ_{w ∈ V₂(o)} ⌊w⌋, which is tight where o's corners meet its neighbours'. A
    /// block's Σ ⌊w⌋ is read from prefix sums ([`masked_sum`]), less a bound on their rounding
    /// ([`PREFIX_ROUNDING`]); a relative slack of 10⁻¹⁰ covers the rounding of the sums over blocks.
    pub fn add_bound(
        &self,
        input: &DecompositionInput<'_>,
        o: u32,
        scratch: &mut FloodScratch,
    ) -> f64 {
        self.add_bound_pure(input, o, scratch).0
    }

    /// [`Greedy::add_bound`], and whether it was computed from ⌊w⌋ sums alone.
    fn add_bound_pure(
        &self,
        input: &DecompositionInput<'_>,
        o: u32,
        scratch: &mut FloodScratch,
    ) -> (f64, bool) {
        if self.placed_count == 0 {
            // Nothing covered, E_f = 0 everywhere: ΔE_v = −|C| exactly and every ⌊w⌋ = 0, with no
            // flood (the initial fill of the queue).
            return (
                with_slack(-(self.candidates.list[o as usize].covering_size as f64)),
                true,
            );
        }
        let sets = self.cache.get(
            input,
            &self.order,
            o,
            self.candidates.list[o as usize],
            scratch,
        );
        let (floor, used_exact) = self.addition_floor_sum(o, &sets, None);
        (
            with_slack(self.addition_coverage(&sets) as f64 + self.params.energy.alpha * floor),
            !used_exact,
        )
    }

    /// The exact cost of delete(g) for a placed g, and lower bounds of the costs of relocate(g → t)
    /// for each target t, valid for α, κ ≥ 0.
    ///
    /// A relocation is the deletion followed by the addition of t to N_w \ {g}:
    /// ΔE_f(g → t) = ΔE_f(delete g) + Σ_{w ∈ V₂(t)} [E_f(w; N_w \ {g} ∪ {t}) − E_f(w; N_w \ {g})], and
    /// each term of the second sum is at least ⌊w⌋ of [`Greedy::add_bound`] taken in the state
    /// without g. The deletion, exact, is evaluated once for all targets (its per-vertex changes
    /// give E_f(w; N_w \ {g})); ΔE_v is exact. Where the last exact evaluation of g → t left its
    /// vertex changes ([`RelocationChanges`]) for a block of V₂(t) whose stamp has not moved, the
    /// block's terms are those changes less the deletion's, exact: a pair re-bounded after a
    /// change elsewhere keeps its bound tight there (rocker-arm: 93 → 74 exact evaluations per
    /// applied operator). Slack as in [`Greedy::add_bound`].
    pub fn relocation_bounds(
        &self,
        input: &DecompositionInput<'_>,
        g: u32,
        targets: &[u32],
        scratch: &mut FloodScratch,
    ) -> (Cost, Vec<f64>) {
        let (deletion, bounds) = self.relocation_bounds_pure(input, g, targets, scratch);
        (deletion, bounds.into_iter().map(|b| b.0).collect())
    }

    /// [`Greedy::relocation_bounds`], each bound with whether it was computed from ⌊w⌋ sums alone
    /// on the target's side.
    fn relocation_bounds_pure(
        &self,
        input: &DecompositionInput<'_>,
        g: u32,
        targets: &[u32],
        scratch: &mut FloodScratch,
    ) -> (Cost, Vec<(f64, bool)>) {
        let rem = self.sets[g as usize].clone().expect("placed");
        // ΔE(delete g), in the order `evaluate` sums it, recording each vertex's change.
        let coverage = self.deletion_coverage(&rem);
        scratch.delta.resize(input.positions.len(), 0.0);
        let delta = &mut scratch.delta;
        let conformity = self.deletion_conformity(g, &rem, |rank, change| {
            delta[rank as usize] = change;
        });
        let deletion = Cost {
            coverage,
            conformity,
        };
        let mut removed_ranks = std::mem::take(&mut scratch.removed_ranks);
        removed_ranks.clear();
        removed_ranks.insert_set(&rem.vertices);
        // ⌊w⌋ without g over the blocks of V₂(g), once for all targets, recomputed only in the
        // blocks whose stamp moved since g's last relocation bounds ([`FloorsWithout`]).
        let mut without = std::mem::take(&mut scratch.without_floors);
        let nv = self.add_floor.len();
        without.position.resize(nv.div_ceil(64), 0);
        without.scale = 0.0;
        let mut slot = self.deletion_changes.0[g as usize]
            .lock()
            .expect("sum cache");
        let blocks = rem.vertices.block_count();
        let kept = slot
            .as_mut()
            .expect("deletion changes just computed")
            .floors
            .get_or_insert_with(|| FloorsWithout {
                stamps: vec![u64::MAX; blocks].into(),
                prefix: vec![0.0; blocks * PREFIX].into(),
                scale: vec![0.0; blocks].into(),
            });
        let mut run = [0.0; 64];
        for (i, (b, mask)) in rem.vertices.blocks().enumerate() {
            let own = &mut kept.prefix[i * PREFIX..(i + 1) * PREFIX];
            let stamp = self.block_stamp[b as usize];
            if kept.stamps[i] != stamp {
                let base = (b as usize) << 6;
                let end = (base + 64).min(nv);
                run[..end - base].copy_from_slice(&self.add_floor[base..end]);
                for bit in Bits(mask) {
                    let rank = base + bit as usize;
                    let brief = self.brief[rank];
                    let e = brief.energy + scratch.delta[rank];
                    run[bit as usize] = addition_floor(e, brief.covering as usize - 1);
                }
                kept.scale[i] = prefix_sums(&run[..end - base], own);
                kept.stamps[i] = stamp;
            }
            without.position[b as usize] = i as u32;
            without.scale = without.scale.max(kept.scale[i]);
        }
        let kept = &*kept;
        let alpha = self.params.energy.alpha;
        let bounds = targets
            .iter()
            .map(|&t| {
                let add = self.cache.get(
                    input,
                    &self.order,
                    t,
                    self.candidates.list[t as usize],
                    scratch,
                );
                let coverage = self.replacement_coverage(&rem, &add);
                let slot = self.relocation_changes.0[t as usize]
                    .lock()
                    .expect("sum cache");
                let exact = slot
                    .as_ref()
                    .and_then(|list| list.iter().find(|(source, _)| *source == g))
                    .map(|(_, changes)| changes);
                let (floor, used_exact) = self.addition_floor_sum(
                    t,
                    &add,
                    Some(Without {
                        ranks: &removed_ranks,
                        floors: &without,
                        prefix: &kept.prefix,
                        exact,
                        delta: &scratch.delta,
                    }),
                );
                (
                    with_slack(coverage as f64 + alpha * (conformity + floor)),
                    !used_exact,
                )
            })
            .collect();
        drop(slot);
        scratch.removed_ranks = removed_ranks;
        scratch.without_floors = without;
        (deletion, bounds)
    }

    /// Whether lower bounds may stand in for exact costs.
    fn bounds_valid(&self) -> bool {
        self.params.recosting == Recosting::Lazy
            && self.params.energy.alpha >= 0.0
            && self.params.energy.kappa >= 0.0
    }

    /// Costs `ops` in parallel and pushes the feasible ones with the current version stamps:
    /// exactly, or, where `bounds` allows and the mode does, additions and relocations with their
    /// lower bounds (the relocations of one generator share its deletion's evaluation).
    fn recost(&mut self, input: &DecompositionInput<'_>, ops: &[Operator], bounds: bool) {
        let bounds = bounds && self.bounds_valid();
        // Work items: one operator, or a placed generator with its deletion (if asked for, by
        // index into `ops`) and relocations (index, target).
        enum Work {
            One(usize),
            Group(u32, Option<usize>, Vec<(usize, u32)>),
        }
        let mut work = Vec::new();
        let mut group_of: std::collections::HashMap<u32, usize> = Default::default();
        for (i, &op) in ops.iter().enumerate() {
            if !self.feasible(op) {
                continue;
            }
            let g = match op {
                Operator::Delete(g) | Operator::Relocate(g, _) if bounds => g,
                _ => {
                    work.push(Work::One(i));
                    continue;
                }
            };
            let at = *group_of.entry(g).or_insert_with(|| {
                work.push(Work::Group(g, None, Vec::new()));
                work.len() - 1
            });
            if let Work::Group(_, delete, relocations) = &mut work[at] {
                match op {
                    Operator::Relocate(_, t) => relocations.push((i, t)),
                    _ => *delete = Some(i),
                }
            }
        }
        let this = &*self;
        let alpha = self.params.energy.alpha;
        let cost_chunk = |chunk: &[Work]| {
            let mut scratch = this.pool.take(input);
            let mut costs = Vec::new();
            for item in chunk {
                match item {
                    Work::One(i) => costs.push(match ops[*i] {
                        Operator::Add(o) if bounds => {
                            let (key, pure) = this.add_bound_pure(input, o, &mut scratch);
                            (*i, key, false, pure)
                        }
                        op => (
                            *i,
                            this.evaluate(input, op, &mut scratch).total(alpha),
                            true,
                            false,
                        ),
                    }),
                    Work::Group(g, delete, relocations) => {
                        let targets: Vec<u32> = relocations.iter().map(|&(_, t)| t).collect();
                        let (deletion, keys) =
                            this.relocation_bounds_pure(input, *g, &targets, &mut scratch);
                        if let Some(i) = delete {
                            costs.push((*i, deletion.total(alpha), true, false));
                        }
                        costs.extend(
                            relocations
                                .iter()
                                .zip(keys)
                                .map(|(&(i, _), (k, pure))| (i, k, false, pure)),
                        );
                    }
                }
            }
            this.pool.give_back(scratch);
            costs
        };
        // Chunks of up to 8 items, at least one per thread; a single item is costed on this
        // thread (waking the pool costs more than one evaluation).
        let chunk = work
            .len()
            .div_ceil(rayon::current_num_threads())
            .clamp(1, 8);
        let costs: Vec<(usize, f64, bool, bool)> = if work.len() <= 1 {
            cost_chunk(&work)
        } else {
            work.par_chunks(chunk).flat_map_iter(cost_chunk).collect()
        };
        for (i, key, exact, pure) in costs {
            let op = ops[i];
            if exact {
                self.recosted += 1;
            } else {
                self.bounded += 1;
            }
            if let Operator::Add(o) | Operator::Relocate(_, o) = op
                && !pure
            {
                self.pure[o as usize] = false;
            }
            if let Operator::Add(o) = op {
                self.add_key[o as usize] = key;
            }
            let kind = if exact {
                KeyKind::Exact
            } else {
                KeyKind::Bound
            };
            self.push(key, op, kind);
        }
    }

    /// Pushes `op` with `key` and the current version stamps.
    fn push(&mut self, key: f64, op: Operator, kind: KeyKind) {
        let (a, b) = op.ids();
        let versions = (
            self.version[a as usize],
            if b == u32::MAX {
                0
            } else {
                self.version[b as usize]
            },
        );
        self.heap.push(Entry {
            key,
            op,
            versions,
            kind,
        });
    }

    fn is_current(&self, e: &Entry) -> bool {
        let (a, b) = e.op.ids();
        self.version[a as usize] == e.versions.0
            && (b == u32::MAX || self.version[b as usize] == e.versions.1)
            && self.feasible(e.op)
    }

    /// Applies `op` to the state (coverage, vertex coverage, energies, placed sets, targets).
    fn apply(
        &mut self,
        input: &DecompositionInput<'_>,
        op: Operator,
        scratch: &mut FloodScratch,
    ) -> Change {
        let (removed, added) = op.effect();
        let mut change = Change {
            removed,
            added,
            ..Change::default()
        };
        if let Some(r) = removed {
            self.unplace(r, &mut change);
        }
        if let Some(a) = added {
            let sets = self
                .cache
                .get(
                    input,
                    &self.order,
                    a,
                    self.candidates.list[a as usize],
                    scratch,
                )
                .into_arc();
            for rank in sets.facets.ranks() {
                let f = self.order.facets.element(rank);
                let v = &mut self.coverage[f as usize];
                self.coverage_energy = self.coverage_energy + 2 * *v as u64 - 1;
                *v += 1;
                self.coverage_planes.set(rank, *v - 1, *v);
            }
            for (rank, view) in sets.views(&self.order.positions) {
                let state = &mut self.vertex_state[rank as usize];
                state.zones += view.in_zone() as u32;
                state.pair_sum += state.cover.iter().map(|h| pair_term(&view, h)).sum::<f64>();
                state.cover.push(view);
            }
            let targets = self.sample_targets(a, sets.facet_ids(&self.order));
            for &t in &targets {
                self.sources[t as usize].push(a);
            }
            self.targets[a as usize] = targets;
            change.facets.extend(sets.facet_ids(&self.order));
            change.vertices.extend(sets.vertex_ids(&self.order));
            self.placed[a as usize] = true;
            // Relocations onto a placed candidate are infeasible: their changes go.
            *self.relocation_changes.0[a as usize]
                .get_mut()
                .expect("sum cache") = None;
            self.placed_count += 1;
            self.sets[a as usize] = Some(sets);
        }
        self.settle(&mut change);
        change
    }

    /// Takes placed generator `r` out of the coverage, the vertex coverage and the target map,
    /// adding its C and V₂ to `change`; the vertex energies are updated by [`Greedy::settle`].
    fn unplace(&mut self, r: u32, change: &mut Change) {
        let sets = self.sets[r as usize].take().expect("placed");
        self.placed[r as usize] = false;
        self.placed_count -= 1;
        for rank in sets.facets.ranks() {
            let f = self.order.facets.element(rank);
            let v = &mut self.coverage[f as usize];
            self.coverage_energy = self.coverage_energy + 3 - 2 * *v as u64;
            *v -= 1;
            self.coverage_planes.set(rank, *v + 1, *v);
        }
        for rank in sets.vertices.ranks() {
            let state = &mut self.vertex_state[rank as usize];
            let Some(at) = state.cover.iter().position(|v| v.generator == r) else {
                continue;
            };
            let rv = state.cover.swap_remove(at);
            let drop: f64 = state.cover.iter().map(|h| pair_term(&rv, h)).sum();
            state.zones -= rv.in_zone() as u32;
            // Below two generators, or with no zone left, every pair term is 0: reset exactly
            // instead of keeping rounding residue.
            state.pair_sum = if state.cover.len() >= 2 && state.zones > 0 {
                state.pair_sum - drop
            } else {
                0.0
            };
        }
        for &t in &std::mem::take(&mut self.targets[r as usize]) {
            self.sources[t as usize].retain(|&s| s != r);
            if let Some(list) = self.relocation_changes.0[t as usize]
                .get_mut()
                .expect("sum cache")
            {
                list.retain(|(source, _)| *source != r);
            }
        }
        change.facets.extend(sets.facet_ids(&self.order));
        change.vertices.extend(sets.vertex_ids(&self.order));
    }

    /// Ends an application: sorts `change`, stamps the blocks of its vertices and brings their
    /// E_f(w), ⌊w⌋ and E_f up to date.
    fn settle(&mut self, change: &mut Change) {
        change.facets.sort_unstable();
        change.facets.dedup();
        change.vertices.sort_unstable();
        change.vertices.dedup();
        self.applications += 1;
        self.lowered.clear();
        for r in self.dropped.drain(..) {
            self.floor_drop[r as usize] = 0.0;
        }
        let mut blocks: Vec<u32> = Vec::with_capacity(change.vertices.len());
        for &w in &change.vertices {
            let rank = self.order.vertices.rank(w);
            blocks.push(rank >> 6);
            self.block_stamp[(rank >> 6) as usize] = self.applications;
            self.vertex_stamp[rank as usize] = self.applications;
            let state = &mut self.vertex_state[rank as usize];
            let e = self.params.energy.vertex_energy_from(
                state.cover.len(),
                state.pair_sum,
                state.cover.first(),
            );
            self.conformity_energy += e - state.energy;
            state.energy = e;
            self.brief[rank as usize] = VertexBrief {
                energy: e,
                covering: state.cover.len() as u32,
                zones: state.zones,
            };
            self.vertex_energy[w as usize] = e;
            let floor = addition_floor(e, state.cover.len());
            if floor < self.add_floor[rank as usize] {
                self.lowered.insert(rank);
                self.floor_drop[rank as usize] = self.add_floor[rank as usize] - floor;
                self.dropped.push(rank);
            }
            self.add_floor[rank as usize] = floor;
        }
        blocks.sort_unstable();
        blocks.dedup();
        for b in blocks {
            let base = (b as usize) << 6;
            let run = &self.add_floor[base..(base + 64).min(self.add_floor.len())];
            let at = b as usize * PREFIX;
            let scale = prefix_sums(run, &mut self.add_floor_prefix[at..at + PREFIX]);
            self.floor_scale = self.floor_scale.max(scale);
        }
    }

    /// The operators whose cost the change can have altered.
    fn dirty_operators(
        &mut self,
        input: &DecompositionInput<'_>,
        change: &Change,
    ) -> Vec<Operator> {
        let keep_pure = change.removed.is_none() && self.bounds_valid();
        if self.vertex_index.is_some() {
            let (dirty, drops) = self.dirty_from_index(&change.vertices, keep_pure);
            return self.operators_of(&dirty, keep_pure.then_some(&drops[..]));
        }
        let mut dirty = Vec::new();
        let mut hits = Vec::new();
        for c in [change.removed, change.added].into_iter().flatten() {
            // BVH hits on the V₂ boxes, then the prisms of both sides as separating axes.
            let bounds = self.candidates.bounds[c as usize];
            hits.clear();
            self.candidates.overlapping(&bounds, &mut hits);
            dirty.extend(hits.iter().copied().filter(|&o| {
                o == c
                    || (self.candidates.prism_meets_bounds_of(o, c)
                        && self.candidates.prism_meets_bounds_of(c, o))
            }));
        }
        dirty.sort_unstable();
        dirty.dedup();
        // Exact filter: an operator of o reads v(f) on C(o), whose vertices lie in V₂(o), and N_w on
        // V₂(o) only; the change touched exactly `change.vertices`, V₂ of the generators removed and
        // added. The bounding-box tests above keep a superset, often several times larger.
        //
        // After an addition, an unplaced candidate whose keys are all pure lower bounds (no exact
        // block sum behind them, `pure`) keeps them when the addition lowered no ⌊w⌋ on its V₂:
        // an addition only raises v(f), so ΔE_v of adding o (Σ_C(o) 2v − 1) and of relocating onto
        // it (+(2v − 1) on C(o) \ C(g), where g, not dirty, kept C(g)'s v) cannot fall; every ⌊w⌋
        // on V₂(o) is no lower. The key it holds is at most the old sums' exact value (its
        // slack and the prefix-sum rounding term cover their rounding), which is at most the new
        // sums' exact value, which is at most the new cost. Such a candidate needs no version bump and no re-costing (amo: about a third of them).
        //
        // The other pure ones are not re-costed either: by the same argument a recomputed bound
        // would be at least the key in the queue minus α·Σ_{w ∈ V₂(o)} (how much ⌊w⌋ fell), so
        // that is pushed instead, as a deferred bound (a slack of 10⁻⁹ covers its rounding), and
        // recomputed only if it reaches the top (rocker-arm: 589 bounds per applied operator
        // become 355 bounds and 273 deferred ones).
        let drops = self.retain_touching(input, &change.vertices, keep_pure, &mut dirty);
        self.operators_of(&dirty, keep_pure.then_some(&drops[..]))
    }

    /// Sets `touched` to the ranks of `vertices`.
    fn mark_touched(&mut self, vertices: &[u32]) {
        self.touched.clear();
        for &w in vertices {
            self.touched.insert(self.order.vertices.rank(w));
        }
    }

    /// The candidates [`Greedy::retain_touching`] would keep of the BVH's, read from the vertex
    /// index: those whose V₂ meets `vertices`, except that with `keep_pure` an unplaced candidate
    /// with pure keys is kept only where its V₂ meets the ranks whose ⌊w⌋ was lowered. Sorted, with
    /// each one's Σ_{w ∈ V₂} of how much ⌊w⌋ fell (0 for the others), summed in rank order as
    /// `retain_touching` sums it: the blocks are scanned in increasing order, and the lowered
    /// ranks lie in touched blocks.
    fn dirty_from_index(&mut self, vertices: &[u32], keep_pure: bool) -> (Vec<u32>, Vec<f64>) {
        self.mark_touched(vertices);
        let mut blocks = self.touched.blocks().to_vec();
        blocks.sort_unstable();
        let Greedy {
            vertex_index,
            scan,
            touched,
            lowered,
            pure,
            placed,
            floor_drop,
            ..
        } = self;
        let index = vertex_index.as_ref().expect("vertex index");
        scan.epoch += 1;
        let epoch = scan.epoch;
        // The candidates of `ids` met in the touched blocks, first seen first; `met` holds their
        // records (the record of candidate o at o − ids.start). Each candidate's drops are summed
        // by one scan, in block and bit order, however the candidates are split.
        let scan_ids = |ids: std::ops::Range<u32>, met: &mut [Met]| -> Vec<u32> {
            let mut found = Vec::new();
            for &b in &blocks {
                let (touched, lowered) = (touched.word(b), lowered.word(b));
                for (o, mask) in index.row_within(b, ids.clone()) {
                    if mask & touched == 0 {
                        continue;
                    }
                    let met = &mut met[(o - ids.start) as usize];
                    if met.epoch != epoch {
                        *met = Met {
                            epoch,
                            drop: 0.0,
                            pure: keep_pure && pure[o as usize] && !placed[o as usize],
                            keep: false,
                        };
                        found.push(o);
                    }
                    if !met.pure {
                        met.keep = true;
                        continue;
                    }
                    let hit = mask & lowered;
                    if hit != 0 {
                        met.keep = true;
                        for bit in Bits(hit) {
                            met.drop += floor_drop[(b << 6 | bit) as usize];
                        }
                    }
                }
            }
            found
        };
        // Two halves of the candidates in parallel when the rows are long enough to pay for it
        // (amo: about 24,000 entries per application).
        let entries: usize = blocks.iter().map(|&b| index.row_len(b)).sum();
        let count = scan.met.len() as u32;
        let mut found = if entries >= PARALLEL_SCAN_ENTRIES && rayon::current_num_threads() > 1 {
            let split = count / 2;
            let (low, high) = scan.met.split_at_mut(split as usize);
            let (mut found, rest) =
                rayon::join(|| scan_ids(0..split, low), || scan_ids(split..count, high));
            found.extend(rest);
            found
        } else {
            scan_ids(0..count, &mut scan.met)
        };
        found.retain(|&o| scan.met[o as usize].keep);
        found.sort_unstable();
        let drops = found.iter().map(|&o| scan.met[o as usize].drop).collect();
        (found, drops)
    }

    /// Keeps the candidates of `dirty` whose V₂ meets `vertices`; with `keep_pure`, drops too the
    /// unplaced candidates with pure keys whose V₂ misses the ranks where ⌊w⌋ was lowered, and
    /// returns for each kept one Σ_{w ∈ V₂} of how much ⌊w⌋ fell (0 without `keep_pure`).
    fn retain_touching(
        &mut self,
        input: &DecompositionInput<'_>,
        vertices: &[u32],
        keep_pure: bool,
        dirty: &mut Vec<u32>,
    ) -> Vec<f64> {
        self.mark_touched(vertices);
        let this = &*self;
        let meets: Vec<(bool, f64)> = dirty
            .par_chunks(32)
            .flat_map_iter(|chunk| {
                let mut scratch = this.pool.take(input);
                let meets: Vec<(bool, f64)> = chunk
                    .iter()
                    .map(|&o| {
                        let sets = match &this.sets[o as usize] {
                            Some(sets) => SetsRef::Cached(sets),
                            None => this.cache.get(
                                input,
                                &self.order,
                                o,
                                this.candidates.list[o as usize],
                                &mut scratch,
                            ),
                        };
                        // Only pure unplaced candidates read the lowered ranks (the lowered
                        // ranks are touched ones, so a candidate meeting them was touched).
                        if !(keep_pure && this.pure[o as usize] && !this.placed[o as usize]) {
                            return (sets.vertices.meets(&this.touched), 0.0);
                        }
                        let mut drop = 0.0;
                        let mut lowered = false;
                        for (b, mask) in sets.vertices.blocks() {
                            let hit = mask & this.lowered.word(b);
                            if hit != 0 {
                                lowered = true;
                                for bit in Bits(hit) {
                                    drop += this.floor_drop[(b << 6 | bit) as usize];
                                }
                            }
                        }
                        (lowered, drop)
                    })
                    .collect();
                this.pool.give_back(scratch);
                meets
            })
            .collect();
        let mut drops = Vec::with_capacity(dirty.len());
        let mut meets = meets.into_iter();
        dirty.retain(|_| {
            let (keep, drop) = meets.next().unwrap_or((false, 0.0));
            if keep {
                drops.push(drop);
            }
            keep
        });
        drops
    }

    /// Invalidates the queue entries of the sorted candidates `dirty` (a version bump) and returns
    /// their operators: toggles, the relocations of placed ones, and relocations onto them.
    fn operators_of(&mut self, dirty: &[u32], drops: Option<&[f64]>) -> Vec<Operator> {
        let deferrable: Vec<Option<f64>> = dirty
            .iter()
            .enumerate()
            .map(|(i, &o)| {
                let pure = self.pure[o as usize] && !self.placed[o as usize];
                drops
                    .filter(|_| pure)
                    .map(|d| self.params.energy.alpha * d[i])
            })
            .collect();
        for &o in dirty {
            self.version[o as usize] = self.version[o as usize].wrapping_add(1);
            self.pure[o as usize] = true;
        }
        let mut ops = Vec::new();
        for (&o, &deferred) in dirty.iter().zip(&deferrable) {
            if let Some(drop) = deferred {
                let old = self.add_key[o as usize];
                let key = old - drop - 1e-9 * (1.0 + old.abs() + drop);
                self.add_key[o as usize] = key;
                self.deferred += 1;
                self.push(key, Operator::Add(o), KeyKind::Deferred);
            } else if self.placed[o as usize] {
                ops.push(Operator::Delete(o));
                ops.extend(
                    self.targets[o as usize]
                        .iter()
                        .map(|&t| Operator::Relocate(o, t)),
                );
            } else {
                ops.push(Operator::Add(o));
            }
        }
        for &t in dirty {
            for &p in &self.sources[t as usize] {
                if dirty.binary_search(&p).is_err() {
                    ops.push(Operator::Relocate(p, t));
                }
            }
        }
        ops
    }

    /// Applies up to `budget` operators (each followed by re-costing its dirty set). The state after
    /// k applications is the same whatever the budgets that got there.
    pub fn step(&mut self, input: &DecompositionInput<'_>, budget: usize) -> StepOutcome {
        let mut outcome = StepOutcome::default();
        let recosted_before = self.recosted;
        let mut scratch = std::mem::take(&mut self.scratch);
        while outcome.applied < budget && !self.converged {
            self.cache.trim();
            let Some(entry) = self.heap.pop() else {
                self.converged = true;
                break;
            };
            if !self.is_current(&entry) {
                continue;
            }
            if entry.kind != KeyKind::Exact {
                // A lower bound reached the top: replace it by the exact cost, together with the
                // bounds right below it (up to 64 per thread), in parallel. Evaluating an
                // operator early does not change which is applied: that is always the least exact
                // cost in (key, kind, ids) order, the bounds being no greater than their costs.
                // Most bounds near the top must be evaluated before the next application anyway,
                // so larger batches waste little (rocker-arm: 88.6 exact evaluations per applied
                // operator instead of 88.4 with two per thread; 89.9 with 64 instead of 88.7 with
                // 16) and wake the pool less often (system time 1.1–1.2 s → 0.4–0.6 s,
                // decomposition 3.2–3.7 s → 2.6–3.4 s with 16; 12,000 → 9,000 context switches
                // and 0.5 → 0.37 s of system time with 64, where a wake-up costs the most when
                // the machine is slow). Deferred bounds are only recomputed as bounds, and a
                // deferred bound at the top takes only the deferred ones below it.
                let only_deferred = entry.kind == KeyKind::Deferred;
                let (mut exact, mut bounds) = (Vec::new(), Vec::new());
                let mut take = |e: &Entry| match e.kind {
                    KeyKind::Deferred => bounds.push(e.op),
                    _ => exact.push(e.op),
                };
                take(&entry);
                let wanted = 64 * rayon::current_num_threads();
                let mut taken = 1;
                while taken < wanted {
                    match self.heap.peek() {
                        Some(next) if !self.is_current(next) => {}
                        Some(next)
                            if next.kind == KeyKind::Deferred
                                || (next.kind == KeyKind::Bound && !only_deferred) =>
                        {
                            take(next);
                            taken += 1;
                        }
                        _ => break,
                    }
                    self.heap.pop();
                }
                if !exact.is_empty() {
                    self.recost(input, &exact, false);
                }
                if !bounds.is_empty() {
                    self.recost(input, &bounds, true);
                }
                continue;
            }
            let tau = 1e-9 * self.energy().max(1.0);
            if entry.key >= -tau {
                // Every other key is exact or a lower bound, and none is below this one.
                self.heap.push(entry);
                self.converged = true;
                break;
            }
            let change = self.apply(input, entry.op, &mut scratch);
            match entry.op {
                Operator::Add(_) => self.counts.add += 1,
                Operator::Delete(_) => self.counts.delete += 1,
                Operator::Relocate(..) => self.counts.relocate += 1,
            }
            self.log.push(LogEntry {
                step: self.log.len() + 1,
                operator: entry.op,
                delta: entry.key,
                coverage_energy: self.coverage_energy,
                conformity_energy: self.conformity_energy,
            });
            let ops = self.dirty_operators(input, &change);
            self.recost(input, &ops, true);
            outcome.changes.push(change);
            outcome.applied += 1;
            if self.heap.len() > 2 * self.compacted_len + 1024 {
                self.compact();
            }
        }
        self.scratch = scratch;
        outcome.converged = self.converged;
        outcome.recosted = self.recosted - recosted_before;
        outcome
    }

    /// Every feasible operator.
    fn all_operators(&self) -> Vec<Operator> {
        let mut ops = Vec::new();
        for c in 0..self.placed.len() as u32 {
            if self.placed[c as usize] {
                ops.push(Operator::Delete(c));
                ops.extend(
                    self.targets[c as usize]
                        .iter()
                        .filter(|&&t| !self.placed[t as usize])
                        .map(|&t| Operator::Relocate(c, t)),
                );
            } else {
                ops.push(Operator::Add(c));
            }
        }
        ops
    }

    /// Drops stale entries from the heap.
    fn compact(&mut self) {
        let heap = std::mem::take(&mut self.heap);
        self.heap = heap.into_iter().filter(|e| self.is_current(e)).collect();
        self.compacted_len = self.heap.len();
    }

    /// Runs to convergence.
    pub fn run(&mut self, input: &DecompositionInput<'_>) {
        while !self.converged {
            self.step(input, usize::MAX);
        }
    }

    /// The queue's invariant, checked from scratch (for tests on small meshes; one exact
    /// evaluation per queue entry): every feasible operator has a current entry, an exact key
    /// equals the operator's cost and any other key is at most it. Returns the violations.
    pub fn queue_violations(&self, input: &DecompositionInput<'_>) -> Vec<String> {
        let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
        let alpha = self.params.energy.alpha;
        let mut seen = std::collections::HashSet::new();
        let mut violations = Vec::new();
        for e in self.heap.iter().filter(|e| self.is_current(e)) {
            seen.insert(e.op);
            let cost = self.evaluate(input, e.op, &mut scratch).total(alpha);
            let holds = match e.kind {
                KeyKind::Exact => e.key == cost,
                KeyKind::Bound | KeyKind::Deferred => e.key <= cost,
            };
            if !holds {
                violations.push(format!("{:?} {:?} key {} cost {cost}", e.op, e.kind, e.key));
            }
        }
        if !self.converged {
            for op in self.all_operators() {
                if !seen.contains(&op) {
                    violations.push(format!("{op:?} has no current entry"));
                }
            }
        }
        violations
    }

    /// The cheapest feasible operator evaluated from scratch over every add, delete and relocation
    /// (for checks on small meshes; costs one evaluation per operator).
    pub fn best_operator_exhaustive(
        &self,
        input: &DecompositionInput<'_>,
    ) -> Option<(Operator, f64)> {
        let ops = self.all_operators();
        let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
        ops.into_iter()
            .map(|op| {
                (
                    op,
                    self.evaluate(input, op, &mut scratch)
                        .total(self.params.energy.alpha),
                )
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

/// E_v and E_f of the generator set `generators` (candidate indices), from scratch.
pub fn energy_from_scratch(
    input: &DecompositionInput<'_>,
    candidates: &Candidates,
    params: &EnergyParams,
    generators: &[u32],
) -> (u64, f64) {
    let mut coverage = vec![0u32; input.geometry.len()];
    let mut cover: Vec<Vec<(u32, usize)>> = vec![Vec::new(); input.positions.len()];
    let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
    let order = MeshOrder::of(input);
    let (mut facets, mut vertices) = (Vec::new(), Vec::new());
    let mut frames = Vec::with_capacity(generators.len());
    for (i, &c) in generators.iter().enumerate() {
        let g = candidates.list[c as usize].facet;
        covering_ranks(input, &order, g, &mut scratch, &mut facets);
        vertex_cover_ranks(input, &order, g, &facets, &mut scratch, &mut vertices);
        let corners = candidates.list[c as usize].corners;
        frames.push(CornerFrame::new(input, &input.metrics[g as usize], corners));
        for &f in &facets {
            coverage[order.facets.element(f) as usize] += 1;
        }
        for &w in &vertices {
            cover[order.vertices.element(w) as usize].push((c, i));
        }
    }
    let ev = coverage.iter().map(|&v| (v as i64 - 1).pow(2) as u64).sum();
    let ef = cover
        .iter()
        .enumerate()
        .map(|(w, list)| {
            let list: Vec<(u32, &CornerFrame)> =
                list.iter().map(|&(c, i)| (c, &frames[i])).collect();
            vertex_energy(input, params, w as u32, &list)
        })
        .sum();
    (ev, ef)
}
