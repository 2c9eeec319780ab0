//! Tolerance refinement: regions whose facets stray beyond ε from their polygon are split.
//!
//! The partition's crease guard keeps every facet of a region within ε of its generator's metric
//! normal n̄_g, but the output polygon is flat, with the Newell normal n(P_r) of its corner loop,
//! and on a curved region n(P_r) is not n̄_g: facets near the region's far edges can then deviate
//! from their polygon by more than ε (torus.stl at ε = 15°: 5% of the area). The paper's method
//! does not bound this; the product promises it, so this pass (an extension) enforces it where it
//! pays:
//!
//! - the stray area of region r is A⁺_r = Σ {area(f) : f ∈ r, ∠(n_f, n(P_r)) > ε};
//! - a region of at least [`RefineParams::min_facets`] facets with A⁺_r > `max_stray_fraction` ·
//!   area(r) is split in two by a two-source flood inside it from its two most divergent facets,
//!   f₁ = argmax_f ∠(n_f, n(P_r)) and f₂ = argmax_f ∠(n_f, n_{f₁}) (smallest ids on ties): facets
//!   are popped in increasing 1 − n_h·n_{source} and each joins the source of the wave that reaches
//!   it first, so each half is edge-connected and holds the facets whose normals lie nearer its
//!   source's. Both halves keep r's generator (its metric measures the collapse);
//! - the partition is repaired into disks again and re-extracted, for at most
//!   [`RefineParams::rounds`] rounds or until no region is split.
//!
//! Deterministic: every choice depends on the partition and the geometry only.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use super::OrdF64;
use super::extract::{Extraction, extract_after_change};
use super::partition::{Partition, repair_disks};
use crate::decomposition::DecompositionInput;
use crate::topology::NO_FACET;

/// Parameters of the tolerance refinement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineParams {
    /// Rounds of splitting and re-extraction; 0 disables the refinement.
    pub rounds: usize,
    /// A region is split when more than this fraction of its area deviates beyond ε from its
    /// polygon's normal.
    pub max_stray_fraction: f64,
    /// Regions with fewer facets are never split.
    pub min_facets: usize,
}

impl Default for RefineParams {
    fn default() -> Self {
        RefineParams {
            rounds: 3,
            max_stray_fraction: 0.15,
            min_facets: 8,
        }
    }
}

/// What the refinement did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct RefineStats {
    /// Rounds that split at least one region.
    pub rounds: usize,
    /// Regions split for their stray area.
    pub splits: usize,
}

/// The regions to split: those with at least `min_facets` facets whose stray area exceeds the
/// fraction, each with its two sources (f₁, f₂).
fn regions_to_split(
    input: &DecompositionInput<'_>,
    partition: &Partition,
    extraction: &Extraction,
    params: &RefineParams,
    only: Option<&[bool]>,
) -> Vec<(u32, u32, u32)> {
    let (offsets, ids) = partition.facets_by_region();
    let cos_eps = input.cos_epsilon;
    let geometry = input.geometry;
    let mut out = Vec::new();
    for r in 0..partition.region_count() {
        let facets = &ids[offsets[r] as usize..offsets[r + 1] as usize];
        if facets.len() < params.min_facets.max(2)
            || r >= extraction.mesh.polygons.len()
            || only.is_some_and(|m| !m[r])
        {
            continue;
        }
        let n = extraction.mesh.newell_normal(r);
        if n == glam::DVec3::ZERO {
            continue;
        }
        let (mut area, mut stray) = (0.0, 0.0);
        // f₁: the smallest n_f·n(P), i.e. the largest angle (smallest id on ties: facets increase).
        let mut f1 = (f64::INFINITY, u32::MAX);
        for &f in facets {
            let g = &geometry[f as usize];
            let c = g.normal.dot(n);
            area += g.area;
            if c < cos_eps {
                stray += g.area;
            }
            if c < f1.0 {
                f1 = (c, f);
            }
        }
        if stray <= params.max_stray_fraction * area {
            continue;
        }
        let n1 = geometry[f1.1 as usize].normal;
        let mut f2 = (f64::INFINITY, u32::MAX);
        for &f in facets {
            let c = geometry[f as usize].normal.dot(n1);
            if c < f2.0 {
                f2 = (c, f);
            }
        }
        if f2.1 != f1.1 {
            out.push((r as u32, f1.1, f2.1));
        }
    }
    out
}

