//! The anisotropic discrete Voronoi partition (paper §5) and its repair into topological disks.
//!
//! **Flooding.** Every placed generator g seeds a region at its own facet. A global min-heap holds
//! (d∞^{𝓜_g}(c(h), Γ_g), h, region): facets are popped in increasing anisotropic distance to the
//! off-centre Γ of their own generator, each measured in that generator's metric. A popped,
//! unassigned facet joins the region and pushes its unassigned edge neighbours with the same
//! generator. The keys are not path lengths, so the order is not monotone along a path; regions are
//! nevertheless edge-connected by construction.
//!
//! **Crease guard** (`notes/algorithm.md` §4.1). A facet h may join g's region only if
//! n_h · n̄_g ≥ cos ε, where n̄_g is the normal of g's metric (the average normal of B(g, ε)). Every
//! facet of a region is then within ε of one normal, so no region spans a crease sharper than 2ε;
//! n̄_g rather than g's own normal centres that cone on the region, whose polygon normal is close
//! to n̄_g (torus.stl at ε = 15° with the lazy decomposition: 94.3% of the area within ε with n_g,
//! at least 95% with n̄_g). Facets left
//! over (orphans the decomposition left where no placed metric fits) may be flooded in a second
//! pass under a relaxed guard (off by default, [`PartitionParams::relaxed_pass`]): n_h · n̄_g ≥
//! cos 2ε, and the dihedral angle between h and each of its neighbours already in the region at
//! most 2ε, so no edge inside a region is sharper than 2ε either way. In a third pass, each facet
//! still unassigned (the smallest first) seeds a new region with its own metric under the strict
//! guard, until every facet is assigned.
//!
//! **Slivers.** A region at most a tenth of the area of a neighbour whose metric normal is within ε
//! of all its facets is absorbed into it ([`PartitionParams::sliver_ratio`]): narrow leftovers
//! between regions, which would otherwise become tiny polygons and T-junctions, join their larger
//! neighbour without breaking the guard.
//!
//! **Repair** (§4.2). A region is a topological disk when it is edge-connected, its Euler
//! characteristic χ = V − E + F is 1 and no vertex is a pinch (its fan meets the region in two or
//! more wedges). A region that is not (an annulus around a cylinder, a cap holding an island, a
//! closed component, a pinched region) is split in two by a two-source breadth-first flood inside
//! it, from its seed and from its facet farthest (in hops) from the seed; both halves keep the
//! host's generator. Each split adds a region and a single facet is always a disk, so the repair
//! terminates.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use super::OrdF64;
use crate::decomposition::DecompositionInput;
use crate::epoch::EpochSet;
use crate::topology::NO_FACET;

/// Marks a facet not assigned to any region yet.
pub const UNASSIGNED: u32 = u32::MAX;

/// Parameters of the partition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PartitionParams {
    /// Keep every facet of a region within ε of its generator's metric normal (the crease guard).
    pub crease_guard: bool,
    /// Let the regions grow into leftover facets under the relaxed guard (second pass) before
    /// orphans seed regions of their own. Off by default: it trades normal accuracy for fewer
    /// polygons (bunny at ε = 15°: 1,109 instead of 1,571 polygons, but 89% instead of 97% of the
    /// area within ε).
    pub relaxed_pass: bool,
    /// Slivers: a region whose area is at most this fraction of a neighbour's, and whose facets
    /// are all within ε of that neighbour's metric normal, is absorbed into it (the one with the
    /// longest shared border; see `absorb_slivers`). 0 disables; so does turning the crease guard
    /// off (the flood is then the paper's plain one). Default 0.1, chosen on the
    /// shared meshes at ε = 15° (decision 0012).
    pub sliver_ratio: f64,
}

impl Default for PartitionParams {
    fn default() -> Self {
        PartitionParams {
            crease_guard: true,
            relaxed_pass: false,
            sliver_ratio: 0.1,
        }
    }
}

