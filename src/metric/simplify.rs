//! Conservative (inward-only) boundary simplification (algorithm.md §2.5).
//!
//! Before the rectangle search each boundary loop of the region is replaced by chords between some of
//! its own vertices. A chord `i → j` may skip the vertices strictly between them when each of them
//!
//! * lies on the outer side of the chord (the right, the region being on the left) or on it,
//! * projects onto the chord and lies within `tolerance` of it, and
//! * is not a pinch vertex (a position the loop visits more than once),
//!
//! and when q is not in the *pocket* cut off between the chord and the skipped chain. The pocket is
//! tested through its bounding box in the chord's frame (conservative).
//!
//! # Why the region never grows
//! The chain stays on the right of the chord's line, so the chord cuts the pocket off the region's
//! side: the simplified loop bounds a subset of the original region. For the face containing q in
//! the arrangement of *all* loops' segments (what the kernel in `largest_rect` uses), the same holds
//! even when a chord crosses another loop: a path from q leaving the original face would first cross
//! a skipped chain from inside its pocket, and q is outside the pocket, so the path would have
//! crossed the chord first. Chords are therefore not tested against other loops; the caller passes
//! every loop (simplified or not) to the kernel. The argument needs the loop to be consistently
//! oriented; on a folded projection, where "left" is not the region, the caller should not simplify.
//!
//! Greedy chord extension stops at the first chord that fails, and skipping the outer vertices of a
//! zig-zag first leaves its inner vertices, which are collinear or nearly so; passes are therefore
//! repeated until nothing changes, each chord always being checked against the *original* vertices
//! it skips, so the tolerance holds with respect to the input. A pass is `O(Σ k²)` for chords that
//! skip `k` vertices, so linear for bounded runs. The first kept vertex is the lexicographically
//! smallest one, which makes the result independent of where the loop starts.

use glam::DVec2;

/// Conservative (inward-only) simplification of one closed boundary loop oriented with the region on
/// its left (algorithm.md §2.5): greedily extend chords i→j while every skipped vertex lies on the
/// outside of (or on) the chord, within `tolerance` of it, and the chord keeps q on its inner side.
/// Collinear runs collapse exactly (a box face becomes 4 segments). Never increases the region.
///
/// The loop is given without repeating its first vertex; consecutive duplicate points are dropped.
/// Every returned vertex is an input vertex, in loop order, starting at the lexicographically
/// smallest one. Loops with fewer than four distinct vertices are returned deduplicated.
pub fn simplify_loop(points: &[DVec2], q: DVec2, tolerance: f64) -> Vec<DVec2> {
    let mut loop_points: Vec<DVec2> = Vec::with_capacity(points.len());
    for &p in points {
        if loop_points.last() != Some(&p) {
            loop_points.push(p);
        }
    }
    while loop_points.len() > 1 && loop_points.first() == loop_points.last() {
        loop_points.pop();
    }
    let n = loop_points.len();
    if n < 4 {
        return loop_points;
    }
    let start = (0..n)
        .min_by(|&i, &j| {
            let (a, b) = (loop_points[i], loop_points[j]);
            a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y))
        })
        .unwrap_or(0);
    loop_points.rotate_left(start);

    let (lo, hi) = loop_points
        .iter()
        .fold((loop_points[0], loop_points[0]), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        });
    let chords = Chords {
        points: &loop_points,
        pinch: pinch_vertices(&loop_points),
        q,
        tolerance: tolerance.max(0.0),
        eps: 1e-12 * (hi - lo).length(),
    };

    // Kept vertices as indices into `loop_points`; index n stands for vertex 0 closing the loop.
    let mut kept: Vec<usize> = (0..n).collect();
    let mut next = Vec::with_capacity(n);
    // failed[a]: the end of the chord from a that failed last. A chord's validity depends only on
    // its ends (it is checked against the original vertices), so a later pass that would try the
    // same chord again knows the answer.
    let mut failed = vec![usize::MAX; n];
    loop {
        next.clear();
        next.push(0);
        let mut i = 0;
        while i < kept.len() {
            let mut j = i + 1;
            while j < kept.len() {
                let (a, b) = (kept[i], index_at(&kept, j + 1, n));
                if failed[a] == b || !chords.valid(a, b) {
                    failed[a] = b;
                    break;
                }
                j += 1;
            }
            if j < kept.len() {
                next.push(kept[j]);
            }
            i = j;
        }
        if next.len() < 3 || next.len() == kept.len() {
            break;
        }
        std::mem::swap(&mut kept, &mut next);
    }
    kept.into_iter().map(|i| loop_points[i]).collect()
}

