//! The greedy decomposition (paper §4): exact incremental energies, budget and thread independence,
//! the stopping rule, and known answers.

mod common;

use rectmesh::TriMesh;
use rectmesh::decomposition::blockset::MeshOrder;
use rectmesh::decomposition::candidates::{
    FloodScratch, covering_ranks, covering_set, v2_flood, vertex_cover_ranks,
};
use rectmesh::decomposition::{
    Candidates, DecompositionParams, EnergyParams, Greedy, Operator, SurfaceEdit,
    energy_from_scratch,
};
use rectmesh::shapes::{Shape, ShapeParams, generate};

use common::Prepared;

fn prepared(mesh: TriMesh, epsilon_deg: f64) -> Prepared {
    Prepared::new(mesh, epsilon_deg, 2)
}

fn shape(s: Shape, resolution: u32, jitter: f64) -> TriMesh {
    generate(
        s,
        &ShapeParams {
            resolution,
            jitter,
            seed: 3,
        },
    )
}

fn params(alpha: f64) -> DecompositionParams {
    DecompositionParams {
        energy: EnergyParams {
            alpha,
            ..EnergyParams::default()
        },
        ..Default::default()
    }
}

#[test]
fn box_gets_six_generators_and_a_partition() {
    for (resolution, jitter) in [(2, 0.0), (6, 0.0), (9, 0.3)] {
        let p = prepared(shape(Shape::Box, resolution, jitter), 15.0);
        let input = p.input();
        let mut g = Greedy::new(&input, params(0.5));
        g.run(&input);
        assert_eq!(g.generators().len(), 6, "resolution {resolution}");
        assert_eq!(g.coverage_energy(), 0);
        assert!(
            g.coverage().iter().all(|&v| v == 1),
            "no orphans, no overlaps"
        );
    }
}

#[test]
fn incremental_energy_equals_from_scratch() {
    for mesh in [
        shape(Shape::Torus, 20, 0.2),
        shape(Shape::CadPart, 8, 0.0),
        shape(Shape::Saddle, 16, 0.0),
    ] {
        let p = prepared(mesh, 15.0);
        let input = p.input();
        let mut g = Greedy::new(&input, params(0.5));
        let mut checks = 0;
        while !g.converged() {
            g.step(&input, 3);
            let (ev, ef) =
                energy_from_scratch(&input, g.candidates(), &g.params().energy, &g.generators());
            assert_eq!(g.coverage_energy(), ev, "E_v is exact");
            assert!(
                (g.conformity_energy() - ef).abs() <= 1e-9 * ef.abs().max(1.0),
                "E_f {} vs from scratch {ef}",
                g.conformity_energy()
            );
            checks += 1;
        }
        assert!(checks > 3);
    }
}

#[test]
fn result_does_not_depend_on_the_budget_or_threads() {
    let p = prepared(shape(Shape::Torus, 18, 0.3), 15.0);
    let input = p.input();
    let run = |budget: usize, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut g = Greedy::new(&input, params(0.5));
            while !g.converged() {
                g.step(&input, budget);
            }
            (g.generators(), g.log().to_vec())
        })
    };
    let reference = run(usize::MAX, 2);
    assert!(!reference.1.is_empty());
    assert_eq!(run(1, 2), reference, "budget 1");
    assert_eq!(run(7, 1), reference, "budget 7, one thread");
}

#[test]
fn every_applied_operator_lowers_the_energy_and_none_remains() {
    for mesh in [
        shape(Shape::Saddle, 10, 0.0),
        shape(Shape::Sphere, 3, 0.0),
        shape(Shape::CappedCylinder, 12, 0.0),
    ] {
        let p = prepared(mesh, 15.0);
        let input = p.input();
        let mut g = Greedy::new(&input, params(0.5));
        g.run(&input);
        let mut previous = f64::INFINITY;
        for entry in g.log() {
            assert!(entry.delta < 0.0, "{:?} raised E", entry.operator);
            let e = entry.coverage_energy as f64 + 0.5 * entry.conformity_energy;
            assert!(e < previous + 1e-9);
            previous = e;
        }
        let (op, cost) = g
            .best_operator_exhaustive(&input)
            .expect("some operator exists");
        let tau = 1e-9 * g.energy().max(1.0);
        assert!(cost >= -tau, "{op:?} would still lower E by {cost}");
    }
}

