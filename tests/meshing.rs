//! Stage 3 (paper §5): partition, extraction and short-edge collapse on shapes with known answers
//! and on the shared real meshes.

mod common;

use rectmesh::TriMesh;
use rectmesh::decomposition::{DecompositionParams, Greedy};
use rectmesh::meshing::partition::disk_regions;
use rectmesh::meshing::{Meshing, MeshingParams, mesh};
use rectmesh::shapes::{Shape, ShapeParams, generate};

use common::Prepared;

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

/// Metric, converged decomposition and meshing of `mesh` at ε.
fn remesh(mesh_in: TriMesh, epsilon_deg: f64) -> (Prepared, Meshing) {
    let p = Prepared::new(mesh_in, epsilon_deg, 2);
    let meshing = {
        let input = p.input();
        let mut g = Greedy::new(&input, DecompositionParams::default());
        g.run(&input);
        let generators: Vec<u32> = g
            .generators()
            .iter()
            .map(|&c| g.candidates().list[c as usize].facet)
            .collect();
        mesh(&input, &generators, &MeshingParams::default())
    };
    (p, meshing)
}

/// The partition and the polygon mesh are valid: every facet in one region, every region a disk,
/// one polygon per region, a valid oriented polygon mesh.
fn assert_valid(p: &Prepared, m: &Meshing, what: &str) {
    let nr = m.partition.region_count();
    assert!(
        m.partition
            .region_of_facet
            .iter()
            .all(|&r| (r as usize) < nr),
        "{what}: every facet in a region"
    );
    let input = p.input();
    let disks = disk_regions(&input, &m.partition.region_of_facet, nr);
    assert!(disks.iter().all(|&d| d), "{what}: every region is a disk");
    assert_eq!(m.mesh.polygons.len(), nr, "{what}: one polygon per region");
    assert_eq!(m.extraction.stats.multi_loop_regions, 0, "{what}");
    if let Err(e) = m.mesh.validate() {
        panic!("{what}: invalid polygon mesh: {e}");
    }
}

#[test]
fn box_is_six_quads_on_eight_vertices() {
    for (resolution, jitter) in [(2, 0.0), (6, 0.0), (9, 0.3)] {
        let (p, m) = remesh(shape(Shape::Box, resolution, jitter), 15.0);
        let what = format!("box {resolution} jitter {jitter}");
        assert_valid(&p, &m, &what);
        assert_eq!(m.mesh.polygons.len(), 6, "{what}");
        assert!(
            m.mesh.polygons.iter().all(|q| q.len() == 4),
            "{what}: quads"
        );
        assert_eq!(m.mesh.positions.len(), 8, "{what}");
    }
}
