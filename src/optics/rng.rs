//! A tiny seeded generator (SplitMix64) for ray jitter: deterministic across platforms and thread
//! counts because every stratum derives its own stream from `(seed, index)`, never from shared state.

/// SplitMix64 (Steele, Lea, Flood 2014): 64-bit state, passes BigCrush, two multiplies per draw.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A stream for `(seed, index)`; distinct indices give decorrelated streams.
    pub fn new(seed: u64, index: u64) -> Self {
        let mut s = Self(seed ^ index.wrapping_mul(0xD1B5_4A32_D192_ED03));
        s.next_u64();
        s
    }
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Wellons' `lowbias32` integer hash (2018; bias 0.17, a bijection of `u32`): the mixer of
/// [`jitter`]. Two multiplies and three shifts, so a batch of rays hashes 8 lanes per AVX2 op.
#[inline(always)]
pub fn lowbias32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^ (x >> 16)
}

/// Counter-based stratum jitter: two uniforms in `[0, 1)` with 24 random bits each for stratum
/// `idx` of the stream `key` (from [`SplitMix64`]). No state is carried from ray to ray, so a batch
/// of strata is drawn in parallel lanes and the same stratum always gets the same jitter.
#[inline(always)]
pub fn jitter(key: u64, idx: u32) -> (f64, f64) {
    let scale = 1.0 / (1u32 << 24) as f64;
    let hx = lowbias32(idx ^ key as u32);
    let hy = lowbias32(idx ^ (key >> 32) as u32);
    ((hx >> 8) as f64 * scale, (hy >> 8) as f64 * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lowbias32_is_injective_on_a_range() {
        // Each step (xor-shift, odd multiply) is a bijection of u32, so no two inputs collide.
        let mut seen: Vec<u32> = (0..1u32 << 20).map(|i| lowbias32(i.wrapping_mul(0x9E37_79B9))).collect();
        seen.sort_unstable();
        seen.dedup();
        assert_eq!(seen.len(), 1 << 20);
        assert_ne!(lowbias32(1), 1);
    }

    #[test]
    fn jitter_is_uniform_and_uncorrelated() {
        // 2^16 strata of one stream: mean 1/2, variance 1/12, x–y correlation 0, each to ~4σ of
        // the sampling error (σ_mean = 0.0011, σ_var = 0.0003, σ_corr = 0.004).
        let key = SplitMix64::new(1, 2).next_u64();
        let n = 1u32 << 16;
        let (mut sx, mut sy, mut sxx, mut sxy) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let (x, y) = jitter(key, i);
            assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
            sx += x;
            sy += y;
            sxx += x * x;
            sxy += x * y;
        }
        let nf = n as f64;
        let (mx, my) = (sx / nf, sy / nf);
        assert!((mx - 0.5).abs() < 5e-3 && (my - 0.5).abs() < 5e-3, "{mx} {my}");
        assert!((sxx / nf - mx * mx - 1.0 / 12.0).abs() < 1.5e-3);
        let corr = (sxy / nf - mx * my) * 12.0;
        assert!(corr.abs() < 0.016, "{corr}");
    }
}
