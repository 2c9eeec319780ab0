//! The metric stage as a system: computes every facet's [`FacetMetric`] when the surface or ε
//! changes, and after a vertex edit ([`MeshEdited`]) only the facets of the dirty set D_M
//! ([`metric_dirty_set`], `notes/algorithm.md` §7), each by the per-facet path
//! ([`compute_metrics_of`]), which equals the shared whole-mesh computation bit for bit.

use bevy_ecs::prelude::*;
use glam::DVec3;
use rectmesh::components::{FacetGeometry, FacetId};
use rectmesh::metric::{
    FacetMetric, MetricInput, MetricStats, compute_metrics, compute_metrics_of, metric_dirty_set,
    regions_meeting,
};
use std::time::Instant;

use crate::events::{EngineEvent, EventSink, Phase};
use crate::messages::{EpsilonChanged, MeshEdited, MetricsChanged, SurfaceChanged};
use crate::params::{EnginePool, Params};
use crate::world::{MarkedColumn, Surface, assert_dense};
use rectmesh::decomposition::SurfaceEdit;

/// What the last metric computation did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Resource)]
pub struct MetricReport {
    /// Counters of the last whole-mesh computation (an incremental run leaves them).
    pub stats: MetricStats,
    /// Wall time of the last run in seconds.
    pub seconds: f64,
    /// How many times the metric stage ran (whole or incremental).
    pub runs: usize,
    /// How many of those runs were incremental (after a vertex edit).
    pub incremental_runs: usize,
    /// Facets whose metric the last run computed (all of them for a whole run, |D_M| after an
    /// edit).
    pub recomputed: usize,
    /// |D_M| of the last incremental run: the conservative superset of `notes/algorithm.md` §7,
    /// which a region-membership check then narrows to [`MetricReport::recomputed`].
    pub dirty_set: usize,
    /// The fixed-point scale of the exact normal sums in the last run: it depends on the largest
    /// facet area, and an edit that changes it makes every metric stale (its rounding changes).
    pub fixed_point_scale: f64,
}

/// Reads [`SurfaceChanged`] and [`EpsilonChanged`] (whole recomputation) and [`MeshEdited`]
/// (recomputation of D_M only, or whole when the fixed-point scale moved); writes the facets'
/// [`FacetMetric`] components on the engine pool and then [`MetricsChanged`] naming the facets
/// recomputed (`None`: all).
#[allow(clippy::too_many_arguments)]
pub fn metric_system(
    mut surface_changed: MessageReader<SurfaceChanged>,
    mut epsilon_changed: MessageReader<EpsilonChanged>,
    mut mesh_edited: MessageReader<MeshEdited>,
    surface: Option<Res<Surface>>,
    params: Res<Params>,
    pool: Res<EnginePool>,
    sink: Res<EventSink>,
    mut facets: Query<(&FacetId, &FacetGeometry, &mut FacetMetric)>,
    mut report: ResMut<MetricReport>,
    mut changed: MessageWriter<MetricsChanged>,
) {
    let mut whole = !surface_changed.is_empty() || !epsilon_changed.is_empty();
    surface_changed.clear();
    epsilon_changed.clear();
    let mut edited: Vec<(u32, DVec3)> = Vec::new();
    let mut moved: Vec<(u32, DVec3)> = Vec::new();
    for m in mesh_edited.read() {
        edited.extend_from_slice(&m.facets);
        moved.extend_from_slice(&m.moved);
    }
    // The first old normal of a facet edited twice is the one before both edits (a stable sort
    // keeps message order), and so is the first old position of a vertex.
    edited.sort_by_key(|e| e.0);
    edited.dedup_by_key(|e| e.0);
    moved.sort_by_key(|e| e.0);
    moved.dedup_by_key(|e| e.0);
    if !whole && edited.is_empty() {
        return;
    }
    let Some(surface) = surface else { return };
    let n = surface.mesh.facet_count();
    let mut chunks = facets
        .contiguous_iter_mut()
        .expect("facet components are dense");
    let Some((ids, geometry, metrics)) = chunks.next() else {
        return;
    };
    let mut metrics = MarkedColumn::new(metrics);
    assert!(
        chunks.next().is_none(),
        "dense-table invariant: facets live in one table"
    );
    assert_dense(ids, n);
    let start = Instant::now();
    let input = MetricInput::new(
        &surface.mesh.positions,
        &surface.mesh.triangles,
        geometry,
        &surface.topology,
    );
    if report.runs == 0 || input.fixed_point_scale != report.fixed_point_scale {
        whole = true;
    }
    if !whole {
        // D_M from the normals before and after the edit, seeded by the edited facets and every
        // facet sharing a vertex with one.
        let new_normals: Vec<DVec3> = geometry.iter().map(|g| g.normal).collect();
        let mut old_normals = new_normals.clone();
        let mut seeds = Vec::new();
        for &(f, old) in &edited {
            old_normals[f as usize] = old;
            for &v in &surface.mesh.triangles[f as usize] {
                seeds.extend_from_slice(surface.topology.vertex_facets(v));
            }
        }
        seeds.sort_unstable();
        seeds.dedup();
        let epsilon = params.metric.epsilon_deg;
        let dirty = pool.install(|| {
            metric_dirty_set(
                &surface.topology,
                &[&old_normals, &new_normals],
                &seeds,
                epsilon,
            )
        });
        // Of D_M, only the facets whose region (old or new) holds an edited facet can change.
        let mut is_edited = vec![false; n];
        for &(f, _) in &edited {
            is_edited[f as usize] = true;
        }
        let candidates = dirty.len();
        let cos_epsilon = params.metric.cos_epsilon();
        let dirty = pool.install(|| {
            regions_meeting(
                &surface.topology,
                &old_normals,
                &new_normals,
                &is_edited,
                &dirty,
                cos_epsilon,
            )
        });
        sink.send(EngineEvent::PhaseStarted {
            phase: Phase::Metric,
            total: dirty.len(),
        });
        let fresh = pool.install(|| compute_metrics_of(&input, &params.metric, &dirty));
        let mut metric_changed = Vec::new();
        for (&f, m) in dirty.iter().zip(fresh) {
            if *metrics.get(f as usize) != m {
                metric_changed.push(f);
                metrics.set(f as usize, m);
            }
        }
        let seconds = start.elapsed().as_secs_f64();
        sink.send(EngineEvent::PhaseFinished {
            phase: Phase::Metric,
            seconds,
        });
        report.seconds = seconds;
        report.runs += 1;
        report.incremental_runs += 1;
        report.recomputed = dirty.len();
        report.dirty_set = candidates;
        changed.write(MetricsChanged {
            facets: Some(dirty),
            edit: Some(SurfaceEdit {
                geometry: edited.iter().map(|e| e.0).collect(),
                metrics: metric_changed,
                moved,
            }),
        });
        return;
    }
    sink.send(EngineEvent::PhaseStarted {
        phase: Phase::Metric,
        total: n,
    });
    let progress = |done: usize| {
        sink.send(EngineEvent::Progress {
            phase: Phase::Metric,
            done,
        })
    };
    let metrics: &mut [FacetMetric] = metrics.all_changed();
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
        incremental_runs: report.incremental_runs,
        recomputed: n,
        dirty_set: report.dirty_set,
        fixed_point_scale: input.fixed_point_scale,
    };
    changed.write(MetricsChanged {
        facets: None,
        edit: None,
    });
}
