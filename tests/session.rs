//! Long-running sessions: parameter edits, events, cancellation, budgets and mesh edits.

mod common;

use glam::DVec3;
use rectmesh::TriMesh;
use rectmesh::components::{FacetGeometry, FacetId, VertexId};
use rectmesh::decomposition::{Candidates, DecompositionInput, EnergyParams, energy_from_scratch};
use rectmesh::metric::{FacetMetric, NO_CORNERS};
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh_systems::metric::MetricReport;
use rectmesh_systems::{
    Budget, EngineEvent, EventSink, Params, Phase, Region, Session, SessionError,
};
use std::time::Duration;

fn sphere(level: u32) -> TriMesh {
    generate(
        Shape::Sphere,
        &ShapeParams {
            resolution: level,
            jitter: 0.0,
            seed: 1,
        },
    )
}

fn torus() -> TriMesh {
    generate(
        Shape::Torus,
        &ShapeParams {
            resolution: 16,
            jitter: 0.2,
            seed: 5,
        },
    )
}

/// The Region component of every facet, by facet id.
fn regions(session: &mut Session) -> Vec<u32> {
    let world = session.world_mut();
    let mut q = world.query::<(&FacetId, &Region)>();
    let mut out: Vec<(u32, u32)> = q.iter(world).map(|(f, r)| (f.0, r.0)).collect();
    out.sort_unstable();
    out.into_iter().map(|e| e.1).collect()
}

fn metric_runs(session: &Session) -> usize {
    session.world().resource::<MetricReport>().runs
}

fn recosted(session: &Session) -> usize {
    session.decomposition().greedy.as_ref().unwrap().recosted()
}

/// The session's facet geometry, in id order.
fn geometry(session: &mut Session) -> Vec<FacetGeometry> {
    let world = session.world_mut();
    let mut rows: Vec<(u32, FacetGeometry)> = world
        .query::<(&FacetId, &FacetGeometry)>()
        .iter(world)
        .map(|(id, g)| (id.0, *g))
        .collect();
    rows.sort_by_key(|r| r.0);
    rows.into_iter().map(|r| r.1).collect()
}

/// Asserts that no single operator lowers the session's energy any more.
fn assert_locally_optimal(session: &mut Session) {
    let geometry = geometry(session);
    let metrics: Vec<FacetMetric> = session.metrics();
    let cos_epsilon = session.params().metric.cos_epsilon();
    let surface = session.surface();
    let input = DecompositionInput::new(
        &surface.mesh,
        &geometry,
        &metrics,
        &surface.topology,
        cos_epsilon,
    );
    let greedy = session.decomposition().greedy.as_ref().unwrap();
    assert!(greedy.converged());
    let tau = 1e-9 * greedy.energy().max(1.0);
    if let Some((op, cost)) = greedy.best_operator_exhaustive(&input) {
        assert!(cost >= -tau, "{op:?} still lowers E by {cost}");
    }
}

#[test]
fn set_beta_reruns_only_the_collapse() {
    let mut session = Session::new(torus(), Params::default()).unwrap();
    session.run();
    let before = session.meshing().meshing.clone().unwrap();
    let (runs, cost, log) = (
        metric_runs(&session),
        recosted(&session),
        session.decomposition().greedy.as_ref().unwrap().log().len(),
    );
    assert_eq!(session.meshing().partitions, 1);

    session.set_beta(1.5).unwrap();
    assert!(!session.is_done(), "a β edit leaves work to do");
    session.run();
    let after = session.meshing().meshing.clone().unwrap();
    assert_eq!(metric_runs(&session), runs, "no metric work");
    assert_eq!(recosted(&session), cost, "no greedy work");
    let greedy = session.decomposition().greedy.as_ref().unwrap();
    assert_eq!(greedy.log().len(), log);
    assert_eq!(session.meshing().partitions, 1, "no new partition");
    assert_eq!(session.meshing().collapses, 1);
    assert_eq!(after.partition, before.partition);
    assert_eq!(after.extraction, before.extraction);
    assert!(
        after.mesh.polygons.len() < before.mesh.polygons.len()
            || after.mesh.positions.len() < before.mesh.positions.len(),
        "a larger β collapses more: {} {} -> {} {}",
        before.mesh.polygons.len(),
        before.mesh.positions.len(),
        after.mesh.polygons.len(),
        after.mesh.positions.len()
    );
    after.mesh.validate().unwrap();

    // The same polygon mesh as a fresh run at that β.
    let mut params = Params::default();
    params.meshing.beta = 1.5;
    let mut fresh = Session::new(torus(), params).unwrap();
    fresh.run();
    assert_eq!(fresh.meshing().meshing.as_ref().unwrap().mesh, after.mesh);

    // Setting the same value again is free.
    session.set_beta(1.5).unwrap();
    assert!(session.is_done());
}

