//! The as-molded, as-assembled deviations: what one casting of the array may differ by, drawn from the
//! spec's `[tolerance]` bounds, and what that does to one lens.
//!
//! A [`Sample`] is one casting: the shared (global) deviations — shrinkage, index, Poisson ratio,
//! sheet thickness, the sheet's registration — and, for each lens of the two evaluated pairs, its own
//! dimple form error, dimple position error and hole-diameter error. Distributions (all independent):
//! - every ± bound: uniform in `[−bound, +bound]`; the Poisson ratio uniform in its range;
//! - the cavity form error of a dimple, a height field `δ(x, y)` over the cell (positive = more
//!   silicone): `g_d·1 + g_r·P(x, y) + g_h·H(x, y)` with the depth mode `1`, the radius mode `P` (the
//!   exact change of the sphere's radius at a fixed apex, scaled to 1 at the cell corner) and a
//!   correlated random field `H` (24 random plane waves with a Gaussian spectrum of correlation length
//!   `tolerance.form_correlation`, normalized to peak 1); `g_* ~ N(0, 1)`; the sum is scaled so that its
//!   peak `|δ|` over the cell is `u·zone`, `u ~ U(0, 1)` and `zone = mold.tolerance − machined`, so every
//!   realisation stays inside the ± profile zone with the machined residual added (tested on a fine grid);
//! - the machined cavity (deterministic, not drawn): `lensmold build`'s toolpaths cut in its simulation
//!   leave up to `machined` of stock under the lenses (the scallops); each checked lens's cell of
//!   it is traced as a front field (`super::evaluate::MachinedEffect`).
//!
//! What the evaluated lens sees ([`LensDeviation`]): its form as depth, radius and residual amplitudes;
//! the offset of its hole from its axis along and across the bend (sheet registration, shrinkage
//! mismatch between the cast and the sheet cut for the nominal shrinkage, dimple position); the
//! scale of the cast (`(1 − s_sample)/(1 − s_nominal)`), index, Poisson ratio, hole and sheet.

use crate::optics::rng::SplitMix64;
use crate::optics::trace::FrontField;

/// Everything that can deviate, in the order of the sensitivity table before sorting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Parameter {
    FormDepth,
    FormRadius,
    FormResidual,
    Position,
    Shrinkage,
    RefractiveIndex,
    PoissonRatio,
    HoleDiameter,
    SheetThickness,
    Registration,
    RegistrationRotation,
}

pub const PARAMETERS: [Parameter; 11] = [
    Parameter::FormDepth,
    Parameter::FormRadius,
    Parameter::FormResidual,
    Parameter::Position,
    Parameter::Shrinkage,
    Parameter::RefractiveIndex,
    Parameter::PoissonRatio,
    Parameter::HoleDiameter,
    Parameter::SheetThickness,
    Parameter::Registration,
    Parameter::RegistrationRotation,
];

impl Parameter {
    /// Stable name (reports; the `[tolerance]` key it comes from where there is one).
    pub fn name(self) -> &'static str {
        match self {
            Parameter::FormDepth => "form.depth",
            Parameter::FormRadius => "form.radius",
            Parameter::FormResidual => "form.residual",
            Parameter::Position => "position",
            Parameter::Shrinkage => "shrinkage",
            Parameter::RefractiveIndex => "refractive_index",
            Parameter::PoissonRatio => "poisson_ratio",
            Parameter::HoleDiameter => "hole_diameter",
            Parameter::SheetThickness => "sheet_thickness",
            Parameter::Registration => "registration",
            Parameter::RegistrationRotation => "registration_rotation",
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Parameter::Shrinkage | Parameter::RefractiveIndex | Parameter::PoissonRatio => "",
            Parameter::RegistrationRotation => "deg",
            _ => "mm",
        }
    }
    pub fn distribution(self) -> &'static str {
        match self {
            Parameter::FormDepth | Parameter::FormRadius | Parameter::FormResidual => {
                "per dimple: N(0,1) mode weights, peak |δ| ~ U(0, zone)"
            }
            Parameter::Position | Parameter::HoleDiameter => "per lens: uniform in ±bound",
            Parameter::PoissonRatio => "uniform in [min, max]",
            _ => "per casting: uniform in ±bound",
        }
    }
}