#[test]
fn first_operator_is_the_best_addition() {
    let p = prepared(shape(Shape::CadPart, 8, 0.2), 15.0);
    let input = p.input();
    // α = 0: the addition with the largest covering set.
    let mut g = Greedy::new(&input, params(0.0));
    g.step(&input, 1);
    let Operator::Add(first) = g.log()[0].operator else {
        panic!("first operator is an addition")
    };
    let largest = g
        .candidates()
        .list
        .iter()
        .map(|c| c.covering_size)
        .max()
        .unwrap();
    assert_eq!(g.candidates().list[first as usize].covering_size, largest);
    // α = 0.5: the addition with the lowest ΔE_v + α·ΔE_f from scratch.
    let mut g = Greedy::new(&input, params(0.5));
    let fresh = g.clone();
    g.step(&input, 1);
    let Operator::Add(first) = g.log()[0].operator else {
        panic!("first operator is an addition")
    };
    let mut scratch = FloodScratch::new(p.geometry.len(), p.mesh.positions.len());
    let order = MeshOrder::of(&input);
    let (mut best, mut best_cost) = (u32::MAX, f64::INFINITY);
    for c in 0..fresh.candidates().len() as u32 {
        let facet = fresh.candidates().list[c as usize].facet;
        let mut cov = Vec::new();
        covering_set(&input, &order, facet, &mut scratch, &mut cov);
        let (ev, ef) =
            energy_from_scratch(&input, fresh.candidates(), &fresh.params().energy, &[c]);
        let cost = ev as f64 - p.geometry.len() as f64 + 0.5 * ef;
        assert_eq!(
            ev as usize,
            p.geometry.len() - cov.len(),
            "one generator leaves the rest orphans"
        );
        if cost < best_cost {
            (best, best_cost) = (c, cost);
        }
    }
    assert!(
        (g.log()[0].delta - best_cost).abs() < 1e-9,
        "{} vs {best_cost}",
        g.log()[0].delta
    );
    assert_eq!(first, best);
}

/// Mean over placed generators' corners of the distance to the nearest corner vertex of another
/// generator, in units of the generator's mean half-axis ḡ: 0 when corners meet exactly.
fn corner_misalignment(p: &Prepared, g: &Greedy) -> f64 {
    let gens = g.generators();
    let facets: Vec<u32> = gens
        .iter()
        .map(|&c| g.candidates().list[c as usize].facet)
        .collect();
    let mut total = 0.0;
    let mut count = 0;
    for (i, &f) in facets.iter().enumerate() {
        let m = &p.metrics[f as usize];
        let gbar = 0.5 * (m.u.length() + m.v.length());
        for &cv in &m.corners {
            let a = p.mesh.positions[cv as usize];
            let nearest = facets
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .flat_map(|(_, &h)| p.metrics[h as usize].corners)
                .map(|w| a.distance(p.mesh.positions[w as usize]))
                .fold(f64::INFINITY, f64::min);
            if nearest.is_finite() {
                total += (nearest / gbar).min(2.0);
                count += 1;
            }
        }
    }
    total / count.max(1) as f64
}

/// Paper Fig. 6–7: with α = 0.5 the final placement has a lower conformity energy E_f (measured with
/// the same α-independent definition for both runs) and its metric corners lie closer to other
/// generators' corners ([`corner_misalignment`]) than with α = 0, which optimises coverage only.
#[test]
fn conformity_term_aligns_corners() {
    for (mesh, epsilon) in [
        (shape(Shape::Sphere, 8, 0.0), 15.0),
        (shape(Shape::Saddle, 16, 0.0), 10.0),
    ] {
        let p = prepared(mesh, epsilon);
        let input = p.input();
        let mut with = Greedy::new(&input, params(0.5));
        with.run(&input);
        let mut without = Greedy::new(&input, params(0.0));
        without.run(&input);
        // Both final states evaluated with the α = 0.5 energy's conformity term.
        let energy = EnergyParams::default();
        let (_, ef_with) =
            energy_from_scratch(&input, with.candidates(), &energy, &with.generators());
        let (_, ef_without) =
            energy_from_scratch(&input, without.candidates(), &energy, &without.generators());
        assert!(
            ef_with < ef_without,
            "E_f with α = 0.5: {ef_with}, with α = 0: {ef_without}"
        );
        let (a, b) = (
            corner_misalignment(&p, &with),
            corner_misalignment(&p, &without),
        );
        assert!(
            a < b,
            "corner misalignment with α = 0.5: {a}, with α = 0: {b}"
        );
    }
}

