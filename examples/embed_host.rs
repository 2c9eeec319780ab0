//! A host application that owns its World and Schedule and steps remeshing between its own systems.
//!
//! The host has its own entities (`Body`), a resource (`Frame`) and two systems, one before and one
//! after the engine's sets. It sizes the engine's thread pool by inserting an [`EnginePool`] before
//! [`init_world`], gives the greedy a budget of operators per frame, and drains the engine's events
//! from a channel after each frame. One surface per World: a host with several surfaces uses one
//! World (or one [`rectmesh_systems::Session`]) per surface.
//!
//! `cargo run --release --example embed_host`

use bevy_ecs::prelude::*;
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh_systems::{
    DecompositionBudget, DecompositionState, EngineEvent, EnginePool, EventSink, MeshingState,
    Params, RemeshSet, add_systems, init_world, load_surface,
};

/// The host's own data: a body falling under gravity.
#[derive(Component, Debug)]
struct Body {
    height: f64,
    speed: f64,
}

/// The host's frame counter.
#[derive(Resource, Default, Debug)]
struct Frame(usize);

fn physics(mut bodies: Query<&mut Body>) {
    for mut b in &mut bodies {
        b.speed -= 9.81 / 60.0;
        b.height = (b.height + b.speed / 60.0).max(0.0);
    }
}

fn count_frame(mut frame: ResMut<Frame>) {
    frame.0 += 1;
}

fn main() {
    let mut world = World::new();
    world.spawn_batch((0..3).map(|i| Body {
        height: 10.0 * (i + 1) as f64,
        speed: 0.0,
    }));
    world.init_resource::<Frame>();

    // The engine: one worker thread of ours, 32 greedy operators per frame, events to a channel.
    world.insert_resource(EnginePool::with_threads(Some(1)));
    init_world(&mut world, Params::default());
    world.insert_resource(DecompositionBudget(32));
    let (tx, rx) = crossbeam::channel::unbounded();
    world.insert_resource(EventSink(Some(tx)));
    let mesh = generate(
        Shape::Torus,
        &ShapeParams {
            resolution: 32,
            ..ShapeParams::default()
        },
    );
    let facets = mesh.facet_count();
    load_surface(&mut world, mesh);

    let mut schedule = Schedule::default();
    add_systems(&mut schedule);
    schedule.add_systems((
        physics.before(RemeshSet::Messages),
        count_frame.after(RemeshSet::Meshing),
    ));

    loop {
        schedule.run(&mut world);
        for event in rx.try_iter() {
            match event {
                EngineEvent::OperatorsApplied { applied, energy } => {
                    let frame = world.resource::<Frame>().0;
                    println!("frame {frame:3}: {applied:2} operators, E = {energy:.3}");
                }
                EngineEvent::ResultReady { polygons } => {
                    println!("result ready: {polygons} polygons from {facets} facets");
                }
                _ => {}
            }
        }
        if world.resource::<DecompositionState>().converged()
            && world.resource::<MeshingState>().is_done()
        {
            break;
        }
    }
    let heights: Vec<f64> = world
        .query::<&Body>()
        .iter(&world)
        .map(|b| b.height)
        .collect();
    println!(
        "{} frames; the host's bodies are at heights {heights:.2?}",
        world.resource::<Frame>().0
    );
}