/// What the repair changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct PartitionRepairs {
    /// Facets that joined a region in the second pass, under the relaxed guard.
    pub relaxed_facets: usize,
    /// Regions seeded in the third pass for facets no generator could reach.
    pub orphan_regions: usize,
    /// Non-disk regions split in two.
    pub splits: usize,
    /// Sliver regions absorbed into a larger neighbour.
    pub absorbed: usize,
}

/// A partition of the facets into regions, each a topological disk.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Partition {
    /// The region of each facet.
    pub region_of_facet: Vec<u32>,
    /// The generator facet of each region: its metric 𝓜 is the region's metric.
    pub region_generator: Vec<u32>,
    /// The facet each region was seeded at.
    pub region_seed: Vec<u32>,
    /// What the repair changed.
    pub repairs: PartitionRepairs,
}

impl Partition {
    /// Number of regions.
    pub fn region_count(&self) -> usize {
        self.region_generator.len()
    }

    /// The facets of every region, in increasing facet order (CSR: offsets, ids).
    pub fn facets_by_region(&self) -> (Vec<u32>, Vec<u32>) {
        let nr = self.region_count();
        let mut offsets = vec![0u32; nr + 1];
        for &r in &self.region_of_facet {
            offsets[r as usize + 1] += 1;
        }
        for r in 0..nr {
            offsets[r + 1] += offsets[r];
        }
        let mut cursor = offsets.clone();
        let mut ids = vec![0u32; self.region_of_facet.len()];
        for (f, &r) in self.region_of_facet.iter().enumerate() {
            ids[cursor[r as usize] as usize] = f as u32;
            cursor[r as usize] += 1;
        }
        (offsets, ids)
    }
}

/// Heap key: (d∞, region, facet), smallest first; the region and facet break ties deterministically.
type Key = Reverse<(OrdF64, u32, u32)>;

/// Floods the surface from `generators` (generator facet ids, each carrying its metric) and repairs
/// the regions into disks. Deterministic: the result depends on the generator set only.
pub fn partition(
    input: &DecompositionInput<'_>,
    generators: &[u32],
    params: &PartitionParams,
) -> Partition {
    let n = input.geometry.len();
    let mut p = Partition {
        region_of_facet: vec![UNASSIGNED; n],
        ..Partition::default()
    };
    let mut heap: BinaryHeap<Key> = BinaryHeap::new();
    let mut sorted = generators.to_vec();
    sorted.sort_unstable();
    sorted.dedup();
    seed_regions(&mut p, &sorted);
    for r in 0..p.region_count() as u32 {
        let seed = p.region_seed[r as usize];
        push_neighbors(input, params, Guard::Strict, &mut p, &mut heap, seed, r);
    }
    drain(input, params, Guard::Strict, &mut p, &mut heap);
    // Second pass: the regions grow into the facets left over under the relaxed guard.
    for f in 0..n as u32 {
        let r = p.region_of_facet[f as usize];
        if r != UNASSIGNED && params.relaxed_pass {
            push_neighbors(input, params, Guard::Relaxed, &mut p, &mut heap, f, r);
        }
    }
    drain(input, params, Guard::Relaxed, &mut p, &mut heap);
    seed_orphans(input, params, &mut p, &mut heap, 0..n as u32);
    if params.sliver_ratio > 0.0 && params.crease_guard {
        let (alive, _) = absorb_slivers(input, params.sliver_ratio, &mut p, None);
        compact_in_order(&mut p, &alive);
    }
    repair_disks(input, &mut p, None);
    p
}

/// Appends a region seeded at each generator facet of `generators` (sorted, distinct), with that
/// generator.
fn seed_regions(p: &mut Partition, generators: &[u32]) {
    for &g in generators {
        let r = p.region_generator.len() as u32;
        p.region_generator.push(g);
        p.region_seed.push(g);
        p.region_of_facet[g as usize] = r;
    }
}

