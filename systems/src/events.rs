//! Events streamed to the host over a crossbeam channel: phase changes, progress, operators
//! applied and results ready. Events are sent from the thread running the schedule; the host drains
//! the receiver from any thread.

use bevy_ecs::resource::Resource;
use crossbeam::channel::Sender;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A stage of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Computing the per-facet metric.
    Metric,
    /// Placing generators.
    Decomposition,
    /// Partition, polygon extraction and short-edge collapse.
    Meshing,
}

impl Phase {
    /// Lower-case name, as in reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Metric => "metric",
            Phase::Decomposition => "decomposition",
            Phase::Meshing => "meshing",
        }
    }
}

/// What the engine tells the host. Non-exhaustive: later versions may add kinds of event.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum EngineEvent {
    /// A phase started; `total` work items are ahead (0: unknown).
    PhaseStarted {
        /// The phase.
        phase: Phase,
        /// Work items in this phase.
        total: usize,
    },
    /// `done` of the phase's items are finished.
    Progress {
        /// The phase.
        phase: Phase,
        /// Items finished.
        done: usize,
    },
    /// A phase finished after `seconds`.
    PhaseFinished {
        /// The phase.
        phase: Phase,
        /// Wall time of the phase.
        seconds: f64,
    },
    /// One run of the decomposition system applied `applied` operators (sent only when
    /// `applied > 0`); `energy` is E = E_v + α·E_f afterwards.
    OperatorsApplied {
        /// Operators applied in this run.
        applied: usize,
        /// The energy after them.
        energy: f64,
    },
    /// A new polygon mesh with `polygons` polygons is complete and readable
    /// ([`crate::MeshingState::meshing`]).
    ResultReady {
        /// Its polygon count.
        polygons: usize,
    },
}

/// Where engine events go: nowhere by default; a host installs a sender to receive them.
#[derive(Clone, Debug, Default, Resource)]
pub struct EventSink(pub Option<Sender<EngineEvent>>);

impl EventSink {
    /// Sends `event` if a receiver is installed; a receiver that hung up is ignored.
    pub fn send(&self, event: EngineEvent) {
        if let Some(tx) = &self.0 {
            let _ = tx.send(event);
        }
    }
}

/// A cloneable request to stop the engine at its next step boundary.
///
/// The decomposition checks it before each slice of operators (so it also interrupts a long
/// schedule run); the metric and the meshing, which are not sliced, finish the run they are in.
/// Stopping leaves every resource consistent: the greedy stands after its last applied operator, so
/// stepping again continues exactly where the uninterrupted run would be, and reaches the same
/// result. [`crate::Session::step`] and [`crate::Session::run`] consume the request when they
/// return; a host running its own schedule calls [`CancelHandle::reset`] itself.
#[derive(Clone, Debug, Default, bevy_ecs::resource::Resource)]
pub struct CancelHandle(Arc<AtomicBool>);

impl CancelHandle {
    /// Asks the engine to stop at its next step boundary (from any thread).
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Whether a stop was requested and not consumed yet.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }

    /// Withdraws a pending request; returns whether there was one.
    pub fn reset(&self) -> bool {
        self.0.swap(false, Ordering::SeqCst)
    }
}
