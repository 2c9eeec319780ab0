//! Stage 3: meshing (paper §5).
//!
//! [`partition`](mod@partition) floods the surface from the placed generators (an anisotropic
//! discrete Voronoi partition) and repairs regions into topological disks;
//! [`extract`](mod@extract) builds the polygon mesh induced by the partition and its
//! meta-vertices; [`collapse`] removes short edges in the local metric; [`refine`] splits regions
//! that stray beyond ε from their polygon; [`quality`] measures any polygon mesh against a
//! reference surface.
pub mod collapse;
pub mod extract;
pub mod partition;
pub mod quality;
pub mod refine;

use crate::PolyMesh;
use crate::decomposition::{DecompositionInput, facet_corners};
use crate::epoch::EpochSet;
use crate::metric::FacetMetric;
use crate::topology::NO_FACET;
use collapse::{CollapseInput, CollapseStats, collapse_short_edges};
use extract::{Extraction, ExtractionStats, extract, extract_after_change};
use partition::{Partition, PartitionChange, PartitionParams, partition, repartition};
use rayon::prelude::*;
use refine::{RefineParams, RefineStats, refine_regions, refine_to_tolerance};

/// Parameters of the meshing stage.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshingParams {
    /// The partition's options.
    pub partition: PartitionParams,
    /// β: edges shorter than β in the local metric (unit = the rectangle's half-side) are
    /// collapsed. Default 0.25; 0 disables the collapse.
    pub beta: f64,
    /// The tolerance refinement: regions straying beyond ε from their polygon are split.
    pub refine: RefineParams,
}

impl Default for MeshingParams {
    fn default() -> Self {
        MeshingParams {
            partition: PartitionParams::default(),
            beta: 0.25,
            refine: RefineParams::default(),
        }
    }
}

/// The meshing stage's result.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Meshing {
    /// The partition into disk regions; polygon `r` of [`Meshing::mesh`] is region `r`.
    pub partition: Partition,
    /// The polygon mesh before the collapse.
    pub extraction: Extraction,
    /// The final polygon mesh.
    pub mesh: PolyMesh,
    /// The input vertex of each vertex of [`Meshing::mesh`].
    pub mesh_vertex: Vec<u32>,
    /// What the collapse did.
    pub collapse: CollapseStats,
    /// What the tolerance refinement did.
    pub refine: RefineStats,
}

impl Meshing {
    /// What the extraction added.
    pub fn extraction_stats(&self) -> ExtractionStats {
        self.extraction.stats
    }
}

/// Partition, extraction and short-edge collapse from the generator facets `generators`.
pub fn mesh(input: &DecompositionInput<'_>, generators: &[u32], params: &MeshingParams) -> Meshing {
    let mut partition = partition(input, generators, &params.partition);
    let mut extraction = extract(input.positions, input.triangles, input.topology, &partition);
    let refine = refine_to_tolerance(input, &mut partition, &mut extraction, &params.refine);
    collapsed(input, partition, extraction, refine, params.beta)
}

/// The meshing of a refined partition and its extraction, with its short edges collapsed.
fn collapsed(
    input: &DecompositionInput<'_>,
    partition: Partition,
    extraction: Extraction,
    refine: RefineStats,
    beta: f64,
) -> Meshing {
    let mut out = Meshing {
        partition,
        extraction,
        refine,
        ..Meshing::default()
    };
    recollapse(input, &mut out, beta);
    out
}

/// What [`remesh_after_change`] re-did.
#[derive(Clone, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct LocalRemesh {
    /// Facets of the re-flooded zone.
    pub zone_facets: usize,
    /// Regions (ids of the result, increasing) whose facets differ from every region of the
    /// previous partition: the re-partition's new or changed regions and those the refinement
    /// split. Every other region is one of the previous partition, with its generator and seed.
    pub changed_regions: Vec<u32>,
    /// Regions the tolerance refinement examined (the changed ones and their neighbours).
    pub refined_regions: usize,
}

/// The largest share of the facets [`remesh_after_change`] re-floods; above it the whole stage
/// runs again ([`mesh`]), which then costs about as much.
pub const MAX_ZONE_FRACTION: f64 = 0.5;