/// Third pass: each facet of `facets` (in increasing id) still unassigned seeds a region of its
/// own, flooded under the strict guard.
fn seed_orphans(
    input: &DecompositionInput<'_>,
    params: &PartitionParams,
    p: &mut Partition,
    heap: &mut BinaryHeap<Key>,
    facets: impl IntoIterator<Item = u32>,
) {
    for f in facets {
        if p.region_of_facet[f as usize] != UNASSIGNED {
            continue;
        }
        let r = p.region_generator.len() as u32;
        p.region_generator.push(f);
        p.region_seed.push(f);
        p.region_of_facet[f as usize] = r;
        p.repairs.orphan_regions += 1;
        push_neighbors(input, params, Guard::Strict, p, heap, f, r);
        drain(input, params, Guard::Strict, p, heap);
    }
}

/// What changed since a partition was made, for [`repartition`].
#[derive(Clone, Copy, Debug, Default)]
pub struct PartitionChange<'a> {
    /// Generator facets that were added or removed, or whose metric changed (a region's metric
    /// is its generator's, orphan regions' included).
    pub generators: &'a [u32],
    /// Facets whose geometry (centroid, normal, area) changed.
    pub facets: &'a [u32],
}

/// The result of [`repartition`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Repartition {
    /// The new partition.
    pub partition: Partition,
    /// Regions (ids of the new partition, increasing) that are new or changed. Every other region
    /// is a region of the previous partition with the same facets, generator and seed.
    pub changed_regions: Vec<u32>,
    /// Facets of the re-flooded zone.
    pub zone_facets: usize,
}

