//! Shared helpers of the integration tests: finding the real meshes of `../shared/meshes`.
#![allow(dead_code)]

use rectmesh::TriMesh;
use rectmesh::components::FacetGeometry;
use rectmesh::decomposition::DecompositionInput;
use rectmesh::metric::{
    FacetMetric, MetricInput, MetricParams, MetricStats, compute_metrics, compute_metrics_of,
};
use rectmesh::topology::Topology;
use std::path::{Path, PathBuf};

pub mod edits;

/// A mesh with its topology, facet geometry and metrics at ε, computed on a pool of `threads`.
pub struct Prepared {
    pub mesh: TriMesh,
    pub topology: Topology,
    pub geometry: Vec<FacetGeometry>,
    pub metrics: Vec<FacetMetric>,
    pub stats: MetricStats,
    pub cos_epsilon: f64,
}

impl Prepared {
    pub fn new(mesh: TriMesh, epsilon_deg: f64, threads: usize) -> Self {
        Self::with(mesh, epsilon_deg, threads, |input, params| {
            let mut metrics = vec![FacetMetric::default(); input.geometry.len()];
            let stats = compute_metrics(input, params, &mut metrics, &|_| {});
            (metrics, stats)
        })
    }

    /// As [`Prepared::new`], but with the metrics of the facets `f` with `f % stride == 0` only
    /// (the others stay default, and `stats` is empty): for checks on a sample of a large mesh.
    pub fn sampled(mesh: TriMesh, epsilon_deg: f64, threads: usize, stride: usize) -> Self {
        Self::with(mesh, epsilon_deg, threads, |input, params| {
            let sample: Vec<u32> = (0..input.geometry.len() as u32)
                .step_by(stride.max(1))
                .collect();
            let mut metrics = vec![FacetMetric::default(); input.geometry.len()];
            for (&f, m) in sample
                .iter()
                .zip(compute_metrics_of(input, params, &sample))
            {
                metrics[f as usize] = m;
            }
            (metrics, MetricStats::default())
        })
    }

    /// The mesh with its topology and geometry, and the metrics `compute` gives at ε on a pool of
    /// `threads`.
    fn with(
        mesh: TriMesh,
        epsilon_deg: f64,
        threads: usize,
        compute: impl FnOnce(&MetricInput<'_>, &MetricParams) -> (Vec<FacetMetric>, MetricStats) + Send,
    ) -> Self {
        let topology = Topology::new(&mesh);
        let geometry = FacetGeometry::of_mesh(&mesh, &topology);
        let params = MetricParams {
            epsilon_deg,
            ..MetricParams::default()
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let (metrics, stats) = pool.install(|| {
            let input = MetricInput::new(&mesh.positions, &mesh.triangles, &geometry, &topology);
            compute(&input, &params)
        });
        Prepared {
            cos_epsilon: params.cos_epsilon(),
            mesh,
            topology,
            geometry,
            metrics,
            stats,
        }
    }

    pub fn metric_input(&self) -> MetricInput<'_> {
        MetricInput::new(
            &self.mesh.positions,
            &self.mesh.triangles,
            &self.geometry,
            &self.topology,
        )
    }

    pub fn input(&self) -> DecompositionInput<'_> {
        DecompositionInput::new(
            &self.mesh,
            &self.geometry,
            &self.metrics,
            &self.topology,
            self.cos_epsilon,
        )
    }
}

/// The workspace root: the nearest ancestor of this package's manifest folder whose `Cargo.toml`
/// declares `[workspace]`.
pub fn workspace_root() -> PathBuf {
    let mut dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    loop {
        let manifest = dir.join("Cargo.toml");
        if std::fs::read_to_string(&manifest).is_ok_and(|t| t.contains("[workspace]")) {
            return dir;
        }
        assert!(
            dir.pop(),
            "no workspace root above {}",
            env!("CARGO_MANIFEST_DIR")
        );
    }
}

/// The folder of real test meshes.
///
/// `RECTMESH_MESHES` names it (a relative path is resolved against the workspace root); unset, it is
/// `../shared/meshes` beside the workspace. When the variable is set and the folder is missing the test
/// fails; when it is unset and the default is missing the test says so and is skipped (`None`).
pub fn meshes_dir() -> Option<PathBuf> {
    let root = workspace_root();
    match std::env::var_os("RECTMESH_MESHES") {
        Some(value) => {
            let path = Path::new(&value);
            let dir = if path.is_absolute() {
                path.to_path_buf()
            } else {
                root.join(path)
            };
            assert!(
                dir.is_dir(),
                "RECTMESH_MESHES is set to {} but that folder does not exist",
                dir.display()
            );
            Some(dir)
        }
        None => {
            let dir = root.join("../shared/meshes");
            if dir.is_dir() {
                Some(dir)
            } else {
                eprintln!(
                    "skipped: RECTMESH_MESHES is unset and {} is missing",
                    dir.display()
                );
                None
            }
        }
    }
}

/// One real mesh by file name, or `None` (skip) as [`meshes_dir`] says.
pub fn mesh_path(name: &str) -> Option<PathBuf> {
    let path = meshes_dir()?.join(name);
    assert!(
        path.is_file(),
        "{} is missing from the meshes folder",
        path.display()
    );
    Some(path)
}

/// Every mesh file in the meshes folder, sorted by name.
pub fn all_mesh_paths() -> Vec<PathBuf> {
    let Some(dir) = meshes_dir() else {
        return Vec::new();
    };
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("readable meshes folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            matches!(
                p.extension().and_then(|e| e.to_str()),
                Some("off" | "obj" | "ply" | "stl")
            )
        })
        .collect();
    paths.sort();
    paths
}
