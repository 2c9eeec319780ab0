//! A remeshing session that owns its World and Schedule.

use bevy_ecs::prelude::*;
use bevy_ecs::schedule::SingleThreadedExecutor;
use glam::DVec3;
use rectmesh::TriMesh;
use rectmesh::components::{FacetGeometry, FacetId, VertexId};
use rectmesh::metric::{FacetMetric, InvalidEpsilon};
use rectmesh::polymesh::PolyMesh;
use rectmesh::smoothing::smooth_facet_normals;
use std::time::{Duration, Instant};

use crate::decomposition::{DecompositionBudget, DecompositionState};
use crate::events::{CancelHandle, Phase};
use crate::meshing::MeshingState;
use crate::messages::{AlphaChanged, BetaChanged, EpsilonChanged, MeshEdited};
use crate::params::{Params, Stage};
use crate::world::{MarkedColumn, Surface, assert_dense, load_surface};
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
    /// A vertex id of an edit is not a vertex of the surface.
    #[error("vertex {vertex} is out of range (the surface has {count} vertices)")]
    VertexOutOfRange {
        /// The id.
        vertex: u32,
        /// The surface's vertex count.
        count: usize,
    },
    /// A position of an edit has a NaN or infinite coordinate.
    #[error("the new position of vertex {vertex} is not finite")]
    NonFinitePosition {
        /// The vertex.
        vertex: u32,
    },
    /// A parameter is out of its range (α and β must be finite and ≥ 0).
    #[error("{name} must be finite and non-negative, got {value}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// The value refused.
        value: f64,
    },
}

/// How much work one [`Session::step_with`] may do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Budget {
    /// At most this many greedy operators (the metric or the meshing, when due, run whole).
    Operators(usize),
    /// Schedule runs of [`SLICE`] operators until this much wall time has passed; the time is
    /// checked between runs, so a metric or meshing phase in progress finishes first.
    Time(Duration),
    /// Until every requested stage is up to date (or a cancel request).
    Unlimited,
}

/// Operators per schedule run under [`Budget::Time`] and [`Budget::Unlimited`].
pub const SLICE: usize = 64;

/// What one [`Session::step_with`] did and where the session stands.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The phase the session is in after the step (the one that has work left, or
    /// [`Phase::Meshing`] when everything is done).
    pub phase: Phase,
    /// E = E_v + α·E_f of the current generator set (`None` before the greedy exists).
    pub energy: Option<f64>,
    /// Greedy operators applied during the step.
    pub applied: usize,
    /// Every requested stage is up to date.
    pub done: bool,
    /// The step stopped early on a cancel request (consumed).
    pub cancelled: bool,
}