/// Re-partitions only where `change` can matter (`notes/algorithm.md` §7, decision 0016): the
/// *core* regions of `previous` — those whose generator is in `change.generators`, those holding an
/// added generator's facet or an edited facet — and the regions edge-adjacent to them form the
/// zone. Its facets are reset and flooded again as [`partition`] does (strict flood from the
/// placed generators whose facet lies in the zone, then the relaxed pass and the orphans), with
/// every region outside the zone kept as a wall; the sliver pass may absorb only zone regions,
/// and the disk repair checks the zone's regions and those that absorbed one. Kept regions keep
/// their ids, except where the last regions move into the ids the zone freed (so that a region's
/// id, and its polygon's, changes only near the change or at the end of the list).
///
/// The result is a valid partition (every facet in one region, every region a disk, the crease
/// guard kept) but not always the one [`partition`] would give on the same generators: a kept
/// region cannot grow into the zone. Returns `None`, leaving the work to [`partition`], when the
/// zone holds more than `max_zone_fraction` of the facets. O(N) scans plus the zone's flood.
pub fn repartition(
    input: &DecompositionInput<'_>,
    previous: &Partition,
    generators: &[u32],
    change: &PartitionChange<'_>,
    params: &PartitionParams,
    max_zone_fraction: f64,
) -> Option<Repartition> {
    let n = input.geometry.len();
    let old = &previous.region_of_facet;
    let nr = previous.region_count();
    if old.len() != n || old.iter().any(|&r| r as usize >= nr) {
        return None;
    }
    let mut changed: Vec<u32> = change.generators.to_vec();
    changed.sort_unstable();
    changed.dedup();
    let mut core = vec![false; nr];
    for (r, g) in previous.region_generator.iter().enumerate() {
        core[r] = changed.binary_search(g).is_ok();
    }
    for &f in changed.iter().chain(change.facets) {
        if (f as usize) < n {
            core[old[f as usize] as usize] = true;
        }
    }
    let mut zone = core.clone();
    for (f, &r) in old.iter().enumerate() {
        if core[r as usize] {
            for &k in &input.topology.neighbors[f] {
                if k != NO_FACET {
                    zone[old[k as usize] as usize] = true;
                }
            }
        }
    }
    let zone_facets: Vec<u32> = (0..n as u32)
        .filter(|&f| zone[old[f as usize] as usize])
        .collect();
    if zone_facets.len() as f64 > max_zone_fraction * n as f64 {
        return None;
    }
    // Kept regions keep their ids; the zone's regions are dead until the compaction, its facets
    // unassigned, and its new regions are appended.
    let mut p = Partition {
        region_of_facet: old
            .iter()
            .map(|&r| if zone[r as usize] { UNASSIGNED } else { r })
            .collect(),
        region_generator: previous.region_generator.clone(),
        region_seed: previous.region_seed.clone(),
        repairs: PartitionRepairs::default(),
    };
    // The placed generators whose facet lies in the zone seed its regions.
    let mut seeds: Vec<u32> = generators
        .iter()
        .copied()
        .filter(|&g| (g as usize) < n && p.region_of_facet[g as usize] == UNASSIGNED)
        .collect();
    seeds.sort_unstable();
    seeds.dedup();
    seed_regions(&mut p, &seeds);
    let mut heap: BinaryHeap<Key> = BinaryHeap::new();
    for r in nr as u32..p.region_count() as u32 {
        let seed = p.region_seed[r as usize];
        push_neighbors(input, params, Guard::Strict, &mut p, &mut heap, seed, r);
    }
    drain(input, params, Guard::Strict, &mut p, &mut heap);
    if params.relaxed_pass {
        // Every region next to a facet still unassigned may grow into it, kept ones included.
        for &h in &zone_facets {
            if p.region_of_facet[h as usize] != UNASSIGNED {
                continue;
            }
            for &f in &input.topology.neighbors[h as usize] {
                if f != NO_FACET && p.region_of_facet[f as usize] != UNASSIGNED {
                    let r = p.region_of_facet[f as usize];
                    push_neighbors(input, params, Guard::Relaxed, &mut p, &mut heap, f, r);
                }
            }
        }
        drain(input, params, Guard::Relaxed, &mut p, &mut heap);
    }
    seed_orphans(
        input,
        params,
        &mut p,
        &mut heap,
        zone_facets.iter().copied(),
    );
    // The new regions are touched, and a kept region that grew (the relaxed pass).
    let mut touched: Vec<bool> = (0..p.region_count()).map(|r| r >= nr).collect();
    for &f in &zone_facets {
        let r = p.region_of_facet[f as usize] as usize;
        touched[r] = true;
    }
    let mut alive: Vec<bool> = (0..p.region_count()).map(|r| r >= nr || !zone[r]).collect();
    if params.sliver_ratio > 0.0 && params.crease_guard {
        let candidates: Vec<bool> = (0..p.region_count()).map(|r| r >= nr).collect();
        let (kept, grew) = absorb_slivers(input, params.sliver_ratio, &mut p, Some(&candidates));
        for r in 0..alive.len() {
            alive[r] &= kept[r];
            touched[r] |= grew[r];
        }
    }
    let new_id = compact_filling_holes(&mut p, &alive);
    let mut moved = vec![false; p.region_count()];
    for (r, &id) in new_id.iter().enumerate() {
        if id != UNASSIGNED {
            moved[id as usize] = touched[r];
        }
    }
    let mut touched = moved;
    let suspects: Vec<u32> = (0..p.region_count() as u32)
        .filter(|&r| touched[r as usize])
        .collect();
    repair_disks(input, &mut p, Some(suspects));
    // A split keeps one half under the suspect's id and appends the other.
    touched.resize(p.region_count(), true);
    Some(Repartition {
        changed_regions: (0..p.region_count() as u32)
            .filter(|&r| touched[r as usize])
            .collect(),
        zone_facets: zone_facets.len(),
        partition: p,
    })
}

