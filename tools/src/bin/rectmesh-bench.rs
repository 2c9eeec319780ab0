//! Benchmark of every stage on the timing meshes.
//!
//! `cargo run --release -p rectmesh-tools --bin rectmesh-bench [-- MESH...]` prints, per mesh, the wall
//! time of each stage at ε = 15° and the process's peak resident memory. Meshes default to `amo.off`
//! and `rocker-arm.obj` in `RECTMESH_MESHES` (or `../shared/meshes`).
//!
//! The metric digest line hashes every bit of the computed metrics (including the corner vertices),
//! the rectangle digest all but the corners: exact speed-ups must leave them unchanged.
//!
//! Environment: `NO_GREEDY=1` stops after the metric; `NET=τ` selects candidates by the metric
//! ε-net with metric tolerance τ (normal tolerance ε/3), `ALL=1` one candidate per facet (the
//! default is the automatic selection of the CLI); `EAGER=1` uses eager re-costing (the reference:
//! the same result as the default lazy re-costing, with every dirty operator evaluated exactly);
//! `BUDGET=N` stops the greedy after N applied operators (so the meshing stage can be timed on meshes
//! whose decomposition does not converge quickly; the figures then describe an unconverged placement);
//! `METRIC_CACHE=FILE` reads the metrics from FILE when it holds the mesh's (else computes and
//! writes them there), so decomposition experiments skip the metric (its time is then not measured);
//! `CORNERS=computed` has the metric stage compute every facet's corner vertices (the pipeline
//! defers them to the decomposition, decision 0020); `CONSTRUCT_ONLY=1` stops after the greedy's
//! construction (candidates, sets, first keys) and prints its time.

use rectmesh::components::FacetGeometry;
use rectmesh::decomposition::{DecompositionInput, DecompositionParams, Greedy};
use rectmesh::meshing::extract::extract;
use rectmesh::meshing::partition::partition;
use rectmesh::meshing::quality::{QualityParams, output_quality};
use rectmesh::meshing::refine::refine_to_tolerance;
use rectmesh::meshing::{Meshing, MeshingParams, recollapse};
use rectmesh::metric::{FacetMetric, MetricInput, MetricParams, compute_metrics};
use rectmesh::topology::Topology;
use std::path::PathBuf;
use std::time::Instant;

fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// The metrics in `path` if it holds exactly `n` of them (`METRIC_CACHE`, for decomposition
/// benchmarks on one mesh: the metric's own time is then not measured).
fn read_metrics(path: &std::path::Path, n: usize) -> Option<Vec<FacetMetric>> {
    let bytes = std::fs::read(path).ok()?;
    const RECORD: usize = 12 * 8 + 4 * 4;
    if bytes.len() != n * RECORD {
        return None;
    }
    let f = |b: &[u8], i: usize| f64::from_le_bytes(b[8 * i..8 * i + 8].try_into().unwrap());
    let v = |b: &[u8], i: usize| glam::DVec3::new(f(b, i), f(b, i + 1), f(b, i + 2));
    Some(
        bytes
            .chunks_exact(RECORD)
            .map(|b| FacetMetric {
                center: v(b, 0),
                u: v(b, 3),
                v: v(b, 6),
                normal: v(b, 9),
                corners: std::array::from_fn(|k| {
                    u32::from_le_bytes(b[96 + 4 * k..100 + 4 * k].try_into().unwrap())
                }),
            })
            .collect(),
    )
}

