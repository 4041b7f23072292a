//! Optics: the paper's closed forms, an exact 3-D ray tracer through a lens cell, its neighbours and
//! its aperture, and the object-side PSF / field of view built on it.
//!
//! Accuracy ladder (cheapest first): [`closed`] (paraxial, the paper's eqs 1–15), the tracer with the
//! deformed front replaced by its fitted sphere ([`FrontModel::FittedSphere`], the fast path), and the
//! tracer on the exact mapped front surface of a mechanics model ([`FrontModel::Exact`], Newton
//! intersection on the parametric surface). [`psf`] turns traced rays into a PSF and `FOV_sim` with an
//! explicit accuracy target and reports the ray count it needed.
//!
//! Frame: the crate-wide cell frame (base `z = 0`, apex at `z = T`, lens axis `x = y = 0`), bent as in
//! [`crate::mechanics`]: the base point `(x, 0)` goes to `o + (1/κ)(sin κx, cos κx)`, `o = (0, −1/κ)`,
//! `y` unchanged. Tracer coordinates are `(X, Y, Z)` with `Y = y` across the bend. Every concentric
//! surface (bent base, detector) is written as `κ(X² + Z² − h²) + 2(Z − h) = 0`, which is exact,
//! has no `1/κ` in it and is the plane `Z = h` at `κ = 0`.
//!
//! No IO here: callers get plain data; [`crate::report`] and the CLI render it.

pub mod closed;
pub mod column;
pub mod focus;
pub mod gap;
pub mod ladder;
pub mod psf;
pub mod rng;
pub mod stops;
pub mod surrogate;
pub mod sweep;
pub mod trace;

pub use trace::{Aperture, Fate, FrontModel, LensSystem, Outcome, Ray};

/// Why an optical computation cannot be done. Values are carried so the message names the culprit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OpticsError {
    #[error(transparent)]
    CurvatureOutOfRange(#[from] crate::mechanics::CurvatureOutOfRange),
    #[error("{name} = {value} must be finite and {constraint}")]
    BadParameter { name: &'static str, value: f64, constraint: &'static str },
    #[error("hole diameter {hole_diameter} mm must be smaller than the pitch {pitch} mm")]
    HoleTooLarge { hole_diameter: f64, pitch: f64 },
    #[error("the ray count needed for relative accuracy {target} exceeds the budget of {max_rays} rays (last estimate {estimate:.3e} relative)")]
    AccuracyNotReached { target: f64, max_rays: u64, estimate: f64 },
    #[error("no light reaches the detector of the centre lens over scene angles ±{half_range_deg}°")]
    NoSignal { half_range_deg: f64 },
    #[error("deformation model")]
    Mechanics(#[from] crate::mechanics::MechanicsError),
}

/// `value` finite and `> 0`, else a [`OpticsError::BadParameter`].
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, OpticsError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(OpticsError::BadParameter { name, value, constraint: "positive" })
    }
}

/// `atan(u)/u` with the removable singularity filled: the alternating series to `u¹²` below 0.1
/// (truncation below `u¹⁴/15 < 7e-16`, i.e. rounding), `atan(u)/u` above.
#[inline]
pub(crate) fn atanc(u: f64) -> f64 {
    if u.abs() < 0.1 {
        let v = u * u;
        1.0 - v * (1.0 / 3.0 - v * (1.0 / 5.0 - v * (1.0 / 7.0 - v * (1.0 / 9.0 - v * (1.0 / 11.0 - v / 13.0)))))
    } else {
        u.atan() / u
    }
}
