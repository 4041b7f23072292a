//! Mechanics: how the silicone array deforms when the sheet it is bonded to bends cylindrically.
//!
//! Frame (the bending plane, mm): undeformed cell cross-section with the lens axis at `x = 0`, base
//! on `z = 0`, apex at `(0, T)`. The base is bonded to an inextensible sheet that bends to curvature
//! `κ`: base point `(x, 0)` goes to `o + (1/κ)(sin κx, cos κx)` with the centre of curvature
//! `o = (0, −1/κ)` (below the base for convex bending `κ > 0`, above it for `κ < 0`), so arc length
//! is kept and the deformed base passes through the origin with tangent `+x`. `y` (across the bend)
//! is unchanged: plane strain. A 3-D point `(x, y, z)` of the cast part goes to `(X, y, Z)` with
//! `(X, Z) = map(x, z)`.
//!
//! Every model implements [`DeformationModel`] and returns a [`DeformedCell`], which is all the
//! optics needs: the fitted front sphere and the full plane map.
#![allow(clippy::needless_range_loop, reason = "index loops mirror the tensor index notation of the numerics")]
#![allow(clippy::neg_cmp_op_on_partial_ord, reason = "`!(x > 0.0)` is meant to be true for NaN")]

use glam::{DMat2, DVec2};
use std::sync::Arc;

use crate::geometry::cell::LensCell;

pub mod analytic;
pub mod fem;
pub mod material;
pub mod slab;

pub use analytic::{Analytic, RivlinFlexure};
pub use fem::{BendingProblem, FemCell, FemOptions, FemStrip, Formulation};
pub use material::NeoHookean;

/// A plane-strain deformation of the cross-section: undeformed `(x, z)` → deformed `(X, Z)`.
/// Defined at least on the undeformed cell cross-section `|x| <= w/2, 0 <= z <= T`.
pub trait PlaneMap: Send + Sync + std::fmt::Debug {
    /// Deformed position of the material point `p`.
    fn map(&self, p: DVec2) -> DVec2;
    /// Deformation gradient `F = ∂map/∂p` at `p` (columns are the images of `e_x` and `e_z`).
    fn gradient(&self, p: DVec2) -> DMat2;
    /// Both at once (a Newton step needs both; an FEM field locates its element once).
    fn map_with_gradient(&self, p: DVec2) -> (DVec2, DMat2) {
        (self.map(p), self.gradient(p))
    }
    /// The map's own piecewise form over the cell `|x| <= half_width`, when it has one a tracer can
    /// evaluate in its own arithmetic (the FEM field's Q9 elements; [`Q9Cell`]). `None` (the default):
    /// the map is only known through [`PlaneMap::map_with_gradient`].
    fn q9_cell(&self, _half_width: f64) -> Option<Q9Cell> {
        None
    }
}

/// A structured Q9 field over one lens's cell, in the lens frame, as the FEM map evaluates it
/// ([`fem::FemField`]): element columns between the breaks `xb` (material `x`, covering the cell),
/// rows between the height fractions `sb` of the column's quadratic profile interpolant
/// `H(ξ) = Σ Lᵢ(ξ) h[c][i]`, and per element (row-major: `row · columns + column`) its nine deformed
/// nodes (local node `3·j + i`, `i` along `ξ`) already in the lens frame. The position at material
/// `(x, z)` is `Σⱼ Lⱼ(η) Σᵢ Lᵢ(ξ) nodes[e][3j + i]` with `ξ = 2(x − xb[c])/(xb[c+1] − xb[c]) − 1` and
/// `η = 2(z/H(ξ) − sb[r])/(sb[r+1] − sb[r]) − 1`, exactly [`PlaneMap::map`] inside the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Q9Cell {
    pub xb: Vec<f64>,
    pub sb: Vec<f64>,
    pub h: Vec<[f64; 3]>,
    pub nodes: Vec<[DVec2; 9]>,
}

