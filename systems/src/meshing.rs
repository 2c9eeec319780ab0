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
//! ([`MeshingState::collapses`] counts these). Otherwise — after every other edit too — the
//! partition is recomputed over the whole surface (≈ N log N; the whole meshing stage takes
//! 0.4 s on amo's 180K facets), so it equals a fresh run on the same generators bit for bit;
//! re-flooding only the regions of changed generators (`notes/algorithm.md` §7) is not built
//! (decision 0013 says why and how it could be done exactly).
//! [`EngineEvent::ResultReady`] follows every new result.

use bevy_ecs::prelude::*;
use rectmesh::components::{FacetGeometry, FacetId};
use rectmesh::decomposition::DecompositionInput;
use rectmesh::meshing::{Meshing, mesh, recollapse};
use rectmesh::metric::FacetMetric;
use std::time::Instant;

use crate::decomposition::DecompositionState;
use crate::events::{EngineEvent, EventSink, Phase};
use crate::messages::{BetaChanged, GeneratorsChanged, RegionsChanged};
use crate::params::{EnginePool, Params, Stage};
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
    let generators: Vec<u32> = greedy.generator_facets();
    let result = pool.install(|| mesh(&input, &generators, &meshing_params));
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
