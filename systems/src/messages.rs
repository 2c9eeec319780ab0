//! Messages carrying dirty sets between systems.

use bevy_ecs::message::Message;

/// The surface (positions and topology) was replaced: every facet's metric is stale.
#[derive(Clone, Debug, Default, PartialEq, Eq, Message)]
pub struct SurfaceChanged;

/// The metric of these facets changed (all facets when `facets` is `None`).
#[derive(Clone, Debug, Default, PartialEq, Message)]
pub struct MetricsChanged {
    /// Facet ids whose metric was recomputed, or `None` for all.
    pub facets: Option<Vec<u32>>,
    /// After a vertex edit recomputed in part: what the edit changed (the facets whose geometry
    /// changed, those whose metric did, the moved vertices' old positions), which bounds what the
    /// decomposition redoes.
    pub edit: Option<rectmesh::decomposition::SurfaceEdit>,
}

/// Generators were placed or removed (candidate indices of the decomposition). After an edit,
/// which renumbers the candidates, `removed` holds indices before it and `added` indices after it.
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

/// ε changed ([`crate::Params::metric`] already holds the new value): every metric is stale.
#[derive(Clone, Debug, Default, PartialEq, Message)]
pub struct EpsilonChanged;

/// α changed ([`crate::Params::decomposition`] already holds the new value): the metric is
/// untouched, the greedy re-keys its operators and resumes.
#[derive(Clone, Debug, Default, PartialEq, Message)]
pub struct AlphaChanged;

/// β changed ([`crate::Params::meshing`] already holds the new value): only the short-edge
/// collapse re-runs.
#[derive(Clone, Debug, Default, PartialEq, Message)]
pub struct BetaChanged;

/// Vertices moved: the positions in [`crate::Surface`] and the [`rectmesh::components::FacetGeometry`]
/// of the touched facets are already updated. Carries what the metric stage needs to bound its
/// dirty set: the touched facets and their normals before the edit.
#[derive(Clone, Debug, Default, PartialEq, Message)]
pub struct MeshEdited {
    /// Facets whose geometry changed (sorted, without repeats), each with its normal before the
    /// edit.
    pub facets: Vec<(u32, glam::DVec3)>,
    /// Moved vertices (sorted, without repeats), each with its position before the edit.
    pub moved: Vec<(u32, glam::DVec3)>,
}