/// Absorbs sliver regions into neighbours. Regions are taken by increasing area (then id); region
/// a joins the neighbour b with the longest shared border among those with
/// `area(a) ≤ ratio · area(b)` whose strict guard admits every facet of a (n_h · n̄_b ≥ cos ε, n̄_b
/// the metric normal of b's generator), so the partition's invariant — every facet of a region
/// within ε of its generator's metric normal — still holds. A region no neighbour admits stays. The
/// merged region keeps b's generator and seed and is a candidate again for larger neighbours.
/// The disk repair that follows splits any union that is not a disk. Each region is scanned once
/// when its turn comes (its facets and their neighbours).
///
/// `candidates` (by region id; `None`: every region) restricts which regions may be absorbed; any
/// region may absorb. Returns, by region id, whether it is still alive (not absorbed) and whether
/// it absorbed a region; the caller compacts the ids.
fn absorb_slivers(
    input: &DecompositionInput<'_>,
    ratio: f64,
    p: &mut Partition,
    candidates: Option<&[bool]>,
) -> (Vec<bool>, Vec<bool>) {
    let nr = p.region_count();
    let (offsets, ids) = p.facets_by_region();
    let mut members: Vec<Vec<u32>> = (0..nr)
        .map(|r| ids[offsets[r] as usize..offsets[r + 1] as usize].to_vec())
        .collect();
    let mut area: Vec<f64> = members
        .iter()
        .map(|m| m.iter().map(|&f| input.geometry[f as usize].area).sum())
        .collect();
    let mut order: Vec<u32> = (0..nr as u32)
        .filter(|&r| candidates.is_none_or(|c| c[r as usize]))
        .collect();
    let mut grew = vec![false; nr];
    order.sort_by(|&a, &b| {
        area[a as usize]
            .total_cmp(&area[b as usize])
            .then(a.cmp(&b))
    });
    let mut alive = vec![true; nr];
    let mut border: Vec<(u32, f64)> = Vec::new();
    for a in order {
        let a = a as usize;
        if !alive[a] {
            continue;
        }
        border.clear();
        for &f in &members[a] {
            let t = input.triangles[f as usize];
            for (i, &k) in input.topology.neighbors[f as usize].iter().enumerate() {
                if k == NO_FACET || p.region_of_facet[k as usize] as usize == a {
                    continue;
                }
                let b = p.region_of_facet[k as usize];
                let length = input.positions[t[i] as usize]
                    .distance(input.positions[t[(i + 1) % 3] as usize]);
                match border.iter_mut().find(|e| e.0 == b) {
                    Some(e) => e.1 += length,
                    None => border.push((b, length)),
                }
            }
        }
        let admits = |b: u32| {
            let normal = input.metrics[p.region_generator[b as usize] as usize].normal;
            area[a] <= ratio * area[b as usize]
                && members[a]
                    .iter()
                    .all(|&f| input.geometry[f as usize].normal.dot(normal) >= input.cos_epsilon)
        };
        let Some(b) = border
            .iter()
            .filter(|&&(b, _)| admits(b))
            .max_by(|x, y| x.1.total_cmp(&y.1).then(y.0.cmp(&x.0)))
            .map(|e| e.0 as usize)
        else {
            continue;
        };
        let moved = std::mem::take(&mut members[a]);
        for &f in &moved {
            p.region_of_facet[f as usize] = b as u32;
        }
        members[b].extend(moved);
        area[b] += area[a];
        alive[a] = false;
        grew[b] = true;
        p.repairs.absorbed += 1;
    }
    (alive, grew)
}

/// Removes the regions `alive` does not mark (none of them may hold a facet), keeping the others
/// in their order. Returns the new id of every old region ([`UNASSIGNED`] for a removed one).
fn compact_in_order(p: &mut Partition, alive: &[bool]) -> Vec<u32> {
    let mut new_id = vec![UNASSIGNED; alive.len()];
    let mut next = 0;
    for (r, _) in alive.iter().enumerate().filter(|e| *e.1) {
        new_id[r] = next as u32;
        next += 1;
    }
    relabel(p, &new_id, next);
    new_id
}