/// Writes the metrics for [`read_metrics`].
fn write_metrics(path: &std::path::Path, metrics: &[FacetMetric]) {
    let mut bytes = Vec::with_capacity(metrics.len() * 112);
    for m in metrics {
        for p in [m.center, m.u, m.v, m.normal] {
            for x in p.to_array() {
                bytes.extend_from_slice(&x.to_le_bytes());
            }
        }
        for c in m.corners {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    if let Err(e) = std::fs::write(path, bytes) {
        eprintln!("METRIC_CACHE {}: {e}", path.display());
    }
}

fn main() {
    let dir = std::env::var_os("RECTMESH_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/meshes"));
    let args: Vec<String> = std::env::args().skip(1).collect();
    let paths: Vec<PathBuf> = if args.is_empty() {
        vec![dir.join("amo.off"), dir.join("rocker-arm.obj")]
    } else {
        args.iter().map(PathBuf::from).collect()
    };
    let threads = rayon::current_num_threads();
    println!("threads: {threads}");
    for path in paths {
        let t0 = Instant::now();
        let loaded = match rectmesh::io::load(&path) {
            Ok(l) => l,
            Err(e) => {
                eprintln!("{e}");
                std::process::exit(3);
            }
        };
        let load = t0.elapsed().as_secs_f64();
        let mesh = &loaded.mesh;
        let t1 = Instant::now();
        let topology = Topology::new(mesh);
        let geometry = FacetGeometry::of_mesh(mesh, &topology);
        let setup = t1.elapsed().as_secs_f64();
        let input = MetricInput::new(&mesh.positions, &mesh.triangles, &geometry, &topology);
        let mut params = MetricParams::default();
        if let Ok(spec) = std::env::var("RECT_SEARCH") {
            let v: Vec<usize> = spec.split(',').map(|x| x.parse().unwrap()).collect();
            params.search = rectmesh::metric::RectSearch {
                coarse_directions: v[0],
                edge_directions: v[1],
                refine_evaluations: v[2],
                refined_candidates: v[3],
            };
        }
        // The pipeline defers the corner vertices to the decomposition (decision 0020);
        // CORNERS=computed times the metric stage with every facet's corners.
        if std::env::var("CORNERS").is_ok_and(|c| c == "computed") {
            params.corner_vertices = rectmesh::metric::CornerVertices::Computed;
        } else {
            params.corner_vertices = rectmesh::metric::CornerVertices::Deferred;
        }
        let mut metrics = vec![FacetMetric::default(); mesh.facet_count()];
        let t2 = Instant::now();
        let cache = std::env::var_os("METRIC_CACHE").map(PathBuf::from);
        let cached = cache
            .as_deref()
            .and_then(|c| read_metrics(c, metrics.len()));
        let stats = match cached {
            Some(m) => {
                metrics = m;
                Default::default()
            }
            None => {
                let stats = compute_metrics(&input, &params, &mut metrics, &|_| {});
                if let Some(c) = &cache {
                    write_metrics(c, &metrics);
                }
                stats
            }
        };
        let metric = t2.elapsed().as_secs_f64();
        println!(
            "{}: {} facets | load {:.3} s | topology+geometry {:.3} s | metric {:.3} s ({} floods, {} shared, {} facets visited, {} fallbacks) | peak RSS {:.0} MiB",
            path.display(),
            mesh.facet_count(),
            load,
            setup,
            metric,
            stats.floods,
            stats.shared_facets,
            stats.facets_visited,
            stats.fallbacks,
            peak_rss_mib().unwrap_or(f64::NAN),
        );
        let mean_area: f64 = metrics.iter().map(|m| m.area()).sum::<f64>() / metrics.len() as f64;
        println!(
            "  mean rectangle area {mean_area:.6e} | metric digest {:016x} | rectangle digest {:016x}",
            metric_digest(&metrics, true),
            metric_digest(&metrics, false)
        );
        if std::env::var_os("NO_GREEDY").is_some() {
            continue;
        }
        let t3 = Instant::now();
        let dinput =
            DecompositionInput::new(mesh, &geometry, &metrics, &topology, params.cos_epsilon());
        // GENERATORS_CACHE=FILE: the generator facets of an earlier run on the same mesh (keyed on
        // the facet count only) stand in for the decomposition, for timing the meshing alone.
        let generators_cache = std::env::var_os("GENERATORS_CACHE").map(PathBuf::from);
        if let Some(generators) = generators_cache
            .as_deref()
            .and_then(|p| read_generators(p, mesh.facet_count()))
        {
            println!(
                "  decomposition skipped: {} generators from the cache",
                generators.len()
            );
            for _ in 0..repeats() {
                bench_meshing(&path, mesh, &geometry, &dinput, &generators);
            }
            continue;
        }
        let recosting = if std::env::var_os("EAGER").is_some() {
            rectmesh::decomposition::Recosting::Eager
        } else {
            rectmesh::decomposition::Recosting::Lazy
        };
        // NET=τ_m selects candidates by the metric ε-net (normal tolerance ε/3), ALL=1 one per
        // facet; by default the selection is automatic, as in the CLI.
        use rectmesh::decomposition::CandidateSelection;
        let candidates = match std::env::var("NET").ok().and_then(|t| t.parse().ok()) {
            Some(metric_tolerance) => CandidateSelection::Net {
                metric_tolerance,
                normal_tolerance_deg: params.epsilon_deg / 3.0,
            },
            None if std::env::var_os("ALL").is_some() => CandidateSelection::All,
            None => CandidateSelection::Auto,
        };
        println!(
            "  estimated covering work Σ|C| {:.3e} (automatic selection: {:?})",
            CandidateSelection::covering_work(&dinput),
            CandidateSelection::Auto.resolve(&dinput)
        );
        let dparams = DecompositionParams {
            recosting,
            candidates,
            ..DecompositionParams::default()
        };
        let mut greedy = Greedy::new(&dinput, dparams);
        let setup = t3.elapsed().as_secs_f64();
        if std::env::var_os("CONSTRUCT_ONLY").is_some() {
            println!(
                "  construction {setup:.3} s: {} candidates",
                greedy.candidates().len()
            );
            continue;
        }
        let budget: Option<usize> = std::env::var("BUDGET").ok().and_then(|b| b.parse().ok());
        // On a pool thread, as the engine runs it (`pool.install`): parallel calls made from
        // outside the pool block on a latch and cost two context switches each.
        rayon::scope(|_| match budget {
            Some(budget) => {
                greedy.step(&dinput, budget);
            }
            None => greedy.run(&dinput),
        });
        let decomposition = t3.elapsed().as_secs_f64();
        let counts = greedy.counts();
        let applied = counts.add + counts.delete + counts.relocate;
        println!(
            "  decomposition ({recosting:?}) {:.3} s (candidates {:.3} s: {} candidates) | {} generators | applied add {} delete {} relocate {} | exact re-costs per applied operator {:.1} (lower bounds {:.1}, deferred {:.1}) | E_v {} E_f {:.3} | peak RSS {:.0} MiB",
            decomposition,
            setup,
            greedy.candidates().len(),
            greedy.generators().len(),
            counts.add,
            counts.delete,
            counts.relocate,
            greedy.recosted_after_fill() as f64 / applied.max(1) as f64,
            greedy.bounded_after_fill() as f64 / applied.max(1) as f64,
            greedy.deferred() as f64 / applied.max(1) as f64,
            greedy.coverage_energy(),
            greedy.conformity_energy(),
            peak_rss_mib().unwrap_or(f64::NAN),
        );
        if !greedy.converged() {
            println!("  (decomposition stopped by BUDGET before convergence)");
        }
        let generators = greedy.generator_facets();
        if let Some(p) = &generators_cache {
            write_generators(p, mesh.facet_count(), &generators);
        }
        for _ in 0..repeats() {
            bench_meshing(&path, mesh, &geometry, &dinput, &generators);
        }
    }
}

/// MESHING_REPEAT=K times the meshing stage K times (default once).
fn repeats() -> usize {
    std::env::var("MESHING_REPEAT")
        .ok()
        .and_then(|k| k.parse().ok())
        .unwrap_or(1)
}

/// The generator facets stored by [`write_generators`] for a mesh of `facets` facets, if any.
fn read_generators(path: &std::path::Path, facets: usize) -> Option<Vec<u32>> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut numbers = text.split_whitespace().map(|t| t.parse::<u32>().ok());
    if numbers.next()?? as usize != facets {
        return None;
    }
    numbers.collect()
}