/// The bounds of one check, from the spec (mm unless said).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Form zone left for the random form error: `mold.tolerance − machined`.
    pub zone: f64,
    /// The simulated machined cavity's largest residual under the lenses (0 when
    /// `tolerance.scallop = false` or no programs): the deterministic part, traced per lens.
    pub machined: f64,
    pub position: f64,
    pub shrinkage: f64,
    pub refractive_index: f64,
    pub poisson: [f64; 2],
    pub hole_diameter: f64,
    pub sheet_thickness: f64,
    pub registration: f64,
    /// Radians.
    pub rotation: f64,
    pub form_correlation: f64,
    /// Compensators.
    pub measured_shrinkage: f64,
    pub fiducial_registration: f64,
    /// Distance of the fiducials from the array centre (mm): a fiducial offset over it is the
    /// rotation left after registering on them.
    pub half_span: f64,
}

impl Bounds {
    /// The ± bound of a parameter in its unit (the Poisson range's half-width; degrees for the
    /// rotation; the form modes' zone).
    pub fn bound(&self, p: Parameter) -> f64 {
        match p {
            Parameter::FormDepth | Parameter::FormRadius | Parameter::FormResidual => self.zone,
            Parameter::Position => self.position,
            Parameter::Shrinkage => self.shrinkage,
            Parameter::RefractiveIndex => self.refractive_index,
            Parameter::PoissonRatio => 0.5 * (self.poisson[1] - self.poisson[0]),
            Parameter::HoleDiameter => self.hole_diameter,
            Parameter::SheetThickness => self.sheet_thickness,
            Parameter::Registration => self.registration,
            Parameter::RegistrationRotation => self.rotation.to_degrees(),
        }
    }
}

/// One dimple's random form error (the shape is regenerated from `seed`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Form {
    /// Mode weights after scaling: depth (mm), radius mode amplitude at the corner (mm), residual
    /// field amplitude (mm, times the unit-peak field `H`).
    pub depth: f64,
    pub radius: f64,
    pub residual: f64,
    /// Seed of the residual field's plane waves.
    pub seed: u64,
}

/// The deviations of one lens and its hole as the optics sees them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensDeviation {
    pub form: Form,
    /// Hole axis minus lens axis along and across the bend (mm, in the lens frame).
    pub offset_along: f64,
    pub offset_across: f64,
    /// Cast scale `(1 − s_sample)/(1 − s_nominal)`.
    pub scale: f64,
    pub d_eta: f64,
    pub poisson: f64,
    pub d_hole: f64,
    pub d_sheet: f64,
}

impl LensDeviation {
    /// No deviation (the nominal lens) at Poisson ratio `poisson`.
    pub fn nominal(poisson: f64) -> Self {
        Self {
            form: Form { depth: 0.0, radius: 0.0, residual: 0.0, seed: 0 },
            offset_along: 0.0,
            offset_across: 0.0,
            scale: 1.0,
            d_eta: 0.0,
            poisson,
            d_hole: 0.0,
            d_sheet: 0.0,
        }
    }
}

/// The per-lens draws of one lens of a pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensDraw {
    pub form: Form,
    pub position: [f64; 2],
    pub d_hole: f64,
}

/// One casting.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub index: u64,
    pub d_shrinkage: f64,
    pub d_eta: f64,
    pub poisson: f64,
    pub d_sheet: f64,
    pub registration: [f64; 2],
    /// Radians.
    pub rotation: f64,
    /// Compensated assembly: the shrinkage measured on the cast (error drawn here) and the registration
    /// left after aligning on the fiducials.
    pub measured_shrinkage_error: f64,
    pub fiducial: [f64; 2],
    pub fiducial_rotation: f64,
    /// Per lens: `[site][lens of the pair]`.
    pub lenses: Vec<[LensDraw; 2]>,
}

/// Position of a lens along the bend and across it, from the array's centre (mm, nominal).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LensPlace {
    pub along: f64,
    pub across: f64,
}