/// Removes the regions `alive` does not mark (none of them may hold a facet) by moving the
/// highest live regions into the lowest holes, so that most regions keep their id. Returns the new
/// id of every old region ([`UNASSIGNED`] for a removed one).
fn compact_filling_holes(p: &mut Partition, alive: &[bool]) -> Vec<u32> {
    let mut new_id: Vec<u32> = (0..alive.len() as u32).collect();
    let live = alive.iter().filter(|&&a| a).count();
    let mut holes = (0..live).filter(|&r| !alive[r]);
    for r in (live..alive.len()).filter(|&r| alive[r]) {
        new_id[r] = holes
            .next()
            .expect("as many holes below as live regions above") as u32;
    }
    for (r, id) in new_id.iter_mut().enumerate() {
        if !alive[r] {
            *id = UNASSIGNED;
        }
    }
    relabel(p, &new_id, live);
    new_id
}

/// Gives old region `r` the id `new_id[r]` (removed when [`UNASSIGNED`]); `count` regions remain.
fn relabel(p: &mut Partition, new_id: &[u32], count: usize) {
    let mut generator = vec![0; count];
    let mut seed = vec![0; count];
    for (r, &id) in new_id.iter().enumerate() {
        if id != UNASSIGNED {
            generator[id as usize] = p.region_generator[r];
            seed[id as usize] = p.region_seed[r];
        }
    }
    p.region_generator = generator;
    p.region_seed = seed;
    for r in p.region_of_facet.iter_mut() {
        *r = new_id[*r as usize];
    }
}

/// Which crease guard a flood applies, n̄_g being the metric normal of the region's generator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Guard {
    /// n_h · n̄_g ≥ cos ε.
    Strict,
    /// n_h · n̄_g ≥ cos 2ε, and n_h · n_j ≥ cos 2ε for every edge neighbour j of h already in the
    /// region: every edge inside the region still has a dihedral angle of at most 2ε.
    Relaxed,
}

fn may_join(
    input: &DecompositionInput<'_>,
    params: &PartitionParams,
    guard: Guard,
    p: &Partition,
    r: u32,
    h: u32,
) -> bool {
    if !params.crease_guard {
        return true;
    }
    let g = p.region_generator[r as usize];
    let nh = input.geometry[h as usize].normal;
    let ng = input.metrics[g as usize].normal;
    let cos = input.cos_epsilon;
    match guard {
        Guard::Strict => nh.dot(ng) >= cos,
        Guard::Relaxed => {
            let cos2 = 2.0 * cos * cos - 1.0;
            nh.dot(ng) >= cos2
                && input.topology.neighbors[h as usize].iter().all(|&j| {
                    j == NO_FACET
                        || p.region_of_facet[j as usize] != r
                        || nh.dot(input.geometry[j as usize].normal) >= cos2
                })
        }
    }
}

fn push_neighbors(
    input: &DecompositionInput<'_>,
    params: &PartitionParams,
    guard: Guard,
    p: &mut Partition,
    heap: &mut BinaryHeap<Key>,
    h: u32,
    r: u32,
) {
    let g = p.region_generator[r as usize];
    let m = &input.metrics[g as usize];
    for &k in &input.topology.neighbors[h as usize] {
        if k != NO_FACET
            && p.region_of_facet[k as usize] == UNASSIGNED
            && may_join(input, params, guard, p, r, k)
        {
            let d = m.linf(input.geometry[k as usize].centroid);
            heap.push(Reverse((OrdF64(d), r, k)));
        }
    }
}

fn drain(
    input: &DecompositionInput<'_>,
    params: &PartitionParams,
    guard: Guard,
    p: &mut Partition,
    heap: &mut BinaryHeap<Key>,
) {
    while let Some(Reverse((_, r, h))) = heap.pop() {
        // The relaxed guard depends on the region's facets around h, which may have grown since
        // the push: check again.
        if p.region_of_facet[h as usize] != UNASSIGNED
            || (guard == Guard::Relaxed && !may_join(input, params, guard, p, r, h))
        {
            continue;
        }
        p.region_of_facet[h as usize] = r;
        if guard == Guard::Relaxed {
            p.repairs.relaxed_facets += 1;
        }
        push_neighbors(input, params, guard, p, heap, h, r);
    }
}

