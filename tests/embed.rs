//! Embedding: the engine's systems in a host World and Schedule that have their own data.

use bevy_ecs::prelude::*;
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh_systems::{
    DecompositionState, EnginePool, MeshingState, Params, RemeshSet, Session, add_systems,
    init_world, load_surface,
};

/// A host component the engine must not touch.
#[derive(Component, Clone, Copy, Debug, PartialEq)]
struct Particle {
    id: u32,
    mass: f64,
}

/// A host resource counting the host system's runs.
#[derive(Resource, Default, Debug)]
struct Ticks {
    before: usize,
    after: usize,
    particles_seen: usize,
}

fn host_before(mut ticks: ResMut<Ticks>, particles: Query<&Particle>) {
    ticks.before += 1;
    ticks.particles_seen = particles.iter().count();
}

fn host_after(mut ticks: ResMut<Ticks>) {
    ticks.after += 1;
}

/// The test surface: a jittered torus.
fn torus() -> rectmesh::TriMesh {
    generate(
        Shape::Torus,
        &ShapeParams {
            resolution: 14,
            jitter: 0.1,
            seed: 2,
        },
    )
}

fn done(world: &World) -> bool {
    world.resource::<DecompositionState>().converged() && world.resource::<MeshingState>().is_done()
}

/// Runs `schedule` with `budget` operators per run until the engine is done; returns the runs.
fn run_to_the_end(world: &mut World, schedule: &mut Schedule, budget: usize) -> usize {
    world.insert_resource(rectmesh_systems::DecompositionBudget(budget));
    let mut runs = 0;
    while !done(world) {
        schedule.run(world);
        runs += 1;
        assert!(runs < 10_000);
    }
    runs
}

#[test]
fn engine_systems_coexist_with_a_host() {
    let mesh = torus();
    let mut world = World::new();
    let particles: Vec<Particle> = (0..50)
        .map(|id| Particle {
            id,
            mass: 1.0 + id as f64,
        })
        .collect();
    let entities: Vec<Entity> = particles.iter().map(|&p| world.spawn(p).id()).collect();
    world.init_resource::<Ticks>();
    // The host sizes the engine's pool by inserting its own before `init_world`.
    world.insert_resource(EnginePool::with_threads(Some(1)));
    let params = Params {
        threads: Some(2),
        ..Params::default()
    };
    init_world(&mut world, params);
    load_surface(&mut world, mesh.clone());
    assert_eq!(
        world.resource::<EnginePool>().0.current_num_threads(),
        1,
        "the host's pool is kept"
    );

    let mut schedule = Schedule::default();
    add_systems(&mut schedule);
    schedule.add_systems((
        host_before.before(RemeshSet::Messages),
        host_after.after(RemeshSet::Meshing),
    ));
    let runs = run_to_the_end(&mut world, &mut schedule, 4);
    let log = world
        .resource::<DecompositionState>()
        .greedy
        .as_ref()
        .unwrap()
        .log()
        .len();
    assert!(
        runs > 2,
        "the budget spreads the work over several runs: {runs} runs, {log} operators"
    );
    let ticks = world.resource::<Ticks>();
    assert_eq!((ticks.before, ticks.after), (runs, runs));
    assert_eq!(ticks.particles_seen, particles.len());
    for (e, p) in entities.iter().zip(&particles) {
        assert_eq!(world.get::<Particle>(*e), Some(p), "host data untouched");
    }
    assert_eq!(
        world.query::<&Particle>().iter(&world).count(),
        particles.len()
    );

    // The same result as a Session on its own World.
    let mut session = Session::new(mesh, params).unwrap();
    assert!(session.run());
    let ours = world.resource::<MeshingState>().meshing.as_ref().unwrap();
    assert_eq!(ours.mesh, session.result().unwrap().mesh.clone());
    ours.mesh.validate().unwrap();
}

#[test]
fn params_threads_size_the_pool_when_the_host_brings_none() {
    let mut world = World::new();
    init_world(
        &mut world,
        Params {
            threads: Some(3),
            ..Params::default()
        },
    );
    assert_eq!(world.resource::<EnginePool>().0.current_num_threads(), 3);
}

/// What a host system after the decomposition saw in each run: the facets `Changed<Coverage>`
/// matched and the facets the run's `CoverageChanged` messages named.
#[derive(Resource, Default, Debug)]
struct CoverageWatch {
    runs: Vec<(Vec<u32>, Vec<u32>)>,
}

fn watch_coverage(
    mut watch: ResMut<CoverageWatch>,
    changed: Query<&rectmesh::components::FacetId, Changed<rectmesh::components::Coverage>>,
    mut messages: MessageReader<rectmesh_systems::messages::CoverageChanged>,
) {
    let mut seen: Vec<u32> = changed.iter().map(|f| f.0).collect();
    seen.sort_unstable();
    let mut named: Vec<u32> = messages.read().flat_map(|m| m.facets.clone()).collect();
    named.sort_unstable();
    named.dedup();
    watch.runs.push((seen, named));
}

/// A host's change detection sees exactly the rows the engine wrote: every facet a
/// `CoverageChanged` message names is `Changed<Coverage>` in that run, and an operator step marks
/// its own covering sets, not the whole column.
#[test]
fn change_detection_marks_only_the_written_rows() {
    let mesh = torus();
    let n = mesh.facet_count();
    let mut world = World::new();
    init_world(&mut world, Params::default());
    load_surface(&mut world, mesh);
    world.init_resource::<CoverageWatch>();
    let mut schedule = Schedule::default();
    add_systems(&mut schedule);
    schedule.add_systems(
        watch_coverage
            .after(RemeshSet::Decomposition)
            .before(RemeshSet::Meshing),
    );
    run_to_the_end(&mut world, &mut schedule, 1);
    let watch = world.resource::<CoverageWatch>();
    let mut partial = 0;
    for (run, (seen, named)) in watch.runs.iter().enumerate() {
        for f in named {
            assert!(
                seen.binary_search(f).is_ok(),
                "run {run}: facet {f} named but not Changed"
            );
        }
        partial += usize::from(!seen.is_empty() && seen.len() < n);
    }
    assert!(
        partial > 3,
        "single operators mark only their covering sets ({partial} of {} runs)",
        watch.runs.len()
    );
}