/// Splits region `r` from sources `f1` (keeps `r`) and `f2` (the new region `new`).
fn split(input: &DecompositionInput<'_>, p: &mut Partition, r: u32, f1: u32, f2: u32) {
    let new = p.region_generator.len() as u32;
    p.region_generator.push(p.region_generator[r as usize]);
    p.region_seed[r as usize] = f1;
    p.region_seed.push(f2);
    const FREE: u32 = u32::MAX;
    // Mark the region's facets free; the flood relabels each exactly once.
    let mut heap: BinaryHeap<Reverse<(OrdF64, u32, u32)>> = BinaryHeap::new();
    let mut stack = vec![f1];
    p.region_of_facet[f1 as usize] = FREE;
    while let Some(h) = stack.pop() {
        for &k in &input.topology.neighbors[h as usize] {
            if k != NO_FACET && p.region_of_facet[k as usize] == r {
                p.region_of_facet[k as usize] = FREE;
                stack.push(k);
            }
        }
    }
    let normal = |f: u32| input.geometry[f as usize].normal;
    let sources = [(f1, r), (f2, new)];
    for (src, label) in sources {
        heap.push(Reverse((OrdF64(0.0), src, label)));
    }
    while let Some(Reverse((_, h, label))) = heap.pop() {
        if p.region_of_facet[h as usize] != FREE {
            continue;
        }
        p.region_of_facet[h as usize] = label;
        let ns = if label == r { normal(f1) } else { normal(f2) };
        for &k in &input.topology.neighbors[h as usize] {
            if k != NO_FACET && p.region_of_facet[k as usize] == FREE {
                heap.push(Reverse((OrdF64(1.0 - normal(k).dot(ns)), k, label)));
            }
        }
    }
}

/// Splits the regions that stray beyond ε from their polygons and re-extracts, per the module
/// doc. `extraction` must be the extraction of `partition`; both are updated together.
pub fn refine_to_tolerance(
    input: &DecompositionInput<'_>,
    partition: &mut Partition,
    extraction: &mut Extraction,
    params: &RefineParams,
) -> RefineStats {
    refine_regions(input, partition, extraction, params, None)
}

/// [`refine_to_tolerance`] restricted to the regions `only` marks (by region id; `None`: all) and
/// the regions their splits create.
pub fn refine_regions(
    input: &DecompositionInput<'_>,
    partition: &mut Partition,
    extraction: &mut Extraction,
    params: &RefineParams,
    mut only: Option<Vec<bool>>,
) -> RefineStats {
    let mut stats = RefineStats::default();
    for _ in 0..params.rounds {
        let splits = regions_to_split(input, partition, extraction, params, only.as_deref());
        if splits.is_empty() {
            break;
        }
        let regions_before = partition.region_count();
        let labels_before = partition.region_of_facet.clone();
        for &(r, f1, f2) in &splits {
            split(input, partition, r, f1, f2);
        }
        stats.rounds += 1;
        stats.splits += splits.len();
        let mut split_regions: Vec<u32> = splits.iter().map(|s| s.0).collect();
        split_regions.extend(regions_before as u32..partition.region_count() as u32);
        repair_disks(input, partition, Some(split_regions));
        if let Some(mask) = only.as_mut() {
            mask.resize(partition.region_count(), true);
        }
        *extraction = extract_after_change(
            input.positions,
            input.triangles,
            input.topology,
            partition,
            &labels_before,
            extraction,
            &[],
        );
    }
    stats
}