/// Stores `generators` (facet ids of a mesh of `facets` facets) as whitespace-separated numbers.
fn write_generators(path: &std::path::Path, facets: usize, generators: &[u32]) {
    let mut text = facets.to_string();
    for g in generators {
        text.push(' ');
        text.push_str(&g.to_string());
    }
    if let Err(e) = std::fs::write(path, text) {
        eprintln!("{}: {e}", path.display());
    }
}

/// A hash of every bit of the metrics (Γ, u, v, n̄ and, with `corners`, the corner vertices),
/// for checking that a speed-up leaves the results bit-identical.
fn metric_digest(metrics: &[FacetMetric], corners: bool) -> u64 {
    use std::hash::{DefaultHasher, Hasher};
    let mut h = DefaultHasher::new();
    for m in metrics {
        for x in [m.center, m.u, m.v, m.normal] {
            for c in x.to_array() {
                h.write_u64(c.to_bits());
            }
        }
        if corners {
            for c in m.corners {
                h.write_u32(c);
            }
        }
    }
    h.finish()
}

/// Times the meshing stage (issue 4's part of the whole job): partition, extraction, tolerance
/// refinement, collapse, the quality figures and the write of the polygon mesh, from the
/// generator facets `generators`.
fn bench_meshing(
    path: &std::path::Path,
    mesh: &rectmesh::TriMesh,
    geometry: &[FacetGeometry],
    input: &DecompositionInput<'_>,
    generators: &[u32],
) {
    let params = MeshingParams::default();
    let t0 = Instant::now();
    let mut partition = partition(input, generators, &params.partition);
    let t_partition = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let mut extraction = extract(input.positions, input.triangles, input.topology, &partition);
    let t_extract = t1.elapsed().as_secs_f64();
    let t5 = Instant::now();
    let refine = refine_to_tolerance(input, &mut partition, &mut extraction, &params.refine);
    let t_refine = t5.elapsed().as_secs_f64();
    let mut meshing = Meshing {
        partition,
        extraction,
        refine,
        ..Meshing::default()
    };
    let t2 = Instant::now();
    recollapse(input, &mut meshing, params.beta);
    let t_collapse = t2.elapsed().as_secs_f64();
    let t3 = Instant::now();
    let quality = output_quality(
        mesh,
        geometry,
        &meshing.mesh,
        Some(&meshing.partition.region_of_facet),
        &QualityParams::default(),
    );
    let t_quality = t3.elapsed().as_secs_f64();
    let digest = {
        use std::hash::{DefaultHasher, Hash, Hasher};
        let mut h = DefaultHasher::new();
        meshing.partition.region_of_facet.hash(&mut h);
        meshing.mesh.polygons.hash(&mut h);
        h.finish()
    };
    let out = std::env::temp_dir().join(format!(
        "rectmesh-bench-{}.obj",
        path.file_stem().and_then(|s| s.to_str()).unwrap_or("mesh")
    ));
    let t4 = Instant::now();
    let written =
        rectmesh::io::write_polygon_mesh(&out, &meshing.mesh.positions, &meshing.mesh.polygons);
    let t_write = t4.elapsed().as_secs_f64();
    std::fs::remove_file(&out).ok();
    if let Err(e) = written {
        eprintln!("{e}");
    }
    println!(
        "  meshing {:.3} s (partition {:.3} s, extraction {:.3} s, refinement {:.3} s: {} splits, collapse {:.3} s) | quality {:.3} s | write {:.3} s | {} polygons, near-rectangles {:.2} ({:.2} of the area), within ε {:.3} | peak RSS {:.0} MiB | digest {digest:016x}",
        t_partition + t_extract + t_refine + t_collapse,
        t_partition,
        t_extract,
        t_refine,
        meshing.refine.splits,
        t_collapse,
        t_quality,
        t_write,
        quality.polygons,
        quality.near_rectangles,
        quality.near_rectangle_area,
        quality.area_fraction_within_epsilon,
        peak_rss_mib().unwrap_or(f64::NAN),
    );
}