/// Every operator's evaluated cost equals the energy difference of the two generator sets computed
/// from scratch: additions, deletions and relocations, at several points of a run.
#[test]
fn evaluated_costs_equal_from_scratch_differences() {
    let p = prepared(shape(Shape::Torus, 16, 0.3), 15.0);
    let input = p.input();
    let mut g = Greedy::new(&input, params(0.5));
    let energy = EnergyParams::default();
    let mut scratch = FloodScratch::new(p.geometry.len(), p.mesh.positions.len());
    let mut checked = [0usize; 3];
    for _ in 0..4 {
        g.step(&input, 6);
        let gens = g.generators();
        let (ev0, ef0) = energy_from_scratch(&input, g.candidates(), &energy, &gens);
        let mut ops: Vec<Operator> = (0..g.candidates().len() as u32)
            .filter(|c| !gens.contains(c))
            .step_by(17)
            .map(Operator::Add)
            .collect();
        for &c in &gens {
            ops.push(Operator::Delete(c));
            ops.extend(
                g.relocation_targets(c)
                    .iter()
                    .filter(|t| !gens.contains(t))
                    .map(|&t| Operator::Relocate(c, t)),
            );
        }
        for op in ops {
            let mut after: Vec<u32> = gens.clone();
            match op {
                Operator::Add(o) => after.push(o),
                Operator::Delete(d) => after.retain(|&c| c != d),
                Operator::Relocate(r, t) => {
                    after.retain(|&c| c != r);
                    after.push(t);
                }
            }
            let (ev1, ef1) = energy_from_scratch(&input, g.candidates(), &energy, &after);
            let cost = g.evaluate(&input, op, &mut scratch);
            assert_eq!(cost.coverage, ev1 as i64 - ev0 as i64, "{op:?}: ΔE_v");
            assert!(
                (cost.conformity - (ef1 - ef0)).abs() < 1e-9 * ef0.max(1.0),
                "{op:?}: ΔE_f {} vs {}",
                cost.conformity,
                ef1 - ef0
            );
            checked[op_kind(op)] += 1;
        }
    }
    assert!(
        checked.iter().all(|&k| k > 0),
        "every kind was checked: {checked:?}"
    );
}

fn op_kind(op: Operator) -> usize {
    match op {
        Operator::Add(_) => 0,
        Operator::Delete(_) => 1,
        Operator::Relocate(..) => 2,
    }
}

/// The real meshes whose decomposition converges in well under a second in release: each ends
/// exactly at the energy its generator set has from scratch. (fandisk, the organic meshes and amo
/// take from seconds to far longer with eager re-costing; they are timed by `rectmesh-bench`.)
#[test]
fn real_meshes_converge() {
    for name in [
        "anchor.off",
        "cylinder.off",
        "couplingdown.off",
        "bunny.off",
    ] {
        let Some(path) = common::mesh_path(name) else {
            return;
        };
        let mesh = rectmesh::io::load(&path).unwrap().mesh;
        let p = prepared(mesh, 15.0);
        let input = p.input();
        let mut g = Greedy::new(&input, params(0.5));
        g.run(&input);
        assert!(g.converged() && !g.generators().is_empty(), "{name}");
        let (ev, ef) =
            energy_from_scratch(&input, g.candidates(), &g.params().energy, &g.generators());
        assert_eq!(ev, g.coverage_energy(), "{name}");
        assert!(
            (ef - g.conformity_energy()).abs() <= 1e-9 * ef.max(1.0),
            "{name}"
        );
        if name == "cylinder.off" {
            // A half cylinder at ε = 15°: six axis-parallel strips of 30° partition it exactly.
            assert_eq!(g.generators().len(), 6);
            assert_eq!(g.coverage_energy(), 0);
        }
    }
}

/// Lazy re-costing (lower bounds for dirty additions, exact costs when they reach the top) applies
/// the same operators as eager re-costing, bit for bit, with fewer exact evaluations; it does not
/// depend on the budget or the thread count either, and ends exactly locally optimal.
#[test]
fn lazy_recosting_equals_eager() {
    use rectmesh::decomposition::Recosting;
    let p = prepared(shape(Shape::Torus, 18, 0.3), 15.0);
    let input = p.input();
    let with = |recosting| DecompositionParams {
        recosting,
        ..params(0.5)
    };
    let run = |params: DecompositionParams, budget: usize, threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut g = Greedy::new(&input, params);
            while !g.converged() {
                g.step(&input, budget);
            }
            g
        })
    };
    let g = run(with(Recosting::Lazy), usize::MAX, 2);
    let eager = run(with(Recosting::Eager), usize::MAX, 2);
    assert_eq!(g.log(), eager.log());
    assert_eq!(g.generators(), eager.generators());
    assert!(g.log().len() > 10);
    assert!(
        g.recosted() < eager.recosted() && g.bounded() > 0 && eager.bounded() == 0,
        "exact evaluations: lazy {} (and {} bounds), eager {}",
        g.recosted(),
        g.bounded(),
        eager.recosted()
    );
    let other = run(with(Recosting::Lazy), 5, 1);
    assert_eq!(g.log(), other.log());
    let mut previous = f64::INFINITY;
    for entry in g.log() {
        let e = entry.coverage_energy as f64 + 0.5 * entry.conformity_energy;
        assert!(
            entry.delta < 0.0 && e < previous + 1e-9,
            "{:?}",
            entry.operator
        );
        previous = e;
    }
    assert_exact_and_locally_optimal(&g, &input);
}

