//! Compact sets of mesh elements for the decomposition's covering sets C and neighbourhoods V₂.
//!
//! Elements (facets or vertices) are ranked along a Morton (Z-order) curve of their positions, so
//! that a set that is a patch of the surface, as C(g) and V₂(g) are, occupies few blocks of 64
//! consecutive ranks. A [`BlockSet`] stores each touched block as (block index, 64-bit mask): on
//! amo (180K facets) a V₂ of 3,700 vertices takes about 1.5 KB instead of 15 KB as a `u32` list
//! with its per-vertex views, so every candidate's sets stay in memory and none is flooded twice.
//! Iteration is in increasing rank, which is also a memory-friendly order for per-element state.

/// A ranking of `len` elements along the Morton curve of their points: `rank[id]` and its inverse
/// `element[rank]`. Ties (equal codes) are broken by id, so the order is deterministic.
#[derive(Clone, Debug, Default)]
pub struct SpatialOrder {
    rank: Vec<u32>,
    element: Vec<u32>,
}

/// Spreads the low 21 bits of `x` to every third bit of a u64.
fn spread3(x: u64) -> u64 {
    let mut x = x & 0x1f_ffff;
    x = (x | x << 32) & 0x001f_0000_0000_ffff;
    x = (x | x << 16) & 0x001f_0000_ff00_00ff;
    x = (x | x << 8) & 0x100f_00f0_0f00_f00f;
    x = (x | x << 4) & 0x10c3_0c30_c30c_30c3;
    x = (x | x << 2) & 0x1249_2492_4924_9249;
    x
}

