//! The paper's purely optical closed forms (eqs 1, 2, 3, 5, 8, 9/15, `FOV_max`, `FOV_fix`), each in a
//! form that keeps full precision down to `κ = 0`, next to the form as printed where that differs.
//!
//! All are paraxial: they are the first rung of the accuracy ladder, and the tracer measures how far
//! the real lens is from them. The deformation closed forms (eq 7 `T'`, eq 13 `R'`) live in
//! [`crate::mechanics::analytic`]; the functions here take `T'` and `R'` as inputs where they need
//! them, except eqs 8 and 15, which the paper prints with eq 7 already substituted.
//!
//! Notation: `η` the lens index, `x = κT` the normalized curvature, `s = √(1 + 2x)` (so `κT' = s − 1`
//! by eq 7 and `T'/T = 2/(s + 1)`), `a = w/2` the half chord and `b` the sag at `a`.

use super::OpticsError;
use crate::mechanics::check_kappa_t;

/// Eq 1: the angle a scene segment `s` at distance `z` from the base subtends from the centre of
/// curvature, `sκ/(zκ + 1)` (rad). Zero for a flat sheet, as the paper says.
pub fn eq1_fov(segment: f64, distance: f64, kappa: f64) -> f64 {
    segment * kappa / (distance * kappa + 1.0)
}

/// Eq 2: the desired field of view `FOV_des = wκ` (rad), the angle the pitch subtends from `o`.
pub fn fov_des(pitch: f64, kappa: f64) -> f64 {
    pitch * kappa
}

/// Eq 3 (the paraxial single-surface focal length, image side, measured from the apex):
/// `f = ηR/(η − 1)`. With `R'` this is the appendix-B actual focal length `f_act`.
pub fn focal_length(eta: f64, radius: f64) -> f64 {
    eta * radius / (eta - 1.0)
}

/// Eq 5, the desired focal length for thickness `T'` at curvature `κ`:
/// `1/f = 1/T' − κ/(η(1 + κT'))`, evaluated as `f = ηT'(1 + κT')/(η + (η − 1)κT')`, which has no
/// difference of reciprocals and is exactly `T'` at `κ = 0`.
pub fn f_des(eta: f64, kappa: f64, t_prime: f64) -> f64 {
    let kt = kappa * t_prime;
    eta * t_prime * (1.0 + kt) / (eta + (eta - 1.0) * kt)
}

/// Eq 8 as printed: `f_des/T = 2η s / (η(1 + 2x + s) − 2x)`. Accurate everywhere in the domain (no
/// cancellation: the denominator is `≥ 2η − 1` near `x = 0`); kept to test the factored form.
pub fn f_des_over_t_printed(eta: f64, kappa_t: f64) -> f64 {
    let s = (1.0 + 2.0 * kappa_t).sqrt();
    2.0 * eta * s / (eta * (1.0 + 2.0 * kappa_t + s) - 2.0 * kappa_t)
}

/// Eq 8 factored, `f_des/T = 2ηs / ((s + 1)(1 + (η − 1)s))`: eq 5 with eq 7's `T'/T = 2/(s + 1)`.
pub fn f_des_over_t(eta: f64, kappa_t: f64) -> Result<f64, OpticsError> {
    check_kappa_t(kappa_t)?;
    let s = (1.0 + 2.0 * kappa_t).sqrt();
    Ok(2.0 * eta * s / ((s + 1.0) * (1.0 + (eta - 1.0) * s)))
}

/// Eqs 9/15 as printed:
/// `f_act/T = (1 + 2x)(1 + s)a² / (2(a² + b²)) + (s − 1)b² / (x(a² + b²))`.
/// The second term is `0/0` at `x = 0` and loses about `log10(1/|x|)` digits near it.
pub fn f_act_over_t_eq15_printed(kappa_t: f64, a: f64, b: f64) -> f64 {
    let s = (1.0 + 2.0 * kappa_t).sqrt();
    let d = a * a + b * b;
    (1.0 + 2.0 * kappa_t) * (1.0 + s) * a * a / (2.0 * d) + (s - 1.0) * b * b / (kappa_t * d)
}