#[test]
fn set_alpha_recosts_without_metric_work() {
    let mut session = Session::new(torus(), Params::default()).unwrap();
    session.run();
    let (runs, cost) = (metric_runs(&session), recosted(&session));
    session.set_alpha(4.0).unwrap();
    session.run();
    assert_eq!(metric_runs(&session), runs, "the metric is not recomputed");
    assert!(recosted(&session) > cost, "the operators were re-keyed");
    let greedy = session.decomposition().greedy.as_ref().unwrap();
    assert_eq!(greedy.params().energy.alpha, 4.0);
    assert_locally_optimal(&mut session);
    session
        .meshing()
        .meshing
        .as_ref()
        .unwrap()
        .mesh
        .validate()
        .unwrap();
}

#[test]
fn set_epsilon_recomputes_like_a_fresh_session() {
    let mut session = Session::new(sphere(8), Params::default()).unwrap();
    session.run();
    let runs = metric_runs(&session);
    session.set_epsilon(25.0).unwrap();
    session.run();
    assert_eq!(metric_runs(&session), runs + 1);
    let mut params = Params::default();
    params.metric.epsilon_deg = 25.0;
    let mut fresh = Session::new(sphere(8), params).unwrap();
    fresh.run();
    assert_eq!(session.metrics(), fresh.metrics());
    let (a, b) = (
        session.decomposition().greedy.as_ref().unwrap(),
        fresh.decomposition().greedy.as_ref().unwrap(),
    );
    assert_eq!(a.generators(), b.generators(), "a cold rebuild");
    assert_eq!(
        session.meshing().meshing.as_ref().unwrap().mesh,
        fresh.meshing().meshing.as_ref().unwrap().mesh
    );
}

#[test]
fn bad_parameters_are_typed_errors_and_change_nothing() {
    let mut session = Session::new(sphere(4), Params::default()).unwrap();
    session.run();
    let params = *session.params();
    assert!(matches!(
        session.set_epsilon(90.0),
        Err(SessionError::InvalidEpsilon(_))
    ));
    assert!(matches!(
        session.set_alpha(f64::NAN),
        Err(SessionError::InvalidParameter { name: "alpha", .. })
    ));
    assert!(matches!(
        session.set_beta(-1.0),
        Err(SessionError::InvalidParameter { name: "beta", .. })
    ));
    assert_eq!(*session.params(), params);
    assert!(session.is_done());
}

/// The generators and the polygon mesh of a finished session.
fn outcome(session: &Session) -> (Vec<u32>, rectmesh::polymesh::PolyMesh) {
    let greedy = session.decomposition().greedy.as_ref().unwrap();
    (greedy.generators(), session.result().unwrap().mesh.clone())
}

