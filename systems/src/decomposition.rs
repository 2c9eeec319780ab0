//! The decomposition stage as systems: greedy generator placement (paper §4) in budgets.
//!
//! [`decomposition_system`] (re)builds the greedy state when [`MetricsChanged`] arrives, then applies
//! up to [`DecompositionBudget`] operators per schedule run. Each applied operator's dirty set is
//! re-costed inside the kernel before the next pop, so the result does not depend on the budget.
//! What changed is mirrored into the World — [`Coverage`] on the facets it touched, [`Conformity`] on
//! the vertices, [`Generator`] entities spawned and despawned — and announced with
//! [`GeneratorsChanged`], [`CoverageChanged`] and [`ConformityChanged`] for later stages.

use bevy_ecs::prelude::*;
use rectmesh::components::{Conformity, Coverage, FacetGeometry, FacetId, VertexId};
use rectmesh::decomposition::{DecompositionInput, Greedy, StepOutcome, SurfaceEdit};
use rectmesh::metric::FacetMetric;
use std::collections::HashMap;
use std::time::Instant;

use crate::events::{CancelHandle, EngineEvent, EventSink, Phase};
use crate::messages::{
    AlphaChanged, ConformityChanged, CoverageChanged, GeneratorsChanged, MetricsChanged,
};
use crate::params::{EnginePool, Params, Stage};
use crate::world::{MarkedColumn, Surface, assert_dense};

/// Operators applied between two progress events.
const PROGRESS_SLICE: usize = 64;

/// A placed generator: an entity per generator, with its candidate and generator facet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Component)]
pub struct Generator {
    /// Candidate index in the decomposition's candidate list.
    pub candidate: u32,
    /// Its generator facet.
    pub facet: u32,
}

/// Operators applied per schedule run (default: unlimited, i.e. run to convergence in one run).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Resource)]
pub struct DecompositionBudget(pub usize);

impl Default for DecompositionBudget {
    fn default() -> Self {
        DecompositionBudget(usize::MAX)
    }
}

/// The greedy state and the generator entities.
#[derive(Debug, Default, Resource)]
pub struct DecompositionState {
    /// The greedy optimisation, once the metric exists.
    pub greedy: Option<Greedy>,
    /// Entity of each placed candidate.
    pub entities: HashMap<u32, Entity>,
    /// Wall time spent in the stage, seconds.
    pub seconds: f64,
    /// Operators applied since the World was initialised, over every rebuild of the greedy.
    pub applied: usize,
    /// Edits applied to the greedy state incrementally ([`Greedy::edit`]).
    pub edits: usize,
    /// Metric changes read but not yet taken, because the requested stages stopped before the
    /// decomposition: `Some(Some(edit))` vertex edits (merged), `Some(None)` a whole change.
    pending: Option<Option<SurfaceEdit>>,
}

impl DecompositionState {
    /// Whether the decomposition has converged (false before it starts).
    pub fn converged(&self) -> bool {
        self.greedy.as_ref().is_some_and(Greedy::converged)
    }
}

