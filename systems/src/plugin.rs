//! The engine as a `bevy_app` [`Plugin`] (feature `bevy_app`), for hosts built on `App`.
//!
//! The plugin does what a host lending its own World does by hand: [`init_world`] on the App's main
//! World and [`add_systems`] into one of its schedules (`Update` unless told otherwise). The host
//! then loads the surface with [`crate::load_surface`] and lets its App run; the engine's systems
//! catch up on their messages at every update. One remeshed surface per World, as everywhere.

use bevy_app::{App, Plugin, Update};
use bevy_ecs::schedule::{InternedScheduleLabel, ScheduleLabel};

use crate::{Params, add_systems, init_world};

/// Adds the rectmesh engine to an [`App`].
#[derive(Clone, Debug)]
pub struct RemeshPlugin {
    /// The engine's parameters (its thread pool is sized from `params.threads` unless the host
    /// inserted an [`crate::EnginePool`] first).
    pub params: Params,
    /// The schedule the engine's systems run in.
    pub schedule: InternedScheduleLabel,
}

impl RemeshPlugin {
    /// The engine with `params`, its systems in `Update`.
    pub fn new(params: Params) -> Self {
        Self {
            params,
            schedule: Update.intern(),
        }
    }
}

impl Plugin for RemeshPlugin {
    fn build(&self, app: &mut App) {
        init_world(app.world_mut(), self.params);
        app.edit_schedule(self.schedule, add_systems);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MeshingState, Stage, load_surface};
    use rectmesh::shapes::{Shape, ShapeParams, generate};

    #[test]
    fn an_app_with_the_plugin_remeshes_a_box() {
        let mut app = App::empty();
        app.add_plugins(RemeshPlugin::new(Params {
            until: Stage::Mesh,
            ..Params::default()
        }));
        let mesh = generate(
            Shape::Box,
            &ShapeParams {
                resolution: 3,
                jitter: 0.0,
                seed: 1,
            },
        );
        load_surface(app.world_mut(), mesh);
        for _ in 0..200 {
            app.world_mut().run_schedule(Update);
            if app.world().resource::<MeshingState>().is_done() {
                break;
            }
        }
        let state = app.world().resource::<MeshingState>();
        assert!(state.is_done());
        assert_eq!(state.meshing.as_ref().unwrap().mesh.polygons.len(), 6);
    }
}