impl SpatialOrder {
    /// The Morton order of `points` (21 bits per axis over their bounding box). Non-finite
    /// coordinates are clamped into the box, so every input yields a permutation.
    pub fn morton(points: impl ExactSizeIterator<Item = glam::DVec3> + Clone) -> Self {
        let (mut lo, mut hi) = (glam::DVec3::INFINITY, glam::DVec3::NEG_INFINITY);
        for p in points.clone() {
            if p.is_finite() {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let scale = if lo.cmple(hi).all() {
            let extent = (hi - lo).max_element();
            if extent > 0.0 {
                ((1u64 << 21) - 1) as f64 / extent
            } else {
                0.0
            }
        } else {
            lo = glam::DVec3::ZERO;
            0.0
        };
        let quantise = |x: f64, lo: f64| -> u64 {
            let q = (x - lo) * scale;
            if q.is_nan() {
                0
            } else {
                q.clamp(0.0, ((1u64 << 21) - 1) as f64) as u64
            }
        };
        let mut keyed: Vec<(u64, u32)> = points
            .enumerate()
            .map(|(i, p)| {
                let code = spread3(quantise(p.x, lo.x))
                    | spread3(quantise(p.y, lo.y)) << 1
                    | spread3(quantise(p.z, lo.z)) << 2;
                (code, i as u32)
            })
            .collect();
        keyed.sort_unstable();
        let element: Vec<u32> = keyed.into_iter().map(|(_, i)| i).collect();
        let mut rank = vec![0u32; element.len()];
        for (r, &e) in element.iter().enumerate() {
            rank[e as usize] = r as u32;
        }
        SpatialOrder { rank, element }
    }

    /// Number of elements.
    pub fn len(&self) -> usize {
        self.element.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.element.is_empty()
    }

    /// The rank of element `id`.
    #[inline]
    pub fn rank(&self, id: u32) -> u32 {
        self.rank[id as usize]
    }

    /// The element at rank `r`.
    #[inline]
    pub fn element(&self, r: u32) -> u32 {
        self.element[r as usize]
    }

    /// `value(element)` for every element, in rank order.
    pub fn gather<T>(&self, value: impl FnMut(u32) -> T) -> Vec<T> {
        self.element.iter().copied().map(value).collect()
    }

    /// Number of 64-rank blocks.
    pub fn blocks(&self) -> usize {
        self.element.len().div_ceil(64)
    }
}

/// The spatial orders of a mesh's facets (by centroid) and vertices (by position), with the
/// data the covering floods read laid out by rank.
///
/// The floods of C and V₂ visit a patch of the surface; in the file's order its facets are
/// scattered over memory (on amo.off two edge-adjacent facets are 39K ids apart at the median),
/// in the Morton order they are mostly neighbours. The arrays here are exact copies of the
/// geometry (and the topology relabelled by rank, in the same corner order), so a flood over them
/// visits the same facets in the same order as one over the ids.
///
/// Invariant: the copies equal the geometry of the input they were last built or refreshed from
/// ([`MeshOrder::of`], [`MeshOrder::refresh`]); the ranks themselves are only a layout, so a
/// refresh after a vertex edit keeps them.
#[derive(Clone, Debug, Default)]
pub struct MeshOrder {
    /// Facets by the Morton order of their centroids.
    pub facets: SpatialOrder,
    /// Vertices by the Morton order of their positions.
    pub vertices: SpatialOrder,
    /// n_f by facet rank.
    pub(crate) normals: Vec<glam::DVec3>,
    /// c(f) by facet rank.
    pub(crate) centroids: Vec<glam::DVec3>,
    /// Edge neighbours by facet rank, as facet ranks (`NO_FACET` kept, same corner order).
    pub(crate) neighbors: Vec<[u32; 3]>,
    /// Corner vertices by facet rank, as vertex ranks (same corner order).
    pub(crate) triangles: Vec<[u32; 3]>,
    /// Vertex positions by vertex rank.
    pub(crate) positions: Vec<glam::DVec3>,
    /// The box of each facet's three vertices (min, max), by facet rank.
    pub(crate) boxes: Vec<[glam::DVec3; 2]>,
    /// By facet rank, the largest distance from c(f) to a vertex of f, rounded up by a relative
    /// 10⁻⁹, and |c(f)|₁ + 2ρ, which bounds |p|₁ over f's vertices: what the corner search's
    /// facet pre-filter reads.
    pub(crate) radii: Vec<[f64; 2]>,
    /// Connected runs of facet ranks that the V₂ flood can accept whole.
    pub(crate) patches: crate::decomposition::patches::Patches,
}

impl MeshOrder {
    /// The orders of the decomposition's mesh, with its geometry by rank.
    pub fn of(input: &crate::decomposition::DecompositionInput<'_>) -> Self {
        use crate::topology::NO_FACET;
        let facets = SpatialOrder::morton(input.geometry.iter().map(|g| g.centroid));
        let vertices = SpatialOrder::morton(input.positions.iter().copied());
        let neighbors = facets.gather(|f| {
            input.topology.neighbors[f as usize].map(|k| {
                if k == NO_FACET {
                    NO_FACET
                } else {
                    facets.rank(k)
                }
            })
        });
        let triangles = facets.gather(|f| input.triangles[f as usize].map(|v| vertices.rank(v)));
        let patches = crate::decomposition::patches::Patches::new(&neighbors, &triangles);
        let mut order = MeshOrder {
            facets,
            vertices,
            normals: Vec::new(),
            centroids: Vec::new(),
            neighbors,
            triangles,
            positions: Vec::new(),
            boxes: Vec::new(),
            radii: Vec::new(),
            patches,
        };
        order.refresh(input);
        order
    }

    /// Copies `input`'s geometry (normals, centroids, positions) into the rank layout, keeping the
    /// ranks: after a vertex edit, whose topology is unchanged.
    pub fn refresh(&mut self, input: &crate::decomposition::DecompositionInput<'_>) {
        assert_eq!(self.facets.len(), input.geometry.len(), "same facets");
        assert_eq!(self.vertices.len(), input.positions.len(), "same vertices");
        self.normals = self.facets.gather(|f| input.geometry[f as usize].normal);
        self.centroids = self.facets.gather(|f| input.geometry[f as usize].centroid);
        self.positions = self.vertices.gather(|v| input.positions[v as usize]);
        let positions = &self.positions;
        self.boxes = self
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|v| positions[v as usize]);
                [a.min(b).min(c), a.max(b).max(c)]
            })
            .collect();
        self.radii = self
            .triangles
            .iter()
            .zip(&self.centroids)
            .map(|(t, &c)| {
                let r = crate::metric::corners::facet_radius(c, t.map(|v| positions[v as usize]));
                [r, c.abs().element_sum() + 2.0 * r]
            })
            .collect();
        self.patches
            .refresh(&self.normals, &self.centroids, &self.positions);
    }
}

/// A set of ranks as (block, mask) pairs in increasing block order: rank r is in the set when
/// block r / 64 is listed and bit r % 64 of its mask is set. Every listed mask is non-zero.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BlockSet {
    blocks: Box<[u32]>,
    masks: Box<[u64]>,
    len: u32,
}

/// Reusable buffers for building [`BlockSet`]s: the slot of each block in the set being built.
#[derive(Clone, Debug, Default)]
pub struct BlockBuilder {
    slot: Vec<u32>,
    pairs: Vec<(u32, u64)>,
}

