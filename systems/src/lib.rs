//! # rectmesh-systems: the engine
//!
//! Facets and vertices of one surface are entities of a bevy_ecs [`World`];
//! each stage of the method is a small set of systems in a [`RemeshSet`], and messages carry the dirty
//! sets between them. A host either lets a [`Session`] own the World and the Schedule, or lends its own
//! with [`init_world`] + [`add_systems`]. One remeshed surface per World (the dense-table invariant of
//! [`world`]); a host with several surfaces runs several Sessions.
//!
//! Parallel work runs inside systems on the engine's own rayon pool ([`EnginePool`]), which the host
//! sizes (insert one before [`init_world`], or set [`Params::threads`]); results are identical
//! whatever its size. The engine never prints and keeps no global state: phase changes, progress,
//! operators applied and finished results go to an optional crossbeam channel ([`EventSink`]) the
//! host drains from any thread, and a [`CancelHandle`] stops it at a step boundary.
//!
//! ## Edits and what they recompute
//! | edit | message | recomputed |
//! |---|---|---|
//! | [`Session::set_beta`] | [`BetaChanged`] | the short-edge collapse only (partition and extraction kept) |
//! | [`Session::set_alpha`] | [`AlphaChanged`] | no metric; every greedy operator re-keyed, the greedy resumes from its generators; meshing, local, if the generators change |
//! | [`Session::set_epsilon`] | [`EpsilonChanged`] | every metric; the greedy cold; meshing whole |
//! | [`Session::move_vertices`] | [`MeshEdited`] | the metric of the dirty set D_M only (exactly equal to a whole recomputation); in the greedy ([`rectmesh::decomposition::Greedy::edit`]) only the candidates whose construction flood can have changed, their placed generators removed and re-added, and only the operators near them re-costed; meshing local: only the regions near changed generators and edited facets re-partitioned and refined (decision 0016) |
//!
//! A local re-partition (after α and vertex edits) keeps every region away from the change as it
//! was — its facets, generator and seed — so it is not always the partition a fresh run on the
//! same generators would give; the whole stage runs instead after an ε edit, a new surface, or
//! when the zone exceeds half the surface. With a candidate ε-net the greedy's edit re-runs the
//! net rule over the freed facets only, which gives a valid net, not always the one a fresh start
//! would pick.

pub mod decomposition;
pub mod events;
pub mod meshing;
pub mod messages;
pub mod metric;
pub mod params;
#[cfg(feature = "bevy_app")]
pub mod plugin;
pub mod session;
pub mod world;

pub use decomposition::{DecompositionBudget, DecompositionState, Generator};
pub use events::{CancelHandle, EngineEvent, EventSink, Phase};
pub use meshing::{MeshingState, Region};
pub use messages::{
    AlphaChanged, BetaChanged, ConformityChanged, CoverageChanged, EpsilonChanged,
    GeneratorsChanged, MeshEdited, MetricsChanged, RegionsChanged, SurfaceChanged,
};
pub use params::{EnginePool, Params, Remeshing, Stage};
#[cfg(feature = "bevy_app")]
pub use plugin::RemeshPlugin;
pub use session::{Budget, SLICE, Session, SessionError, SessionResult, StepReport};
pub use world::{Surface, load_surface};

use bevy_ecs::message::{MessageRegistry, message_update_system};
use bevy_ecs::prelude::*;

/// The phases of one engine step, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RemeshSet {
    /// Message buffers are swapped.
    Messages,
    /// Per-facet anisotropic rectangular metric (paper §3).
    Metric,
    /// Greedy generator placement (paper §4).
    Decomposition,
    /// Partition, extraction and short-edge collapse (paper §5).
    Meshing,
}

/// Prepares a World (the host's or ours) for the engine: parameters, thread pool, event sink and
/// message registrations. Existing entities and resources of the host are left alone.
pub fn init_world(world: &mut World, params: Params) {
    if !world.contains_resource::<EnginePool>() {
        world.insert_resource(EnginePool::with_threads(params.threads));
    }
    world.insert_resource(params);
    world.init_resource::<EventSink>();
    world.init_resource::<CancelHandle>();
    world.init_resource::<metric::MetricReport>();
    MessageRegistry::register_message::<SurfaceChanged>(world);
    MessageRegistry::register_message::<MetricsChanged>(world);
    MessageRegistry::register_message::<GeneratorsChanged>(world);
    MessageRegistry::register_message::<CoverageChanged>(world);
    MessageRegistry::register_message::<ConformityChanged>(world);
    MessageRegistry::register_message::<RegionsChanged>(world);
    MessageRegistry::register_message::<EpsilonChanged>(world);
    MessageRegistry::register_message::<AlphaChanged>(world);
    MessageRegistry::register_message::<BetaChanged>(world);
    MessageRegistry::register_message::<MeshEdited>(world);
    world.init_resource::<DecompositionBudget>();
    world.init_resource::<DecompositionState>();
    world.init_resource::<MeshingState>();
}

/// Adds the engine's systems, in their sets, to a schedule (the host's or ours).
pub fn add_systems(schedule: &mut Schedule) {
    schedule.configure_sets(
        (
            RemeshSet::Messages,
            RemeshSet::Metric,
            RemeshSet::Decomposition,
            RemeshSet::Meshing,
        )
            .chain(),
    );
    schedule.add_systems(message_update_system.in_set(RemeshSet::Messages));
    schedule.add_systems(metric::metric_system.in_set(RemeshSet::Metric));
    schedule.add_systems(decomposition::decomposition_system.in_set(RemeshSet::Decomposition));
    schedule.add_systems(meshing::meshing_system.in_set(RemeshSet::Meshing));
}
