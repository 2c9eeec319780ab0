//! Greedy generator placement (paper §4, Algorithm 2) with a version-stamped priority queue whose
//! entries are re-costed only where an applied operator changed the energy.
//!
//! Operators: add(o) for an unplaced candidate, delete(g) for a placed one, relocate(g → t) for a
//! placed g and an unplaced t among g's relocation targets (a seeded `relocate_fraction` sample of
//! the candidates covered by g: a pure function of (seed, g, t)). Each operator's cost is its exact
//! energy change ΔE = ΔE_v + α·ΔE_f. The queue pops the cheapest operator (ties: delete, relocate,
//! add, then ids); it is applied only if ΔE < −τ with τ = 10⁻⁹·max(1, E), else the run has
//! converged. After an application the dirty set — every candidate whose V₂ bounds overlap the V₂
//! bounds of the generators just removed or added (a BVH query) — is re-costed before the next pop
//! (eager mode, the paper's semantics): toggles of dirty candidates, relocations from dirty placed
//! generators, and relocations onto dirty targets through the reverse target → sources map. Any
//! other operator's cost depends only on coverage and vertex coverage the application did not touch.

use super::candidates::{Candidates, DecompositionInput, FloodScratch, covering_set, vertex_cover};
use super::energy::{CornerView, EnergyParams, Isolation, pair_term, vertex_energy};
use crate::rng::mix;
use rayon::prelude::*;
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
    /// When dirty operators are re-costed. Default [`Recosting::Eager`].
    pub recosting: Recosting,
}

/// When the operators an application made dirty are re-costed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Recosting {
    /// Right after each application, before the next pop (the paper's semantics: every key in the
    /// queue is exact, so the operator applied is always the cheapest one).
    #[default]
    Eager,
    /// Marked stale and re-evaluated when they reach the top of the queue, with a sweep that
    /// re-evaluates every feasible operator before convergence is declared (`notes/algorithm.md`
    /// §3.6). The end state is exactly locally optimal, but an operator whose cost dropped can stay
    /// buried under its stale key for a while, so the order of applications, and hence the result,
    /// can differ from eager mode: experimental, for measurement.
    Lazy,
}