/// Whether each region is a topological disk: χ = 1 and no pinch vertex (regions are connected by
/// construction). O(N) over the facets and vertex fans.
pub fn disk_regions(
    input: &DecompositionInput<'_>,
    region_of_facet: &[u32],
    regions: usize,
) -> Vec<bool> {
    // χ_r = V_r − E_r + F_r.
    let mut chi = vec![0i64; regions];
    let mut pinched = vec![false; regions];
    for f in 0..region_of_facet.len() as u32 {
        let r = region_of_facet[f as usize];
        chi[r as usize] += facet_and_edges(input, region_of_facet, f);
    }
    let mut fan_regions: Vec<(u32, u32, u32)> = Vec::new();
    for v in 0..input.positions.len() as u32 {
        fan_wedges(input, region_of_facet, v, &mut fan_regions);
        for &(r, facets, inner2) in &fan_regions {
            chi[r as usize] += 1;
            pinched[r as usize] |= is_pinch(facets, inner2);
        }
    }
    (0..regions).map(|r| chi[r] == 1 && !pinched[r]).collect()
}

/// Whether region `r`, whose facets are `facets`, is a topological disk (as [`disk_regions`]
/// decides), in time proportional to its facets and their vertex fans; `seen` is scratch.
fn region_is_disk(
    input: &DecompositionInput<'_>,
    region_of_facet: &[u32],
    r: u32,
    facets: &[u32],
    seen: &mut EpochSet,
) -> bool {
    let mut chi: i64 = facets
        .iter()
        .map(|&f| facet_and_edges(input, region_of_facet, f))
        .sum();
    let mut fan_regions: Vec<(u32, u32, u32)> = Vec::new();
    seen.clear();
    for &f in facets {
        for v in input.triangles[f as usize] {
            if !seen.insert(v) {
                continue;
            }
            fan_wedges(input, region_of_facet, v, &mut fan_regions);
            let &(_, count, inner2) = fan_regions
                .iter()
                .find(|e| e.0 == r)
                .expect("v is a vertex of a facet of r");
            if is_pinch(count, inner2) {
                return false;
            }
            chi += 1;
        }
    }
    chi == 1
}

/// Facet f's share of its region's F − E: 1 for the facet, −1 for each border edge (counted once
/// per side) and for each inner edge seen from its smaller facet (so once).
fn facet_and_edges(input: &DecompositionInput<'_>, region_of_facet: &[u32], f: u32) -> i64 {
    let r = region_of_facet[f as usize];
    let mut share = 1;
    for &k in &input.topology.neighbors[f as usize] {
        if k == NO_FACET || region_of_facet[k as usize] != r || f < k {
            share -= 1;
        }
    }
    share
}

/// Per region around vertex v: (region, facets of the fan in it, edges at v inside it counted
/// twice), into `out`.
fn fan_wedges(
    input: &DecompositionInput<'_>,
    region_of_facet: &[u32],
    v: u32,
    out: &mut Vec<(u32, u32, u32)>,
) {
    out.clear();
    for &f in input.topology.vertex_facets(v) {
        let r = region_of_facet[f as usize];
        let t = input.triangles[f as usize];
        let mut inner = 0;
        for i in 0..3 {
            if t[i] == v || t[(i + 1) % 3] == v {
                let k = input.topology.neighbors[f as usize][i];
                if k != NO_FACET && region_of_facet[k as usize] == r {
                    inner += 1;
                }
            }
        }
        match out.iter_mut().find(|e| e.0 == r) {
            Some(e) => {
                e.1 += 1;
                e.2 += inner;
            }
            None => out.push((r, 1, inner)),
        }
    }
}

/// Whether a region meets a vertex's fan in two or more wedges: wedges = facets − inner edges,
/// except a whole closed fan, which is one wedge.
fn is_pinch(facets: u32, inner2: u32) -> bool {
    facets - inner2 / 2 >= 2
}