#[test]
fn events_drain_from_another_thread() {
    let (tx, rx) = crossbeam::channel::unbounded();
    let listener = std::thread::spawn(move || rx.iter().collect::<Vec<EngineEvent>>());
    let mut session = Session::new(torus(), Params::default()).unwrap();
    session.world_mut().insert_resource(EventSink(Some(tx)));
    assert!(session.run());
    // Dropping the sink hangs the channel up, which ends the listener.
    session.world_mut().insert_resource(EventSink(None));
    let events = listener.join().unwrap();

    let greedy = session.decomposition().greedy.as_ref().unwrap();
    let applied: usize = events
        .iter()
        .filter_map(|e| match e {
            EngineEvent::OperatorsApplied { applied, .. } => Some(*applied),
            _ => None,
        })
        .sum();
    assert_eq!(applied, greedy.log().len());
    let last_energy = events.iter().rev().find_map(|e| match e {
        EngineEvent::OperatorsApplied { energy, .. } => Some(*energy),
        _ => None,
    });
    assert_eq!(last_energy, Some(greedy.energy()));
    let phases: Vec<(Phase, bool)> = events
        .iter()
        .filter_map(|e| match e {
            EngineEvent::PhaseStarted { phase, .. } => Some((*phase, true)),
            EngineEvent::PhaseFinished { phase, .. } => Some((*phase, false)),
            _ => None,
        })
        .collect();
    assert_eq!(
        phases,
        [
            (Phase::Metric, true),
            (Phase::Metric, false),
            (Phase::Decomposition, true),
            (Phase::Decomposition, false),
            (Phase::Meshing, true),
            (Phase::Meshing, false),
        ]
    );
    assert_eq!(
        events.last(),
        Some(&EngineEvent::ResultReady {
            polygons: session.result().unwrap().mesh.polygons.len()
        })
    );
}

#[test]
fn budgets_report_and_do_not_change_the_result() {
    let mut reference = Session::new(sphere(10), Params::default()).unwrap();
    assert!(reference.run());
    let expected = outcome(&reference);

    let mut session = Session::new(sphere(10), Params::default()).unwrap();
    assert!(session.result().is_none());
    let first = session.step_with(Budget::Operators(5));
    assert_eq!(first.applied, 5);
    assert_eq!(first.phase, Phase::Decomposition);
    assert!(!first.done && !first.cancelled);
    let energy = first.energy.unwrap();
    let second = session.step_with(Budget::Operators(7));
    assert_eq!(second.applied, 7);
    assert!(second.energy.unwrap() < energy, "each operator lowers E");
    let mut applied = first.applied + second.applied;
    let mut steps = 0;
    loop {
        let r = session.step_with(Budget::Time(Duration::ZERO));
        applied += r.applied;
        steps += 1;
        assert!(steps < 10_000);
        if r.done {
            assert_eq!(r.phase, Phase::Meshing);
            break;
        }
    }
    assert!(
        steps > 1,
        "a zero time budget still makes progress, one slice a time"
    );
    assert_eq!(
        applied,
        session.decomposition().greedy.as_ref().unwrap().log().len()
    );
    assert_eq!(outcome(&session), expected);
    let result = session.result().unwrap();
    assert!(result.up_to_date);
    assert_eq!(
        result.energy,
        session.decomposition().greedy.as_ref().unwrap().energy()
    );
}

#[test]
fn cancelling_leaves_a_session_that_reaches_the_same_result() {
    let mut reference = Session::new(sphere(12), Params::default()).unwrap();
    assert!(reference.run());
    let expected = outcome(&reference);

    // A request made before a run stops it at the first slice boundary.
    let mut session = Session::new(sphere(12), Params::default()).unwrap();
    let handle = session.cancel_handle();
    session.step_with(Budget::Operators(3));
    handle.cancel();
    assert!(!session.run(), "cancelled");
    assert!(!handle.is_cancelled(), "the request is consumed");
    assert!(session.result().is_none());
    assert!(session.run());
    assert_eq!(outcome(&session), expected);

    // A request from another thread, while the greedy runs in one long schedule run.
    let (tx, rx) = crossbeam::channel::unbounded();
    let mut session = Session::new(sphere(12), Params::default()).unwrap();
    session.world_mut().insert_resource(EventSink(Some(tx)));
    let handle = session.cancel_handle();
    let canceller = std::thread::spawn(move || {
        for e in rx {
            // Sent before the greedy is built, which takes longer than this thread's reaction.
            if matches!(
                e,
                EngineEvent::PhaseStarted {
                    phase: Phase::Decomposition,
                    ..
                }
            ) {
                handle.cancel();
                break;
            }
        }
    });
    let finished = session.run();
    canceller.join().unwrap();
    session.world_mut().insert_resource(EventSink(None));
    let ops = session.decomposition().greedy.as_ref().unwrap().log().len();
    assert!(
        !finished,
        "the request stops the run before convergence ({ops} operators)"
    );
    assert!(!session.decomposition().converged());
    assert!(session.run());
    assert_eq!(outcome(&session), expected);
}

