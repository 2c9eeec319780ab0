//! A tiny deterministic pseudo-random number generator.
//!
//! [`Rng`] is xoshiro256** (Blackman & Vigna) seeded through SplitMix64, so every 64-bit seed,
//! including 0, gives a valid, well-mixed state. The sequence is a pure function of the seed: no
//! global state, no entropy source, identical on every platform. [`mix`] derives independent
//! per-item seeds (e.g. one stream per vertex or per relocation candidate) so that results do not
//! depend on the order in which items are processed.

/// SplitMix64 step: advances `state` by the golden-ratio increment and returns its mixed image.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Hash of `(seed, key)` to a new 64-bit seed.
///
/// For a fixed `seed` the map `key ↦ mix(seed, key)` is a bijection of `u64` (SplitMix64's
/// finaliser is invertible), so distinct keys never share a stream. Typical use:
/// `Rng::new(mix(seed, item_id))` gives a sample that is a pure function of `(seed, item_id)`.
pub fn mix(seed: u64, key: u64) -> u64 {
    let mut s = seed;
    let mut t = splitmix64(&mut s) ^ key;
    splitmix64(&mut t)
}

/// xoshiro256** generator. Period 2²⁵⁶ − 1; not cryptographic.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// Generator whose state is four successive SplitMix64 outputs of `seed`. These are distinct
    /// (SplitMix64 is a bijection on distinct counters), so the state is never all zero.
    pub fn new(seed: u64) -> Self {
        let mut st = seed;
        Self {
            s: [
                splitmix64(&mut st),
                splitmix64(&mut st),
                splitmix64(&mut st),
                splitmix64(&mut st),
            ],
        }
    }

    /// Next uniformly distributed 64-bit value.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in [0, 1): the top 53 bits scaled by 2⁻⁵³, so every value is a multiple of 2⁻⁵³.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi) for finite lo < hi; returns `lo` when `hi <= lo`.
    ///
    /// `lo + (hi − lo)·u` can round up to `hi`; such draws are mapped to the largest float below
    /// `hi` so the interval stays half-open.
    pub fn range_f64(&mut self, lo: f64, hi: f64) -> f64 {
        if hi <= lo {
            return lo;
        }
        let x = lo + (hi - lo) * self.next_f64();
        if x >= hi { hi.next_down() } else { x }
    }

    /// Uniform integer in [0, n), without modulo bias (Lemire's multiply-and-reject method).
    ///
    /// # Panics
    /// If `n == 0` (the range is empty).
    pub fn below(&mut self, n: u64) -> u64 {
        assert!(n > 0, "Rng::below: empty range");
        let mut m = u128::from(self.next_u64()) * u128::from(n);
        if (m as u64) < n {
            // Reject the 2⁶⁴ mod n low products that would over-represent some outputs.
            let threshold = n.wrapping_neg() % n;
            while (m as u64) < threshold {
                m = u128::from(self.next_u64()) * u128::from(n);
            }
        }
        (m >> 64) as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_sequence_and_different_seeds_differ() {
        let mut a = Rng::new(42);
        let mut b = Rng::new(42);
        let mut c = Rng::new(43);
        let xs: Vec<u64> = (0..100).map(|_| a.next_u64()).collect();
        let ys: Vec<u64> = (0..100).map(|_| b.next_u64()).collect();
        let zs: Vec<u64> = (0..100).map(|_| c.next_u64()).collect();
        assert_eq!(xs, ys);
        assert!(xs.iter().zip(&zs).all(|(x, z)| x != z));
    }

    #[test]
    fn splitmix_matches_reference() {
        // Reference outputs of SplitMix64 seeded with 0 (Vigna's splitmix64.c).
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xE220_A839_7B1D_CDAF);
        assert_eq!(splitmix64(&mut s), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn floats_are_in_range() {
        let mut r = Rng::new(7);
        for _ in 0..10_000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            let y = r.range_f64(-2.5, 0.5);
            assert!((-2.5..0.5).contains(&y));
        }
        assert_eq!(r.range_f64(3.0, 3.0), 3.0);
        // A tiny interval where rounding up to `hi` is likely must still exclude `hi`.
        let hi = 1.0f64.next_up();
        for _ in 0..1000 {
            assert!(r.range_f64(1.0, hi) < hi);
        }
    }

    #[test]
    fn below_is_in_range_and_roughly_uniform() {
        let mut r = Rng::new(123);
        let n = 10u64;
        let draws = 100_000;
        let mut hist = [0u32; 10];
        for _ in 0..draws {
            let k = r.below(n);
            assert!(k < n);
            hist[k as usize] += 1;
        }
        // Expected 10 000 per bin, σ ≈ 95: 5σ bounds.
        for &h in &hist {
            assert!((9_500..=10_500).contains(&h), "histogram {hist:?}");
        }
        assert_eq!(r.below(1), 0);
        // A range near 2⁶⁴ exercises the rejection path.
        let big = u64::MAX - 1;
        assert!((0..1000).all(|_| r.below(big) < big));
    }

    #[test]
    fn floats_are_roughly_uniform() {
        let mut r = Rng::new(99);
        let draws = 100_000;
        let mean = (0..draws).map(|_| r.next_f64()).sum::<f64>() / f64::from(draws);
        // Mean of U(0,1) is 1/2 with σ = 1/√(12·draws) ≈ 0.0009.
        assert!((mean - 0.5).abs() < 0.005, "mean {mean}");
        let mut bins = [0u32; 4];
        for _ in 0..draws {
            bins[(r.next_f64() * 4.0) as usize] += 1;
        }
        assert!(
            bins.iter().all(|&b| (24_000..=26_000).contains(&b)),
            "{bins:?}"
        );
    }

    #[test]
    fn mix_is_injective_in_key_and_depends_on_seed() {
        let keys: Vec<u64> = (0..1000).map(|k| mix(5, k)).collect();
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), keys.len());
        assert_ne!(mix(5, 0), mix(6, 0));
        assert_eq!(mix(5, 17), mix(5, 17));
    }
}
