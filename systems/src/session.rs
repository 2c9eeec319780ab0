//! A remeshing session that owns its World and Schedule.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::SingleThreadedExecutor;
use rectmesh::TriMesh;
use rectmesh::components::FacetId;
use rectmesh::metric::{FacetMetric, InvalidEpsilon};

use crate::decomposition::DecompositionState;
use crate::meshing::MeshingState;
use crate::messages::{AlphaChanged, BetaChanged, EpsilonChanged};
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
    /// A parameter is out of its range (α and β must be finite and ≥ 0).
    #[error("{name} must be finite and non-negative, got {value}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value refused.
        value: f64,
    },
}

/// One surface being remeshed: a World holding its facets and vertices, and the engine's Schedule.
///
/// The schedule runs on a single-threaded executor (≈ 0.2 µs per run); the parallel work happens
/// inside systems on the engine's rayon pool.
pub struct Session {
    world: World,
    schedule: Schedule,
    /// An edit wrote messages the systems have not read yet (they read them at the next step).
    pending: bool,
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
        Ok(Session {
            world,
            schedule,
            pending: true,
        })
    }

    /// One schedule run: every stage catches up on its messages, and the decomposition applies up to
    /// its [`crate::DecompositionBudget`] of operators. Returns whether every requested stage is up
    /// to date.
    pub fn step(&mut self) -> bool {
        self.schedule.run(&mut self.world);
        self.pending = false;
        self.is_done()
    }

    /// Whether every requested stage is up to date.
    pub fn is_done(&self) -> bool {
        if self.pending {
            return false;
        }
        let until = self.world.resource::<Params>().until;
        until < Stage::Decomposition
            || (self.world.resource::<DecompositionState>().converged()
                && (until < Stage::Partition || self.world.resource::<MeshingState>().is_done()))
    }

    /// Runs the engine until every requested stage is up to date.
    pub fn run(&mut self) {
        while !self.step() {}
    }

    /// Sets ε (degrees, in (0, 90)). Every metric is recomputed and the greedy rebuilt from
    /// nothing at the next step (the tolerance regions of all facets can change). A value equal to
    /// the current one does nothing. On error the session is unchanged.
    pub fn set_epsilon(&mut self, epsilon_deg: f64) -> Result<(), SessionError> {
        let mut metric = self.world.resource::<Params>().metric;
        metric.epsilon_deg = epsilon_deg;
        metric.validate()?;
        if self.world.resource::<Params>().metric == metric {
            return Ok(());
        }
        self.world.resource_mut::<Params>().metric = metric;
        self.world.write_message(EpsilonChanged);
        self.pending = true;
        Ok(())
    }

    /// Sets α (finite, ≥ 0). The metric and the candidates are kept; at the next step the greedy
    /// re-keys every operator with the new α and resumes from its current generators. A value
    /// equal to the current one does nothing. On error the session is unchanged.
    pub fn set_alpha(&mut self, alpha: f64) -> Result<(), SessionError> {
        check_non_negative("alpha", alpha)?;
        let current = &mut self.world.resource_mut::<Params>();
        if current.decomposition.energy.alpha == alpha {
            return Ok(());
        }
        current.decomposition.energy.alpha = alpha;
        self.world.write_message(AlphaChanged);
        self.pending = true;
        Ok(())
    }

    /// Sets β (finite, ≥ 0; 0 disables the collapse). Only the short-edge collapse re-runs, on the
    /// current partition and extraction; the metric and the generators are untouched. A value equal
    /// to the current one does nothing. On error the session is unchanged.
    pub fn set_beta(&mut self, beta: f64) -> Result<(), SessionError> {
        check_non_negative("beta", beta)?;
        let current = &mut self.world.resource_mut::<Params>();
        if current.meshing.beta == beta {
            return Ok(());
        }
        current.meshing.beta = beta;
        self.world.write_message(BetaChanged);
        self.pending = true;
        Ok(())
    }

    /// The parameters in force.
    pub fn params(&self) -> &Params {
        self.world.resource::<Params>()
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

/// `Ok` when `value` is finite and ≥ 0.
fn check_non_negative(name: &'static str, value: f64) -> Result<(), SessionError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(SessionError::InvalidParameter { name, value })
    }
}
