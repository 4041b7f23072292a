//! Focus figures of the flat lens: paraxial focus, the real-ray focus of the edge-of-cell ray and of
//! the corner ray, and the longitudinal spherical aberration between them.
//!
//! All distances are measured from the apex along the axis, with the base refraction into the hole
//! medium included (the system as built); the same figures for a lens in silicone alone (no base
//! refraction) are given too, because that is what eq 3 describes.

use glam::DVec3;

use super::closed::{focal_length, paraxial_focus_from_apex};
use super::trace::{LensSystem, Ray};

/// Focus figures of a flat lens system (mm from the apex).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatFocus {
    /// Paraxial focus of the system as built (base refraction into `fill_index` included).
    pub paraxial_focus_mm: f64,
    /// Where the real ray entering at height `w/2` in the bending plane crosses the axis.
    pub marginal_focus_mm: f64,
    /// The same for the ray entering at the cell corner (`w/2, w/2`): where it crosses the axis plane
    /// of its own meridian (it is meridional: it stays in the plane through the axis).
    pub corner_focus_mm: f64,
    /// Longitudinal spherical aberration `paraxial − marginal` (positive: marginal focus is short).
    pub lsa_mm: f64,
    /// Eq 3 in silicone alone, `ηR/(η − 1)`.
    pub paraxial_focus_silicone_mm: f64,
    /// The marginal ray's axis crossing if the silicone continued below the base.
    pub marginal_focus_silicone_mm: f64,
    /// Where the detector is: `T + sheet_thickness`.
    pub detector_mm: f64,
}

/// Axis crossing (mm from the apex) of the meridional ray entering parallel to the axis at `(x0, y0)`;
/// `silicone_only` continues the in-lens segment instead of refracting at the base.
pub fn axis_crossing(sys: &LensSystem, x0: f64, y0: f64, silicone_only: bool) -> Option<f64> {
    let apex = sys.cell().thickness();
    let rho = x0.hypot(y0);
    let (ux, uy) = (x0 / rho, y0 / rho);
    let origin = DVec3::new(x0, y0, sys.z_top() + 1.0);
    let path = sys.trace_unclipped(Ray { origin, dir: DVec3::NEG_Z })?;
    // Radial coordinate along the meridian; the ray crosses the axis where it changes sign.
    let radial = |p: DVec3| p.x * ux + p.y * uy;
    let cross = |p: DVec3, d: DVec3| {
        let dr = d.x * ux + d.y * uy;
        (dr != 0.0).then(|| p.z - radial(p) / dr * d.z)
    };
    let z = if silicone_only || radial(path.base) <= 0.0 {
        cross(path.front, path.in_lens)?
    } else {
        cross(path.base, path.in_hole)?
    };
    Some(apex - z)
}

/// The focus figures of the flat lens `sys` (which must be flat: `κ = 0`).
pub fn flat_focus(sys: &LensSystem) -> Option<FlatFocus> {
    let c = sys.cell();
    let a = 0.5 * c.pitch();
    let eta = sys.eta();
    let fill = sys.aperture().fill_index();
    let paraxial = paraxial_focus_from_apex(eta, c.radius(), c.thickness(), fill);
    let marginal = axis_crossing(sys, a, 0.0, false)?;
    let corner = axis_crossing(sys, a, a, false)?;
    Some(FlatFocus {
        paraxial_focus_mm: paraxial,
        marginal_focus_mm: marginal,
        corner_focus_mm: corner,
        lsa_mm: paraxial - marginal,
        paraxial_focus_silicone_mm: focal_length(eta, c.radius()),
        marginal_focus_silicone_mm: axis_crossing(sys, a, 0.0, true)?,
        detector_mm: c.thickness() + sys.aperture().sheet_thickness(),
    })
}
