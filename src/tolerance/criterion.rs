//! What "the adaptation holds" means (eq 1–2 and §3 of the paper), as a number.
//!
//! Adjacent lenses must image adjacent scene segments without a gap (no aliasing) and without much
//! overlap (no excess blur). Lens A's footprint is the interval `[lo_A, hi_A]` of angles from the centre
//! of curvature `o` holding `fov_energy` of its PSF; lens B, one (cast) pitch `w'` further along the
//! bend, sees from a frame turned by `κw'`, so its footprint is `κw' + [lo_B, hi_B]`. The boundary
//! between them is covered to the ratio
//!
//! `ρ = (hi_A − lo_B) / (κw')`
//!
//! — for two identical centred lenses `FOV_sim/FOV_des`: `ρ < 1` leaves a gap of `(1 − ρ)·FOV_des`,
//! `ρ > 1` an overlap. The pair passes when `1 − gap ≤ ρ ≤ 1 + overlap`; its *margin* is the distance to
//! the nearer limit, `min(ρ − (1 − gap), (1 + overlap) − ρ)`, in units of `FOV_des` (≥ 0 passes). The
//! ratio carries everything a deviation does: widths, pointing (a hole offset turns a lens's view by
//! about `offset/D`, `D` the detector's reduced depth) and the cast pitch.

use super::evaluate::Interval;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    pub gap: f64,
    pub overlap: f64,
}

impl Criterion {
    /// `ρ` of the boundary between `a` and `b` (B one pitch further along the bend), `pitch_angle = κw'`.
    pub fn ratio(a: Interval, b: Interval, pitch_angle: f64) -> f64 {
        (a.hi - b.lo) / pitch_angle
    }

    pub fn margin(&self, ratio: f64) -> f64 {
        (ratio - (1.0 - self.gap)).min(1.0 + self.overlap - ratio)
    }
}

/// Wilson score interval of a binomial proportion at 95 % (z = 1.959964): exact enough at the sample
/// sizes the check uses and, unlike the normal approximation, inside [0, 1] at 0 or n successes.
pub fn wilson95(successes: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054;
    let (k, n) = (successes as f64, n as f64);
    let p = k / n;
    let den = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / den;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / den;
    // At 0 (n) successes the lower (upper) end is exactly 0 (1): centre and half are equal there in
    // exact arithmetic, and their rounded difference is not a bound anyone should read.
    let lo = if successes == 0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if k == n { 1.0 } else { (centre + half).min(1.0) };
    [lo, hi]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_ends_are_exact_at_none_and_all() {
        // Closed form at k = 0: [0, z²/(n + z²)]; at k = n: [n/(n + z²), 1].
        let z2 = 1.959_963_984_540_054f64.powi(2);
        for n in [1usize, 7, 200, 5000] {
            let (lo, hi) = (wilson95(0, n), wilson95(n, n));
            let nf = n as f64;
            assert_eq!(lo[0], 0.0);
            assert!((lo[1] - z2 / (nf + z2)).abs() < 1e-15, "{lo:?}");
            assert_eq!(hi[1], 1.0);
            assert!((hi[0] - nf / (nf + z2)).abs() < 1e-15, "{hi:?}");
        }
    }

    #[test]
    fn identical_centred_lenses_give_fov_sim_over_fov_des() {
        let w = 0.02;
        let a = Interval { lo: -0.6 * w, hi: 0.6 * w };
        let r = Criterion::ratio(a, a, w);
        assert!((r - 1.2).abs() < 1e-12);
        let c = Criterion { gap: 0.1, overlap: 0.25 };
        assert!((c.margin(r) - 0.05).abs() < 1e-12);
        assert!((c.margin(0.85) + 0.05).abs() < 1e-12);
        // A pointing shift of B by +s opens the boundary by s.
        let b = Interval { lo: a.lo + 0.1 * w, hi: a.hi + 0.1 * w };
        assert!((Criterion::ratio(a, b, w) - 1.1).abs() < 1e-12);
    }

    #[test]
    fn wilson_interval_matches_published_values() {
        // Newcombe (1998), Table I: 81/263 → Wilson 0.2553–0.3662; 0/10 → 0–0.2775.
        let [lo, hi] = wilson95(81, 263);
        assert!((lo - 0.2553).abs() < 5e-4 && (hi - 0.3662).abs() < 5e-4, "{lo} {hi}");
        let [lo, hi] = wilson95(0, 10);
        assert!(lo == 0.0 && (hi - 0.2775).abs() < 5e-4, "{hi}");
    }
}