/// Splits non-disk regions until every region is a disk. `suspects` names the regions that may
/// not be disks (None: all). Each round splits the non-disk suspects in increasing id; only the two
/// halves of a split can be non-disks afterwards, so they are the next round's suspects, checked
/// region by region — the same splits, in the same order, as re-checking every region each round.
pub(crate) fn repair_disks(
    input: &DecompositionInput<'_>,
    p: &mut Partition,
    suspects: Option<Vec<u32>>,
) {
    let n = input.geometry.len();
    let neighbors = &input.topology.neighbors;
    let mut hops = vec![0u32; n];
    let mut seen = EpochSet::new(n);
    let mut vertices_seen = EpochSet::new(input.positions.len());
    let mut queue: VecDeque<(u32, u32)> = VecDeque::new();
    let mut labels: Vec<(u32, u32)> = Vec::new();
    let mut bad: Vec<u32> = match suspects {
        None => {
            let disks = disk_regions(input, &p.region_of_facet, p.region_count());
            (0..p.region_count() as u32)
                .filter(|&r| !disks[r as usize])
                .collect()
        }
        Some(suspects) => non_disks(input, p, suspects, &mut vertices_seen),
    };
    loop {
        let mut halves: Vec<u32> = Vec::new();
        for r in std::mem::take(&mut bad) {
            // Hop distances from the seed inside the region; the farthest facet (smallest id among
            // the farthest) seeds the new half.
            let seed = p.region_seed[r as usize];
            seen.clear();
            queue.clear();
            seen.insert(seed);
            hops[seed as usize] = 0;
            queue.push_back((seed, r));
            let mut far = seed;
            while let Some((h, _)) = queue.pop_front() {
                let key = |f: u32| (hops[f as usize], Reverse(f));
                if key(h) > key(far) {
                    far = h;
                }
                for &k in &neighbors[h as usize] {
                    if k != NO_FACET && p.region_of_facet[k as usize] == r && seen.insert(k) {
                        hops[k as usize] = hops[h as usize] + 1;
                        queue.push_back((k, r));
                    }
                }
            }
            if far == seed {
                continue; // a single facet is a disk; not reached on a manifold mesh
            }
            let new = p.region_generator.len() as u32;
            p.region_generator.push(p.region_generator[r as usize]);
            p.region_seed.push(far);
            p.repairs.splits += 1;
            // Two-source breadth-first flood: each facet takes the label of the wave that reaches it
            // first (the seed's on ties), so each half is connected through its BFS tree.
            seen.clear();
            queue.clear();
            labels.clear();
            for (src, label) in [(seed, r), (far, new)] {
                seen.insert(src);
                labels.push((src, label));
                queue.push_back((src, label));
            }
            while let Some((h, label)) = queue.pop_front() {
                for &k in &neighbors[h as usize] {
                    if k != NO_FACET && p.region_of_facet[k as usize] == r && seen.insert(k) {
                        labels.push((k, label));
                        queue.push_back((k, label));
                    }
                }
            }
            for &(f, label) in &labels {
                p.region_of_facet[f as usize] = label;
            }
            halves.extend([r, new]);
        }
        if halves.is_empty() {
            return;
        }
        bad = non_disks(input, p, halves, &mut vertices_seen);
    }
}

/// The regions of `suspects` that are not disks, in increasing id, each checked on its own facets
/// (one scan of the facets gathers them); `seen` is scratch over the vertices.
fn non_disks(
    input: &DecompositionInput<'_>,
    p: &Partition,
    mut suspects: Vec<u32>,
    seen: &mut EpochSet,
) -> Vec<u32> {
    suspects.sort_unstable();
    suspects.dedup();
    let mut members: Vec<Vec<u32>> = vec![Vec::new(); suspects.len()];
    for (f, r) in p.region_of_facet.iter().enumerate() {
        if let Ok(i) = suspects.binary_search(r) {
            members[i].push(f as u32);
        }
    }
    suspects
        .into_iter()
        .zip(members)
        .filter(|(r, facets)| !region_is_disk(input, &p.region_of_facet, *r, facets, seen))
        .map(|(r, _)| r)
        .collect()
}