/// Eqs 9/15 in stable form: `(s − 1)/x = 2/(s + 1)`, so
/// `f_act/T = (1 + 2x)(1 + s)a² / (2(a² + b²)) + 2b² / ((s + 1)(a² + b²))`.
/// This is `ηR'/((η − 1)T)` with eq 13's `R'` only under eq 14's assumption `R = T(η − 1)/η`; for a
/// lens that does not satisfy it (the paper's own prototype) use [`focal_length`] with `R'`.
pub fn f_act_over_t_eq15(kappa_t: f64, a: f64, b: f64) -> Result<f64, OpticsError> {
    check_kappa_t(kappa_t)?;
    let s = (1.0 + 2.0 * kappa_t).sqrt();
    let d = a * a + b * b;
    Ok((1.0 + 2.0 * kappa_t) * (1.0 + s) * a * a / (2.0 * d) + 2.0 * b * b / ((s + 1.0) * d))
}

/// Eq 14: the radius for which the flat lens focuses exactly on its base, `R = T(η − 1)/η`.
pub fn eq14_radius(eta: f64, thickness: f64) -> f64 {
    thickness * (eta - 1.0) / eta
}

/// The limiting-ray field of view of a paraxial lens with a point detector on its axis at depth `T'`
/// below the apex: a ray meeting the front at height `h` reaches the detector iff its incident slope is
/// `u = −ηh(1/T' − 1/f)` (paraxial refraction `ηu' = u − h(η − 1)/R'` and `u' = −h/T'`), so the
/// directions that reach it from a chord `|h| ≤ a'` span `2η a' |1/T' − 1/f|` (rad).
///
/// Written as `2η a' |f − T'| / (f T')`. For the desired lens (`f = f_des`, `a' = a(1 + κT')`) this is
/// exactly `wκ = FOV_des` — the consistency the paper's design rests on (tested).
pub fn limiting_ray_fov(eta: f64, half_chord: f64, t_prime: f64, focal: f64) -> f64 {
    2.0 * eta * half_chord * (focal - t_prime).abs() / (focal * t_prime)
}

/// `FOV_max` (rad): [`limiting_ray_fov`] of the deformed lens, chord `a' = a·L'/L = a(1 + κT')`
/// (eq 6 with the model's `T'`), focal length `f_act = ηR'/(η − 1)` with the model's `R'`.
pub fn fov_max(eta: f64, pitch: f64, kappa: f64, t_prime: f64, r_prime: f64) -> f64 {
    let a1 = 0.5 * pitch * (1.0 + kappa * t_prime);
    limiting_ray_fov(eta, a1, t_prime, focal_length(eta, r_prime))
}

/// `FOV_fix` (rad): a rigid lens keeps its flat focal length and thickness, so for a scene at infinity
/// its field of view is the flat lens's [`limiting_ray_fov`] at every curvature (eq 1 with `s` growing
/// like `z`). Zero when eq 14 holds; the prototype (R 7.5, T 23) gives 2.66°.
pub fn fov_fix(eta: f64, pitch: f64, radius: f64, thickness: f64) -> f64 {
    limiting_ray_fov(eta, 0.5 * pitch, thickness, focal_length(eta, radius))
}

