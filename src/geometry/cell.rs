//! One lens cell of the array: the closed forms every other module builds on.
//!
//! Frame (used crate-wide): base plane `z = 0`, lens axis through the cell centre, apex at `z = T`,
//! the cell is the square `|x|, |y| <= w/2`. The front face is the sphere of radius `R` whose apex is at
//! `z = T`, clipped to the cell; equal neighbouring spheres meet exactly in the bisector planes.

/// Pitch, sphere radius and thickness of one cell, in mm. Constructed only from a validated spec (or
/// with [`LensCell::new`], which enforces the same invariants), so `R > w/√2` and `T > sag(corner)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensCell {
    pitch: f64,
    radius: f64,
    thickness: f64,
}

/// Why a [`LensCell`] cannot exist.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CellError {
    #[error("pitch, lens radius and thickness must be finite and positive (got w = {pitch}, R = {radius}, T = {thickness})")]
    NonPositive { pitch: f64, radius: f64, thickness: f64 },
    #[error("lens radius {radius} mm is not larger than the cell half-diagonal {half_diagonal} mm")]
    RadiusTooSmall { radius: f64, half_diagonal: f64 },
    #[error("thickness {thickness} mm is not larger than the corner sag {corner_sag} mm")]
    ThicknessTooSmall { thickness: f64, corner_sag: f64 },
}

impl LensCell {
    pub fn new(pitch: f64, radius: f64, thickness: f64) -> Result<Self, CellError> {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(pitch) && ok(radius) && ok(thickness)) {
            return Err(CellError::NonPositive { pitch, radius, thickness });
        }
        let half_diagonal = pitch * std::f64::consts::FRAC_1_SQRT_2;
        if radius <= half_diagonal {
            return Err(CellError::RadiusTooSmall { radius, half_diagonal });
        }
        let cell = Self { pitch, radius, thickness };
        let corner_sag = cell.sag(half_diagonal);
        if thickness <= corner_sag {
            return Err(CellError::ThicknessTooSmall { thickness, corner_sag });
        }
        Ok(cell)
    }
    /// Lens pitch `w` (mm).
    pub fn pitch(&self) -> f64 {
        self.pitch
    }
    /// Front-sphere radius `R` (mm).
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// Apex height above the base `T` (mm).
    pub fn thickness(&self) -> f64 {
        self.thickness
    }
    /// Half of the cell diagonal, `w/√2`: the farthest point of the cell from its axis.
    pub fn half_diagonal(&self) -> f64 {
        self.pitch * std::f64::consts::FRAC_1_SQRT_2
    }
    /// Height of the sphere centre above the base, `T − R` (may be negative).
    pub fn centre_z(&self) -> f64 {
        self.thickness - self.radius
    }
    /// Sag at distance `rho` from the axis: `R − √(R² − ρ²)`, written as `ρ²/(R + √(R² − ρ²))` so it
    /// keeps full relative precision near the axis.
    pub fn sag(&self, rho: f64) -> f64 {
        let r = self.radius;
        rho * rho / (r + (r * r - rho * rho).sqrt())
    }
    /// Height of the front surface above the base at `(x, y)` in the cell frame.
    pub fn front_z(&self, x: f64, y: f64) -> f64 {
        self.thickness - self.sag((x * x + y * y).sqrt())
    }
}
