//! Engine parameters and the thread pool.

use bevy_ecs::resource::Resource;
use rectmesh::decomposition::DecompositionParams;
use rectmesh::meshing::MeshingParams;
use rectmesh::metric::{CornerVertices, MetricParams};
use rectmesh::smoothing::SmoothingParams;
use std::sync::Arc;

/// Parameters of a remeshing run. Defaults follow the paper, but for the corner vertices of the
/// facet metrics, which the engine defers to the decomposition ([`CornerVertices::Deferred`]):
/// only candidates need them, and it finds them over the covering sets it floods anyway, with the
/// same result (decision 0020).
#[derive(Clone, Copy, Debug, PartialEq, Resource)]
pub struct Params {
    /// ε, the rectangle search and whether the facets' corner vertices are computed.
    pub metric: MetricParams,
    /// Feature-preserving normal smoothing before the metric; `None` (the default) keeps the mesh's
    /// own normals.
    pub smoothing: Option<SmoothingParams>,
    /// Worker threads of the engine's own pool; `None` uses all available cores.
    pub threads: Option<usize>,
    /// α, κ, the isolation rule, the relocation fraction and seed.
    pub decomposition: DecompositionParams,
    /// β and the partition's options.
    pub meshing: MeshingParams,
    /// The last stage to run.
    pub until: Stage,
    /// How the meshing stage redoes its work after a change of the generators or an edit.
    pub remeshing: Remeshing,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            metric: MetricParams {
                corner_vertices: CornerVertices::Deferred,
                ..MetricParams::default()
            },
            smoothing: None,
            threads: None,
            decomposition: DecompositionParams::default(),
            meshing: MeshingParams::default(),
            until: Stage::default(),
            remeshing: Remeshing::default(),
        }
    }
}

/// How the meshing stage redoes its work after a change (decision 0016).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Remeshing {
    /// Re-partition and refine only the regions near the change
    /// ([`rectmesh::meshing::remesh_after_change`]); regions away from it keep their facets,
    /// generator and seed.
    #[default]
    Local,
    /// Run the whole stage again: the result equals a fresh run on the same generators.
    Whole,
}

/// The stages of the pipeline, in order.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Stage {
    /// The per-facet metric (paper §3).
    Metric,
    /// Greedy generator placement (paper §4).
    Decomposition,
    /// The discrete Voronoi partition and the polygon mesh it induces, without the short-edge
    /// collapse (paper §5).
    Partition,
    /// The whole method: partition, extraction and short-edge collapse (paper §5).
    #[default]
    Mesh,
}

/// The rayon pool every parallel kernel of the engine runs on. A host inserts its own before
/// [`crate::init_world`] to share or size it.
#[derive(Clone, Debug, Resource)]
pub struct EnginePool(pub Arc<rayon::ThreadPool>);

impl EnginePool {
    /// A pool of `threads` workers (`None`: one per available core).
    ///
    /// # Panics
    /// If the operating system refuses to start threads.
    pub fn with_threads(threads: Option<usize>) -> Self {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.unwrap_or(0))
            .thread_name(|i| format!("rectmesh-{i}"))
            .build()
            .expect("the engine's worker threads start");
        EnginePool(Arc::new(pool))
    }

    /// Runs `f` on the pool.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.0.install(f)
    }
}
