//! Events streamed to the host over a crossbeam channel: phase changes, progress, operators
//! applied and results ready. Events are sent from the thread running the schedule; the host drains
//! the receiver from any thread.

use bevy_ecs::resource::Resource;
use crossbeam::channel::Sender;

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