/// Builds the greedy state on [`MetricsChanged`] and applies a budget of operators per run.
///
/// A whole-mesh metric change (`facets: None`) rebuilds the greedy cold. A partial one (a vertex
/// edit, with its [`SurfaceEdit`]) goes through [`Greedy::edit`], the dirty-set path of
/// `notes/algorithm.md` §7: only the candidates whose construction flood can have changed are
/// rebuilt, the placed generators among them removed, and only the operators near them
/// re-costed; the greedy then resumes. The generator entities follow the renumbered candidates.
#[allow(clippy::too_many_arguments)]
pub fn decomposition_system(
    mut commands: Commands,
    mut metrics_changed: MessageReader<MetricsChanged>,
    mut alpha_changed: MessageReader<AlphaChanged>,
    surface: Option<Res<Surface>>,
    params: Res<Params>,
    budget: Res<DecompositionBudget>,
    pool: Res<EnginePool>,
    sink: Res<EventSink>,
    cancel: Res<CancelHandle>,
    mut state: ResMut<DecompositionState>,
    mut facets: Query<(&FacetId, &FacetGeometry, &FacetMetric, &mut Coverage)>,
    mut vertices: Query<(&VertexId, &mut Conformity)>,
    mut generators_changed: MessageWriter<GeneratorsChanged>,
    mut coverage_changed: MessageWriter<CoverageChanged>,
    mut conformity_changed: MessageWriter<ConformityChanged>,
) {
    // The incremental path needs every change to be an edit and a previous state; the edits of
    // several messages merge (the earliest old position of a vertex wins), with those still
    // pending from runs that stopped before this stage (taken first: they are older).
    for m in metrics_changed.read() {
        let edit = state
            .pending
            .get_or_insert_with(|| Some(SurfaceEdit::default()));
        match (edit, &m.edit) {
            (Some(all), Some(e)) => {
                all.geometry.extend_from_slice(&e.geometry);
                all.metrics.extend_from_slice(&e.metrics);
                all.moved.extend_from_slice(&e.moved);
            }
            (edit, _) => *edit = None,
        }
    }
    // α is compared with the greedy's own below, so a change made while the requested stages
    // stopped earlier is not lost with its message.
    alpha_changed.clear();
    if params.until < Stage::Decomposition {
        return;
    }
    let rebuild = state.pending.is_some();
    let mut edit = state.pending.take().flatten();
    if let Some(e) = &mut edit {
        e.geometry.sort_unstable();
        e.geometry.dedup();
        e.metrics.sort_unstable();
        e.metrics.dedup();
        e.moved.sort_by_key(|m| m.0);
        e.moved.dedup_by_key(|m| m.0);
    }
    let Some(surface) = surface else { return };
    let n = surface.mesh.facet_count();
    let mut chunks = facets
        .contiguous_iter_mut()
        .expect("facet components are dense");
    let Some((ids, geometry, metrics, coverage)) = chunks.next() else {
        return;
    };
    let mut coverage = MarkedColumn::new(coverage);
    assert!(
        chunks.next().is_none(),
        "dense-table invariant: facets live in one table"
    );
    assert_dense(ids, n);
    let cos_epsilon = params.metric.cos_epsilon();
    let input = DecompositionInput::new(
        &surface.mesh,
        geometry,
        metrics,
        &surface.topology,
        cos_epsilon,
    );
    let nv = surface.mesh.vertex_count();
    let mut vchunks = vertices
        .contiguous_iter_mut()
        .expect("vertex components are dense");
    let (vids, conformity) = vchunks.next().expect("one vertex table");
    let mut conformity = MarkedColumn::new(conformity);
    assert_dense(vids, nv);
    let start = Instant::now();
    if rebuild && edit.is_some() && state.greedy.is_some() {
        let edit = edit.take().expect("checked");
        let DecompositionState {
            greedy, entities, ..
        } = &mut *state;
        let greedy = greedy.as_mut().expect("checked");
        let outcome = pool.install(|| greedy.edit(&input, &edit));
        // Mirror what the removals and re-additions changed, despawn the removed generators'
        // entities, renumber the others' candidates and spawn the re-added ones.
        for &f in &outcome.change.facets {
            coverage.set(f as usize, Coverage(greedy.coverage()[f as usize]));
        }
        for &w in &outcome.change.vertices {
            conformity.set(w as usize, Conformity(greedy.vertex_energies()[w as usize]));
        }
        let mut renumbered = HashMap::with_capacity(entities.len());
        for (c, e) in entities.drain() {
            match outcome.remap.get(c as usize).copied() {
                Some(to) if to != u32::MAX => {
                    commands.entity(e).insert(Generator {
                        candidate: to,
                        facet: greedy.candidates().list[to as usize].facet,
                    });
                    renumbered.insert(to, e);
                }
                _ => commands.entity(e).despawn(),
            }
        }
        for &a in &outcome.readded {
            renumbered.insert(a, spawn_generator(&mut commands, greedy, a));
        }
        *entities = renumbered;
        generators_changed.write(GeneratorsChanged {
            added: outcome.readded,
            removed: outcome.removed,
        });
        coverage_changed.write(CoverageChanged {
            facets: outcome.change.facets,
        });
        conformity_changed.write(ConformityChanged {
            vertices: outcome.change.vertices,
        });
        state.edits += 1;
        sink.send(EngineEvent::PhaseStarted {
            phase: Phase::Decomposition,
            total: 0,
        });
    } else if rebuild {
        let removed: Vec<u32> = state.entities.keys().copied().collect();
        for (_, e) in state.entities.drain() {
            commands.entity(e).despawn();
        }
        if !removed.is_empty() {
            generators_changed.write(GeneratorsChanged {
                added: Vec::new(),
                removed,
            });
        }
        // The number of operators ahead is unknown.
        sink.send(EngineEvent::PhaseStarted {
            phase: Phase::Decomposition,
            total: 0,
        });
        let decomposition = params.decomposition;
        let greedy = pool.install(|| Greedy::new(&input, decomposition));
        // Mirror the starting state whole: coverage, conformity and one entity per generator.
        for (f, &v) in greedy.coverage().iter().enumerate() {
            coverage.set(f, Coverage(v));
        }
        for (w, &e) in greedy.vertex_energies().iter().enumerate() {
            conformity.set(w, Conformity(e));
        }
        let placed = greedy.generators();
        for &a in &placed {
            state
                .entities
                .insert(a, spawn_generator(&mut commands, &greedy, a));
        }
        if !placed.is_empty() {
            generators_changed.write(GeneratorsChanged {
                added: placed,
                removed: Vec::new(),
            });
            coverage_changed.write(CoverageChanged {
                facets: (0..n as u32).collect(),
            });
            conformity_changed.write(ConformityChanged {
                vertices: (0..nv as u32).collect(),
            });
        }
        state.greedy = Some(greedy);
    }
    let DecompositionState {
        greedy,
        entities,
        seconds,
        applied,
        ..
    } = &mut *state;
    let Some(greedy) = greedy.as_mut() else {
        return;
    };
    let alpha = params.decomposition.energy.alpha;
    // (After a cold rebuild the greedy has it already; after an edit it may not.)
    if greedy.params().energy.alpha != alpha {
        // The metric and the candidates do not depend on α: re-key and resume.
        sink.send(EngineEvent::PhaseStarted {
            phase: Phase::Decomposition,
            total: 0,
        });
        pool.install(|| greedy.set_alpha(&input, alpha));
    }
    if greedy.converged() {
        return;
    }
    // Stepped in slices so that progress reaches the host during a long run; the result does not
    // depend on how the budget is sliced.
    let mut outcome = StepOutcome::default();
    while outcome.applied < budget.0 && !greedy.converged() && !cancel.is_cancelled() {
        let slice = PROGRESS_SLICE.min(budget.0 - outcome.applied);
        let part = pool.install(|| greedy.step(&input, slice));
        outcome.applied += part.applied;
        outcome.changes.extend(part.changes);
        let c = greedy.counts();
        sink.send(EngineEvent::Progress {
            phase: Phase::Decomposition,
            done: c.add + c.delete + c.relocate,
        });
    }
    *applied += outcome.applied;
    if outcome.applied > 0 {
        sink.send(EngineEvent::OperatorsApplied {
            applied: outcome.applied,
            energy: greedy.energy(),
        });
    }
    let converged = greedy.converged();
    let (coverage_now, energies) = (greedy.coverage(), greedy.vertex_energies());

    let mut added = Vec::new();
    let mut removed = Vec::new();

    for change in &outcome.changes {
        for &f in &change.facets {
            coverage.set(f as usize, Coverage(coverage_now[f as usize]));
        }
        for &w in &change.vertices {
            conformity.set(w as usize, Conformity(energies[w as usize]));
        }
        if let Some(r) = change.removed {
            if let Some(e) = entities.remove(&r) {
                commands.entity(e).despawn();
            }
            removed.push(r);
        }
        if let Some(a) = change.added {
            entities.insert(a, spawn_generator(&mut commands, greedy, a));
            added.push(a);
        }
    }
    if !added.is_empty() || !removed.is_empty() {
        generators_changed.write(GeneratorsChanged { added, removed });
        let facets = sorted_union(outcome.changes.iter().map(|c| &c.facets[..]));
        let vertices = sorted_union(outcome.changes.iter().map(|c| &c.vertices[..]));
        coverage_changed.write(CoverageChanged { facets });
        conformity_changed.write(ConformityChanged { vertices });
    }
    *seconds += start.elapsed().as_secs_f64();
    if converged {
        let seconds = *seconds;
        sink.send(EngineEvent::PhaseFinished {
            phase: Phase::Decomposition,
            seconds,
        });
    }
}

/// Spawns the [`Generator`] entity of placed candidate `a`.
fn spawn_generator(commands: &mut Commands, greedy: &Greedy, a: u32) -> Entity {
    let facet = greedy.candidates().list[a as usize].facet;
    commands
        .spawn(Generator {
            candidate: a,
            facet,
        })
        .id()
}

/// The sorted union of id lists, without repeats.
fn sorted_union<'a>(lists: impl Iterator<Item = &'a [u32]>) -> Vec<u32> {
    let mut all: Vec<u32> = lists.flatten().copied().collect();
    all.sort_unstable();
    all.dedup();
    all
}