#[test]
fn a_local_edit_recomputes_few_metrics_exactly() {
    let mut session = Session::new(sphere(12), Params::default()).unwrap();
    assert!(session.run());
    let n = session.surface().mesh.facet_count();
    let before = session.result().unwrap().mesh.clone();
    let regions_before = regions(&mut session);
    let moves = common::edits::sphere_disc_moves(&session.surface().mesh);
    assert!(moves.len() > 3);
    let edited = session.move_vertices(&moves).unwrap();
    assert!(edited > 0);
    assert!(!session.is_done());
    // The previous result stays readable until the new one is complete.
    assert_eq!(session.result().unwrap().mesh, &before);
    assert!(!session.result().unwrap().up_to_date);
    assert!(session.run());

    let edited_mesh = session.surface().mesh.clone();
    let reference = common::Prepared::new(edited_mesh.clone(), 15.0, 1);
    assert_eq!(
        geometry(&mut session),
        reference.geometry,
        "geometry of a fresh load"
    );
    let metrics = session.metrics();
    assert_eq!(metrics.len(), n);
    // The engine defers the corner vertices to the decomposition (decision 0020).
    for (f, (m, r)) in metrics.iter().zip(&reference.metrics).enumerate() {
        let r = FacetMetric {
            corners: NO_CORNERS,
            ..*r
        };
        assert_eq!(*m, r, "facet {f}");
    }
    let report = *session.world().resource::<MetricReport>();
    assert_eq!(report.incremental_runs, 1);
    assert!(report.recomputed > 0);
    assert!(report.dirty_set >= report.recomputed, "D_M is a superset");
    assert!(
        report.recomputed * 10 < n,
        "{} of {n} facets recomputed",
        report.recomputed
    );
    // The greedy took the edit incrementally: its candidates are those of a fresh start, and its
    // tracked energies those of its generators evaluated from scratch.
    assert_eq!(session.decomposition().edits, 1);
    {
        let input = reference.input();
        let greedy = session.decomposition().greedy.as_ref().unwrap();
        let fresh = Candidates::new(&input);
        let kept = greedy.candidates();
        assert_eq!(kept.list, fresh.list);
        assert_eq!(kept.of_facet, fresh.of_facet);
        assert_eq!(kept.reach, fresh.reach);
        for (c, (a, b)) in kept.bounds.iter().zip(&fresh.bounds).enumerate() {
            assert_eq!((a.min, a.max), (b.min, b.max), "V₂ bounds of candidate {c}");
        }
        let (ev, ef) =
            energy_from_scratch(&input, kept, &EnergyParams::default(), &greedy.generators());
        assert_eq!(greedy.coverage_energy(), ev);
        assert!((greedy.conformity_energy() - ef).abs() <= 1e-9 * ef.max(1.0));
    }
    assert_locally_optimal(&mut session);

    // The meshing re-partitioned only the regions near the edit.
    let meshing = session.meshing();
    assert_eq!((meshing.partitions, meshing.local_partitions), (2, 1));
    let zone_facets = meshing
        .local
        .as_ref()
        .expect("a local re-partition")
        .zone_facets;
    assert!(
        zone_facets > 0 && zone_facets * 4 < n,
        "{zone_facets} of {n} facets re-flooded"
    );
    // It walked again only the regions whose facets changed, and got a whole extraction's result
    // on the edited surface.
    {
        let input = reference.input();
        let m = meshing.meshing.as_ref().unwrap();
        let whole = rectmesh::meshing::extract::extract(
            input.positions,
            input.triangles,
            input.topology,
            &m.partition,
        );
        assert_eq!(m.extraction, whole, "the extraction after the edit");
    }
    // A host sees the facets' Region components change near the edit only (kept regions keep
    // their ids; a whole re-meshing renumbers every region after the first changed generator).
    let regions_after = regions(&mut session);
    let moved = regions_before
        .iter()
        .zip(&regions_after)
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        moved > 0 && moved * 4 < n,
        "{moved} of {n} facets changed region, {zone_facets} re-flooded"
    );
    let result = session.result().unwrap();
    assert!(result.up_to_date);
    result.mesh.validate().unwrap();
    let mut fresh = Session::new(edited_mesh, Params::default()).unwrap();
    assert!(fresh.run());
    let (e, e0) = (result.energy, fresh.result().unwrap().energy);
    assert!(
        (e - e0).abs() <= 0.05 * e0,
        "energy after the edit {e} vs a fresh run {e0}"
    );
}

