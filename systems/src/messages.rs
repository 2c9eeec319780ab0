//! Messages carrying dirty sets between systems.

use bevy_ecs::message::Message;

/// The surface (positions and topology) was replaced: every facet's metric is stale.
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct SurfaceChanged;

/// The metric of these facets changed (all facets when `facets` is `None`).
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct MetricsChanged {
    /// Facet ids whose metric changed, or `None` for all.
    pub facets: Option<Vec<u32>>,
}

/// Generators were placed or removed (candidate indices of the decomposition).
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct GeneratorsChanged {
    /// Candidates placed.
    pub added: Vec<u32>,
    /// Candidates removed.
    pub removed: Vec<u32>,
}

/// The partition region of these facets changed (sorted facet ids).
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct RegionsChanged {
    /// Facet ids, sorted, without repeats.
    pub facets: Vec<u32>,
}

/// The coverage v(f) of these facets changed (one message per schedule run of the decomposition).
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct CoverageChanged {
    /// Facet ids, sorted, without repeats.
    pub facets: Vec<u32>,
}

/// The conformity E_f(w) of these vertices may have changed.
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct ConformityChanged {
    /// Vertex ids, sorted, without repeats.
    pub vertices: Vec<u32>,
}
