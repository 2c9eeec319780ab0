//! Benchmark of the rasteriser, the coverage maps and the EXR writer.
//!
//! `cargo run --release -p rectmesh-tools --bin rectmesh-render-bench [-- MESH [LONG_SIDE]]` loads a
//! mesh (default `amo.off` in `RECTMESH_MESHES`, which defaults to `../shared/meshes`; a relative
//! folder is resolved against the workspace root) and prints one line per figure: the wall time of
//! `rasterize` and of `coverage_maps` for each of the seven views at `LONG_SIDE` pixels (default
//! 1024), then of `write_exr` for all seven parts. Every optional stage input is filled with
//! synthetic per-facet and per-vertex values so that every channel is computed (the worst case).

use glam::DVec3;
use rectmesh::components::FacetGeometry;
use rectmesh::metric::FacetMetric;
use rectmesh::render::exr_maps::write_exr;
use rectmesh::render::maps::{MapInputs, coverage_maps};
use rectmesh::render::raster::rasterize;
use rectmesh::render::{Camera, View};
use rectmesh::topology::Topology;
use std::path::{Path, PathBuf};
use std::time::Instant;

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

fn main() {
    let root = workspace_root();
    let dir = std::env::var_os("RECTMESH_MESHES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("../shared/meshes"));
    let dir = if dir.is_absolute() {
        dir
    } else {
        root.join(dir)
    };
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .map(PathBuf::from)
        .unwrap_or_else(|| dir.join("amo.off"));
    let long_side: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(1024);
    let loaded = match rectmesh::io::load(&path) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(3);
        }
    };
    let mesh = &loaded.mesh;
    let topology = Topology::new(mesh);
    let geometry = FacetGeometry::of_mesh(mesh, &topology);
    let normals: Vec<DVec3> = geometry.iter().map(|g| g.normal).collect();
    let n = mesh.facet_count();
    let coverage = vec![1u32; n];
    let ids: Vec<u32> = (0..n as u32).map(|f| f / 64).collect();
    let conformity: Vec<f64> = (0..mesh.vertex_count()).map(|v| v as f64).collect();
    let deviation = vec![1.0; n];
    let metric = vec![
        FacetMetric {
            u: DVec3::X,
            v: 0.5 * DVec3::Y,
            normal: DVec3::Z,
            ..FacetMetric::default()
        };
        n
    ];
    let inputs = MapInputs {
        coverage: Some(&coverage),
        generator: Some(&ids),
        region: Some(&ids),
        vertex_conformity: Some(&conformity),
        deviation_deg: Some(&deviation),
        metric: Some(&metric),
        ..MapInputs::geometry(&mesh.positions, &mesh.triangles, &normals)
    };
    println!(
        "{}: {} facets, {} px long side, {} threads",
        path.display(),
        n,
        long_side,
        rayon::current_num_threads()
    );
    let (lo, hi) = mesh.bounds().unwrap_or((DVec3::ZERO, DVec3::ZERO));
    let mut maps = Vec::new();
    for view in View::ALL {
        let camera = Camera::fit(view, lo, hi, long_side);
        let t = Instant::now();
        let buffer = rasterize(&mesh.positions, &mesh.triangles, &camera);
        let raster = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mut one = coverage_maps(&inputs, &[view], long_side);
        let all = t.elapsed().as_secs_f64();
        println!(
            "  {:<6} {}x{} | rasterize {:.1} ms ({} px covered) | coverage_maps {:.1} ms",
            view.name(),
            camera.width,
            camera.height,
            raster * 1e3,
            buffer.covered(),
            all * 1e3
        );
        maps.append(&mut one);
    }
    let t = Instant::now();
    let mut bytes = Vec::new();
    if let Err(e) = write_exr(maps, &mut bytes) {
        eprintln!("{e}");
        std::process::exit(1);
    }
    println!(
        "  write_exr 7 parts {:.1} ms ({:.1} MiB)",
        t.elapsed().as_secs_f64() * 1e3,
        bytes.len() as f64 / (1024.0 * 1024.0)
    );
}