fn uniform(rng: &mut SplitMix64, bound: f64) -> f64 {
    bound * (2.0 * rng.next_f64() - 1.0)
}

/// A standard normal (Box–Muller; one of the pair).
fn normal(rng: &mut SplitMix64) -> f64 {
    let u1 = rng.next_f64().max(1e-300);
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl Sample {
    /// Draw casting `index` of the stream `seed` for `sites` evaluated pairs; `shape` scales a dimple's
    /// form to its peak (see [`FormShape::peak`]).
    pub fn draw(seed: u64, index: u64, sites: usize, b: &Bounds, shape: &FormShape) -> Self {
        let mut rng = SplitMix64::new(seed, index);
        let d_shrinkage = uniform(&mut rng, b.shrinkage);
        let d_eta = uniform(&mut rng, b.refractive_index);
        let poisson = b.poisson[0] + (b.poisson[1] - b.poisson[0]) * rng.next_f64();
        let d_sheet = uniform(&mut rng, b.sheet_thickness);
        let registration = [uniform(&mut rng, b.registration), uniform(&mut rng, b.registration)];
        let rotation = uniform(&mut rng, b.rotation);
        let measured_shrinkage_error = uniform(&mut rng, b.measured_shrinkage);
        let fiducial = [uniform(&mut rng, b.fiducial_registration), uniform(&mut rng, b.fiducial_registration)];
        let fiducial_rotation = uniform(&mut rng, b.fiducial_registration / b.half_span);
        let lenses = (0..sites)
            .map(|_| {
                [0, 1].map(|_| {
                    let (gd, gr, gh) = (normal(&mut rng), normal(&mut rng), normal(&mut rng));
                    let u = rng.next_f64();
                    let seed = rng.next_u64();
                    let form = shape.scaled(gd, gr, gh, seed, u * b.zone);
                    LensDraw {
                        form,
                        position: [uniform(&mut rng, b.position), uniform(&mut rng, b.position)],
                        d_hole: uniform(&mut rng, b.hole_diameter),
                    }
                })
            })
            .collect();
        Self {
            index,
            d_shrinkage,
            d_eta,
            poisson,
            d_sheet,
            registration,
            rotation,
            measured_shrinkage_error,
            fiducial,
            fiducial_rotation,
            lenses,
        }
    }

    /// What lens `which` of pair `site`, at `place`, sees. `compensated`: the sheet is cut to the
    /// shrinkage measured on the cast and registered on the fiducials.
    pub fn lens(
        &self,
        site: usize,
        which: usize,
        place: LensPlace,
        nominal_shrinkage: f64,
        compensated: bool,
    ) -> LensDeviation {
        let d = self.lenses[site][which];
        let scale = (1.0 - nominal_shrinkage - self.d_shrinkage) / (1.0 - nominal_shrinkage);
        // The sheet's pitch factor: nominal, or the measured cast scale (with its measurement error).
        let (sheet_scale, reg, rot) = if compensated {
            (scale + self.measured_shrinkage_error, self.fiducial, self.fiducial_rotation)
        } else {
            (1.0, self.registration, self.rotation)
        };
        // Hole centre (sheet, rotated and offset) minus the lens axis (cast, scaled, dimple offset).
        let (x, y) = (place.along, place.across);
        let hole = [sheet_scale * x + reg[0] - rot * y, sheet_scale * y + reg[1] + rot * x];
        let lens = [scale * x + d.position[0], scale * y + d.position[1]];
        LensDeviation {
            form: d.form,
            offset_along: hole[0] - lens[0],
            offset_across: hole[1] - lens[1],
            scale,
            d_eta: self.d_eta,
            poisson: self.poisson,
            d_hole: d.d_hole,
            d_sheet: self.d_sheet,
        }
    }
}

/// The form modes of one cell (pitch `w`, sphere `R`): evaluates `δ(x, y)` and scales a draw to its peak.
#[derive(Debug, Clone, PartialEq)]
pub struct FormShape {
    pitch: f64,
    radius: f64,
    correlation: f64,
    /// Sag difference of the radius mode's reference change at the corner (normalizer of `P`).
    corner: f64,
}

/// Points per side of the grid the peak is taken on (the modes vary over ≥ 1 mm; the spacing is
/// w/64 ≈ 0.11 mm, and the test checks a 4x finer grid stays inside the zone).
const PEAK_GRID: usize = 65;
/// Plane waves of the residual field.
const WAVES: usize = 24;
/// Reference radius change of the radius mode (relative), small enough to be linear.
const RADIUS_STEP: f64 = 1e-3;

impl FormShape {
    pub fn new(pitch: f64, radius: f64, correlation: f64) -> Self {
        let rho2 = 0.5 * pitch * pitch;
        let corner = sag(radius, rho2) - sag(radius * (1.0 + RADIUS_STEP), rho2);
        Self { pitch, radius, correlation, corner }
    }

    /// The radius mode `P(x, y)`: the height gained when the sphere's radius grows at a fixed apex,
    /// normalized to 1 at the cell corner.
    pub fn radius_mode(&self, x: f64, y: f64) -> f64 {
        let rho2 = x * x + y * y;
        (sag(self.radius, rho2) - sag(self.radius * (1.0 + RADIUS_STEP), rho2)) / self.corner
    }

    /// Radius change (mm) of the sphere whose radius mode has amplitude `a` at the corner: the exact
    /// sphere the depth and radius modes together describe is `LensCell(w, R + ΔR, T + depth)`.
    pub fn radius_change(&self, a: f64) -> f64 {
        // Solve sag(R) − sag(R + ΔR) = a at the corner (monotone in ΔR; Newton from the linear guess).
        let rho2 = 0.5 * self.pitch * self.pitch;
        let target = sag(self.radius, rho2) - a;
        let mut r = self.radius * (1.0 + RADIUS_STEP * a / self.corner);
        for _ in 0..50 {
            let f = sag(r, rho2) - target;
            let h = 1e-7 * r;
            let df = (sag(r + h, rho2) - sag(r - h, rho2)) / (2.0 * h);
            let step = f / df;
            r -= step;
            if step.abs() < 1e-14 * r {
                break;
            }
        }
        r - self.radius
    }

    /// The unit-peak residual field `H(x, y)` of seed `seed`: 24 plane waves, wave numbers drawn from a
    /// Gaussian spectrum of correlation length `ℓ` (`k ~ N(0, 1/ℓ²)` per axis), random phases, divided by
    /// its peak over the cell grid.
    pub fn residual(&self, seed: u64) -> Residual {
        let mut rng = SplitMix64::new(seed, 0xF0_12);
        let waves: Vec<[f64; 3]> = (0..WAVES)
            .map(|_| {
                let kx = normal(&mut rng) / self.correlation;
                let ky = normal(&mut rng) / self.correlation;
                [kx, ky, std::f64::consts::TAU * rng.next_f64()]
            })
            .collect();
        let mut field = Residual { waves, norm: 1.0 };
        let peak = self.grid().map(|(x, y)| field.raw(x, y).abs()).fold(0.0, f64::max);
        field.norm = if peak > 0.0 { 1.0 / peak } else { 0.0 };
        field
    }

    fn grid(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let n = PEAK_GRID;
        let w = self.pitch;
        (0..n * n)
            .map(move |i| (w * ((i % n) as f64 / (n - 1) as f64 - 0.5), w * ((i / n) as f64 / (n - 1) as f64 - 0.5)))
    }

    /// `δ(x, y)` of a form.
    pub fn height(&self, f: &Form, residual: &Residual, x: f64, y: f64) -> f64 {
        f.depth + f.radius * self.radius_mode(x, y) + f.residual * residual.value(x, y)
    }

    /// Weights `(gd, gr, gh)` scaled so the peak `|δ|` over the cell grid is `peak`.
    pub fn scaled(&self, gd: f64, gr: f64, gh: f64, seed: u64, peak: f64) -> Form {
        let res = self.residual(seed);
        let unit = Form { depth: gd, radius: gr, residual: gh, seed };
        let m = self.grid().map(|(x, y)| self.height(&unit, &res, x, y).abs()).fold(0.0, f64::max);
        let k = if m > 0.0 { peak / m } else { 0.0 };
        Form { depth: gd * k, radius: gr * k, residual: gh * k, seed }
    }
}

/// The residual field of one dimple.
#[derive(Debug, Clone, PartialEq)]
pub struct Residual {
    waves: Vec<[f64; 3]>,
    norm: f64,
}

impl Residual {
    fn raw(&self, x: f64, y: f64) -> f64 {
        self.waves.iter().map(|[kx, ky, ph]| (kx * x + ky * y + ph).cos()).sum()
    }
    pub fn value(&self, x: f64, y: f64) -> f64 {
        self.norm * self.raw(x, y)
    }
    /// `(∂H/∂x, ∂H/∂y)`.
    pub fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (mut gx, mut gy) = (0.0, 0.0);
        for [kx, ky, ph] in &self.waves {
            let s = -(kx * x + ky * y + ph).sin();
            gx += kx * s;
            gy += ky * s;
        }
        (self.norm * gx, self.norm * gy)
    }
}

