//! Epoch-stamped sets over dense ids: O(1) insert and test, O(1) clear, no per-use allocation.

/// A set of dense ids `0..len` that clears in O(1) by advancing an epoch.
#[derive(Clone, Debug, Default)]
pub struct EpochSet {
    stamp: Vec<u32>,
    epoch: u32,
}

impl EpochSet {
    /// An empty set over ids `0..len`.
    pub fn new(len: usize) -> Self {
        EpochSet {
            stamp: vec![0; len],
            epoch: 1,
        }
    }

    /// Empties the set.
    pub fn clear(&mut self) {
        self.epoch = self.epoch.wrapping_add(1);
        if self.epoch == 0 {
            self.stamp.fill(0);
            self.epoch = 1;
        }
    }

    /// Adds `id`; `true` if it was not in the set.
    pub fn insert(&mut self, id: u32) -> bool {
        let s = &mut self.stamp[id as usize];
        let fresh = *s != self.epoch;
        *s = self.epoch;
        fresh
    }

    /// Whether `id` is in the set.
    pub fn contains(&self, id: u32) -> bool {
        self.stamp[id as usize] == self.epoch
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn insert_contains_clear() {
        let mut s = EpochSet::new(4);
        assert!(s.insert(2));
        assert!(!s.insert(2));
        assert!(s.contains(2) && !s.contains(1));
        s.clear();
        assert!(!s.contains(2));
    }
}