impl BlockBuilder {
    /// The set of the elements `ids` (repeats allowed) ranked by `order`.
    pub fn build(&mut self, order: &SpatialOrder, ids: &[u32]) -> BlockSet {
        self.build_ranks(order.blocks(), ids.iter().map(|&id| order.rank(id)))
    }

    /// The set of the ranks `ranks` (repeats allowed), all below `64 · blocks`.
    pub fn build_ranks(&mut self, blocks: usize, ranks: impl Iterator<Item = u32>) -> BlockSet {
        if self.slot.len() < blocks {
            self.slot.resize(blocks, u32::MAX);
        }
        self.pairs.clear();
        for r in ranks {
            let b = (r >> 6) as usize;
            let bit = 1u64 << (r & 63);
            match self.slot[b] {
                u32::MAX => {
                    self.slot[b] = self.pairs.len() as u32;
                    self.pairs.push((b as u32, bit));
                }
                s => self.pairs[s as usize].1 |= bit,
            }
        }
        for &(b, _) in &self.pairs {
            self.slot[b as usize] = u32::MAX;
        }
        self.pairs.sort_unstable_by_key(|&(b, _)| b);
        BlockSet {
            blocks: self.pairs.iter().map(|&(b, _)| b).collect(),
            masks: self.pairs.iter().map(|&(_, m)| m).collect(),
            len: self.pairs.iter().map(|&(_, m)| m.count_ones()).sum(),
        }
    }
}

impl BlockSet {
    /// Number of elements.
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The (block, mask) pairs, in increasing block order.
    pub fn blocks(&self) -> impl ExactSizeIterator<Item = (u32, u64)> + '_ {
        self.blocks.iter().copied().zip(self.masks.iter().copied())
    }

    /// Number of blocks.
    pub fn block_count(&self) -> usize {
        self.blocks.len()
    }

    /// The ranks, increasing.
    pub fn ranks(&self) -> impl Iterator<Item = u32> + '_ {
        self.blocks
            .iter()
            .zip(self.masks.iter())
            .flat_map(|(&b, &m)| Bits(m).map(move |i| b << 6 | i))
    }

    /// The element ids, in increasing rank.
    pub fn ids<'a>(&'a self, order: &'a SpatialOrder) -> impl Iterator<Item = u32> + 'a {
        self.ranks().map(|r| order.element(r))
    }

    /// Calls `each(b, self \ other, other \ self)` with the masks of the two differences at every
    /// block b of either set, in increasing block order (a merge of the two block lists).
    pub fn differences(&self, other: &BlockSet, mut each: impl FnMut(u32, u64, u64)) {
        let (mut i, mut j) = (0, 0);
        while i < self.blocks.len() || j < other.blocks.len() {
            let bi = self.blocks.get(i).copied().unwrap_or(u32::MAX);
            let bj = other.blocks.get(j).copied().unwrap_or(u32::MAX);
            match bi.cmp(&bj) {
                std::cmp::Ordering::Less => {
                    each(bi, self.masks[i], 0);
                    i += 1;
                }
                std::cmp::Ordering::Greater => {
                    each(bj, 0, other.masks[j]);
                    j += 1;
                }
                std::cmp::Ordering::Equal => {
                    let (m, n) = (self.masks[i], other.masks[j]);
                    each(bi, m & !n, n & !m);
                    i += 1;
                    j += 1;
                }
            }
        }
    }

    /// Whether the set meets `bitmap`, whose word b holds ranks 64b..64b + 63.
    pub fn meets(&self, bitmap: &RankBitmap) -> bool {
        self.blocks
            .iter()
            .zip(self.masks.iter())
            .any(|(&b, &m)| bitmap.words[b as usize] & m != 0)
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        12 * self.blocks.len()
    }
}

/// A family of [`BlockSet`]s over one order, transposed: for each block of 64 ranks, the sets (by
/// index) that meet it, in increasing index, with their masks there (compressed rows). Holds one
/// entry per (set, block) pair, as many as the sets hold together.
///
/// Which sets meet a bitmap is then read from the bitmap's own blocks: `Σ_b |sets meeting b|`
/// mask tests, instead of a test per block of every set a coarser query returns.
#[derive(Clone, Debug, Default)]
pub struct BlockIndex {
    /// Row b is `start[b]..start[b + 1]`.
    start: Vec<u32>,
    sets: Vec<u32>,
    masks: Vec<u64>,
}

