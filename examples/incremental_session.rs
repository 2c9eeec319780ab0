//! An incremental session on the built-in sphere: remesh, displace a small disc, remesh again, and
//! compare with a fresh run on the edited mesh.
//!
//! The sphere is the icosphere of level n (20·n² facets; n = 50 gives 50 000), ε = 15°. The edit
//! moves every vertex of a geodesic disc covering 1% of the sphere's area (the cap cos θ = 0.98
//! around vertex 0) by 2% of the disc radius θ along its normal. Prints one JSON line: the facet
//! count, |D_M| (the conservative dirty set) and the facets whose metric was recomputed (those of
//! D_M whose tolerance region holds an edited facet), the facets the meshing re-partitioned (null
//! when it ran whole), the operators the greedy re-costed (exactly or
//! with a lower bound) and applied after the edit, the energy before the edit and the final
//! energies of the incremental and the fresh run, and their wall times, whole and per stage.
//!
//! With a mesh file instead of a level, the edit moves the 1% of the vertices nearest to vertex 0
//! by 2% of that disc's radius along their normals (the benchmark on `amo.off`).
//!
//! `cargo run --release -p rectmesh --example incremental_session [-- LEVEL | MESH]`; with
//! `REMESHING=whole` the meshing after the edit runs whole instead of locally.

use glam::DVec3;
use rectmesh::TriMesh;
use rectmesh::components::VertexId;
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh_systems::metric::MetricReport;
use rectmesh_systems::{Params, Remeshing, Session};
use std::path::Path;

#[path = "../tests/common/edits.rs"]
mod edits;
use edits::sphere_disc_moves;
use std::time::Instant;

/// A mesh file's edit: the `fraction` of the vertices nearest to vertex 0 moved by 2% of their
/// largest distance to it along their area-weighted normals.
fn nearest_vertices_moves(mesh: &TriMesh, fraction: f64) -> Vec<(VertexId, DVec3)> {
    let mut normals = vec![DVec3::ZERO; mesh.vertex_count()];
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|v| mesh.positions[v as usize]);
        let n = (b - a).cross(c - a);
        for v in t {
            normals[*v as usize] += n;
        }
    }
    let centre = mesh.positions[0];
    let mut by_distance: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    by_distance.sort_by(|&a, &b| {
        let da = mesh.positions[a as usize].distance(centre);
        let db = mesh.positions[b as usize].distance(centre);
        da.total_cmp(&db)
    });
    let count = ((mesh.vertex_count() as f64 * fraction).ceil() as usize).max(1);
    let disc = &by_distance[..count];
    let radius = mesh.positions[disc[count - 1] as usize].distance(centre);
    disc.iter()
        .map(|&v| {
            let p = mesh.positions[v as usize];
            (
                VertexId(v),
                p + normals[v as usize].normalize_or_zero() * (0.02 * radius),
            )
        })
        .collect()
}

fn main() {
    let arg = std::env::args().nth(1);
    let (mesh, label, sphere) = match arg.as_deref().map(|a| (a, a.parse::<u32>())) {
        Some((file, Err(_))) => {
            let loaded = rectmesh::io::load(Path::new(file)).unwrap_or_else(|e| {
                eprintln!("incremental_session: {e}");
                std::process::exit(1)
            });
            (loaded.mesh, file.to_string(), false)
        }
        level => {
            let level = level.and_then(|(_, l)| l.ok()).unwrap_or(50);
            let mesh = generate(
                Shape::Sphere,
                &ShapeParams {
                    resolution: level,
                    jitter: 0.0,
                    seed: 1,
                },
            );
            (mesh, format!("sphere level {level}"), true)
        }
    };
    let mut params = Params::default();
    params.metric.epsilon_deg = 15.0;
    // REMESHING=whole runs the meshing whole after the edit (the default re-partitions locally).
    if std::env::var("REMESHING").is_ok_and(|m| m == "whole") {
        params.remeshing = Remeshing::Whole;
    }

    let start = Instant::now();
    let mut session = Session::new(mesh, params).expect("a valid mesh");
    session.run();
    let seconds_first = start.elapsed().as_secs_f64();
    let energy_before_edit = session.result().expect("a result").energy;

    let surface = &session.surface().mesh;
    let moves = if sphere {
        sphere_disc_moves(surface)
    } else {
        nearest_vertices_moves(surface, 0.01)
    };

    let decomposition_seconds_before = session.decomposition().seconds;
    let (recosted_before, applied_before) = {
        let g = session.decomposition().greedy.as_ref().expect("converged");
        (g.recosted() + g.bounded(), g.log().len())
    };
    let start = Instant::now();
    let edited = session.move_vertices(&moves).expect("valid moves");
    session.run();
    let seconds_incremental = start.elapsed().as_secs_f64();
    let report = *session.world().resource::<MetricReport>();
    let metric_recomputed = report.recomputed;
    let metric_seconds = report.seconds;
    let decomposition_seconds = session.decomposition().seconds - decomposition_seconds_before;
    let meshing_seconds = session.meshing().seconds;
    let facets_repartitioned = session.meshing().local.as_ref().map(|l| l.zone_facets);
    let greedy = session.decomposition().greedy.as_ref().expect("converged");
    let operators_recosted = greedy.recosted() + greedy.bounded() - recosted_before;
    let operators_applied = greedy.log().len() - applied_before;
    let result = session.result().expect("a result");
    let energy_incremental = result.energy;
    let polygons_incremental = result.mesh.polygons.len();
    result.mesh.validate().expect("a valid polygon mesh");

    let edited_mesh = session.surface().mesh.clone();
    let facets = edited_mesh.facet_count();
    let start = Instant::now();
    let mut fresh = Session::new(edited_mesh, params).expect("a valid sphere");
    fresh.run();
    let seconds_from_scratch = start.elapsed().as_secs_f64();
    let fresh_stages = serde_json::json!({
        "metric": fresh.world().resource::<MetricReport>().seconds,
        "decomposition": fresh.decomposition().seconds,
        "meshing": fresh.meshing().seconds,
    });
    let scratch = fresh.result().expect("a result");
    let line = serde_json::json!({
        "mesh": label,
        "facets": facets,
        "moved_vertices": moves.len(),
        "edited_facets": edited,
        "metric_dirty_set": report.dirty_set,
        "metric_recomputed": metric_recomputed,
        "facets_repartitioned": facets_repartitioned,
        "operators_recosted": operators_recosted,
        "operators_applied": operators_applied,
        "operators_recosted_from_scratch": fresh.decomposition().greedy.as_ref().map(|g| g.recosted() + g.bounded()),
        "energy_before_edit": energy_before_edit,
        "energy_incremental": energy_incremental,
        "energy_from_scratch": scratch.energy,
        "polygons_incremental": polygons_incremental,
        "polygons_from_scratch": scratch.mesh.polygons.len(),
        "seconds_first_run": seconds_first,
        "seconds_incremental": seconds_incremental,
        "seconds_incremental_stages": {
            "metric": metric_seconds,
            "decomposition": decomposition_seconds,
            "meshing": meshing_seconds,
        },
        "seconds_from_scratch": seconds_from_scratch,
        "seconds_from_scratch_stages": fresh_stages,
    });
    println!("{line}");
}