/// The vertex index gives the dirty sets the BVH and prism path gives: the same operators applied,
/// and the same numbers of exact evaluations, bounds and deferred bounds (so the same operators
/// re-costed after every application), on a jittered torus, a CAD part, an open saddle and a
/// capped cylinder (whose long strips make index rows long enough for the scan to split the
/// candidates between two threads, where there are two).
#[test]
fn vertex_index_gives_the_bvh_dirty_sets() {
    let meshes = [
        shape(Shape::Torus, 18, 0.3),
        shape(Shape::CadPart, 6, 0.2),
        shape(Shape::Saddle, 14, 0.3),
        shape(Shape::CappedCylinder, 24, 0.2),
    ];
    for mesh in meshes {
        let p = prepared(mesh, 15.0);
        let input = p.input();
        let run = |index: bool| {
            let mut g = Greedy::new(&input, params(0.5));
            assert!(g.has_vertex_index(), "small sets fit the cache");
            if !index {
                g.drop_vertex_index();
            }
            g.run(&input);
            g
        };
        let (with, without) = (run(true), run(false));
        assert!(with.log().len() > 10);
        assert_eq!(with.log(), without.log());
        assert_eq!(with.generators(), without.generators());
        assert_eq!(
            (with.recosted(), with.bounded(), with.deferred()),
            (without.recosted(), without.bounded(), without.deferred())
        );
    }
}

/// Every lower bound the lazy mode would push for an addition is at most the addition's exact
/// cost, at every state of a run.
#[test]
fn addition_bounds_never_exceed_exact_costs() {
    let p = prepared(shape(Shape::Saddle, 14, 0.3), 15.0);
    let input = p.input();
    let mut g = Greedy::new(&input, params(0.5));
    let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
    let mut checked = 0;
    while !g.converged() {
        g.step(&input, 3);
        let generators = g.generators();
        for o in (0..g.candidates().len() as u32).filter(|o| generators.binary_search(o).is_err()) {
            let bound = g.add_bound(&input, o, &mut scratch);
            let exact = g
                .evaluate(&input, Operator::Add(o), &mut scratch)
                .total(0.5);
            assert!(bound <= exact, "add({o}): bound {bound} > exact {exact}");
            checked += 1;
        }
    }
    assert!(checked > 1000, "{checked}");
}

/// The queue's invariant at every state of lazy runs: each feasible operator has a current entry,
/// exact keys are the costs and the other keys (bounds, deferred bounds) at most the costs. Checks
/// too that deferred bounds were used, so that the check covers them.
#[test]
fn queue_keys_are_exact_or_lower_bounds_throughout() {
    for (mesh, epsilon) in [
        (shape(Shape::Saddle, 16, 0.3), 15.0),
        (shape(Shape::Torus, 14, 0.3), 10.0),
    ] {
        let p = prepared(mesh, epsilon);
        let input = p.input();
        let mut g = Greedy::new(&input, params(0.5));
        let mut states = 0;
        while !g.converged() {
            let violations = g.queue_violations(&input);
            assert!(
                violations.is_empty(),
                "{:?}",
                &violations[..violations.len().min(5)]
            );
            g.step(&input, 1);
            states += 1;
        }
        assert!(g.queue_violations(&input).is_empty());
        assert!(
            states > 10 && g.deferred() > 0,
            "{states} states, {} deferred",
            g.deferred()
        );
    }
}

/// Checks the tracked energies against a from-scratch evaluation and that no single operator
/// lowers E.
fn assert_exact_and_locally_optimal(
    g: &Greedy,
    input: &rectmesh::decomposition::DecompositionInput<'_>,
) {
    assert_energies_exact(g, input);
    assert!(g.converged());
    let tau = 1e-9 * g.energy().max(1.0);
    if let Some((op, cost)) = g.best_operator_exhaustive(input) {
        assert!(cost >= -tau, "{op:?} still lowers E by {cost}");
    }
}

/// Checks the tracked energies against a from-scratch evaluation of the generators.
fn assert_energies_exact(g: &Greedy, input: &rectmesh::decomposition::DecompositionInput<'_>) {
    let (ev, ef) = energy_from_scratch(input, g.candidates(), &g.params().energy, &g.generators());
    assert_eq!(g.coverage_energy(), ev, "E_v is exact");
    assert!(
        (g.conformity_energy() - ef).abs() <= 1e-9 * ef.abs().max(1.0),
        "E_f {} vs from scratch {ef}",
        g.conformity_energy()
    );
}

#[test]
fn set_alpha_and_warm_start_keep_the_invariants() {
    let p = prepared(shape(Shape::Torus, 18, 0.3), 15.0);
    let input = p.input();
    let mut g = Greedy::new(&input, params(0.5));
    g.run(&input);
    let before = g.log().len();
    g.set_alpha(&input, 3.0);
    assert!(!g.converged(), "a new α clears convergence");
    assert_eq!(g.params().energy.alpha, 3.0);
    g.run(&input);
    assert!(g.log().len() >= before, "the log is kept");
    assert_exact_and_locally_optimal(&g, &input);

    // A warm start from the generator facets reproduces the state's energies, then converges.
    let facets: Vec<u32> = g.generator_facets();
    let mut warm = Greedy::warm(&input, params(3.0), &facets);
    assert_eq!(warm.generators(), g.generators());
    assert_eq!(warm.coverage_energy(), g.coverage_energy());
    warm.run(&input);
    assert!(
        warm.log().is_empty(),
        "already locally optimal: nothing to apply"
    );
    assert_exact_and_locally_optimal(&warm, &input);

    // From another state (the α = 0.5 optimum seeding α = 3), the warm run still ends optimal.
    let mut cold = Greedy::new(&input, params(0.5));
    cold.run(&input);
    let facets: Vec<u32> = cold.generator_facets();
    let mut warm = Greedy::warm(&input, params(3.0), &facets);
    warm.run(&input);
    assert_exact_and_locally_optimal(&warm, &input);
}