impl BlockIndex {
    /// The index of `sets` (set i is `sets[i]`) over `blocks` blocks; `None` when a set is missing
    /// or there would be more than `max_entries` entries.
    pub fn build<'a>(
        blocks: usize,
        sets: impl Iterator<Item = Option<&'a BlockSet>> + Clone,
        max_entries: usize,
    ) -> Option<Self> {
        let mut start = vec![0u32; blocks + 1];
        let mut total = 0usize;
        for set in sets.clone() {
            let set = set?;
            total += set.block_count();
            if total > max_entries.min(u32::MAX as usize) {
                return None;
            }
            for &b in set.blocks.iter() {
                start[b as usize + 1] += 1;
            }
        }
        for b in 0..blocks {
            start[b + 1] += start[b];
        }
        let mut next = start.clone();
        let (mut ids, mut masks) = (vec![0u32; total], vec![0u64; total]);
        for (i, set) in sets.enumerate() {
            for (b, mask) in set?.blocks() {
                let at = &mut next[b as usize];
                ids[*at as usize] = i as u32;
                masks[*at as usize] = mask;
                *at += 1;
            }
        }
        Some(BlockIndex {
            start,
            sets: ids,
            masks,
        })
    }

    /// The sets meeting block `b`, increasing, with their masks there.
    #[inline]
    pub fn row(&self, b: u32) -> impl Iterator<Item = (u32, u64)> + '_ {
        let range = self.start[b as usize] as usize..self.start[b as usize + 1] as usize;
        self.sets[range.clone()]
            .iter()
            .copied()
            .zip(self.masks[range].iter().copied())
    }

    /// The sets meeting block `b` whose indices lie in `sets`, increasing, with their masks there.
    #[inline]
    pub fn row_within(
        &self,
        b: u32,
        sets: std::ops::Range<u32>,
    ) -> impl Iterator<Item = (u32, u64)> + '_ {
        let (start, end) = (
            self.start[b as usize] as usize,
            self.start[b as usize + 1] as usize,
        );
        let row = &self.sets[start..end];
        let from = start + row.partition_point(|&i| i < sets.start);
        let to = start + row.partition_point(|&i| i < sets.end);
        self.sets[from..to]
            .iter()
            .copied()
            .zip(self.masks[from..to].iter().copied())
    }

    /// How many sets meet block `b`.
    #[inline]
    pub fn row_len(&self, b: u32) -> usize {
        (self.start[b as usize + 1] - self.start[b as usize]) as usize
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        4 * self.start.len() + 12 * self.sets.len()
    }
}

/// The set bits of a word, lowest first.
#[derive(Clone, Copy, Debug)]
pub struct Bits(pub u64);

impl Iterator for Bits {
    type Item = u32;

    #[inline]
    fn next(&mut self) -> Option<u32> {
        if self.0 == 0 {
            return None;
        }
        let i = self.0.trailing_zeros();
        self.0 &= self.0 - 1;
        Some(i)
    }
}

/// A bitmap over ranks that clears in time proportional to what was inserted.
#[derive(Clone, Debug, Default)]
pub struct RankBitmap {
    words: Vec<u64>,
    used: Vec<u32>,
}

impl RankBitmap {
    /// An empty bitmap over ranks `0..len`.
    pub fn new(len: usize) -> Self {
        RankBitmap {
            words: vec![0; len.div_ceil(64)],
            used: Vec::new(),
        }
    }

    /// Adds rank `r`.
    pub fn insert(&mut self, r: u32) {
        let w = &mut self.words[(r >> 6) as usize];
        if *w == 0 {
            self.used.push(r >> 6);
        }
        *w |= 1 << (r & 63);
    }

    /// Adds every rank of `set`.
    pub fn insert_set(&mut self, set: &BlockSet) {
        for (b, m) in set.blocks() {
            let w = &mut self.words[b as usize];
            if *w == 0 {
                self.used.push(b);
            }
            *w |= m;
        }
    }

    /// The ranks of block `b` in the bitmap, as a mask.
    #[inline]
    pub fn word(&self, b: u32) -> u64 {
        self.words[b as usize]
    }

    /// The blocks holding a rank of the bitmap, each once, in the order they were first filled.
    pub fn blocks(&self) -> &[u32] {
        &self.used
    }

    /// Empties the bitmap.
    pub fn clear(&mut self) {
        for &b in &self.used {
            self.words[b as usize] = 0;
        }
        self.used.clear();
    }
}

