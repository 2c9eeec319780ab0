//! Building the engine's World from a mesh, and the dense-table invariant.
//!
//! Facets and vertices are spawned once per surface with `spawn_batch`, in id order, each kind in one
//! archetype that never changes (no marker components, no single despawns). Each kind therefore
//! lives in one table whose rows are in id order, and a query's contiguous slices are indexed by the
//! dense id: random access at slice speed, with the components as the only copy of the data.

use bevy_ecs::prelude::*;
use rectmesh::TriMesh;
use rectmesh::components::{Conformity, Coverage, FacetGeometry, FacetId, VertexId};
use rectmesh::metric::FacetMetric;
use rectmesh::smoothing::smooth_facet_normals;
use rectmesh::topology::Topology;

use crate::meshing::Region;
use crate::messages::SurfaceChanged;
use crate::params::Params;

/// The surface being remeshed: the mesh (positions, facets) and its topology.
#[derive(Clone, Debug, Default, Resource)]
pub struct Surface {
    /// The triangle mesh after intake.
    pub mesh: TriMesh,
    /// Its adjacency and incidence.
    pub topology: Topology,
}

/// Replaces the World's surface by `mesh`: despawns the previous facet and vertex entities, spawns
/// new ones in id order, computes facet geometry (smoothing normals if [`Params::smoothing`] says so)
/// and writes [`SurfaceChanged`].
pub fn load_surface(world: &mut World, mesh: TriMesh) {
    let old: Vec<Entity> = world
        .query_filtered::<Entity, Or<(With<FacetId>, With<VertexId>)>>()
        .iter(world)
        .collect();
    for e in old {
        world.despawn(e);
    }
    let topology = Topology::new(&mesh);
    let mut geometry = FacetGeometry::of_mesh(&mesh, &topology);
    let params = world.get_resource::<Params>().copied().unwrap_or_default();
    if let Some(smoothing) = params.smoothing {
        let raw: Vec<_> = geometry.iter().map(|g| g.normal).collect();
        let smoothed = smooth_facet_normals(&mesh, &raw, &smoothing);
        for (g, n) in geometry.iter_mut().zip(smoothed) {
            g.normal = n;
        }
    }
    let vertex_count = mesh.positions.len() as u32;
    world.spawn_batch(geometry.into_iter().enumerate().map(|(f, g)| {
        (
            FacetId(f as u32),
            g,
            FacetMetric::default(),
            Coverage(0),
            Region::default(),
        )
    }));
    world.spawn_batch((0..vertex_count).map(|v| (VertexId(v), Conformity(0.0))));
    world.insert_resource(Surface { mesh, topology });
    world.write_message(SurfaceChanged);
}

/// Checks the dense-table invariant on the id column of one contiguous chunk: row `i` holds id `i`
/// and the chunk holds all `expected` elements.
///
/// # Panics
/// If the invariant is broken, which means an entity of this kind changed archetype or was spawned
/// out of order: a bug in the engine or in a host that modified our entities.
pub fn assert_dense<I: Copy + Into<u32>>(ids: &[I], expected: usize) {
    assert_eq!(
        ids.len(),
        expected,
        "dense-table invariant: one table must hold all {expected} elements"
    );
    debug_assert!(
        ids.iter().enumerate().all(|(i, &id)| id.into() == i as u32),
        "dense-table invariant: rows must be in id order"
    );
}

/// A component column taken as a contiguous slice, written row by row with change detection kept
/// exact: a write marks its own row changed, not the column.
///
/// Writing through a `ContiguousMut` directly (`column[i] = x`) goes through `DerefMut`, which
/// marks *every* row of the column changed, an O(N) pass per write: on amo (180K facets) the
/// decomposition's per-operator writes spent about 7 s there. Rows written here are exactly those
/// a host's `Changed<T>` filter then sees. (Our components keep no column summary tick, so the
/// per-row ticks are the whole of their change detection.)
pub struct MarkedColumn<'w, T> {
    values: &'w mut [T],
    ticks: bevy_ecs::change_detection::ContiguousComponentTicksMut<'w>,
}

impl<'w, T> MarkedColumn<'w, T> {
    /// The column behind `slice`, no row marked yet.
    pub fn new(slice: bevy_ecs::change_detection::ContiguousMut<'w, T>) -> Self {
        let (values, ticks) =
            bevy_ecs::change_detection::ContiguousMut::bypass_change_detection_split(slice);
        MarkedColumn { values, ticks }
    }

    /// Row `i`.
    pub fn get(&self, i: usize) -> &T {
        &self.values[i]
    }

    /// Every row, all marked changed (one O(N) pass): for writing the whole column.
    pub fn all_changed(&mut self) -> &mut [T] {
        self.ticks.mark_all_as_changed();
        self.values
    }

    /// Sets row `i` to `value` and marks it changed.
    #[track_caller]
    pub fn set(&mut self, i: usize, value: T) {
        self.values[i] = value;
        let now = self.ticks.this_run();
        self.ticks.changed_mut()[i] = now;
        let caller = std::panic::Location::caller();
        self.ticks.changed_by_mut().map(|by| by[i] = caller);
    }
}

impl<T> std::fmt::Debug for MarkedColumn<'_, T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MarkedColumn")
            .field("rows", &self.values.len())
            .finish_non_exhaustive()
    }
}
