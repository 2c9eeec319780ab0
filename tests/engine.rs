//! The engine: a Session's World mirrors the decomposition, and a host World keeps its own data.

use bevy_ecs::message::Messages;
use rectmesh::components::{Coverage, FacetId};
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh_systems::{CoverageChanged, DecompositionBudget, Generator, Params, Session};

#[test]
fn session_mirrors_generators_and_coverage_in_the_world() {
    let mesh = generate(
        Shape::Torus,
        &ShapeParams {
            resolution: 16,
            jitter: 0.2,
            seed: 5,
        },
    );
    let mut session = Session::new(mesh.clone(), Params::default()).unwrap();
    session.world_mut().insert_resource(DecompositionBudget(3));
    assert!(!session.step());
    // After three additions from nothing, the coverage message names exactly the covered facets.
    let covered: Vec<u32> = {
        let greedy = session.decomposition().greedy.as_ref().unwrap();
        assert_eq!(greedy.log().len(), 3);
        (0..mesh.facet_count() as u32)
            .filter(|&f| greedy.coverage()[f as usize] > 0)
            .collect()
    };
    let messages = session.world().resource::<Messages<CoverageChanged>>();
    let named: Vec<u32> = messages
        .get_cursor()
        .read(messages)
        .flat_map(|m| m.facets.iter().copied())
        .collect();
    assert_eq!(named, covered);
    let mut runs = 0;
    while !session.step() {
        runs += 1;
        assert!(runs < 100_000);
    }
    assert!(
        runs > 1,
        "a budget of 3 operators needs several schedule runs"
    );
    let greedy = session
        .decomposition()
        .greedy
        .clone()
        .expect("decomposition ran");
    let world = session.world_mut();
    let mut gens: Vec<u32> = world
        .query::<&Generator>()
        .iter(world)
        .map(|g| g.candidate)
        .collect();
    gens.sort_unstable();
    assert_eq!(gens, greedy.generators(), "one entity per placed generator");
    let mut q = world.query::<(&FacetId, &Coverage)>();
    for (id, c) in q.iter(world) {
        assert_eq!(c.0, greedy.coverage()[id.0 as usize], "facet {}", id.0);
    }
    // The same result in one schedule run with an unlimited budget.
    let mut once = Session::new(mesh, Params::default()).unwrap();
    once.run();
    let other = once.decomposition().greedy.as_ref().unwrap();
    assert_eq!(other.generators(), greedy.generators());
    assert_eq!(other.log(), greedy.log());
}
