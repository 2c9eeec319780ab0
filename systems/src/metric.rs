//! The metric stage as a system: recomputes every facet's [`FacetMetric`] when the surface changes.

use bevy_ecs::prelude::*;
use rectmesh::components::{FacetGeometry, FacetId};
use rectmesh::metric::{FacetMetric, MetricInput, MetricStats, compute_metrics};
use std::time::Instant;

use crate::events::{EngineEvent, EventSink, Phase};
use crate::messages::{EpsilonChanged, MetricsChanged, SurfaceChanged};
use crate::params::{EnginePool, Params};
use crate::world::{Surface, assert_dense};

/// What the last metric computation did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Resource)]
pub struct MetricReport {
    /// Counters of the computation.
    pub stats: MetricStats,
    /// Wall time in seconds.
    pub seconds: f64,
    /// How many times the metric stage ran.
    pub runs: usize,
}

/// Reads [`SurfaceChanged`] and [`EpsilonChanged`]; computes the metric of every facet into the facets' [`FacetMetric`]
/// components on the engine pool; writes [`MetricsChanged`].
#[allow(clippy::too_many_arguments)]
pub fn metric_system(
    mut surface_changed: MessageReader<SurfaceChanged>,
    mut epsilon_changed: MessageReader<EpsilonChanged>,
    surface: Option<Res<Surface>>,
    params: Res<Params>,
    pool: Res<EnginePool>,
    sink: Res<EventSink>,
    mut facets: Query<(&FacetId, &FacetGeometry, &mut FacetMetric)>,
    mut report: ResMut<MetricReport>,
    mut changed: MessageWriter<MetricsChanged>,
) {
    let whole = !surface_changed.is_empty() || !epsilon_changed.is_empty();
    surface_changed.clear();
    epsilon_changed.clear();
    if !whole {
        return;
    }
    let Some(surface) = surface else { return };
    let n = surface.mesh.facet_count();
    let mut chunks = facets
        .contiguous_iter_mut()
        .expect("facet components are dense");
    let Some((ids, geometry, mut metrics)) = chunks.next() else {
        return;
    };
    assert!(
        chunks.next().is_none(),
        "dense-table invariant: facets live in one table"
    );
    assert_dense(ids, n);
    let start = Instant::now();
    sink.send(EngineEvent::PhaseStarted {
        phase: Phase::Metric,
        total: n,
    });
    let input = MetricInput::new(
        &surface.mesh.positions,
        &surface.mesh.triangles,
        geometry,
        &surface.topology,
    );
    let progress = |done: usize| {
        sink.send(EngineEvent::Progress {
            phase: Phase::Metric,
            done,
        })
    };
    let metrics: &mut [FacetMetric] = &mut metrics;
    let stats = pool.install(|| compute_metrics(&input, &params.metric, metrics, &progress));
    let seconds = start.elapsed().as_secs_f64();
    sink.send(EngineEvent::PhaseFinished {
        phase: Phase::Metric,
        seconds,
    });
    *report = MetricReport {
        stats,
        seconds,
        runs: report.runs + 1,
    };
    changed.write(MetricsChanged { facets: None });
}
