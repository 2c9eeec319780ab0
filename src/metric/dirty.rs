//! The metric dirty set of a mesh edit (`notes/algorithm.md` §7).
//!
//! If h ∈ B(f, ε) then every facet on the path from f to h lies within ε of n_f, hence within 2ε of
//! n_h, and ∠(n_f, n_h) ≤ ε. So every facet f whose tolerance region contains h is in
//! {f ∈ C_{2ε}(h) : ∠(n_f, n_h) ≤ ε}, where C_{2ε}(h) is the edge-connected component of h among the
//! facets within 2ε of n_h. Taking the union over the facets h an edit touched (their geometry, and
//! the ring around them), once with the normals before the edit and once with those after, gives a
//! superset of every facet whose tolerance region — and hence metric — can have changed:
//!
//!   D_M = ⋃_{normals ∈ {old, new}} ⋃_{h ∈ seeds} {f ∈ C_{2ε}(h) : ∠(n_f, n_h) ≤ ε}.
//!
//! The angle tests carry a small margin so that rounding in the dot products can only enlarge the
//! set.

use crate::epoch::EpochSet;
use crate::topology::{NO_FACET, Topology};
use glam::DVec3;
use rayon::prelude::*;

/// Radians added to both thresholds: dot products of unit vectors are rounded, and the set must
/// stay a superset.
const MARGIN: f64 = 1e-7;

/// D_M for an edit whose touched facets (plus ring) are `seeds`, with one 2ε-flood per seed and per
/// normal field (in parallel on the current rayon pool), deduplicated with epoch stamps.
/// `normal_fields` are per-facet unit normals indexed by facet id (typically the normals before and
/// after the edit). Returns sorted facet ids without repeats. Seeds out of range are ignored.
///
/// # Panics
/// If a normal field's length differs from the topology's facet count.
pub fn metric_dirty_set(
    topology: &Topology,
    normal_fields: &[&[DVec3]],
    seeds: &[u32],
    epsilon_deg: f64,
) -> Vec<u32> {
    let n = topology.facet_count();
    let eps = epsilon_deg.to_radians();
    let cos_member = (eps + MARGIN).min(std::f64::consts::PI).cos();
    let cos_path = (2.0 * eps + MARGIN).min(std::f64::consts::PI).cos();
    for normals in normal_fields {
        assert_eq!(normals.len(), n, "one normal per facet");
    }
    let work: Vec<(&[DVec3], u32)> = normal_fields
        .iter()
        .flat_map(|&normals| {
            seeds
                .iter()
                .filter(|&&h| (h as usize) < n)
                .map(move |&h| (normals, h))
        })
        .collect();
    // The floods are independent: in parallel, a chunk of seeds per work item with its own stamps
    // (the union is a set, so the result does not depend on the split).
    let mut out: Vec<u32> = work
        .par_chunks(FLOODS_PER_ITEM)
        .flat_map_iter(|chunk| {
            let mut flood = Flood::new(n);
            // Each chunk reports a facet once, so the union holds at most one copy per chunk.
            let mut member = EpochSet::new(n);
            let mut out = Vec::new();
            for &(normals, h) in chunk {
                let nh = normals[h as usize];
                flood.run(
                    topology,
                    h,
                    |g| normals[g as usize].dot(nh) >= cos_path,
                    |g| {
                        if !member.contains(g) && normals[g as usize].dot(nh) >= cos_member {
                            member.insert(g);
                            out.push(g);
                        }
                        false
                    },
                );
            }
            out
        })
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// Floods per parallel work item in [`metric_dirty_set`] and [`regions_meeting`].
const FLOODS_PER_ITEM: usize = 64;

/// A depth-first edge flood over an [`EpochSet`], reused across floods.
struct Flood {
    seen: EpochSet,
    stack: Vec<u32>,
}

impl Flood {
    fn new(n: usize) -> Self {
        Flood {
            seen: EpochSet::new(n),
            stack: Vec::new(),
        }
    }

    /// Floods from `start` through neighbours admitted by `admit`, calling `visit` on each facet
    /// reached (`start` included); stops, returning true, as soon as `visit` does.
    fn run(
        &mut self,
        topology: &Topology,
        start: u32,
        admit: impl Fn(u32) -> bool,
        mut visit: impl FnMut(u32) -> bool,
    ) -> bool {
        self.seen.clear();
        self.seen.insert(start);
        self.stack.clear();
        self.stack.push(start);
        while let Some(g) = self.stack.pop() {
            if visit(g) {
                return true;
            }
            for &k in &topology.neighbors[g as usize] {
                if k != NO_FACET && !self.seen.contains(k) && admit(k) {
                    self.seen.insert(k);
                    self.stack.push(k);
                }
            }
        }
        false
    }
}

/// The facets of `candidates` (typically [`metric_dirty_set`]) whose tolerance region B(f, ε)
/// contains an edited facet under `old_normals` or under `new_normals`: the others keep their
/// metric bit for bit. (If neither flood from f meets an edited facet, both floods make the same
/// decision at every step — an unedited facet has the same normal in both, and an edited one
/// accepted by either would be a member — so B is the same set, of unedited facets, whose corners
/// did not move.) Uses the flood predicate of the metric itself, `n_k · n_f ≥ cos ε`.
/// `edited[f]` marks the facets whose geometry changed; returns sorted ids. The floods run in
/// parallel on the current rayon pool.
///
/// # Panics
/// If a slice's length differs from the topology's facet count.
pub fn regions_meeting(
    topology: &Topology,
    old_normals: &[DVec3],
    new_normals: &[DVec3],
    edited: &[bool],
    candidates: &[u32],
    cos_epsilon: f64,
) -> Vec<u32> {
    let n = topology.facet_count();
    assert!(old_normals.len() == n && new_normals.len() == n && edited.len() == n);
    // Each candidate's floods are independent: in parallel, with one stamp array per work item.
    let mut out: Vec<u32> = candidates
        .par_chunks(FLOODS_PER_ITEM)
        .flat_map_iter(|chunk| {
            let mut flood = Flood::new(n);
            let mut meets = |normals: &[DVec3], f: u32| {
                let nf = normals[f as usize];
                flood.run(
                    topology,
                    f,
                    |k| normals[k as usize].dot(nf) >= cos_epsilon,
                    |g| edited[g as usize],
                )
            };
            chunk
                .iter()
                .copied()
                .filter(|&f| meets(old_normals, f) || meets(new_normals, f))
                .collect::<Vec<u32>>()
        })
        .collect();
    out.sort_unstable();
    out
}
