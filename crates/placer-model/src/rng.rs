//! A tiny seeded RNG (SplitMix64) for shuffling, sampling and toy data. Kept in-crate so
//! results are reproducible across platforms and we need no `rand` version pin.

/// SplitMix64: fast, statistically fine for shuffling and categorical sampling.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }
    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in [lo, hi).
    pub fn range_f32(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }
    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    /// Fisher–Yates shuffle.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i + 1);
            v.swap(i, j);
        }
    }
}

/// Index chosen by greedy argmax (`temperature == None`) or by sampling `softmax(logits / T)`.
/// Entries at `f32::NEG_INFINITY` (masked) are never chosen. Returns (index, log-probability).
pub(crate) fn choose(
    logits: &[f32],
    temperature: Option<f32>,
    rng: &mut SplitMix64,
) -> (usize, f32) {
    let t = temperature.unwrap_or(1.0).max(1e-4);
    let max = logits.iter().cloned().fold(f32::NEG_INFINITY, f32::max);
    let weights: Vec<f32> = logits
        .iter()
        .map(|&l| {
            if l == f32::NEG_INFINITY {
                0.0
            } else {
                ((l - max) / t).exp()
            }
        })
        .collect();
    let total: f32 = weights.iter().sum();
    let idx = match temperature {
        None => {
            logits
                .iter()
                .enumerate()
                .fold(
                    (0, f32::NEG_INFINITY),
                    |acc, (i, &l)| if l > acc.1 { (i, l) } else { acc },
                )
                .0
        }
        Some(_) => {
            let mut u = rng.next_f32() * total;
            let mut pick = weights.iter().rposition(|&w| w > 0.0).unwrap_or(0);
            for (i, &w) in weights.iter().enumerate() {
                if w > 0.0 && u < w {
                    pick = i;
                    break;
                }
                u -= w;
            }
            pick
        }
    };
    // Log-probability under the tempered distribution actually sampled from.
    (idx, (weights[idx] / total).ln())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masked_entries_never_chosen() {
        let mut rng = SplitMix64::new(3);
        let logits = [f32::NEG_INFINITY, 0.0, f32::NEG_INFINITY, -1.0];
        for _ in 0..200 {
            let (i, lp) = choose(&logits, Some(1.0), &mut rng);
            assert!(i == 1 || i == 3);
            assert!(lp <= 0.0);
        }
        assert_eq!(choose(&logits, None, &mut rng).0, 1);
    }
}