#[test]
fn bad_edits_are_typed_errors_and_change_nothing() {
    let mut session = Session::new(sphere(4), Params::default()).unwrap();
    assert!(session.run());
    let mesh = session.surface().mesh.clone();
    let count = mesh.vertex_count();
    let ok = (VertexId(0), DVec3::new(0.0, 0.0, 1.1));
    assert!(matches!(
        session.move_vertices(&[ok, (VertexId(count as u32), DVec3::ZERO)]),
        Err(SessionError::VertexOutOfRange { .. })
    ));
    assert!(matches!(
        session.move_vertices(&[ok, (VertexId(1), DVec3::new(f64::NAN, 0.0, 0.0))]),
        Err(SessionError::NonFinitePosition { vertex: 1 })
    ));
    assert_eq!(session.surface().mesh.positions, mesh.positions);
    assert!(session.is_done());
    assert_eq!(session.move_vertices(&[]).unwrap(), 0);
    // Moving a vertex to where it is changes nothing.
    assert_eq!(
        session
            .move_vertices(&[(VertexId(2), mesh.positions[2])])
            .unwrap(),
        0
    );
    assert!(session.is_done());
}

/// With a candidate ε-net an edit is taken incrementally too (the freed facets go through the net
/// rule again), and the session still ends in a locally optimal state and a valid polygon mesh.
#[test]
fn an_edit_with_a_candidate_net_is_incremental() {
    let mut params = Params::default();
    params.decomposition.candidates = rectmesh::decomposition::CandidateSelection::Net {
        metric_tolerance: 0.2,
        normal_tolerance_deg: 5.0,
    };
    let mut session = Session::new(sphere(10), params).unwrap();
    assert!(session.run());
    let moves = common::edits::sphere_disc_moves(&session.surface().mesh);
    assert!(session.move_vertices(&moves).unwrap() > 0);
    assert!(session.run());
    assert_eq!(session.decomposition().edits, 1);
    assert_locally_optimal(&mut session);
    session.result().unwrap().mesh.validate().unwrap();
}

/// An edit and an α change made while the requested stages stop at the metric are not lost: when
/// the host asks for the whole method again, the greedy takes them (its candidates are those of a
/// fresh start on the edited mesh, its α the new one) and ends exact and locally optimal.
#[test]
fn changes_made_while_stopped_at_the_metric_are_taken_later() {
    use rectmesh_systems::Stage;
    let mut session = Session::new(sphere(12), Params::default()).unwrap();
    assert!(session.run());
    session.world_mut().resource_mut::<Params>().until = Stage::Metric;
    let moves = common::edits::sphere_disc_moves(&session.surface().mesh);
    session.move_vertices(&moves).unwrap();
    session.set_alpha(2.0).unwrap();
    assert!(session.run());
    assert_eq!(session.decomposition().edits, 0, "nothing taken yet");
    session.world_mut().resource_mut::<Params>().until = Stage::Mesh;
    assert!(session.run());
    assert_eq!(
        session.decomposition().edits,
        1,
        "the edit taken incrementally"
    );

    let reference = common::Prepared::new(session.surface().mesh.clone(), 15.0, 1);
    let input = reference.input();
    let greedy = session.decomposition().greedy.as_ref().unwrap();
    assert_eq!(greedy.params().energy.alpha, 2.0);
    let fresh = Candidates::new(&input);
    assert_eq!(greedy.candidates().list, fresh.list);
    assert_eq!(greedy.candidates().of_facet, fresh.of_facet);
    let (ev, ef) = energy_from_scratch(
        &input,
        greedy.candidates(),
        &greedy.params().energy,
        &greedy.generators(),
    );
    assert_eq!(greedy.coverage_energy(), ev);
    assert!((greedy.conformity_energy() - ef).abs() <= 1e-9 * ef.max(1.0));
    assert_locally_optimal(&mut session);
    assert!(session.result().unwrap().up_to_date);
}
