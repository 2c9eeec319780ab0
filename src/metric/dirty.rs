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

use crate::topology::{NO_FACET, Topology};
use glam::DVec3;

/// Radians added to both thresholds: dot products of unit vectors are rounded, and the set must
/// stay a superset.
const MARGIN: f64 = 1e-7;

/// D_M for an edit whose touched facets (plus ring) are `seeds`, with one 2ε-flood per seed and per
/// normal field, deduplicated with epoch stamps. `normal_fields` are per-facet unit normals indexed
/// by facet id (typically the normals before and after the edit). Returns sorted facet ids without
/// repeats. Seeds out of range are ignored.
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
    let mut stamp = vec![0u32; n];
    let mut epoch = 0u32;
    let mut dirty = vec![false; n];
    let mut out = Vec::new();
    let mut stack = Vec::new();
    for normals in normal_fields {
        assert_eq!(normals.len(), n, "one normal per facet");
        for &h in seeds {
            if h as usize >= n {
                continue;
            }
            epoch += 1;
            let nh = normals[h as usize];
            stamp[h as usize] = epoch;
            stack.clear();
            stack.push(h);
            while let Some(g) = stack.pop() {
                if !dirty[g as usize] && normals[g as usize].dot(nh) >= cos_member {
                    dirty[g as usize] = true;
                    out.push(g);
                }
                for &k in &topology.neighbors[g as usize] {
                    if k != NO_FACET
                        && stamp[k as usize] != epoch
                        && normals[k as usize].dot(nh) >= cos_path
                    {
                        stamp[k as usize] = epoch;
                        stack.push(k);
                    }
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// The facets of `candidates` (typically [`metric_dirty_set`]) whose tolerance region B(f, ε)
/// contains an edited facet under `old_normals` or under `new_normals`: the others keep their
/// metric bit for bit. (If neither flood from f meets an edited facet, both floods make the same
/// decision at every step — an unedited facet has the same normal in both, and an edited one
/// accepted by either would be a member — so B is the same set, of unedited facets, whose corners
/// did not move.) Uses the flood predicate of the metric itself, `n_k · n_f ≥ cos ε`.
/// `edited[f]` marks the facets whose geometry changed; returns sorted ids.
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
    let mut stamp = vec![0u32; n];
    let mut epoch = 0u32;
    let mut stack = Vec::new();
    let mut meets = |normals: &[DVec3], f: u32| {
        epoch += 1;
        let nf = normals[f as usize];
        stamp[f as usize] = epoch;
        stack.clear();
        stack.push(f);
        while let Some(g) = stack.pop() {
            if edited[g as usize] {
                return true;
            }
            for &k in &topology.neighbors[g as usize] {
                if k != NO_FACET
                    && stamp[k as usize] != epoch
                    && normals[k as usize].dot(nf) >= cos_epsilon
                {
                    stamp[k as usize] = epoch;
                    stack.push(k);
                }
            }
        }
        false
    };
    let mut out: Vec<u32> = candidates
        .iter()
        .copied()
        .filter(|&f| meets(old_normals, f) || meets(new_normals, f))
        .collect();
    out.sort_unstable();
    out
}
