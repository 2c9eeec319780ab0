//! The meshing stage as systems: partition, extraction and short-edge collapse (paper §5).
//!
//! [`meshing_system`] collects [`GeneratorsChanged`] while the decomposition runs and, once it has
//! converged with a changed generator set (or [`MeshingState::stale`] was set by a parameter edit),
//! floods the partition from the generators, writes each facet's [`Region`] component, extracts the
//! polygon mesh and collapses its short edges. It then writes [`RegionsChanged`] and sends
//! [`EngineEvent::PhaseFinished`] for [`Phase::Meshing`]. The previous result stays in
//! [`MeshingState::meshing`] until the new one replaces it.
//!
//! After a β edit ([`BetaChanged`]) only the collapse re-runs, on the kept partition and extraction
//! ([`MeshingState::collapses`] counts these). After a change of the generator set or a vertex
//! edit ([`MeshEdited`]) only the affected regions are re-partitioned
//! ([`rectmesh::meshing::remesh_after_change`], decision 0016): the regions of the generators
//! that were added, removed or whose metric changed, those holding an edited facet, and their
//! neighbours are flooded again with the other regions as walls, only the regions whose facets
//! changed are walked again by the extraction (whose result equals a whole extraction), and only
//! the changed regions and their neighbours are refined ([`MeshingState::local_partitions`] counts these, and
//! [`MeshingState::local`] says what the latest one did). Regions away from the change keep
//! their facets, generator and seed. The first meshing, a new surface ([`SurfaceChanged`]), an ε
//! edit ([`EpsilonChanged`]), a change of the partition or refinement parameters, or a zone over
//! half the surface run the whole stage, which equals a fresh run on the same generators.
//! [`EngineEvent::ResultReady`] follows every new result.

use bevy_ecs::prelude::*;
use rectmesh::components::{FacetGeometry, FacetId};
use rectmesh::decomposition::DecompositionInput;
use rectmesh::meshing::partition::PartitionChange;
use rectmesh::meshing::{
    LocalRemesh, Meshing, MeshingParams, mesh, recollapse, remesh_after_change,
};
use rectmesh::metric::FacetMetric;
use std::time::Instant;

use crate::decomposition::DecompositionState;
use crate::events::{EngineEvent, EventSink, Phase};
use crate::messages::{
    BetaChanged, EpsilonChanged, GeneratorsChanged, MeshEdited, RegionsChanged, SurfaceChanged,
};
use crate::params::{EnginePool, Params, Remeshing, Stage};
use crate::world::{MarkedColumn, Surface, assert_dense};

/// The partition region of a facet (`u32::MAX` before the first partition).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Component)]
pub struct Region(pub u32);

impl Default for Region {
    fn default() -> Self {
        Region(u32::MAX)
    }
}

/// The meshing result and whether it is stale.
#[derive(Debug, Default, Resource)]
pub struct MeshingState {
    /// The latest complete result.
    pub meshing: Option<Meshing>,
    /// The generator set changed (or a parameter did) since [`MeshingState::meshing`] was made.
    pub stale: bool,
    /// Wall time of the latest meshing, seconds.
    pub seconds: f64,
    /// β changed since [`MeshingState::meshing`] was made: only its collapse is out of date.
    pub recollapse: bool,
    /// E = E_v + α·E_f of the generator set [`MeshingState::meshing`] was made from.
    pub energy: f64,
    /// The number of generators it was made from.
    pub generators: usize,
    /// Full meshing runs (partition, extraction and collapse) so far.
    pub partitions: usize,
    /// Collapse-only runs (after a β edit) so far.
    pub collapses: usize,
    /// Of [`MeshingState::partitions`], those that re-partitioned only the affected regions.
    pub local_partitions: usize,
    /// What the latest local re-partition did (`None` when the latest ran whole).
    pub local: Option<LocalRemesh>,
    /// What [`MeshingState::meshing`] was made from, for the next local re-partition.
    basis: Option<Basis>,
    /// Facets whose geometry changed since [`MeshingState::meshing`] was made.
    edited: Vec<u32>,
    /// The next meshing must run whole (a new surface or a new ε).
    whole: bool,
}

/// What a result was made from: the placed generators and the metric of every generator the
/// partition used (placed or orphan seed), sorted by facet; and the parameters.
#[derive(Debug)]
struct Basis {
    placed: Vec<u32>,
    metrics: Vec<(u32, FacetMetric)>,
    params: MeshingParams,
}

impl Basis {
    fn new(
        meshing: &Meshing,
        placed: &[u32],
        metrics: &[FacetMetric],
        params: MeshingParams,
    ) -> Self {
        let mut facets: Vec<u32> = placed
            .iter()
            .chain(&meshing.partition.region_generator)
            .copied()
            .collect();
        facets.sort_unstable();
        facets.dedup();
        Basis {
            placed: placed.to_vec(),
            metrics: facets.iter().map(|&g| (g, metrics[g as usize])).collect(),
            params,
        }
    }