/// The candidate ε-net keeps far fewer candidates on a smooth surface, maps every facet to a kept
/// candidate whose covering set holds it, still finds the box's six faces, and the greedy over it
/// keeps its invariants.
#[test]
fn candidate_net_decimates_and_keeps_the_invariants() {
    use rectmesh::decomposition::{CandidateSelection, Candidates};
    let net = CandidateSelection::Net {
        metric_tolerance: 0.2,
        normal_tolerance_deg: 5.0,
    };
    let p = prepared(shape(Shape::Ellipsoid, 32, 0.0), 25.0);
    let input = p.input();
    let all = Candidates::select(&input, CandidateSelection::All);
    let kept = Candidates::select(&input, net);
    assert!(
        2 * kept.len() < all.len(),
        "net {} vs all {}",
        kept.len(),
        all.len()
    );
    assert!(kept.list.windows(2).all(|w| w[0].facet < w[1].facet));
    assert_valid_candidates(&kept, &input, "net");
    let with_net = DecompositionParams {
        candidates: net,
        ..params(0.5)
    };
    let mut g = Greedy::new(&input, with_net);
    g.run(&input);
    assert_exact_and_locally_optimal(&g, &input);

    let b = prepared(shape(Shape::Box, 6, 0.2), 15.0);
    let input = b.input();
    let mut g = Greedy::new(&input, with_net);
    g.run(&input);
    assert_eq!(g.generators().len(), 6);
    assert_eq!(g.coverage_energy(), 0);
}

/// Decision 0020: with the metric stage's corner vertices deferred, the decomposition finds each
/// candidate's over its covering set, and the collapse each region generator's. They equal the
/// metric stage's own corners (the same C(g), the same total order), so a decomposition with
/// deferred corners places the same generators with the same energies, with every facet's
/// candidate and with an ε-net. The deferred metrics themselves are the full ones without corners.
#[test]
fn deferred_corner_vertices_give_the_same_decomposition() {
    use rectmesh::decomposition::{CandidateSelection, DecompositionInput, facet_corners};
    use rectmesh::epoch::EpochSet;
    use rectmesh::metric::{
        CornerVertices, FacetMetric, MetricParams, NO_CORNERS, compute_metrics,
    };
    let net = CandidateSelection::Net {
        metric_tolerance: 0.2,
        normal_tolerance_deg: 5.0,
    };
    for (mesh, selection) in [
        (shape(Shape::Torus, 14, 0.3), CandidateSelection::All),
        (shape(Shape::Ellipsoid, 12, 0.2), CandidateSelection::All),
        (shape(Shape::Ellipsoid, 20, 0.0), net),
    ] {
        let full = prepared(mesh, 15.0);
        let metric_params = MetricParams {
            epsilon_deg: 15.0,
            corner_vertices: CornerVertices::Deferred,
            ..MetricParams::default()
        };
        let mut deferred = vec![FacetMetric::default(); full.metrics.len()];
        compute_metrics(&full.metric_input(), &metric_params, &mut deferred, &|_| {});
        for (f, (d, m)) in deferred.iter().zip(&full.metrics).enumerate() {
            assert!(m.has_corners() && !d.has_corners(), "facet {f}");
            assert_eq!(
                *d,
                FacetMetric {
                    corners: NO_CORNERS,
                    ..*m
                },
                "facet {f}"
            );
        }
        let input = DecompositionInput::new(
            &full.mesh,
            &full.geometry,
            &deferred,
            &full.topology,
            full.cos_epsilon,
        );
        let (mut seen, mut stack) = (EpochSet::new(deferred.len()), Vec::new());
        for (f, m) in full.metrics.iter().enumerate() {
            let found = facet_corners(&input, f as u32, &mut seen, &mut stack);
            assert_eq!(found, m.corners, "facet {f}: corner vertices");
        }
        let with = DecompositionParams {
            candidates: selection,
            ..params(0.5)
        };
        let mut reference = Greedy::new(&full.input(), with);
        reference.run(&full.input());
        let mut g = Greedy::new(&input, with);
        g.run(&input);
        assert_eq!(g.generators(), reference.generators());
        assert_eq!(g.coverage_energy(), reference.coverage_energy());
        assert_eq!(
            g.conformity_energy().to_bits(),
            reference.conformity_energy().to_bits()
        );
        assert_energies_exact(&g, &input);
    }
}

