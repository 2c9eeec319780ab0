//! Compares the paper's ambiguous energy choices (`notes/algorithm.md` §3.7) on built-in shapes:
//! the pair normalisation κ and the isolated-subdomain rule. Prints, per variant, the generators
//! placed, the final E_v and E_f (E_f always measured with the default definition, so that the
//! placements are compared on equal terms) and the operators applied.
//!
//! `cargo run --release --example energy_variants`

use rectmesh::components::FacetGeometry;
use rectmesh::decomposition::{
    DecompositionInput, DecompositionParams, EnergyParams, Greedy, Isolation, energy_from_scratch,
};
use rectmesh::metric::{FacetMetric, MetricInput, MetricParams, compute_metrics};
use rectmesh::shapes::{Shape, ShapeParams, generate};
use rectmesh::topology::Topology;

fn main() {
    for (shape, resolution) in [(Shape::Sphere, 8), (Shape::Saddle, 16), (Shape::Torus, 24)] {
        let mesh = generate(
            shape,
            &ShapeParams {
                resolution,
                ..ShapeParams::default()
            },
        );
        let topology = Topology::new(&mesh);
        let geometry = FacetGeometry::of_mesh(&mesh, &topology);
        let params = MetricParams::default();
        let mut metrics = vec![FacetMetric::default(); mesh.facet_count()];
        let input = MetricInput::new(&mesh.positions, &mesh.triangles, &geometry, &topology);
        compute_metrics(&input, &params, &mut metrics, &|_| {});
        let input =
            DecompositionInput::new(&mesh, &geometry, &metrics, &topology, params.cos_epsilon());
        println!("{} ({} facets)", shape.name(), mesh.facet_count());
        for (label, energy) in [
            (
                "κ = 2, corner-zone isolation (default)",
                EnergyParams::default(),
            ),
            (
                "κ = 1, corner-zone isolation",
                EnergyParams {
                    kappa: 1.0,
                    ..EnergyParams::default()
                },
            ),
            (
                "κ = 2, isolation at every vertex",
                EnergyParams {
                    isolation: Isolation::AllVertices,
                    ..EnergyParams::default()
                },
            ),
            (
                "κ = 2, no isolation term",
                EnergyParams {
                    isolation: Isolation::Off,
                    ..EnergyParams::default()
                },
            ),
        ] {
            let mut g = Greedy::new(
                &input,
                DecompositionParams {
                    energy,
                    ..DecompositionParams::default()
                },
            );
            g.run(&input);
            let (ev, ef) = energy_from_scratch(
                &input,
                g.candidates(),
                &EnergyParams::default(),
                &g.generators(),
            );
            let c = g.counts();
            println!(
                "  {label:<40} generators {:>4}  E_v {:>5}  E_f(default) {:>9.2}  ops {}/{}/{}",
                g.generators().len(),
                ev,
                ef,
                c.add,
                c.delete,
                c.relocate
            );
        }
    }
}