    /// The generators added or removed since, and those whose metric changed.
    fn changed(&self, placed: &[u32], metrics: &[FacetMetric]) -> Vec<u32> {
        let mut out: Vec<u32> = placed
            .iter()
            .filter(|g| self.placed.binary_search(g).is_err())
            .chain(
                self.placed
                    .iter()
                    .filter(|g| placed.binary_search(g).is_err()),
            )
            .copied()
            .collect();
        out.extend(
            self.metrics
                .iter()
                .filter(|(g, m)| metrics.get(*g as usize) != Some(m))
                .map(|e| e.0),
        );
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Whether a result made with `params` could differ from this one by more than β.
    fn same_params(&self, params: &MeshingParams) -> bool {
        self.params.partition == params.partition && self.params.refine == params.refine
    }
}

impl MeshingState {
    /// Whether an up-to-date result exists.
    pub fn is_done(&self) -> bool {
        self.meshing.is_some() && !self.stale && !self.recollapse
    }
}

/// Re-meshes after the decomposition converged with a changed generator set.
#[allow(clippy::too_many_arguments)]
pub fn meshing_system(
    mut generators_changed: MessageReader<GeneratorsChanged>,
    mut beta_changed: MessageReader<BetaChanged>,
    mut mesh_edited: MessageReader<MeshEdited>,
    mut surface_changed: MessageReader<SurfaceChanged>,
    mut epsilon_changed: MessageReader<EpsilonChanged>,
    surface: Option<Res<Surface>>,
    params: Res<Params>,
    pool: Res<EnginePool>,
    sink: Res<EventSink>,
    decomposition: Res<DecompositionState>,
    mut state: ResMut<MeshingState>,
    mut facets: Query<(&FacetId, &FacetGeometry, &FacetMetric, &mut Region)>,
    mut regions_changed: MessageWriter<RegionsChanged>,
) {
    if !generators_changed.is_empty() {
        state.stale = true;
    }
    generators_changed.clear();
    if !beta_changed.is_empty() {
        state.recollapse = true;
    }
    beta_changed.clear();
    for edit in mesh_edited.read() {
        state.stale = true;
        state.edited.extend(edit.facets.iter().map(|e| e.0));
        // Kept at most as long as the facet list while edits pile up before the next meshing.
        state.edited.sort_unstable();
        state.edited.dedup();
    }
    if !surface_changed.is_empty() || !epsilon_changed.is_empty() {
        state.whole = true;
    }
    surface_changed.clear();
    epsilon_changed.clear();
    if params.until < Stage::Partition || !decomposition.converged() {
        return;
    }
    if state.meshing.is_some() && !state.stale && !state.recollapse {
        return;
    }
    let (Some(surface), Some(greedy)) = (surface, decomposition.greedy.as_ref()) else {
        return;
    };
    let n = surface.mesh.facet_count();
    let mut chunks = facets
        .contiguous_iter_mut()
        .expect("facet components are dense");
    let Some((ids, geometry, metrics, region)) = chunks.next() else {
        return;
    };
    let mut region = MarkedColumn::new(region);
    assert_dense(ids, n);
    sink.send(EngineEvent::PhaseStarted {
        phase: Phase::Meshing,
        total: 0,
    });
    let start = Instant::now();
    let input = DecompositionInput::new(
        &surface.mesh,
        geometry,
        metrics,
        &surface.topology,
        params.metric.cos_epsilon(),
    );
    let mut meshing_params = params.meshing;
    if params.until < Stage::Mesh {
        meshing_params.beta = 0.0;
    }
    let state = &mut *state;
    if !state.stale
        && let Some(meshing) = state.meshing.as_mut()
    {
        // Only β changed: the partition and the extraction do not depend on it.
        pool.install(|| recollapse(&input, meshing, meshing_params.beta));
        state.recollapse = false;
        state.collapses += 1;
        state.seconds = start.elapsed().as_secs_f64();
        let polygons = meshing.mesh.polygons.len();
        sink.send(EngineEvent::PhaseFinished {
            phase: Phase::Meshing,
            seconds: state.seconds,
        });
        sink.send(EngineEvent::ResultReady { polygons });
        return;
    }
    let mut generators: Vec<u32> = greedy.generator_facets();
    generators.sort_unstable();
    generators.dedup();
    let local = match (&state.meshing, &state.basis) {
        (Some(previous), Some(basis))
            if params.remeshing == Remeshing::Local
                && !state.whole
                && basis.same_params(&meshing_params) =>
        {
            let changed = basis.changed(&generators, metrics);
            let change = PartitionChange {
                generators: &changed,
                facets: &state.edited,
            };
            pool.install(|| {
                remesh_after_change(&input, previous, &generators, &change, &meshing_params)
            })
        }
        _ => None,
    };
    let result = match local {
        Some((result, stats)) => {
            state.local_partitions += 1;
            state.local = Some(stats);
            result
        }
        None => {
            state.local = None;
            pool.install(|| mesh(&input, &generators, &meshing_params))
        }
    };
    state.basis = Some(Basis::new(&result, &generators, metrics, meshing_params));
    state.edited.clear();
    state.whole = false;
    let mut changed = Vec::new();
    for (f, &r) in result.partition.region_of_facet.iter().enumerate() {
        if region.get(f).0 != r {
            region.set(f, Region(r));
            changed.push(f as u32);
        }
    }
    regions_changed.write(RegionsChanged { facets: changed });
    let polygons = result.mesh.polygons.len();
    state.meshing = Some(result);
    state.stale = false;
    state.recollapse = false;
    state.partitions += 1;
    state.energy = greedy.energy();
    state.generators = generators.len();
    state.seconds = start.elapsed().as_secs_f64();
    sink.send(EngineEvent::PhaseFinished {
        phase: Phase::Meshing,
        seconds: state.seconds,
    });
    sink.send(EngineEvent::ResultReady { polygons });
}
