//! Seeded sampling helpers over any `rand_core::Rng`.
//!
//! Only integer RNG output is used and converted here, so the same seed gives
//! the same home on every target.

use rand_core::Rng;

/// Wraps an RNG with the few distributions the generator needs.
pub(crate) struct Sampler<'a, R: Rng + ?Sized> {
    rng: &'a mut R,
}

impl<'a, R: Rng + ?Sized> Sampler<'a, R> {
    pub(crate) fn new(rng: &'a mut R) -> Self {
        Sampler { rng }
    }

    /// Uniform in `[0, 1)` with 24 bits of precision.
    pub(crate) fn unit(&mut self) -> f32 {
        (self.rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// Uniform in `[lo, hi)` (returns `lo` when `hi <= lo`).
    pub(crate) fn range(&mut self, lo: f32, hi: f32) -> f32 {
        if hi <= lo {
            lo
        } else {
            lo + (hi - lo) * self.unit()
        }
    }

    /// Uniform integer in `0..n` (`n > 0`), by widening multiplication.
    pub(crate) fn index(&mut self, n: usize) -> usize {
        debug_assert!(n > 0);
        ((self.rng.next_u32() as u64 * n as u64) >> 32) as usize
    }

    /// Uniform integer in `lo..=hi`.
    pub(crate) fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.index(hi - lo + 1)
    }

    /// True with probability `p`.
    pub(crate) fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    /// One element, uniformly.
    pub(crate) fn pick<'s, T>(&mut self, items: &'s [T]) -> &'s T {
        &items[self.index(items.len())]
    }

    /// Fisher-Yates shuffle.
    pub(crate) fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.index(i + 1);
            items.swap(i, j);
        }
    }
}