/// The `j`-th kept index, where position `kept.len()` is the closing vertex `n`.
fn index_at(kept: &[usize], j: usize, n: usize) -> usize {
    kept.get(j).copied().unwrap_or(n)
}

/// Flags vertices whose position occurs more than once in the loop (coordinates compared with
/// `==`, so `−0.0` and `0.0` are one position): one pass over an open-addressing table keyed by the
/// coordinates' bits, with `−0.0` hashed as `0.0`.
fn pinch_vertices(points: &[DVec2]) -> Vec<bool> {
    let mut pinch = vec![false; points.len()];
    let size = (2 * points.len()).next_power_of_two();
    let mask = size - 1;
    let mut table = vec![u32::MAX; size];
    for (i, &p) in points.iter().enumerate() {
        let [x, y] = [p.x, p.y].map(|c| (c + 0.0).to_bits());
        let hash = (x ^ y.rotate_left(32)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        let mut slot = (hash >> 32) as usize & mask;
        loop {
            let j = table[slot];
            if j == u32::MAX {
                table[slot] = i as u32;
                break;
            }
            if points[j as usize] == p {
                pinch[i] = true;
                pinch[j as usize] = true;
                break;
            }
            slot = (slot + 1) & mask;
        }
    }
    pinch
}

/// Chord validity tests for one loop.
struct Chords<'a> {
    points: &'a [DVec2],
    pinch: Vec<bool>,
    q: DVec2,
    tolerance: f64,
    /// Rounding allowance for "on the chord", relative to the loop's extent.
    eps: f64,
}

impl Chords<'_> {
    /// Whether the chord from vertex `a` to vertex `b` (`a < b ≤ n`, `n` meaning vertex 0) may skip
    /// all original vertices strictly between them.
    fn valid(&self, a: usize, b: usize) -> bool {
        let n = self.points.len();
        let pa = self.points[a];
        let pb = self.points[if b == n { 0 } else { b }];
        let chord = pb - pa;
        let length = chord.length();
        if length <= self.eps {
            return false;
        }
        let dir = chord / length;
        // Outer side of a loop with the region on its left: the right-hand normal.
        let outward = -dir.perp();
        let (mut u_min, mut u_max, mut w_max) = (0.0_f64, length, 0.0_f64);
        // The newest vertex first: the chord to b − 1 was valid, so a failure is most likely
        // there (the test is a conjunction, so the order changes nothing else).
        let skipped = (a + 1 < b).then(|| b - 1).into_iter().chain(a + 1..b - 1);
        for k in skipped {
            if self.pinch[k] {
                return false;
            }
            let d = self.points[k] - pa;
            let (u, w) = (d.dot(dir), d.dot(outward));
            if w < -self.eps
                || w > self.tolerance + self.eps
                || u < -self.eps
                || u > length + self.eps
            {
                return false;
            }
            u_min = u_min.min(u);
            u_max = u_max.max(u);
            w_max = w_max.max(w);
        }
        let d = self.q - pa;
        let (uq, wq) = (d.dot(dir), d.dot(outward));
        let q_in_pocket = uq >= u_min - self.eps
            && uq <= u_max + self.eps
            && wq >= -self.eps
            && wq <= w_max + self.eps;
        !q_in_pocket
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The table finds exactly the positions that occur more than once, as a quadratic scan with
    /// `==` does (so `−0.0` and `0.0` coincide and NaN never does).
    #[test]
    fn pinch_vertices_are_the_repeated_positions() {
        let mut rng = Rng::new(7);
        let values = [0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, f64::NAN];
        for _ in 0..200 {
            let n = 1 + rng.below(40) as usize;
            let points: Vec<DVec2> = (0..n)
                .map(|_| {
                    let pick = |rng: &mut Rng| values[rng.below(values.len() as u64) as usize];
                    DVec2::new(pick(&mut rng), pick(&mut rng))
                })
                .collect();
            let brute: Vec<bool> = (0..n)
                .map(|i| (0..n).any(|j| j != i && points[j] == points[i]))
                .collect();
            assert_eq!(pinch_vertices(&points), brute, "{points:?}");
        }
    }
}