/// Small counts per rank (the coverage v(f) of facets) stored as bit planes over the ranks, so
/// that the sum of the counts over a block's mask is `Σ_k 2ᵏ·|mask ∩ plane_k|`: a few popcounts per
/// block of a [`BlockSet`] instead of a lookup per element. Planes are added as counts grow.
#[derive(Clone, Debug, Default)]
pub struct CountPlanes {
    blocks: usize,
    /// `planes[k][b]`: the ranks of block `b` whose count has bit k set.
    planes: Vec<Vec<u64>>,
}

impl CountPlanes {
    /// All counts 0 over ranks `0..len`.
    pub fn new(len: usize) -> Self {
        CountPlanes {
            blocks: len.div_ceil(64),
            planes: Vec::new(),
        }
    }

    /// Changes the count of rank `r` from `old` to `new`.
    pub fn set(&mut self, r: u32, old: u32, new: u32) {
        let needed = (u32::BITS - new.leading_zeros()) as usize;
        while self.planes.len() < needed {
            self.planes.push(vec![0; self.blocks]);
        }
        let (b, bit) = ((r >> 6) as usize, 1u64 << (r & 63));
        let mut flips = old ^ new;
        while flips != 0 {
            let k = flips.trailing_zeros() as usize;
            self.planes[k][b] ^= bit;
            flips &= flips - 1;
        }
    }

    /// The sum of the counts of the ranks of block `b` in `mask`.
    #[inline]
    pub fn sum(&self, b: u32, mask: u64) -> u64 {
        self.planes
            .iter()
            .enumerate()
            .map(|(k, plane)| u64::from((plane[b as usize] & mask).count_ones()) << k)
            .sum()
    }