/// The automatic selection: its covering-work estimate is within a factor 2 of Σ_f |C(f)|
/// measured by flooding every facet, it takes the ε-net (τ_m 0.5, τ_n ε/3) above its limit and
/// every facet below, and a greedy built with it reports the selection it built.
#[test]
fn automatic_selection_estimates_the_covering_work() {
    use rectmesh::decomposition::CandidateSelection;
    for (mesh, epsilon) in [
        (shape(Shape::Ellipsoid, 32, 0.0), 25.0),
        (shape(Shape::Torus, 24, 0.3), 15.0),
    ] {
        let p = prepared(mesh, epsilon);
        let input = p.input();
        let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
        let mut cov = Vec::new();
        let mut measured = 0usize;
        let order = MeshOrder::of(&input);
        for f in 0..input.geometry.len() as u32 {
            covering_set(&input, &order, f, &mut scratch, &mut cov);
            measured += cov.len();
        }
        let estimate = CandidateSelection::covering_work(&input);
        let ratio = estimate / measured as f64;
        assert!(
            (0.5..=2.0).contains(&ratio),
            "estimate {estimate} vs {measured}"
        );
        let auto = CandidateSelection::Auto;
        assert_eq!(
            auto.resolve_with_limit(&input, 0.5 * measured as f64),
            CandidateSelection::Net {
                metric_tolerance: CandidateSelection::AUTO_NET_METRIC_TOLERANCE,
                normal_tolerance_deg: input.cos_epsilon.acos().to_degrees() / 3.0,
            }
        );
        assert_eq!(
            auto.resolve_with_limit(&input, 4.0 * measured as f64),
            CandidateSelection::All
        );
        let net = CandidateSelection::Net {
            metric_tolerance: 0.1,
            normal_tolerance_deg: 1.0,
        };
        assert_eq!(
            net.resolve_with_limit(&input, 0.0),
            net,
            "only Auto is resolved"
        );
        let g = Greedy::new(&input, DecompositionParams::default());
        assert_eq!(g.params().candidates, CandidateSelection::All);
    }
}

/// C(g) by the definition, flooded over the facet ids: the component of g in
/// {h : n_h · n_g ≥ cos ε ∧ d∞(c(h), Γ_g) ≤ 1}, depth first through the edge neighbours in corner
/// order — the reference for the flood over the rank layout.
fn covering_set_by_id(input: &rectmesh::decomposition::DecompositionInput<'_>, g: u32) -> Vec<u32> {
    let m = &input.metrics[g as usize];
    let (u, v) = (m.u / m.u.length_squared(), m.v / m.v.length_squared());
    let linf = |p: glam::DVec3| (p - m.center).dot(u).abs().max((p - m.center).dot(v).abs());
    let ng = input.geometry[g as usize].normal;
    let mut seen = vec![false; input.geometry.len()];
    let (mut out, mut stack) = (Vec::new(), vec![g]);
    seen[g as usize] = true;
    while let Some(h) = stack.pop() {
        out.push(h);
        for &k in &input.topology.neighbors[h as usize] {
            if k == rectmesh::topology::NO_FACET || seen[k as usize] {
                continue;
            }
            let gk = &input.geometry[k as usize];
            if gk.normal.dot(ng) >= input.cos_epsilon && linf(gk.centroid) <= 1.0 {
                seen[k as usize] = true;
                stack.push(k);
            }
        }
    }
    out
}

/// The floods over the spatial rank layout find exactly the facets of the definition, also after the layout's geometry is refreshed for moved vertices (ranks kept).
#[test]
fn rank_layout_floods_equal_the_definition() {
    let before = prepared(shape(Shape::Torus, 14, 0.3), 15.0);
    let mut moved = before.mesh.clone();
    for p in moved.positions.iter_mut().step_by(7) {
        *p *= 1.03;
    }
    let after = prepared(moved, 15.0);
    let mut order = MeshOrder::of(&before.input());
    let mut scratch = FloodScratch::new(before.geometry.len(), before.mesh.positions.len());
    let mut cov = Vec::new();
    for (what, p) in [("before", &before), ("after", &after)] {
        let input = p.input();
        order.refresh(&input);
        let mut nontrivial = 0;
        for g in 0..input.geometry.len() as u32 {
            covering_set(&input, &order, g, &mut scratch, &mut cov);
            let mut expected = covering_set_by_id(&input, g);
            cov.sort_unstable();
            expected.sort_unstable();
            assert_eq!(cov, expected, "{what}: C({g})");
            nontrivial += usize::from(cov.len() > 3);
        }
        assert!(
            nontrivial > 0,
            "{what}: some covering sets span several facets"
        );
    }
}