/// The state of one lens after bending to base curvature `κ`.
#[derive(Debug, Clone)]
pub struct DeformedCell {
    /// Base curvature (1/mm), signed as in the module frame.
    pub kappa: f64,
    /// Deformed apex height along the lens axis, measured from the bent base (mm).
    pub t_prime: f64,
    /// Radius of the front sphere fitted to the deformed front surface (mm).
    pub r_prime: f64,
    /// Deformed apex position in the bending plane (on the axis `X = 0` for a symmetric unit cell).
    pub apex: DVec2,
    /// The whole deformation field, to carry the exact 3-D front surface (and the cell walls).
    pub map: Arc<dyn PlaneMap>,
    /// The lenses the array has beside this one along the bend.
    pub neighbours: Neighbours,
}

/// How many lenses an array has on each side of one lens along the bend: `None` where the field
/// repeats without end (a unit cell's periodic extension, the analytic flexure); a strip's lens `i` of
/// `n` has `i` before it and `n − 1 − i` after it, and past the last one the free face (no lens, no
/// hole: a tracer models no patch there).
#[derive(Debug, Clone, Default)]
pub struct Neighbours {
    /// Lenses on the side of decreasing `x`.
    pub before: Option<u32>,
    /// Lenses on the side of increasing `x`.
    pub after: Option<u32>,
    /// Each lens's own field, the first before this one to the last after it (this lens's at index
    /// `before`), each in its own lens frame: a strip's real neighbours. `None`: the neighbours are
    /// this lens's copies (a unit cell's periodic extension).
    pub maps: Option<Arc<[Arc<dyn PlaneMap>]>>,
}

/// Errors a deformation model reports instead of returning NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MechanicsError {
    #[error(transparent)]
    CurvatureOutOfRange(#[from] CurvatureOutOfRange),
    #[error("{0}")]
    Solver(String),
    #[error("invalid mechanics options: {0}")]
    InvalidOptions(String),
    #[error(transparent)]
    Material(#[from] material::MaterialError),
    #[error("fem setup failed")]
    Setup(#[from] fem::SetupError),
    #[error("fem solve did not reach κT = {kappa_t}: stopped at κT = {reached_kappa_t} after {halvings} step halvings ({reason}){}", concave_hint(.kappa_t))]
    Diverged { kappa_t: f64, reached_kappa_t: f64, halvings: usize, reason: String },
    #[error(
        "fem unit cell at κT = {kappa_t}: the valleys fold, the flanks of neighbouring lenses crossing the radial line \
         between them (this FEM has no contact, so the state is not physical); bend less concavely or use \
         mechanics.model = \"analytic\""
    )]
    Folded { kappa_t: f64 },
}

/// What a failed concave solve means and what to change: the unit cell's valleys crease (measured
/// along the load path: the cusp where two caps meet sinks below Rivlin's flexure and its flanks turn
/// onto the radial line between the lenses, the sooner the finer the mesh at the cusp).
fn concave_hint(kappa_t: &f64) -> &'static str {
    if *kappa_t < 0.0 {
        "; bent concave, the valleys crease: the cusp where neighbouring caps meet folds under the front's \
         compression until the flanks meet, which this FEM (no contact) cannot follow; bend less concavely \
         or use mechanics.model = \"analytic\""
    } else {
        ""
    }
}

/// The domain of eq 7, which every bent-sheet computation shares (models, closed forms, tracer, the
/// spec's `optics.kappa_t` and `lensmold trace --kappa-t`), as the text of every message about it.
pub const KAPPA_T_RULE: &str =
    "every normalized curvature κT must be finite and > -0.5 (eq 7 has no real thickness at κT <= -0.5)";

/// A normalized base curvature outside [`KAPPA_T_RULE`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("κT = {kappa_t}: {rule}", rule = KAPPA_T_RULE)]
pub struct CurvatureOutOfRange {
    pub kappa_t: f64,
}