/// Paraxial focus of the flat lens as built, measured from the apex: the front focuses at `f = ηR/(η −
/// 1)`; if that lies beyond the base (`f > T`) the converging beam refracts at the base into the hole
/// medium and the remaining distance scales by `n_fill/η` (paraxial plane refraction).
pub fn paraxial_focus_from_apex(eta: f64, radius: f64, thickness: f64, fill_index: f64) -> f64 {
    let f = focal_length(eta, radius);
    if f > thickness {
        thickness + (f - thickness) * fill_index / eta
    } else {
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ETA: f64 = 1.41;

    #[test]
    fn f_des_factored_matches_printed_and_eq5() {
        for i in -49..=100 {
            let x = i as f64 * 0.01;
            let printed = f_des_over_t_printed(ETA, x);
            let factored = f_des_over_t(ETA, x).unwrap();
            assert!((printed - factored).abs() < 1e-14, "x {x}: {printed} vs {factored}");
            // eq 5 with eq 7 written out by hand: κT' = s − 1, T = 1.
            let t1 = ((1.0 + 2.0 * x).sqrt() - 1.0) / x;
            if x.abs() > 1e-3 {
                assert!((f_des(ETA, x, t1) - factored).abs() < 1e-13);
            }
        }
        assert_eq!(f_des_over_t(ETA, 0.0).unwrap(), 1.0);
    }

    #[test]
    fn f_des_series_near_zero() {
        // d(f_des/T)/dx at 0: with s ≈ 1 + x, f/T ≈ 2η(1+x)/((2+x)(η+(η−1)x)) ≈ 1 + x(1 − 1/2 − (η−1)/η).
        let slope = 0.5 - (ETA - 1.0) / ETA;
        for x in [1e-6, 1e-8, -1e-7] {
            let v = f_des_over_t(ETA, x).unwrap();
            assert!((v - (1.0 + slope * x)).abs() < 10.0 * x * x, "x {x}");
        }
    }

    #[test]
    fn eq15_stable_matches_printed_and_series() {
        let (a, b) = (3.5, 7.5 - (7.5f64 * 7.5 - 3.5 * 3.5).sqrt());
        for x in [0.085, 0.05, 0.01, -0.05, -0.2, -0.45, 0.5] {
            let p = f_act_over_t_eq15_printed(x, a, b);
            let s = f_act_over_t_eq15(x, a, b).unwrap();
            assert!((p - s).abs() < 1e-13, "x {x}: {p} vs {s}");
        }
        // Near 0 the printed form loses digits; the stable one follows the series
        // f/T = 1 + x(5a²/2 − b²/2)/(a² + b²) + O(x²) (s ≈ 1 + x, (s−1)/x ≈ 1 − x/2).
        let d = a * a + b * b;
        let slope = (2.5 * a * a - 0.5 * b * b) / d;
        for x in [1e-9, 1e-11, -1e-10] {
            let v = f_act_over_t_eq15(x, a, b).unwrap();
            assert!((v - (1.0 + slope * x)).abs() < 1e-15, "x {x}: {v}");
        }
        let printed_err = (f_act_over_t_eq15_printed(1e-11, a, b) - (1.0 + slope * 1e-11)).abs();
        assert!(printed_err > 1e-9, "printed form is expected to lose digits, err {printed_err}");
        assert!(f_act_over_t_eq15_printed(0.0, a, b).is_nan());
        assert_eq!(f_act_over_t_eq15(0.0, a, b).unwrap(), 1.0);
    }

    #[test]
    fn desired_lens_has_limiting_fov_equal_to_fov_des() {
        let (w, t) = (7.0, 23.0);
        for x in [0.085f64, 0.04, -0.1, -0.3] {
            let kappa = x / t;
            let t1 = 2.0 * t / ((1.0 + 2.0 * x).sqrt() + 1.0);
            let f = f_des(ETA, kappa, t1);
            let fov = limiting_ray_fov(ETA, 0.5 * w * (1.0 + kappa * t1), t1, f);
            assert!((fov - fov_des(w, kappa).abs()).abs() < 1e-15, "x {x}: {fov}");
        }
    }

    #[test]
    fn prototype_numbers() {
        // Hand values: f = 1.41·7.5/0.41 = 25.7927 mm; air-filled hole: 23 + 2.7927/1.41 = 24.9806 mm.
        assert!((focal_length(ETA, 7.5) - 25.792_682_926_829_27).abs() < 1e-12);
        assert!((paraxial_focus_from_apex(ETA, 7.5, 23.0, 1.0) - 24.980_626_189_240_616).abs() < 1e-12);
        assert!((paraxial_focus_from_apex(ETA, 7.5, 23.0, ETA) - focal_length(ETA, 7.5)).abs() < 1e-12);
        // FOV_fix = 2·1.41·3.5·(25.7927 − 23)/(25.7927·23) rad.
        let fix = fov_fix(ETA, 7.0, 7.5, 23.0);
        assert!((fix - 2.0 * 1.41 * 3.5 * (1.0 / 23.0 - 0.41 / (1.41 * 7.5))).abs() < 1e-15);
        assert!((fix.to_degrees() - 2.6622).abs() < 1e-3, "{}", fix.to_degrees());
        assert!((fov_des(7.0, 0.085 / 23.0).to_degrees() - 1.4823).abs() < 1e-3);
        // Under eq 14 the flat lens focuses on its base: FOV_fix = 0.
        assert!(fov_fix(ETA, 7.0, eq14_radius(ETA, 23.0), 23.0).abs() < 1e-15);
    }

    #[test]
    fn out_of_domain_is_an_error() {
        assert!(matches!(f_des_over_t(ETA, -0.5), Err(OpticsError::CurvatureOutOfRange { .. })));
        assert!(matches!(f_act_over_t_eq15(-0.7, 1.0, 0.1), Err(OpticsError::CurvatureOutOfRange { .. })));
        assert!(f_des_over_t(ETA, f64::NAN).is_err());
        assert!(f_des_over_t(ETA, -0.4999).is_ok());
    }
}