impl Default for DecompositionParams {
    fn default() -> Self {
        DecompositionParams {
            energy: EnergyParams::default(),
            relocate_fraction: 0.2,
            seed: 1,
            recosting: Recosting::Eager,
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
    /// The application count when the key was computed (lazy mode's staleness test).
    pushed_at: u64,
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

/// The covering set C and vertex neighbourhood V₂ of a candidate.
#[derive(Clone, Debug, Default)]
struct CandidateSets {
    facets: Vec<u32>,
    vertices: Vec<u32>,
    /// `in_zone[i]`: `vertices[i]` lies in one of the candidate's corner zones (Φ > 0).
    in_zone: Vec<bool>,
}

/// Ids held by the candidate-set cache at most (4 bytes each): beyond it sets are recomputed on
/// demand, so memory stays bounded on surfaces where Σ(|C| + |V₂|) is large.
const CACHE_CAPACITY: usize = 1 << 25;

/// Candidate sets computed once and reused by every later evaluation, up to [`CACHE_CAPACITY`].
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
    fn new(candidates: usize) -> Self {
        SetCache {
            sets: (0..candidates).map(|_| OnceLock::new()).collect(),
            held: AtomicUsize::new(0),
        }
    }

    /// C and V₂ of candidate `c` (generator facet `g`): the same lists whether cached or not.
    fn get(
        &self,
        input: &DecompositionInput<'_>,
        c: u32,
        g: u32,
        scratch: &mut FloodScratch,
    ) -> Arc<CandidateSets> {
        if let Some(sets) = self.sets[c as usize].get() {
            return sets.clone();
        }
        let mut sets = CandidateSets::default();
        covering_set(input, g, scratch, &mut sets.facets);
        vertex_cover(input, g, &sets.facets, scratch, &mut sets.vertices);
        sets.in_zone = sets
            .vertices
            .iter()
            .map(|&w| CornerView::new(input, c, g, w).in_zone())
            .collect();
        let sets = Arc::new(sets);
        let size = sets.facets.len() + sets.vertices.len();
        if self.held.fetch_add(size, AtomicOrdering::Relaxed) + size <= CACHE_CAPACITY {
            let _ = self.sets[c as usize].set(sets.clone());
        } else {
            self.held.fetch_sub(size, AtomicOrdering::Relaxed);
        }
        sets
    }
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

/// The greedy optimisation state: generators, coverage, vertex coverage, energies and the queue.
#[derive(Clone, Debug)]
pub struct Greedy {
    params: DecompositionParams,
    candidates: Candidates,
    placed: Vec<bool>,
    /// C and V₂ of the placed generators.
    sets: Vec<Option<Arc<CandidateSets>>>,
    cache: SetCache,
    coverage: Vec<u32>,
    /// N_w with each generator's cached view of w.
    vertex_cover: Vec<Vec<CornerView>>,
    /// P(w) = Σ over unordered pairs of N_w of the pair term.
    pair_sum: Vec<f64>,
    /// #{h ∈ N_w : w lies in a corner zone of h}. Where it is 0, E_f(w) = 0 exactly (P(w) is reset
    /// to 0) under the corner-zone and no-isolation rules, and an operator whose generator has no
    /// zone at w cannot change E_f(w): evaluations skip such vertices.
    zone_count: Vec<u32>,
    vertex_energy: Vec<f64>,
    coverage_energy: u64,
    conformity_energy: f64,
    version: Vec<u32>,
    targets: Vec<Vec<u32>>,
    sources: Vec<Vec<u32>>,
    heap: BinaryHeap<Entry>,
    log: Vec<LogEntry>,
    counts: OperatorCounts,
    converged: bool,
    recosted: usize,
    /// Applications so far.
    clock: u64,
    /// Lazy mode: the application after which each candidate's operators were last made dirty.
    dirty_since: Vec<u64>,
    /// Lazy mode: every feasible operator was re-evaluated since the last application.
    swept: bool,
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
        greedy.recost(input, &all);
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
        greedy.recost(input, &ops);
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
        self.heap.clear();
        self.converged = false;
        self.swept = false;
        let ops = self.all_operators();
        self.recost(input, &ops);
    }

    /// Candidates of `input` and an empty generator set; the queue is empty.
    fn empty(input: &DecompositionInput<'_>, params: DecompositionParams) -> Self {
        let candidates = Candidates::new(input);
        let nc = candidates.len();
        let nf = input.geometry.len();
        let nv = input.positions.len();
        Greedy {
            params,
            placed: vec![false; nc],
            sets: vec![None; nc],
            cache: SetCache::new(nc),
            coverage: vec![0; nf],
            vertex_cover: vec![Vec::new(); nv],
            pair_sum: vec![0.0; nv],
            zone_count: vec![0; nv],
            vertex_energy: vec![0.0; nv],
            coverage_energy: nf as u64,
            conformity_energy: 0.0,
            version: vec![0; nc],
            targets: vec![Vec::new(); nc],
            sources: vec![Vec::new(); nc],
            heap: BinaryHeap::new(),
            log: Vec::new(),
            counts: OperatorCounts::default(),
            converged: false,
            recosted: 0,
            clock: 0,
            dirty_since: vec![0; nc],
            swept: false,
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

    /// Operators re-costed so far (the initial fill included).
    pub fn recosted(&self) -> usize {
        self.recosted
    }

    /// The relocation targets of placed generator `g` (empty when g is not placed).
    pub fn relocation_targets(&self, g: u32) -> &[u32] {
        &self.targets[g as usize]
    }

    /// The parameters.
    pub fn params(&self) -> &DecompositionParams {
        &self.params
    }

    /// Relocation targets of candidate `g`: the sampled candidates covered by g (a pure function
    /// of the seed, g and its covering set).
    fn sample_targets(&self, g: u32, covering: &[u32]) -> Vec<u32> {
        let threshold = (self.params.relocate_fraction.clamp(0.0, 1.0) * u64::MAX as f64) as u64;
        let mut targets: Vec<u32> = covering
            .iter()
            .map(|&f| self.candidates.of_facet[f as usize])
            .filter(|&t| t != g && mix(mix(self.params.seed, g as u64), t as u64) < threshold)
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

    /// The exact cost of a feasible operator, from the current state (read-only).
    pub fn evaluate(
        &self,
        input: &DecompositionInput<'_>,
        op: Operator,
        scratch: &mut FloodScratch,
    ) -> Cost {
        let (removed, added) = op.effect();
        let empty = Arc::new(CandidateSets::default());
        let add = added.map_or(empty.clone(), |a| {
            self.cache
                .get(input, a, self.candidates.list[a as usize].facet, scratch)
        });
        let (add_facets, add_vertices) = (&add.facets, &add.vertices);
        let rem = removed.map_or(empty, |r| self.sets[r as usize].clone().expect("placed"));

        scratch.facets.clear();
        for &f in &rem.facets {
            scratch.facets.insert(f);
        }
        scratch.second.clear();
        let mut coverage = 0i64;
        for &f in add_facets {
            scratch.second.insert(f);
            if !scratch.facets.contains(f) {
                coverage += 2 * self.coverage[f as usize] as i64 - 1;
            }
        }
        for &f in &rem.facets {
            if !scratch.second.contains(f) {
                coverage += 3 - 2 * self.coverage[f as usize] as i64;
            }
        }

        scratch.vertices.clear();
        for &w in &rem.vertices {
            scratch.vertices.insert(w);
        }
        scratch.second_vertices.clear();
        let added_facet = added.map(|a| self.candidates.list[a as usize].facet);
        let energy = &self.params.energy;
        // `in_added`: w ∈ V₂ of the added candidate (a relocation's removed-only vertices are not).
        let eval = |w: u32, in_added: bool| {
            let list = &self.vertex_cover[w as usize];
            let view = added
                .zip(added_facet)
                .filter(|_| in_added)
                .map(|(a, f)| CornerView::new(input, a, f, w));
            let kept = |h: &&CornerView| Some(h.generator) != removed;
            let mut pair_sum = self.pair_sum[w as usize];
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
            let zones = self.zone_count[w as usize] as i64
                - removed_view.is_some_and(CornerView::in_zone) as i64
                + view.is_some_and(|v| v.in_zone()) as i64;
            // As `apply` does: with fewer than two generators or no zone left there are no pairs.
            let pair_sum = if n >= 2 && zones > 0 { pair_sum } else { 0.0 };
            energy.vertex_energy_from(n, pair_sum, lone.as_ref()) - self.vertex_energy[w as usize]
        };
        let skip_zone_free = energy.isolation != Isolation::AllVertices;
        let zone_free = |w: u32| skip_zone_free && self.zone_count[w as usize] == 0;
        let mut conformity = 0.0;
        for (&w, &in_zone) in add_vertices.iter().zip(&add.in_zone) {
            scratch.second_vertices.insert(w);
            if in_zone || !zone_free(w) {
                conformity += eval(w, true);
            }
        }
        for &w in &rem.vertices {
            if !scratch.second_vertices.contains(w) && !zone_free(w) {
                conformity += eval(w, false);
            }
        }
        Cost {
            coverage,
            conformity,
        }
    }

    /// Evaluates `ops` in parallel and pushes the feasible ones with fresh version stamps.
    fn recost(&mut self, input: &DecompositionInput<'_>, ops: &[Operator]) {
        let this = &*self;
        let costs: Vec<Option<f64>> = ops
            .par_chunks(32)
            .flat_map_iter(|chunk| {
                let mut scratch = this.pool.take(input);
                let costs: Vec<Option<f64>> = chunk
                    .iter()
                    .map(|&op| {
                        this.feasible(op).then(|| {
                            this.evaluate(input, op, &mut scratch)
                                .total(this.params.energy.alpha)
                        })
                    })
                    .collect();
                this.pool.give_back(scratch);
                costs
            })
            .collect();
        self.recosted += ops.len();
        for (&op, cost) in ops.iter().zip(costs) {
            if let Some(key) = cost {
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
                    pushed_at: self.clock,
                });
            }
        }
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
            let sets = self.sets[r as usize].take().expect("placed");
            self.placed[r as usize] = false;
            for &f in &sets.facets {
                let v = &mut self.coverage[f as usize];
                self.coverage_energy = self.coverage_energy + 3 - 2 * *v as u64;
                *v -= 1;
            }
            for &w in &sets.vertices {
                let list = &mut self.vertex_cover[w as usize];
                let Some(at) = list.iter().position(|v| v.generator == r) else {
                    continue;
                };
                let rv = list.swap_remove(at);
                let drop: f64 = list.iter().map(|h| pair_term(&rv, h)).sum();
                let zones = &mut self.zone_count[w as usize];
                *zones -= rv.in_zone() as u32;
                // Below two generators, or with no zone left, every pair term is 0: reset exactly
                // instead of keeping rounding residue.
                let sum = &mut self.pair_sum[w as usize];
                *sum = if list.len() >= 2 && *zones > 0 {
                    *sum - drop
                } else {
                    0.0
                };
            }
            for &t in &std::mem::take(&mut self.targets[r as usize]) {
                self.sources[t as usize].retain(|&s| s != r);
            }
            change.facets.extend_from_slice(&sets.facets);
            change.vertices.extend_from_slice(&sets.vertices);
        }
        if let Some(a) = added {
            let g = self.candidates.list[a as usize].facet;
            let sets = self.cache.get(input, a, g, scratch);
            for &f in &sets.facets {
                let v = &mut self.coverage[f as usize];
                self.coverage_energy = self.coverage_energy + 2 * *v as u64 - 1;
                *v += 1;
            }
            for &w in &sets.vertices {
                let view = CornerView::new(input, a, g, w);
                self.zone_count[w as usize] += view.in_zone() as u32;
                let list = &mut self.vertex_cover[w as usize];
                self.pair_sum[w as usize] += list.iter().map(|h| pair_term(&view, h)).sum::<f64>();
                list.push(view);
            }
            let targets = self.sample_targets(a, &sets.facets);
            for &t in &targets {
                self.sources[t as usize].push(a);
            }
            self.targets[a as usize] = targets;
            change.facets.extend_from_slice(&sets.facets);
            change.vertices.extend_from_slice(&sets.vertices);
            self.placed[a as usize] = true;
            self.sets[a as usize] = Some(sets);
        }
        change.facets.sort_unstable();
        change.facets.dedup();
        change.vertices.sort_unstable();
        change.vertices.dedup();
        for &w in &change.vertices {
            let list = &self.vertex_cover[w as usize];
            let e = self.params.energy.vertex_energy_from(
                list.len(),
                self.pair_sum[w as usize],
                list.first(),
            );
            self.conformity_energy += e - self.vertex_energy[w as usize];
            self.vertex_energy[w as usize] = e;
        }
        change
    }

    /// The operators whose cost the change can have altered.
    fn dirty_operators(
        &mut self,
        input: &DecompositionInput<'_>,
        change: &Change,
    ) -> Vec<Operator> {
        let mut dirty = Vec::new();
        let mut hits = Vec::new();
        for c in [change.removed, change.added].into_iter().flatten() {
            // BVH hits on the V₂ boxes, then the prisms of both sides as separating axes.
            let bounds = self.candidates.bounds[c as usize];
            hits.clear();
            self.candidates.overlapping(&bounds, &mut hits);
            dirty.extend(hits.iter().copied().filter(|&o| {
                o == c
                    || (self.candidates.prism_meets(input, o, &bounds)
                        && self.candidates.prism_meets(
                            input,
                            c,
                            &self.candidates.bounds[o as usize],
                        ))
            }));
        }
        dirty.sort_unstable();
        dirty.dedup();
        if self.params.recosting == Recosting::Lazy {
            for &o in &dirty {
                self.dirty_since[o as usize] = self.clock;
            }
            return self.new_operators(change);
        }
        for &o in &dirty {
            self.version[o as usize] = self.version[o as usize].wrapping_add(1);
        }
        let mut ops = Vec::new();
        for &o in &dirty {
            if self.placed[o as usize] {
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
        for &t in &dirty {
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
            let Some(entry) = self.heap.pop() else {
                self.converged = true;
                break;
            };
            if !self.is_current(&entry) {
                continue;
            }
            if self.is_stale(&entry) {
                self.recost(input, &[entry.op]);
                continue;
            }
            let tau = 1e-9 * self.energy().max(1.0);
            if entry.key >= -tau {
                if self.params.recosting == Recosting::Lazy && !self.swept {
                    // Nothing stale lowers E: re-evaluate everything before stopping.
                    self.swept = true;
                    self.version.iter_mut().for_each(|v| *v = v.wrapping_add(1));
                    self.heap.clear();
                    let ops = self.all_operators();
                    self.recost(input, &ops);
                    continue;
                }
                self.heap.push(entry);
                self.converged = true;
                break;
            }
            self.clock += 1;
            self.swept = false;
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
            self.recost(input, &ops);
            outcome.changes.push(change);
            outcome.applied += 1;
            if self.heap.len() > 4 * self.placed.len() + 1024 {
                self.compact();
            }
        }
        self.scratch = scratch;
        outcome.converged = self.converged;
        outcome.recosted = self.recosted - recosted_before;
        outcome
    }

    /// The operators an application made feasible (lazy mode pushes only these at once).
    fn new_operators(&self, change: &Change) -> Vec<Operator> {
        let mut ops = Vec::new();
        if let Some(a) = change.added {
            ops.push(Operator::Delete(a));
            ops.extend(
                self.targets[a as usize]
                    .iter()
                    .map(|&t| Operator::Relocate(a, t)),
            );
        }
        if let Some(r) = change.removed {
            ops.push(Operator::Add(r));
            ops.extend(
                self.sources[r as usize]
                    .iter()
                    .map(|&p| Operator::Relocate(p, r)),
            );
        }
        ops
    }

    /// Lazy mode: whether the entry's key predates a change that can alter its cost.
    fn is_stale(&self, e: &Entry) -> bool {
        let (a, b) = e.op.ids();
        self.params.recosting == Recosting::Lazy
            && (self.dirty_since[a as usize] > e.pushed_at
                || (b != u32::MAX && self.dirty_since[b as usize] > e.pushed_at))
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
    }

    /// Runs to convergence.
    pub fn run(&mut self, input: &DecompositionInput<'_>) {
        while !self.converged {
            self.step(input, usize::MAX);
        }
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
    let mut cover: Vec<Vec<(u32, u32)>> = vec![Vec::new(); input.positions.len()];
    let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
    let (mut facets, mut vertices) = (Vec::new(), Vec::new());
    for &c in generators {
        let g = candidates.list[c as usize].facet;
        covering_set(input, g, &mut scratch, &mut facets);
        vertex_cover(input, g, &facets, &mut scratch, &mut vertices);
        for &f in &facets {
            coverage[f as usize] += 1;
        }
        for &w in &vertices {
            cover[w as usize].push((c, g));
        }
    }
    let ev = coverage.iter().map(|&v| (v as i64 - 1).pow(2) as u64).sum();
    let ef = cover
        .iter()
        .enumerate()
        .map(|(w, list)| vertex_energy(input, params, w as u32, list))
        .sum();
    (ev, ef)
}