/// A dimple's residual form error as the tracer's [`FrontField`]: `amplitude · H(x, y)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualField {
    pub residual: Residual,
    pub amplitude: f64,
}

impl FrontField for ResidualField {
    fn height(&self, x: f64, y: f64) -> f64 {
        self.amplitude * self.residual.value(x, y)
    }
    fn gradient(&self, x: f64, y: f64) -> (f64, f64) {
        let (gx, gy) = self.residual.gradient(x, y);
        (self.amplitude * gx, self.amplitude * gy)
    }
}

/// Sphere sag at squared radius `rho2` (stable form `ρ²/(R + √(R² − ρ²))`).
fn sag(r: f64, rho2: f64) -> f64 {
    rho2 / (r + (r * r - rho2).max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) fn bounds() -> Bounds {
        Bounds {
            zone: 0.04,
            machined: 0.01,
            position: 0.01,
            shrinkage: 0.005,
            refractive_index: 0.005,
            poisson: [0.48, 0.49],
            hole_diameter: 0.02,
            sheet_thickness: 0.05,
            registration: 0.1,
            rotation: 0.05f64.to_radians(),
            form_correlation: 2.0,
            measured_shrinkage: 0.0005,
            fiducial_registration: 0.02,
            half_span: 112.0,
        }
    }

    #[test]
    fn every_form_realisation_stays_inside_its_zone_on_a_finer_grid() {
        let b = bounds();
        let shape = FormShape::new(7.0, 7.5, b.form_correlation);
        let mut worst: f64 = 0.0;
        for i in 0..200 {
            let s = Sample::draw(7, i, 1, &b, &shape);
            for d in s.lenses[0] {
                let res = shape.residual(d.form.seed);
                let n = 257;
                for k in 0..n * n {
                    let x = 7.0 * ((k % n) as f64 / (n - 1) as f64 - 0.5);
                    let y = 7.0 * ((k / n) as f64 / (n - 1) as f64 - 0.5);
                    worst = worst.max(shape.height(&d.form, &res, x, y).abs());
                }
            }
        }
        // The peak is taken on a 65² grid; between its nodes the field can only exceed it by the
        // curvature over half a spacing (~1e-3 relative for ℓ = 2 mm).
        assert!(worst <= b.zone * 1.002, "peak {worst} outside the zone {}", b.zone);
        assert!(worst > 0.9 * b.zone, "the draws reach the zone edge: {worst}");
    }

    #[test]
    fn radius_mode_is_the_exact_sphere_change() {
        let shape = FormShape::new(7.0, 7.5, 2.0);
        let a = 0.03;
        let dr = shape.radius_change(a);
        // The corner of the sphere R + ΔR with the same apex is `a` higher (closed form by hand).
        let rho2: f64 = 24.5;
        let s = |r: f64| r - (r * r - rho2).sqrt();
        assert!((s(7.5) - s(7.5 + dr) - a).abs() < 1e-12, "{dr}");
        // A flatter sphere gains height at the rim: ΔR > 0 for a > 0, to first order a / |∂sag/∂R| with
        // ∂sag/∂R = 1 − R/√(R² − ρ²) (differentiating the sag by hand).
        let dsag = 1.0 - 7.5 / (56.25 - rho2).sqrt();
        assert!(dr > 0.0 && (dr * dsag.abs() / a - 1.0).abs() < 0.05, "{dr}");
        assert_eq!(shape.radius_mode(0.0, 0.0), 0.0);
        assert!((shape.radius_mode(3.5, 3.5) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn registration_and_shrinkage_offsets_grow_toward_the_edge_and_compensation_removes_them() {
        let mut b = bounds();
        b.position = 0.0;
        let shape = FormShape::new(7.0, 7.5, 2.0);
        let s = Sample::draw(3, 1, 2, &b, &shape);
        let centre = s.lens(0, 0, LensPlace { along: 0.0, across: 0.0 }, 0.02, false);
        let edge = s.lens(1, 0, LensPlace { along: -112.0, across: 0.0 }, 0.02, false);
        // Uncompensated: hole − lens = x(1 − scale) + registration − rotation·y (y = 0 here).
        let scale = (0.98 - s.d_shrinkage) / 0.98;
        assert!((edge.offset_along - (-112.0 * (1.0 - scale) + s.registration[0])).abs() < 1e-12);
        assert!((centre.offset_along - s.registration[0]).abs() < 1e-12);
        assert!((edge.offset_across - (s.registration[1] - 112.0 * s.rotation)).abs() < 1e-12);
        // Compensated: the sheet's pitch follows the measured scale; what is left is the measurement
        // error times the distance plus the fiducial residue.
        let c = s.lens(1, 0, LensPlace { along: -112.0, across: 0.0 }, 0.02, true);
        let bound = 112.0 * b.measured_shrinkage + b.fiducial_registration;
        assert!(c.offset_along.abs() <= bound + 1e-12, "{}", c.offset_along);
    }
}

#[cfg(test)]
mod bounds_tests {
    use super::tests::bounds;
    use super::*;

    #[test]
    fn every_drawn_deviation_stays_inside_its_bound_and_reaches_near_it() {
        let b = bounds();
        let shape = FormShape::new(7.0, 7.5, 2.0);
        let samples: Vec<Sample> = (0..400).map(|i| Sample::draw(11, i, 2, &b, &shape)).collect();
        let check = |name: &str, v: &dyn Fn(&Sample) -> f64, lo: f64, hi: f64| {
            let vals: Vec<f64> = samples.iter().map(v).collect();
            let (min, max) = vals.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, &x| (a.0.min(x), a.1.max(x)));
            assert!(min >= lo && max <= hi, "{name}: [{min}, {max}] outside [{lo}, {hi}]");
            // Uniform draws fill their range: 400 samples come within 3 % of each end.
            let span = hi - lo;
            assert!(
                min < lo + 0.03 * span && max > hi - 0.03 * span,
                "{name}: [{min}, {max}] does not fill [{lo}, {hi}]"
            );
        };
        check("shrinkage", &|s| s.d_shrinkage, -b.shrinkage, b.shrinkage);
        check("index", &|s| s.d_eta, -b.refractive_index, b.refractive_index);
        check("poisson", &|s| s.poisson, b.poisson[0], b.poisson[1]);
        check("sheet", &|s| s.d_sheet, -b.sheet_thickness, b.sheet_thickness);
        check("registration x", &|s| s.registration[0], -b.registration, b.registration);
        check("registration y", &|s| s.registration[1], -b.registration, b.registration);
        check("rotation", &|s| s.rotation, -b.rotation, b.rotation);
        check("position", &|s| s.lenses[1][0].position[0], -b.position, b.position);
        check("hole", &|s| s.lenses[0][1].d_hole, -b.hole_diameter, b.hole_diameter);
        let fr = b.fiducial_registration / b.half_span;
        check("fiducial rotation", &|s| s.fiducial_rotation, -fr, fr);
        // Same seed and index: the same casting.
        assert_eq!(Sample::draw(11, 7, 2, &b, &shape), samples[7]);
    }
}