/// The meshing stage after `change`, redoing only what it can affect (decision 0016): the
/// partition is re-flooded on the zone of [`repartition`] only, and the tolerance refinement
/// examines only the regions the re-partition changed and their edge neighbours (whose polygons
/// share the changed corners). The extraction walks again only the regions whose facets changed
/// ([`extract_after_change`], equal to a whole extraction); its anchor rules and the collapse run
/// over the whole partition, as in [`mesh`]: they are linear in the polygons' size with small
/// constants, and give every region far from the change the polygon it had. The partition's
/// repair counts and the refinement's counts are those of this run. `None` when the zone exceeds
/// [`MAX_ZONE_FRACTION`] or `previous` is not a partition of this surface: run [`mesh`].
pub fn remesh_after_change(
    input: &DecompositionInput<'_>,
    previous: &Meshing,
    generators: &[u32],
    change: &PartitionChange<'_>,
    params: &MeshingParams,
) -> Option<(Meshing, LocalRemesh)> {
    let local = repartition(
        input,
        &previous.partition,
        generators,
        change,
        &params.partition,
        MAX_ZONE_FRACTION,
    )?;
    let mut partition = local.partition;
    let nr = partition.region_count();
    let mut changed = vec![false; nr];
    for &r in &local.changed_regions {
        changed[r as usize] = true;
    }
    let mut examined = changed.clone();
    for (f, &r) in partition.region_of_facet.iter().enumerate() {
        if changed[r as usize] {
            for &k in &input.topology.neighbors[f] {
                if k != NO_FACET {
                    examined[partition.region_of_facet[k as usize] as usize] = true;
                }
            }
        }
    }
    let refined_regions = examined.iter().filter(|&&e| e).count();
    let size = |p: &Partition| {
        let mut size = vec![0u32; p.region_count()];
        for &r in &p.region_of_facet {
            size[r as usize] += 1;
        }
        size
    };
    let size_before = size(&partition);
    let moved: Vec<u32> = {
        let mut moved: Vec<u32> = change
            .facets
            .iter()
            .flat_map(|&f| input.triangles[f as usize])
            .collect();
        moved.sort_unstable();
        moved.dedup();
        moved
    };
    let mut extraction = extract_after_change(
        input.positions,
        input.triangles,
        input.topology,
        &partition,
        &previous.partition.region_of_facet,
        &previous.extraction,
        &moved,
    );
    let refine = refine_regions(
        input,
        &mut partition,
        &mut extraction,
        &params.refine,
        Some(examined),
    );
    // The refinement only moves facets out of the regions it splits into regions it appends.
    let size_after = size(&partition);
    let stats = LocalRemesh {
        zone_facets: local.zone_facets,
        changed_regions: (0..partition.region_count())
            .filter(|&r| r >= nr || changed[r] || size_after[r] != size_before[r])
            .map(|r| r as u32)
            .collect(),
        refined_regions,
    };
    Some((
        collapsed(input, partition, extraction, refine, params.beta),
        stats,
    ))
}

/// Re-runs only the short-edge collapse of `meshing` with a new β (the partition and extraction
/// do not depend on β).
pub fn recollapse(input: &DecompositionInput<'_>, meshing: &mut Meshing, beta: f64) {
    // The collapse reads each region generator's corner vertices: found over its covering set
    // where the metric stage deferred them.
    let n = input.geometry.len();
    let polygon_metric: Vec<FacetMetric> = meshing
        .partition
        .region_generator
        .par_iter()
        .map_init(
            || None,
            |buffers: &mut Option<(EpochSet, Vec<u32>)>, &g| {
                let m = input.metrics[g as usize];
                if m.has_corners() {
                    return m;
                }
                let (seen, stack) = buffers.get_or_insert_with(|| (EpochSet::new(n), Vec::new()));
                FacetMetric {
                    corners: facet_corners(input, g, seen, stack),
                    ..m
                }
            },
        )
        .collect();
    let (facet_offsets, facet_ids) = meshing.partition.facets_by_region();
    let ex = &meshing.extraction;
    let collapsed = collapse_short_edges(
        &ex.mesh,
        &CollapseInput {
            polygon_metric: &polygon_metric,
            mesh_vertex: &ex.mesh_vertex,
            on_boundary: &ex.on_boundary,
            locked: &ex.locked,
            facet_offsets: &facet_offsets,
            facet_ids: &facet_ids,
            geometry: input.geometry,
            cos_epsilon: input.cos_epsilon,
        },
        beta,
    );
    meshing.mesh_vertex = collapsed
        .kept
        .iter()
        .map(|&v| ex.mesh_vertex[v as usize])
        .collect();
    meshing.mesh = collapsed.mesh;
    meshing.collapse = collapsed.stats;
}

/// An `f64` heap key ordered by `total_cmp`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct OrdF64(pub(crate) f64);

impl Eq for OrdF64 {}

impl PartialOrd for OrdF64 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrdF64 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}
