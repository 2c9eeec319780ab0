//! A remeshing session that owns its World and Schedule.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::SingleThreadedExecutor;
use rectmesh::TriMesh;
use rectmesh::components::FacetId;
use rectmesh::metric::{FacetMetric, InvalidEpsilon};

use crate::decomposition::DecompositionState;
use crate::meshing::MeshingState;
use crate::params::{Params, Stage};
use crate::world::{Surface, assert_dense, load_surface};
use crate::{add_systems, init_world};

/// Why a session could not be created.
#[derive(Debug, thiserror::Error)]
pub enum SessionError {
    /// ε is outside (0°, 90°).
    #[error(transparent)]
    InvalidEpsilon(#[from] InvalidEpsilon),
    /// The mesh has no facets.
    #[error("the mesh has no facets")]
    EmptyMesh,
}

/// One surface being remeshed: a World holding its facets and vertices, and the engine's Schedule.
///
/// The schedule runs on a single-threaded executor (≈ 0.2 µs per run); the parallel work happens
/// inside systems on the engine's rayon pool.
pub struct Session {
    world: World,
    schedule: Schedule,
}

impl std::fmt::Debug for Session {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Session")
            .field("world", &self.world)
            .finish_non_exhaustive()
    }
}

impl Session {
    /// Builds the World for `mesh` with `params`; nothing is computed until [`Session::run`].
    pub fn new(mesh: TriMesh, params: Params) -> Result<Self, SessionError> {
        params.metric.validate()?;
        if mesh.triangles.is_empty() {
            return Err(SessionError::EmptyMesh);
        }
        let mut world = World::new();
        init_world(&mut world, params);
        load_surface(&mut world, mesh);
        let mut schedule = Schedule::default();
        schedule.set_executor(SingleThreadedExecutor::new());
        add_systems(&mut schedule);
        Ok(Session { world, schedule })
    }

    /// One schedule run: every stage catches up on its messages, and the decomposition applies up to
    /// its [`crate::DecompositionBudget`] of operators. Returns whether every requested stage is up
    /// to date.
    pub fn step(&mut self) -> bool {
        self.schedule.run(&mut self.world);
        self.is_done()
    }

    /// Whether every requested stage is up to date.
    pub fn is_done(&self) -> bool {
        let until = self.world.resource::<Params>().until;
        until < Stage::Decomposition
            || (self.world.resource::<DecompositionState>().converged()
                && (until < Stage::Partition || self.world.resource::<MeshingState>().is_done()))
    }

    /// Runs the engine until every requested stage is up to date.
    pub fn run(&mut self) {
        while !self.step() {}
    }

    /// The decomposition state (greedy optimisation and generator entities).
    pub fn decomposition(&self) -> &DecompositionState {
        self.world.resource::<DecompositionState>()
    }

    /// The meshing state (the latest partition and polygon mesh).
    pub fn meshing(&self) -> &MeshingState {
        self.world.resource::<MeshingState>()
    }

    /// The World, for reading components and resources.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The World, mutably (to install an [`crate::EventSink`], say).
    pub fn world_mut(&mut self) -> &mut World {
        &mut self.world
    }

    /// The surface.
    pub fn surface(&self) -> &Surface {
        self.world.resource::<Surface>()
    }

    /// A copy of every facet's metric, indexed by facet id.
    pub fn metrics(&mut self) -> Vec<FacetMetric> {
        let n = self.surface().mesh.facet_count();
        let mut q = self.world.query::<(&FacetId, &FacetMetric)>();
        let mut chunks = q
            .contiguous_iter(&self.world)
            .expect("facet components are dense");
        let Some((ids, metrics)) = chunks.next() else {
            return Vec::new();
        };
        assert_dense(ids, n);
        metrics.to_vec()
    }
}