/// The floods that accept whole patches find the covering sets of the definition, and the V₂
/// flood the same vertex set and extent as the facet-by-facet flood, on shapes with flat faces (whole patches everywhere), a jittered torus
/// before and after its geometry is refreshed, and fandisk.
#[test]
fn patch_flood_equals_the_facet_flood() {
    let mut cases = vec![
        ("box", prepared(shape(Shape::Box, 12, 0.0), 15.0)),
        ("cad part", prepared(shape(Shape::CadPart, 10, 0.2), 15.0)),
    ];
    let torus = shape(Shape::Torus, 14, 0.3);
    let mut moved = torus.clone();
    for p in moved.positions.iter_mut().step_by(5) {
        *p *= 1.02;
    }
    cases.push(("torus", prepared(torus, 15.0)));
    if let Some(path) = common::mesh_path("fandisk.off") {
        let mesh = rectmesh::io::load(&path).expect("fandisk loads").mesh;
        cases.push(("fandisk", prepared(mesh, 15.0)));
    }
    let moved = prepared(moved, 15.0);
    let mut torus_order = MeshOrder::of(&cases[2].1.input());
    torus_order.refresh(&moved.input());
    let mut checked = Vec::new();
    for (what, p) in cases
        .iter()
        .map(|(w, p)| (*w, p))
        .chain([("moved torus", &moved)])
    {
        let input = p.input();
        let order = if what == "moved torus" {
            torus_order.clone()
        } else {
            MeshOrder::of(&input)
        };
        let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
        let (mut cov, mut fast, mut slow) = (Vec::new(), Vec::new(), Vec::new());
        let stride = (input.geometry.len() / 1500).max(1);
        for g in (0..input.geometry.len() as u32).step_by(stride) {
            covering_set(&input, &order, g, &mut scratch, &mut cov);
            let mut expected = covering_set_by_id(&input, g);
            cov.sort_unstable();
            expected.sort_unstable();
            assert_eq!(cov, expected, "{what}: C({g})");
            covering_ranks(&input, &order, g, &mut scratch, &mut cov);
            scratch.track_extent();
            vertex_cover_ranks(&input, &order, g, &cov, &mut scratch, &mut fast);
            let fast_extent = scratch.take_extent();
            scratch.track_extent();
            v2_flood(&input, &order, g, &cov, &mut scratch, &mut slow, false);
            let slow_extent = scratch.take_extent();
            fast.sort_unstable();
            slow.sort_unstable();
            assert_eq!(fast, slow, "{what}: V₂ of facet {g}");
            assert_eq!(fast_extent, slow_extent, "{what}: extent of facet {g}");
        }
        checked.push(what);
    }
    assert!(checked.len() >= 4, "{checked:?}");
}

/// The [`SurfaceEdit`] between two preparations of the same topology: facets whose geometry or
/// metric differs, and the moved vertices' old positions.
fn edit_between(before: &Prepared, after: &Prepared) -> SurfaceEdit {
    let n = before.geometry.len() as u32;
    SurfaceEdit {
        geometry: (0..n)
            .filter(|&f| before.geometry[f as usize] != after.geometry[f as usize])
            .collect(),
        metrics: (0..n)
            .filter(|&f| before.metrics[f as usize] != after.metrics[f as usize])
            .collect(),
        moved: before
            .mesh
            .positions
            .iter()
            .zip(&after.mesh.positions)
            .enumerate()
            .filter(|(_, (a, b))| a != b)
            .map(|(v, (a, _))| (v as u32, *a))
            .collect(),
    }
}

/// After an edit the greedy's candidates are exactly those of a fresh start on the edited mesh,
/// its tracked energies those of its generators from scratch, and its next run ends locally
/// optimal; a small edit re-floods only part of the surface. Exercised with a bump of a few
/// vertices and with one vertex pulled far out (a spike), whose old position matters.
#[test]
fn an_edit_rebuilds_only_what_changed_and_keeps_the_invariants() {
    let before = prepared(shape(Shape::Torus, 20, 0.2), 15.0);
    let input = before.input();
    let mut g = Greedy::new(&input, params(0.5));
    g.run(&input);
    let n = before.geometry.len();
    let bump = |mesh: &TriMesh| {
        let mut mesh = mesh.clone();
        let centre = mesh.positions[0];
        for p in &mut mesh.positions {
            if p.distance(centre) < 0.3 {
                *p += (*p - centre).normalize_or_zero() * 0.02 + glam::DVec3::Z * 0.03;
            }
        }
        mesh
    };
    let spike = |mesh: &TriMesh| {
        let mut mesh = mesh.clone();
        let far = mesh.positions.len() / 2;
        mesh.positions[far] *= 1.6;
        mesh
    };
    let mut current = before;
    for (name, edit) in [
        ("bump", &bump as &dyn Fn(&TriMesh) -> TriMesh),
        ("spike", &spike),
    ] {
        let after = prepared(edit(&current.mesh), 15.0);
        let surface_edit = edit_between(&current, &after);
        assert!(!surface_edit.moved.is_empty());
        let input = after.input();
        let before_generators = g.generators().len();
        let outcome = g.edit(&input, &surface_edit);
        assert!(
            outcome.reflooded < n / 2,
            "{name}: {} of {n} facets re-flooded",
            outcome.reflooded
        );
        assert!(outcome.removed.len() <= before_generators);
        let fresh = Candidates::new(&input);
        let kept = g.candidates();
        assert_eq!(kept.list, fresh.list, "{name}: candidates");
        assert_eq!(
            kept.of_facet, fresh.of_facet,
            "{name}: candidate of each facet"
        );
        assert_eq!(kept.reach, fresh.reach, "{name}: reach");
        for (f, (a, b)) in kept.extent.iter().zip(&fresh.extent).enumerate() {
            assert_eq!(
                (a.min, a.max),
                (b.min, b.max),
                "{name}: extent of facet {f}"
            );
        }
        for (c, (a, b)) in kept.bounds.iter().zip(&fresh.bounds).enumerate() {
            assert_eq!((a.min, a.max), (b.min, b.max), "{name}: V₂ bounds of {c}");
        }
        assert_energies_exact(&g, &input);
        assert!(!g.converged());
        g.run(&input);
        assert_exact_and_locally_optimal(&g, &input);
        current = after;
    }
}