/// The latest complete result of a session and its key figures.
#[derive(Clone, Copy, Debug)]
pub struct SessionResult<'a> {
    /// The polygon mesh.
    pub mesh: &'a PolyMesh,
    /// The generator count it was made from.
    pub generators: usize,
    /// E = E_v + α·E_f of that generator set.
    pub energy: f64,
    /// Whether it reflects every edit so far (false while a newer result is being computed: the
    /// previous one stays readable until the new one replaces it whole).
    pub up_to_date: bool,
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

    /// A handle that stops [`Session::run`] / [`Session::step_with`] at the next step boundary,
    /// from any thread. Every clone controls this session.
    pub fn cancel_handle(&self) -> CancelHandle {
        self.world.resource::<CancelHandle>().clone()
    }

    /// The phase with work left ([`Phase::Meshing`] once everything is done).
    pub fn phase(&self) -> Phase {
        let d = self.world.resource::<DecompositionState>();
        match &d.greedy {
            None => Phase::Metric,
            Some(g) if !g.converged() => Phase::Decomposition,
            Some(_) => Phase::Meshing,
        }
    }

    /// Works within `budget` and reports. Several schedule runs may happen; the result of the
    /// whole session does not depend on how its work is cut into steps (the greedy's state after k
    /// operators is the same whatever the budgets that got there).
    pub fn step_with(&mut self, budget: Budget) -> StepReport {
        let applied_before = self.decomposition().applied;
        let start = Instant::now();
        let mut cancelled = false;
        let done = match budget {
            Budget::Operators(k) => {
                let previous = *self.world.resource::<DecompositionBudget>();
                self.world.insert_resource(DecompositionBudget(k));
                let (done, c) = self.run_once();
                self.world.insert_resource(previous);
                cancelled = c;
                done
            }
            Budget::Time(_) | Budget::Unlimited => {
                let previous = *self.world.resource::<DecompositionBudget>();
                self.world
                    .insert_resource(DecompositionBudget(SLICE.min(previous.0)));
                let done = loop {
                    let (done, c) = self.run_once();
                    if done || c {
                        cancelled = c;
                        break done;
                    }
                    if let Budget::Time(limit) = budget
                        && start.elapsed() >= limit
                    {
                        break false;
                    }
                };
                self.world.insert_resource(previous);
                done
            }
        };
        StepReport {
            phase: self.phase(),
            energy: self.decomposition().greedy.as_ref().map(|g| g.energy()),
            applied: self.decomposition().applied - applied_before,
            done,
            cancelled,
        }
    }

    /// One schedule run; (done, a cancel request was consumed).
    fn run_once(&mut self) -> (bool, bool) {
        self.schedule.run(&mut self.world);
        self.pending = false;
        let cancelled = self.world.resource::<CancelHandle>().reset();
        (self.is_done(), cancelled && !self.is_done())
    }

    /// The latest complete polygon mesh and its figures (`None` before the first one).
    pub fn result(&self) -> Option<SessionResult<'_>> {
        let state = self.meshing();
        let meshing = state.meshing.as_ref()?;
        Some(SessionResult {
            mesh: &meshing.mesh,
            generators: state.generators,
            energy: state.energy,
            up_to_date: self.is_done(),
        })
    }

    /// One schedule run: every stage catches up on its messages, and the decomposition applies up to
    /// its [`crate::DecompositionBudget`] of operators. Returns whether every requested stage is up
    /// to date.
    ///
    /// A pending cancel request stops the decomposition at its next slice and is consumed.
    pub fn step(&mut self) -> bool {
        self.run_once().0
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

    /// Runs the engine until every requested stage is up to date (returns true) or a cancel
    /// request arrives through a [`CancelHandle`] (returns false at the next step boundary, the
    /// request consumed; the session stays valid and a later `run` continues to the same result).
    pub fn run(&mut self) -> bool {
        loop {
            let (done, cancelled) = self.run_once();
            if done {
                return true;
            }
            if cancelled {
                return false;
            }
        }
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

    /// Moves vertices (`(id, new position)`; a later pair for the same id wins). The positions
    /// and the [`FacetGeometry`] of every facet whose geometry changed are updated at once, and
    /// [`MeshEdited`] names those facets with their previous normals and the moved vertices with
    /// their previous positions. At the next step the metric is recomputed only on the dirty set
    /// D_M (`notes/algorithm.md` §7) — or whole, if the edit changed the largest facet area's power
    /// of two, on which the exact normal sums' rounding depends, and then the greedy restarts cold
    /// — the greedy takes the edit incrementally
    /// ([`rectmesh::decomposition::Greedy::edit`]: only the candidates whose flood can have
    /// changed are rebuilt and only the operators near them re-costed), and the meshing
    /// re-partitions and refines only the regions near the changed generators and the edited
    /// facets ([`rectmesh::meshing::remesh_after_change`]). The previous result stays readable through [`Session::result`] until the new one
    /// replaces it. The topology is unchanged.
    ///
    /// Every pair is checked before anything changes: on error the session is unchanged. Returns
    /// the number of facets whose geometry changed.
    pub fn move_vertices(&mut self, moves: &[(VertexId, DVec3)]) -> Result<usize, SessionError> {
        let count = self.surface().mesh.vertex_count();
        for &(VertexId(v), p) in moves {
            if v as usize >= count {
                return Err(SessionError::VertexOutOfRange { vertex: v, count });
            }
            if !p.is_finite() {
                return Err(SessionError::NonFinitePosition { vertex: v });
            }
        }
        if moves.is_empty() {
            return Ok(0);
        }
        let smoothing = self.params().smoothing;
        let (new_geometry, moved_facets, moved) = {
            let mut surface = self.world.resource_mut::<Surface>();
            let surface = &mut *surface;
            let mut moved_facets = Vec::new();
            let mut moved = Vec::new();
            for &(VertexId(v), p) in moves {
                let was = surface.mesh.positions[v as usize];
                if was != p {
                    moved.push((v, was));
                    surface.mesh.positions[v as usize] = p;
                    moved_facets.extend_from_slice(surface.topology.vertex_facets(v));
                }
            }
            moved_facets.sort_unstable();
            moved_facets.dedup();
            // The first old position of a vertex moved twice is the one before the edit.
            moved.sort_by_key(|m| m.0);
            moved.dedup_by_key(|m| m.0);
            // Whole-surface geometry (cheap next to the metric) so that the degenerate-facet
            // fallback and the optional smoothing are exactly those of a fresh load.
            let mut geometry = FacetGeometry::of_mesh(&surface.mesh, &surface.topology);
            if let Some(smoothing) = smoothing {
                let raw: Vec<_> = geometry.iter().map(|g| g.normal).collect();
                let smoothed = smooth_facet_normals(&surface.mesh, &raw, &smoothing);
                for (g, n) in geometry.iter_mut().zip(smoothed) {
                    g.normal = n;
                }
            }
            (geometry, moved_facets, moved)
        };
        let n = new_geometry.len();
        let mut q = self.world.query::<(&FacetId, &mut FacetGeometry)>();
        let mut chunks = q
            .contiguous_iter_mut(&mut self.world)
            .expect("facet components are dense");
        let (ids, geometry) = chunks.next().expect("one facet table");
        assert_dense(ids, n);
        let mut geometry = MarkedColumn::new(geometry);
        let mut edited = Vec::new();
        let mut touched_facets = moved_facets.iter().peekable();
        for (f, new) in new_geometry.iter().enumerate() {
            let touched = touched_facets.next_if(|&&m| m as usize == f).is_some();
            let old = *geometry.get(f);
            if touched || old != *new {
                edited.push((f as u32, old.normal));
                geometry.set(f, *new);
            }
        }
        let changed = edited.len();
        if changed > 0 {
            self.world.write_message(MeshEdited {
                facets: edited,
                moved,
            });
            self.pending = true;
        }
        Ok(changed)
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
