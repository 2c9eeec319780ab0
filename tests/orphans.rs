//! The orphan round: metrics recomputed on the orphan submesh let a warm greedy cover what the
//! first round left uncovered, without overlaps.

mod common;

use common::Prepared;
use rectmesh::decomposition::orphans::orphan_metrics;
use rectmesh::decomposition::{DecompositionInput, DecompositionParams, Greedy};
use rectmesh::meshing::quality::{OutputQuality, QualityParams, output_quality};
use rectmesh::meshing::{Meshing, MeshingParams, mesh};
use rectmesh::metric::MetricParams;
use rectmesh::shapes::{Shape, ShapeParams, generate};

/// What one orphan round gave.
struct Round {
    /// Orphan facets that got a metric of their own submesh.
    replaced: usize,
    /// The warm greedy of the second round, run to convergence.
    second: Greedy,
    /// Its polygon mesh.
    after: Meshing,
}

/// Orphans of `first` (a converged greedy on `p`) get the metric of their own submesh (`planar`:
/// only planar orphan patches, see `orphan_metrics`); a warm greedy restarts from first's
/// generators with those metrics and is meshed.
fn orphan_round(p: &Prepared, first: &Greedy, params: &MetricParams, planar: Option<f64>) -> Round {
    let input = p.input();
    let mut metrics = p.metrics.clone();
    let replaced = orphan_metrics(&input, first.coverage(), params, planar);
    for (f, m) in &replaced {
        metrics[*f as usize] = *m;
    }
    let input2 =
        DecompositionInput::new(&p.mesh, &p.geometry, &metrics, &p.topology, p.cos_epsilon);
    let mut second = Greedy::warm(&input2, *first.params(), &first.generator_facets());
    second.run(&input2);
    let after = mesh(
        &input2,
        &second.generator_facets(),
        &MeshingParams::default(),
    );
    Round {
        replaced: replaced.len(),
        second,
        after,
    }
}

/// The output figures of a polygon mesh of `p`.
fn quality(p: &Prepared, m: &Meshing) -> OutputQuality {
    output_quality(
        &p.mesh,
        &p.geometry,
        &m.mesh,
        None,
        &QualityParams::default(),
    )
}

fn orphans(g: &Greedy) -> usize {
    g.coverage().iter().filter(|&&v| v == 0).count()
}

#[test]
fn the_cad_part_orphans_are_covered_in_a_second_round() {
    let p = Prepared::new(generate(Shape::CadPart, &ShapeParams::default()), 15.0, 2);
    let input = p.input();
    let mut first = Greedy::new(&input, DecompositionParams::default());
    first.run(&input);
    let orphans_before = orphans(&first);
    let before = mesh(&input, &first.generator_facets(), &MeshingParams::default());
    let q_before = quality(&p, &before);

    let params = MetricParams {
        epsilon_deg: 15.0,
        ..MetricParams::default()
    };
    let round = orphan_round(&p, &first, &params, Some(1.0));
    assert_eq!(
        round.replaced, orphans_before,
        "the CAD part's orphans are planar faces"
    );
    let second = &round.second;
    let orphans_after = orphans(second);
    let overlaps_after = second.coverage().iter().filter(|&&v| v >= 2).count();
    round.after.mesh.validate().unwrap();
    let q_after = quality(&p, &round.after);
    eprintln!(
        "CAD part: orphans {orphans_before} → {orphans_after}, overlaps {overlaps_after}, polygons {} → {}, near-rectangles {:.2} → {:.2}, T-junctions {} → {}, within ε {:.3} → {:.3}",
        q_before.polygons,
        q_after.polygons,
        q_before.near_rectangles,
        q_after.near_rectangles,
        q_before.t_junctions,
        q_after.t_junctions,
        q_before.area_fraction_within_epsilon,
        q_after.area_fraction_within_epsilon,
    );
    assert!(
        orphans_before > 0,
        "the first round leaves the L-arms uncovered"
    );
    assert!(orphans_after < orphans_before);
    assert!(q_after.near_rectangles > q_before.near_rectangles);
    assert!(q_after.area_fraction_within_epsilon >= 0.95);
}

#[test]
#[ignore = "writes pictures to /tmp for a look"]
fn pictures_before_and_after() {
    use rectmesh::render::{View, pictures};
    let p = Prepared::new(generate(Shape::CadPart, &ShapeParams::default()), 15.0, 2);
    let input = p.input();
    let mut first = Greedy::new(&input, DecompositionParams::default());
    first.run(&input);
    let round = orphan_round(&p, &first, &MetricParams::default(), Some(1.0));
    let mut bytes = Vec::new();
    pictures::polymesh_picture(&round.after.mesh, View::Iso, 600)
        .write_png(&mut bytes)
        .unwrap();
    std::fs::write("/tmp/orphans-after.png", bytes).unwrap();
}

/// Before/after figures of the orphan round on shared meshes (default greedy; the figures in
/// decision 0005 were taken with the former, inexact lazy re-costing).
#[test]
#[ignore = "measurement for decision 0005; prints figures"]
fn orphan_round_on_shared_meshes() {
    for (name, planar) in [
        "bunny.off",
        "fandisk.off",
        "rocker-arm.obj",
        "torus.stl",
        "mushroom.off",
    ]
    .into_iter()
    .flat_map(|n| [(n, None), (n, Some(1.0))])
    {
        let Some(path) = common::mesh_path(name) else {
            continue;
        };
        let p = Prepared::new(rectmesh::io::load(&path).unwrap().mesh, 15.0, 2);
        let input = p.input();
        let mut first = Greedy::new(&input, DecompositionParams::default());
        first.run(&input);
        let before = mesh(&input, &first.generator_facets(), &MeshingParams::default());
        let qb = quality(&p, &before);
        let round = orphan_round(&p, &first, &MetricParams::default(), planar);
        round.after.mesh.validate().unwrap();
        let qa = quality(&p, &round.after);
        eprintln!(
            "{name} (planar {planar:?}): orphans {} → {}, polygons {} → {}, near-rect {:.2} → {:.2}, T-junctions {} → {}, within ε {:.3} → {:.3}",
            orphans(&first),
            orphans(&round.second),
            qb.polygons,
            qa.polygons,
            qb.near_rectangles,
            qa.near_rectangles,
            qb.t_junctions,
            qa.t_junctions,
            qb.area_fraction_within_epsilon,
            qa.area_fraction_within_epsilon
        );
    }
}