/// Asserts that `c` is a valid candidate set of `input`: every facet lies in C of its candidate,
/// every candidate represents its own facet, and sizes, V₂ bounds and reach are those of a flood
/// on `input`.
fn assert_valid_candidates(
    c: &Candidates,
    input: &rectmesh::decomposition::DecompositionInput<'_>,
    what: &str,
) {
    // One flood per candidate: its size, and that it holds every facet it represents.
    let mut represented = vec![Vec::new(); c.len()];
    for (f, &k) in c.of_facet.iter().enumerate() {
        represented[k as usize].push(f as u32);
    }
    let mut scratch = FloodScratch::new(input.geometry.len(), input.positions.len());
    let mut cov = Vec::new();
    let order = MeshOrder::of(input);
    for (i, cand) in c.list.iter().enumerate() {
        assert_eq!(
            c.of_facet[cand.facet as usize] as usize, i,
            "{what}: candidate {i} represents its facet"
        );
        covering_set(input, &order, cand.facet, &mut scratch, &mut cov);
        assert_eq!(
            cand.covering_size as usize,
            cov.len(),
            "{what}: |C| of candidate {i}"
        );
        for f in &represented[i] {
            assert!(
                cov.contains(f),
                "{what}: facet {f} outside C of its candidate"
            );
        }
    }
    let fresh_bounds = Candidates::new(input);
    for (i, cand) in c.list.iter().enumerate() {
        let j = fresh_bounds.of_facet[cand.facet as usize] as usize;
        if fresh_bounds.list[j].facet == cand.facet {
            let (a, b) = (c.bounds[i], fresh_bounds.bounds[j]);
            assert_eq!(
                (a.min, a.max),
                (b.min, b.max),
                "{what}: V₂ bounds of candidate {i}"
            );
            assert_eq!(
                c.reach[i], fresh_bounds.reach[j],
                "{what}: reach of candidate {i}"
            );
        }
    }
}

/// With a candidate ε-net an edit re-floods part of the surface only and leaves a valid net:
/// every facet in C of its candidate, the candidates of untouched facets unchanged, exact
/// energies, and a locally optimal state after the next run.
#[test]
fn an_edit_with_a_candidate_net_keeps_a_valid_net() {
    use rectmesh::decomposition::CandidateSelection;
    let net = DecompositionParams {
        candidates: CandidateSelection::Net {
            metric_tolerance: 0.2,
            normal_tolerance_deg: 5.0,
        },
        ..params(0.5)
    };
    let before = prepared(shape(Shape::Torus, 20, 0.2), 15.0);
    let input = before.input();
    let mut g = Greedy::new(&input, net);
    g.run(&input);
    let n = before.geometry.len();
    let old = g.candidates().clone();
    let mut mesh = before.mesh.clone();
    let centre = mesh.positions[0];
    for p in &mut mesh.positions {
        if p.distance(centre) < 0.3 {
            *p += glam::DVec3::Z * 0.03;
        }
    }
    let after = prepared(mesh, 15.0);
    let edit = edit_between(&before, &after);
    let input = after.input();
    let outcome = g.edit(&input, &edit);
    assert!(
        outcome.reflooded > 0 && outcome.reflooded < n / 2,
        "{} of {n} re-flooded",
        outcome.reflooded
    );
    assert_valid_candidates(g.candidates(), &input, "net after the edit");
    for (c, &to) in outcome.remap.iter().enumerate() {
        if to != u32::MAX {
            assert_eq!(
                g.candidates().list[to as usize],
                old.list[c],
                "kept candidate {c}"
            );
        }
    }
    assert!(outcome.remap.iter().filter(|&&to| to != u32::MAX).count() > old.len() / 2);
    assert_energies_exact(&g, &input);
    g.run(&input);
    assert_exact_and_locally_optimal(&g, &input);
}