    /// The sum of the counts over `set`, and its size.
    pub fn sum_over(&self, set: &BlockSet) -> (u64, u64) {
        set.blocks().fold((0, 0), |(sum, len), (b, mask)| {
            (sum + self.sum(b, mask), len + u64::from(mask.count_ones()))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn grid(n: usize) -> Vec<DVec3> {
        (0..n * n)
            .map(|i| DVec3::new((i % n) as f64, (i / n) as f64, 0.0))
            .collect()
    }

    #[test]
    fn morton_is_a_permutation() {
        let mut points = grid(20);
        points[7] = DVec3::NAN;
        let order = SpatialOrder::morton(points.iter().copied());
        let mut seen = vec![false; points.len()];
        for id in 0..points.len() as u32 {
            assert_eq!(order.element(order.rank(id)), id);
            seen[order.rank(id) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }

    #[test]
    fn block_set_round_trip_and_meets() {
        let points = grid(40);
        let order = SpatialOrder::morton(points.iter().copied());
        // A 10 × 10 patch, listed twice and out of order.
        let mut ids: Vec<u32> = (0..1600u32)
            .filter(|&i| (5..15).contains(&(i % 40)) && (20..30).contains(&(i / 40)))
            .collect();
        ids.reverse();
        ids.extend(ids.clone());
        let mut builder = BlockBuilder::default();
        let set = builder.build(&order, &ids);
        assert_eq!(set.len(), 100);
        let mut got: Vec<u32> = set.ids(&order).collect();
        let ranks: Vec<u32> = set.ranks().collect();
        assert!(ranks.windows(2).all(|w| w[0] < w[1]));
        got.sort_unstable();
        let mut want = ids.clone();
        want.sort_unstable();
        want.dedup();
        assert_eq!(got, want);
        // Locality: a 10 × 10 patch needs far fewer blocks than elements.
        assert!(set.bytes() < 12 * 16, "{} bytes", set.bytes());
        let mut bitmap = RankBitmap::new(order.len());
        bitmap.insert(order.rank(0));
        assert!(!set.meets(&bitmap));
        bitmap.insert(order.rank(want[37]));
        assert!(set.meets(&bitmap));
        let mut filled = vec![order.rank(0) >> 6, order.rank(want[37]) >> 6];
        filled.dedup();
        assert_eq!(bitmap.blocks(), &filled[..]);
        bitmap.clear();
        assert!(!set.meets(&bitmap));
        assert!(bitmap.blocks().is_empty());
        // The builder is reusable.
        assert_eq!(builder.build(&order, &ids[..1]).len(), 1);
    }

    #[test]
    fn block_index_rows_are_the_sets_meeting_each_block() {
        let points = grid(30);
        let order = SpatialOrder::morton(points.iter().copied());
        let mut builder = BlockBuilder::default();
        // Square patches of varying size and place, and an empty set.
        let sets: Vec<BlockSet> = (0..12u32)
            .map(|k| {
                let (x0, y0, side) = (k * 2 % 25, k * 7 % 23, 1 + k % 6);
                let ids: Vec<u32> = (0..900u32)
                    .filter(|&i| {
                        (x0..x0 + side).contains(&(i % 30))
                            && (y0..y0 + side).contains(&(i / 30))
                            && k != 5
                    })
                    .collect();
                builder.build(&order, &ids)
            })
            .collect();
        let index =
            BlockIndex::build(order.blocks(), sets.iter().map(Some), usize::MAX).expect("fits");
        for b in 0..order.blocks() as u32 {
            let want: Vec<(u32, u64)> = sets
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    s.blocks()
                        .find(|&(sb, _)| sb == b)
                        .map(|(_, m)| (i as u32, m))
                })
                .collect();
            assert_eq!(index.row(b).collect::<Vec<_>>(), want, "block {b}");
        }
        for b in 0..order.blocks() as u32 {
            let all: Vec<(u32, u64)> = index.row(b).collect();
            assert_eq!(index.row_len(b), all.len());
            for ids in [0..5, 5..12, 3..4, 7..7] {
                let want: Vec<(u32, u64)> = all
                    .iter()
                    .copied()
                    .filter(|(i, _)| ids.contains(i))
                    .collect();
                assert_eq!(index.row_within(b, ids.clone()).collect::<Vec<_>>(), want);
            }
        }
        let entries: usize = sets.iter().map(BlockSet::block_count).sum();
        assert!(BlockIndex::build(order.blocks(), sets.iter().map(Some), entries - 1).is_none());
        let missing = sets.iter().enumerate().map(|(i, s)| (i != 3).then_some(s));
        assert!(BlockIndex::build(order.blocks(), missing, usize::MAX).is_none());
    }

    #[test]
    fn differences_are_the_set_differences_by_block() {
        let points = grid(30);
        let order = SpatialOrder::morton(points.iter().copied());
        let mut builder = BlockBuilder::default();
        let square = |x0: u32, y0: u32, side: u32| -> Vec<u32> {
            (0..900u32)
                .filter(|&i| {
                    (x0..x0 + side).contains(&(i % 30)) && (y0..y0 + side).contains(&(i / 30))
                })
                .collect()
        };
        for (p, q) in [
            (square(2, 3, 9), square(6, 5, 12)),
            (square(0, 0, 5), square(20, 20, 6)),
            (square(4, 4, 8), Vec::new()),
        ] {
            let (a, b) = (builder.build(&order, &p), builder.build(&order, &q));
            let (mut only_a, mut only_b, mut blocks) = (Vec::new(), Vec::new(), Vec::new());
            a.differences(&b, |block, x, y| {
                blocks.push(block);
                only_a.extend(Bits(x).map(|i| order.element(block << 6 | i)));
                only_b.extend(Bits(y).map(|i| order.element(block << 6 | i)));
            });
            assert!(blocks.windows(2).all(|w| w[0] < w[1]));
            let minus = |x: &[u32], y: &[u32]| -> Vec<u32> {
                x.iter().copied().filter(|e| !y.contains(e)).collect()
            };
            only_a.sort_unstable();
            only_b.sort_unstable();
            assert_eq!(only_a, minus(&p, &q));
            assert_eq!(only_b, minus(&q, &p));
        }
    }

    #[test]
    fn count_planes_sum_the_counts_of_a_mask() {
        let mut planes = CountPlanes::new(200);
        let mut counts = vec![0u32; 200];
        let mut state = 7u64;
        for _ in 0..2000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = (state >> 33) as usize % 200;
            let new = if (state >> 20) & 1 == 1 || counts[r] == 0 {
                counts[r] + 1
            } else {
                counts[r] - 1
            };
            planes.set(r as u32, counts[r], new);
            counts[r] = new;
        }
        assert!(counts.iter().any(|&c| c >= 4), "several planes in use");
        for b in 0..4u32 {
            for mask in [u64::MAX, 0x5555_5555_5555_5555, 1 << 17, 0] {
                let expected: u64 = (0..64)
                    .filter(|&i| mask >> i & 1 == 1)
                    .map(|i| (b as usize) * 64 + i)
                    .filter(|&r| r < 200)
                    .map(|r| u64::from(counts[r]))
                    .sum();
                assert_eq!(planes.sum(b, mask), expected, "block {b} mask {mask:x}");
            }
        }
    }
}