/// [`KAPPA_T_RULE`]: `κT` finite and `> −0.5`; beyond it the ideal slab's top fibre would reach the
/// centre of curvature.
pub fn check_kappa_t(kappa_t: f64) -> Result<(), CurvatureOutOfRange> {
    if kappa_t.is_finite() && kappa_t > -0.5 {
        Ok(())
    } else {
        Err(CurvatureOutOfRange { kappa_t })
    }
}

/// A way of predicting the deformed lens from the undeformed cell and the base curvature.
pub trait DeformationModel: Send + Sync {
    /// Short stable name, reported in JSON (`analytic`, `fem-cell`, `fem-strip`).
    fn name(&self) -> &'static str;
    fn deform(&self, cell: &LensCell, kappa: f64) -> Result<DeformedCell, MechanicsError>;
}

/// The models `lensmold` offers, by their stable names. The doc comments are the `--model` help text;
/// the names are clap's (kebab-case), the ones the spec's `mechanics.model` accepts and reports print.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ModelKind {
    /// Ideal incompressible closed form (eq 7, eq 13) with Rivlin's flexure field.
    Analytic,
    /// FEM unit cell: an interior lens of the array.
    FemCell,
    /// FEM strip of `mechanics.strip_lenses` lenses with free ends; reports the centre lens.
    FemStrip,
}

impl ModelKind {
    /// The stable name (as `&'static str` for reports; equal to clap's value name, tested).
    pub fn name(self) -> &'static str {
        match self {
            ModelKind::Analytic => "analytic",
            ModelKind::FemCell => "fem-cell",
            ModelKind::FemStrip => "fem-strip",
        }
    }
}

/// Everything needed to build any model: the material, the accuracy target on `R'` (relative, picks
/// the mesh through [`FemOptions::for_accuracy`]) and the strip width in lenses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelConfig {
    pub material: NeoHookean,
    pub accuracy: f64,
    pub strip_lenses: usize,
}

/// Build the model `kind` as a trait object for the optics.
pub fn build_model(kind: ModelKind, cfg: &ModelConfig) -> Result<Box<dyn DeformationModel>, MechanicsError> {
    if !(cfg.accuracy > 0.0 && cfg.accuracy.is_finite()) {
        return Err(MechanicsError::InvalidOptions(format!("accuracy {} must be finite and positive", cfg.accuracy)));
    }
    let options = FemOptions::for_accuracy(cfg.accuracy);
    Ok(match kind {
        ModelKind::Analytic => Box::new(Analytic),
        ModelKind::FemCell => Box::new(FemCell::new(cfg.material, options)),
        ModelKind::FemStrip => {
            if cfg.strip_lenses == 0 {
                return Err(MechanicsError::InvalidOptions("a strip needs at least one lens".into()));
            }
            Box::new(FemStrip::new(cfg.material, options, cfg.strip_lenses))
        }
    })
}

/// A model that remembers what it computed (per cell and curvature), so the tracer's sweep and the
/// reports can ask the same question twice at the cost of once. Deterministic: the cached value is the
/// one the inner model returned.
pub struct Memoized {
    inner: Box<dyn DeformationModel>,
    cache: std::sync::Mutex<Vec<(LensCell, u64, DeformedCell)>>,
}

impl Memoized {
    pub fn new(inner: Box<dyn DeformationModel>) -> Self {
        Self { inner, cache: std::sync::Mutex::new(Vec::new()) }
    }
}

impl DeformationModel for Memoized {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn deform(&self, cell: &LensCell, kappa: f64) -> Result<DeformedCell, MechanicsError> {
        let key = kappa.to_bits();
        {
            let cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
            if let Some((_, _, d)) = cache.iter().find(|(c, k, _)| c == cell && *k == key) {
                return Ok(d.clone());
            }
        }
        let d = self.inner.deform(cell, kappa)?;
        self.cache.lock().unwrap_or_else(|e| e.into_inner()).push((*cell, key, d.clone()));
        Ok(d)
    }
}
