//! One deviated lens → its footprint on the scene: the interval `[lo, hi]` of angles from the centre
//! of curvature `o` that holds `fov_energy` of its object-side PSF along the bend. Three rungs, cheapest
//! first; each is checked against the next on samples by [`super::check`]:
//! - [`Surface`]: a diagonal quadratic response in the normalized deviations, fitted to the two-stop
//!   model by one-at-a-time ± bound evaluations (microseconds per sample);
//! - [`Context::model`]: the isoplanatic two-stop model (`optics::stops`) of the deviated lens,
//!   offset by the traced nominal (`calibrate`): milliseconds;
//! - [`Context::traced`]: the exact tracer through the front rung chosen for the lens and κT
//!   ([`Context::choose_front`]: `lensmold trace`'s rung rule, `optics::ladder::pick_front`, on the
//!   footprint's two edges: the cheapest of the fitted sphere, the surrogate and the exact mapped
//!   front whose error on them, measured against the exact front, fits the check's accuracy) on the deformed, deviated cell (the hole offset as a lens shift along the bend), with
//!   the sampling accuracy the same budget leaves, on the nominal's seed (common random numbers).
//!
//! Every traced edge also carries its lens kind's [`MachinedEffect`]: the simulated machined cavity of
//! that lens's cell (`lensmold build`'s toolpaths cut in their simulation), measured once on the nominal
//! by tracing the exact front with and without it, with a stated error.
//!
//! The common-random-numbers rung ([`Context::traced_level`]) stays on the fitted sphere: it serves
//! differences between samples and the nominal, calibrated at the nominal, and the check measures its
//! error against [`Context::traced`] on samples (the "level 1" shortcut, `check.json` `shortcuts`): at
//! the edge lens the sphere's error does not cancel in the differences, and the default spec's figure
//! is well above `check.accuracy` (see the README's check section). Moving it to the exact front is
//! still to do.
//!
//! The deformation of a deviated cell is solved again (FEM unit cell: ~20 ms) for the centre lens; the
//! edge lenses take the nominal full-length strip plus the change a 9-lens strip predicts for the
//! deviation (a 33-lens strip costs ~1 s per solve).

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use glam::DVec2;

use super::deviation::{FormShape, LensDeviation, Residual, ResidualField};
use crate::geometry::cell::LensCell;
use crate::mechanics::{DeformationModel, DeformedCell, FemCell, FemOptions, FemStrip, MechanicsError, NeoHookean};
use crate::optics::closed::eq1_fov;
use crate::optics::ladder::{pick_front, Levels};
use crate::optics::psf::{fov_at_level, fov_sim, fov_sim_within, support, FovOptions, FovSim, Psf, Scene, Support};
use crate::optics::stops::{Rays, StopModel};
use crate::optics::sweep::ring_for;
use crate::optics::trace::FrontField;
use crate::optics::{Aperture, FrontModel, LensSystem, OpticsError};

/// Which lens of the array, for its mechanics.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LensKind {
    /// An interior lens: the FEM unit cell.
    Interior,
    /// The outermost lens along the bend (lens 0 of the strip).
    EdgeOuter,
    /// Its inner neighbour (lens 1 of the strip).
    EdgeInner,
}

impl LensKind {
    /// The name `check.json` uses.
    pub fn name(self) -> &'static str {
        match self {
            LensKind::Interior => "interior",
            LensKind::EdgeOuter => "edge-outer",
            LensKind::EdgeInner => "edge-inner",
        }
    }
}

/// Lenses of the short strip whose change is added to the full strip's edge lenses.
const SHORT_STRIP: usize = 9;

/// Errors of an evaluation.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    #[error("deformation model failed")]
    Mechanics(#[from] MechanicsError),
    #[error("optics failed")]
    Optics(#[from] OpticsError),
    #[error("the deviated lens is not a valid cell (pitch {pitch} mm, radius {radius} mm, thickness {thickness} mm)")]
    Cell { pitch: f64, radius: f64, thickness: f64 },
    #[error("material is invalid at Poisson ratio {0}")]
    Material(f64),
}

/// A footprint: angles from `o` (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

/// A deformed cell's cache key: the lens kind, the cell's and the strip length's bits, ν and κ mixed.
type CellKey = (LensKind, [u64; 4], u64);

/// The nominal design and the check's evaluation settings.
#[derive(Debug)]
pub struct Context {
    pub cell: LensCell,
    pub eta: f64,
    pub aperture: Aperture,
    pub shore_a: f64,
    pub poisson: f64,
    pub fem: FemOptions,
    pub strip_lenses: usize,
    pub scene: Scene,
    pub fov: FovOptions,
    pub shape: FormShape,
    /// The deterministic part of the as-molded front per lens kind: the simulated machined cavity's
    /// residual over that lens's cell (scallops included), or nothing (`tolerance.scallop = false`).
    machined: HashMap<LensKind, Arc<dyn FrontField>>,
    /// The margin resolution the traced footprints are chosen for (fraction of `FOV_des`): half goes to
    /// the front rung, half to the sampling.
    pub accuracy: f64,
    fronts: Mutex<HashMap<(LensKind, u64), FrontRung>>,
    cache: Mutex<HashMap<CellKey, DeformedCell>>,
    /// Held while a FEM strip is solved: the strip's two lenses (both edge kinds) come from one solve,
    /// which a second thread asking for either waits for instead of repeating it (and its ~0.3 GB).
    strip_solve: Mutex<()>,
    /// Every lens of the nominal full strip per κT (its bits), from the solve the edge lenses take.
    strips: Mutex<HashMap<u64, Arc<Vec<DeformedCell>>>>,
    supports: Mutex<HashMap<(LensKind, u64), Arc<Support>>>,
    /// The nominal lens's PSFs on the exact front at levels 0, 1 (and 2 with a machined cavity), by
    /// lens kind, κT and max offset: traced for [`Context::choose_front`], and the first levels of that
    /// lens's `FOV_sim` ([`Context::traced_loose`]), which are the same rays.
    exact_levels: Mutex<HashMap<LevelsKey, Arc<Vec<Psf>>>>,
}

/// Lens kind, κT and max offset (their bits).
type LevelsKey = (LensKind, u64, u64);

impl Context {
    #[allow(clippy::too_many_arguments)] // the nominal design's plain parts, built once by the check
    pub fn new(
        cell: LensCell,
        eta: f64,
        aperture: Aperture,
        shore_a: f64,
        poisson: f64,
        fem: FemOptions,
        strip_lenses: usize,
        scene: Scene,
        fov: FovOptions,
        shape: FormShape,
        machined: HashMap<LensKind, Arc<dyn FrontField>>,
        accuracy: f64,
    ) -> Self {
        Self {
            cell,
            eta,
            aperture,
            shore_a,
            poisson,
            fem,
            strip_lenses,
            scene,
            fov: FovOptions { scene, ..fov },
            shape,
            machined,
            accuracy,
            fronts: Mutex::new(HashMap::new()),
            cache: Mutex::new(HashMap::new()),
            strip_solve: Mutex::new(()),
            strips: Mutex::new(HashMap::new()),
            supports: Mutex::new(HashMap::new()),
            exact_levels: Mutex::new(HashMap::new()),
        }
    }

    /// The cast cell of a deviated lens: scaled, its sphere changed by the depth and radius modes.
    pub fn deviated_cell(&self, d: &LensDeviation) -> Result<LensCell, EvalError> {
        let c = self.cell;
        let dr = self.shape.radius_change(d.form.radius);
        let (pitch, radius, thickness) =
            (c.pitch() * d.scale, (c.radius() + dr) * d.scale, (c.thickness() + d.form.depth) * d.scale);
        LensCell::new(pitch, radius, thickness).map_err(|_| EvalError::Cell { pitch, radius, thickness })
    }

    fn material(&self, poisson: f64) -> Result<NeoHookean, EvalError> {
        NeoHookean::from_shore_a(self.shore_a, poisson).map_err(|_| EvalError::Material(poisson))
    }

    fn solve(
        &self,
        kind: LensKind,
        cell: &LensCell,
        poisson: f64,
        kappa: f64,
        lenses: usize,
    ) -> Result<DeformedCell, EvalError> {
        let key = (
            kind,
            [cell.pitch().to_bits(), cell.radius().to_bits(), cell.thickness().to_bits(), lenses as u64],
            poisson.to_bits() ^ kappa.to_bits().rotate_left(17),
        );
        if let Some(d) = self.cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(d.clone());
        }
        let material = self.material(poisson)?;
        match kind {
            LensKind::Interior => {
                let d = FemCell::new(material, self.fem).deform(cell, kappa)?;
                self.cache.lock().unwrap_or_else(|e| e.into_inner()).insert(key, d.clone());
                Ok(d)
            }
            LensKind::EdgeOuter | LensKind::EdgeInner => {
                let _solving = self.strip_solve.lock().unwrap_or_else(|e| e.into_inner());
                if let Some(d) = self.cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
                    return Ok(d.clone());
                }
                let strip = FemStrip::new(material, self.fem, lenses).solve(cell, kappa)?;
                if *cell == self.cell && poisson == self.poisson && lenses == self.strip_lenses.max(2) {
                    let all = (0..lenses)
                        .map(|i| Ok(strip.lens(cell, i)?.deformed))
                        .collect::<Result<Vec<_>, EvalError>>()?;
                    self.strips.lock().unwrap_or_else(|e| e.into_inner()).insert(kappa.to_bits(), Arc::new(all));
                }
                let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
                for (k, i) in
                    [(LensKind::EdgeOuter, 0), (LensKind::EdgeInner, 1)].into_iter().filter(|&(_, i)| i < lenses)
                {
                    cache.insert((k, key.1, key.2), strip.lens(cell, i)?.deformed);
                }
                Ok(cache[&key].clone())
            }
        }
    }

    /// The deformed lens of a deviated cell at curvature `kappa`.
    pub fn deformed(
        &self,
        kind: LensKind,
        cell: &LensCell,
        poisson: f64,
        kappa: f64,
    ) -> Result<DeformedCell, EvalError> {
        let full = self.strip_lenses.max(2);
        if kind == LensKind::Interior {
            return self.solve(kind, cell, poisson, kappa, 1);
        }
        let nominal = self.solve(kind, &self.cell, self.poisson, kappa, full)?;
        if *cell == self.cell && poisson == self.poisson {
            return Ok(nominal);
        }
        let short = SHORT_STRIP.min(full);
        let a = self.solve(kind, &self.cell, self.poisson, kappa, short)?;
        let b = self.solve(kind, cell, poisson, kappa, short)?;
        let (dt, dr) = (b.t_prime - a.t_prime, b.r_prime - a.r_prime);
        let axis = DVec2::new(kappa * nominal.apex.x, 1.0 + kappa * nominal.apex.y).normalize();
        Ok(DeformedCell {
            kappa,
            t_prime: nominal.t_prime + dt,
            r_prime: nominal.r_prime + dr,
            apex: nominal.apex + dt * axis,
            map: Arc::clone(&nominal.map),
            neighbours: nominal.neighbours.clone(),
        })
    }

    fn aperture_of(&self, d: &LensDeviation) -> Result<Aperture, EvalError> {
        let a = self.aperture;
        Ok(Aperture::new(a.sheet_thickness() + d.d_sheet, a.hole_diameter() + d.d_hole, a.fill_index())?)
    }

    fn angle(&self, coord: f64, kappa: f64) -> f64 {
        match self.scene {
            Scene::Infinite => coord,
            Scene::Finite(z) => eq1_fov(coord, z, kappa),
        }
    }

    /// The two-stop model's footprint of a deviated lens (uncalibrated) at the check's scene.
    pub fn model(&self, kind: LensKind, d: &LensDeviation, kappa_t: f64) -> Result<Interval, EvalError> {
        self.model_at(kind, d, kappa_t, self.scene)
    }

    /// The same at another scene (the scene-distance scan).
    pub fn model_at(
        &self,
        kind: LensKind,
        d: &LensDeviation,
        kappa_t: f64,
        scene: Scene,
    ) -> Result<Interval, EvalError> {
        let cell = self.deviated_cell(d)?;
        let kappa = kappa_t / self.cell.thickness();
        let def = self.deformed(kind, &cell, d.poisson, kappa)?;
        // The fitted sphere's centre off the hole's axis (an edge lens of the strip shifts toward the
        // interior, its axis turned inward) is a hole offset for the model, as it is for the tracer,
        // which builds the same sphere.
        let axis = DVec2::new(kappa * def.apex.x, 1.0 + kappa * def.apex.y).normalize();
        let lean = (def.apex - def.r_prime * axis).x;
        let m = StopModel::deformed(cell.pitch(), self.eta + d.d_eta, &self.aperture_of(d)?, &def, Rays::Isoplanatic)?
            .with_hole_offset(d.offset_along - lean);
        let f = m.fov(scene, self.fov.energy, MODEL_SAMPLES, MODEL_TOL)?;
        let angle = |c: f64| match scene {
            Scene::Infinite => c,
            Scene::Finite(z) => eq1_fov(c, z, kappa),
        };
        Ok(Interval { lo: angle(f.lo), hi: angle(f.hi) })
    }

    /// The traced system of a deviated lens through `front` (the hole offset as a lens shift).
    pub fn system_with(
        &self,
        kind: LensKind,
        d: &LensDeviation,
        kappa_t: f64,
        front: FrontModel,
    ) -> Result<LensSystem, EvalError> {
        let cell = self.deviated_cell(d)?;
        let kappa = kappa_t / self.cell.thickness();
        let mut def = self.deformed(kind, &cell, d.poisson, kappa)?;
        // Moving the lens by −e along the bend is moving the hole by +e (every patch of the ring moves
        // with it; the cell walls stay, an error confined to an e-wide band at the walls).
        def.apex.x -= d.offset_along;
        let eta = self.eta + d.d_eta;
        let aperture = self.aperture_of(d)?;
        let probe = LensSystem::deformed(cell, eta, aperture, &def, FrontModel::FittedSphere, 1)?;
        Ok(LensSystem::deformed(cell, eta, aperture, &def, front, ring_for(&probe))?)
    }

    /// The front rung for `kind` at `kappa_t` (chosen once, then cached): the cheapest of
    /// [`FRONT_RUNGS`] whose error on the nominal's footprint edges fits a quarter of the accuracy
    /// budget per edge (a pair's margin takes one edge of each lens: the fronts may take half the
    /// budget), and the sampling accuracy the rest of the lens's half leaves.
    ///
    /// Each cheaper front's edges are measured against the exact front's at refinement levels 0 and 1
    /// of the same support, on the same rays (common random numbers), and stated as
    /// `max(|Δ₀|, |Δ₁|) + |Δ₁ − Δ₀|`; failing that, the same front *corrected* by the measured `Δ₁`
    /// (a control variate) is stated as `2|Δ₁ − Δ₀|` — the rule of `optics::ladder`, applied to the
    /// edges the criterion reads instead of the width.
    pub fn choose_front(&self, kind: LensKind, kappa_t: f64, max_offset: f64) -> Result<FrontRung, EvalError> {
        let key = (kind, kappa_t.to_bits());
        if let Some(r) = self.fronts.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Ok(r.clone());
        }
        let nominal = LensDeviation::nominal(self.poisson);
        let support = self.support_of(kind, kappa_t, max_offset)?;
        let kappa = kappa_t / self.cell.thickness();
        let fov_des = self.cell.pitch() * kappa;
        // Edge coordinates → margin units (eq 1 is linear in the coordinate).
        let margin = |c: f64| self.angle(c, kappa).abs() / fov_des;
        let share = 0.25 * self.accuracy;
        let edges = |sys: &LensSystem| -> Result<Levels<2>, EvalError> {
            let mut e = [[0.0; 2]; 2];
            for (l, v) in e.iter_mut().enumerate() {
                let (lo, hi, _) = fov_at_level(sys, &self.fov, &support, l as u32)?;
                *v = [lo, hi];
            }
            Ok(e)
        };
        let exact_sys = self.system_with(kind, &nominal, kappa_t, FrontModel::Exact)?;
        let mut levels = Vec::new();
        let mut exact = [[0.0; 2]; 2];
        for (l, v) in exact.iter_mut().enumerate() {
            let (lo, hi, psf) = fov_at_level(&exact_sys, &self.fov, &support, l as u32)?;
            *v = [lo, hi];
            levels.push(psf);
        }
        // The machined cavity's effect on the edges, on the exact front (a field needs it), by the same
        // rule as a corrected rung one level finer: the level-2 difference, stated as twice its change
        // from level 1 (at level 0 the coarse ray grid aliases with the scallops, tenths of a mm apart).
        let machined = match self.machined.get(&kind) {
            None => None,
            Some(field) => {
                let at = |sys: &LensSystem, l: u32| -> Result<[f64; 2], EvalError> {
                    let (lo, hi, _) = fov_at_level(sys, &self.fov, &support, l)?;
                    Ok([lo, hi])
                };
                let with_sys = exact_sys.clone().with_front_field(Arc::clone(field))?;
                let (lo, hi, psf) = fov_at_level(&exact_sys, &self.fov, &support, 2)?;
                levels.push(psf);
                let (e2, w1, w2) = ([lo, hi], at(&with_sys, 1)?, at(&with_sys, 2)?);
                let (d1, d2) = ([w1[0] - exact[1][0], w1[1] - exact[1][1]], [w2[0] - e2[0], w2[1] - e2[1]]);
                Some(MachinedEffect {
                    shift: d2,
                    error: (0..2).map(|e| margin(2.0 * (d2[e] - d1[e]).abs())).fold(0.0, f64::max),
                    ideal: e2,
                    machined: w2,
                })
            }
        };
        self.exact_levels
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert((kind, kappa_t.to_bits(), max_offset.to_bits()), Arc::new(levels));
        let machined_error = machined.as_ref().map_or(0.0, |m| m.error);
        let rung = pick_front(
            &exact,
            |front| match edges(&self.system_with(kind, &nominal, kappa_t, front)?) {
                Ok(f) => Ok(Some(f)),
                Err(EvalError::Optics(OpticsError::NoSignal { .. })) => Ok(None),
                Err(e) => Err(e),
            },
            margin,
            share,
            " of FOV_des",
        )?;
        let (front, correction, error) = (rung.front, rung.correction, rung.error);
        let mut why = rung.why;
        if let Some(m) = &machined {
            why.push(format!(
                "machined cavity (exact front with and without it): edges {:+.5} / {:+.5}, stated {:.4} of FOV_des",
                m.shift[0], m.shift[1], m.error
            ));
        }
        // The sampling gets what the front and the machined cavity's effect leave of this lens's half of
        // the pair's budget (a pair's margin takes one edge of each lens); an edge moves by at most
        // `est_rel_error · width`, the exact front's level-1 width the scale. The machined effect's
        // error is the sampling noise of a two-level difference, which finer sampling of every lens
        // would not reduce: should it take more than half of what the front leaves, the sampling keeps
        // that half, and the stated errors (`methods`) say the budget is exceeded.
        let width = margin(exact[1][1] - exact[1][0]);
        let left = (0.5 * self.accuracy - error - machined_error).max(0.5 * (0.5 * self.accuracy - error));
        let rel_tol = (left / width).min(MAX_REL_TOL);
        let rung = FrontRung { front, correction, error, rel_tol, machined, why: why.join("; ") };
        self.fronts.lock().unwrap_or_else(|e| e.into_inner()).insert(key, rung.clone());
        Ok(rung)
    }

    /// A nominal lens's footprint without and with a front `field` (a residual form error, the STL's
    /// facets) on the common-random-numbers level: the exact front (Newton) with and without it, or —
    /// `surrogate`, for a smooth field — each fitted by the surrogate front, so the surrogate's own
    /// error cancels. Returns the two footprints (rad from `o`).
    pub fn field_effect(
        &self,
        kind: LensKind,
        kappa_t: f64,
        field: Arc<dyn FrontField>,
        max_offset: f64,
        surrogate: bool,
    ) -> Result<(Interval, Interval), EvalError> {
        let nominal = LensDeviation::nominal(self.poisson);
        let support = self.support_of(kind, kappa_t, max_offset)?;
        let kappa = kappa_t / self.cell.thickness();
        let def = self.deformed(kind, &self.deviated_cell(&nominal)?, self.poisson, kappa)?;
        let probe = LensSystem::deformed(self.cell, self.eta, self.aperture, &def, FrontModel::Exact, 1)?;
        let exact =
            LensSystem::deformed(self.cell, self.eta, self.aperture, &def, FrontModel::Exact, ring_for(&probe))?;
        let with = exact.clone().with_front_field(field)?;
        let (s0, s1) = if surrogate { (exact.surrogate_of()?, with.surrogate_of()?) } else { (exact, with) };
        let (a0, b0, _) = fov_at_level(&s0, &self.fov, &support, CRN_LEVEL)?;
        let (a1, b1, _) = fov_at_level(&s1, &self.fov, &support, CRN_LEVEL)?;
        let g = |v: f64| self.angle(v, kappa);
        Ok((Interval { lo: g(a0), hi: g(b0) }, Interval { lo: g(a1), hi: g(b1) }))
    }

    /// The change `(Δlo, Δhi)` a residual form error `amplitude · H` makes (surrogate front).
    pub fn residual_effect(
        &self,
        kind: LensKind,
        kappa_t: f64,
        residual: &Residual,
        amplitude: f64,
        max_offset: f64,
    ) -> Result<(f64, f64), EvalError> {
        let field = Arc::new(ResidualField { residual: residual.clone(), amplitude });
        let (a, b) = self.field_effect(kind, kappa_t, field, max_offset, true)?;
        Ok((b.lo - a.lo, b.hi - a.hi))
    }

    /// The traced footprint of a deviated lens through its lens's front rung ([`Context::choose_front`],
    /// the rung's correction added), `FOV_sim` to the rung's sampling accuracy.
    pub fn traced(
        &self,
        kind: LensKind,
        d: &LensDeviation,
        kappa_t: f64,
        max_offset: f64,
    ) -> Result<(Interval, FovSim), EvalError> {
        self.traced_loose(kind, d, kappa_t, max_offset, 1.0)
    }

    /// [`Context::traced`] with the rung's sampling accuracy loosened `loosen` times (at most to
    /// [`MAX_REL_TOL`]): the coarse pass of a coarse-then-fine refinement. The footprint's edges then
    /// carry up to `est_rel_error · width` each ([`FovSim`]).
    pub fn traced_loose(
        &self,
        kind: LensKind,
        d: &LensDeviation,
        kappa_t: f64,
        max_offset: f64,
        loosen: f64,
    ) -> Result<(Interval, FovSim), EvalError> {
        let rung = self.choose_front(kind, kappa_t, max_offset)?;
        let sys = self.system_with(kind, d, kappa_t, rung.front)?;
        let opts = FovOptions { rel_tol: (rung.rel_tol * loosen).min(MAX_REL_TOL.max(rung.rel_tol)), ..self.fov };
        // On the nominal's support (searched once per lens and κT): the search would cost more rays
        // than the levels of a loose pass; a PSF that lights the support's end is searched afresh.
        let support = self.support_of(kind, kappa_t, max_offset)?;
        let known = match rung.front == FrontModel::Exact && *d == LensDeviation::nominal(self.poisson) {
            true => self
                .exact_levels
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .get(&(kind, kappa_t.to_bits(), max_offset.to_bits()))
                .cloned(),
            false => None,
        };
        let mut sim = fov_sim_within(&sys, &opts, &support, known.as_deref().map_or(&[], |v| v.as_slice()))?;
        let shift = rung.machined.as_ref().map_or([0.0; 2], |m| m.shift);
        sim.lo += rung.correction[0] + shift[0];
        sim.hi += rung.correction[1] + shift[1];
        sim.width = sim.hi - sim.lo;
        let k = kappa_t / self.cell.thickness();
        sim.angle = self.angle(sim.width, k);
        Ok((Interval { lo: self.angle(sim.lo, k), hi: self.angle(sim.hi, k) }, sim))
    }

    /// The traced footprint at the fixed level [`CRN_LEVEL`] on the nominal lens's support with the
    /// nominal's seed: the common-random-numbers rung whose differences build the response surfaces.
    ///
    /// `max_offset` (mm) is the largest hole offset this lens will be evaluated at: the nominal's support
    /// is widened by the view shift it causes (offset over the detector's reduced depth, with a 50 %
    /// margin), so every deviated PSF lies inside it.
    pub fn traced_level(
        &self,
        kind: LensKind,
        d: &LensDeviation,
        kappa_t: f64,
        max_offset: f64,
    ) -> Result<Interval, EvalError> {
        let support = self.support_of(kind, kappa_t, max_offset)?;
        let sys = self.system_with(kind, d, kappa_t, FrontModel::FittedSphere)?;
        let (lo, hi, _) = fov_at_level(&sys, &self.fov, &support, CRN_LEVEL)?;
        let k = kappa_t / self.cell.thickness();
        Ok(Interval { lo: self.angle(lo, k), hi: self.angle(hi, k) })
    }

    /// Every lens of the nominal strip at `kappa_t` (lens 0 at the free face), each with its real
    /// neighbours: the solve the edge lenses take (done here if it was not).
    pub fn strip_at(&self, kappa_t: f64) -> Result<Arc<Vec<DeformedCell>>, EvalError> {
        let kappa = kappa_t / self.cell.thickness();
        self.solve(LensKind::EdgeOuter, &self.cell, self.poisson, kappa, self.strip_lenses.max(2))?;
        let strips = self.strips.lock().unwrap_or_else(|e| e.into_inner());
        Ok(strips.get(&kappa.to_bits()).cloned().expect("the full strip's solve keeps its lenses"))
    }

    /// The PSF support a strip lens between the checked ones is traced on at `kappa_t`: the union of
    /// the runs of `kinds`' supports (each searched once, on the surrogate; `max_offset` per kind as
    /// the check searched it), which cover where the strip's lenses look, from the free face's to the
    /// interior's. A PSF that lights a run's end is searched afresh ([`fov_sim_within`]).
    pub fn strip_support(&self, kinds: &[(LensKind, f64)], kappa_t: f64) -> Result<Support, EvalError> {
        let mut runs: Vec<(f64, f64)> = Vec::new();
        let mut coarse = f64::INFINITY;
        for &(kind, max_offset) in kinds {
            let s = self.support_of(kind, kappa_t, max_offset)?;
            runs.extend_from_slice(&s.0);
            coarse = coarse.min(s.1);
        }
        runs.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64)> = Vec::new();
        for (lo, hi) in runs {
            match merged.last_mut() {
                Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        Ok((merged, coarse, 0))
    }

    /// The traced footprint of the nominal strip's lens `i` at `kappa_t` on the exact front (real
    /// neighbours), `FOV_sim` to `rel_tol` on `support`, its edges moved by `shift` (a machined cavity's,
    /// scene coordinates as [`MachinedEffect::shift`]).
    pub fn strip_traced(
        &self,
        i: usize,
        kappa_t: f64,
        support: &Support,
        rel_tol: f64,
        shift: [f64; 2],
    ) -> Result<(Interval, FovSim), EvalError> {
        let strip = self.strip_at(kappa_t)?;
        let def = &strip[i];
        let probe = LensSystem::deformed(self.cell, self.eta, self.aperture, def, FrontModel::FittedSphere, 1)?;
        let sys = LensSystem::deformed(self.cell, self.eta, self.aperture, def, FrontModel::Exact, ring_for(&probe))?;
        let opts = FovOptions { rel_tol, ..self.fov };
        // Only the runs of the union this lens lights at level 0: a run with no detected ray at any of
        // its level-0 coordinates holds far less than the tail (1 − fov_energy)/2 the edges sit in.
        let (_, _, psf0) = fov_at_level(&sys, &opts, support, 0)?;
        let lit =
            |&(a, b): &(f64, f64)| psf0.coords.iter().zip(&psf0.power).any(|(&c, &p)| c >= a && c <= b && p > 0.0);
        let runs: Vec<(f64, f64)> = support.0.iter().copied().filter(|r| lit(r)).collect();
        // Every run lit: that level 0 is the first level of the `FOV_sim` (the same coordinates and rays).
        let known = if runs.len() == support.0.len() { vec![psf0] } else { Vec::new() };
        let mut sim = fov_sim_within(&sys, &opts, &(runs, support.1, 0), &known)?;
        sim.lo += shift[0];
        sim.hi += shift[1];
        sim.width = sim.hi - sim.lo;
        let k = kappa_t / self.cell.thickness();
        sim.angle = self.angle(sim.width, k);
        Ok((Interval { lo: self.angle(sim.lo, k), hi: self.angle(sim.hi, k) }, sim))
    }

    /// The nominal lens's PSF support at `kappa_t`, widened for hole offsets up to `max_offset` (cached).
    fn support_of(&self, kind: LensKind, kappa_t: f64, max_offset: f64) -> Result<Arc<Support>, EvalError> {
        let key = (kind, kappa_t.to_bits() ^ max_offset.to_bits().rotate_left(29));
        let cached = self.supports.lock().unwrap_or_else(|e| e.into_inner()).get(&key).cloned();
        match cached {
            Some(s) => Ok(s),
            None => {
                // On the surrogate front: its lit region is the exact front's to a fraction of a coarse
                // step (the search widens every run by two), where the fitted sphere of a leaning edge
                // lens points its PSF elsewhere; every rung is measured and traced on it.
                let nominal =
                    self.system_with(kind, &LensDeviation::nominal(self.poisson), kappa_t, FrontModel::Surrogate)?;
                let (runs, coarse, rays) = support(&nominal, &self.fov)?;
                let a = self.aperture;
                let depth = self.cell.thickness() / self.eta + a.sheet_thickness() / a.fill_index();
                let turn = 1.5 * max_offset / depth;
                let widen = match self.scene {
                    Scene::Infinite => turn,
                    Scene::Finite(z) => turn * (z + self.cell.thickness()),
                };
                let mut wide: Vec<(f64, f64)> = Vec::new();
                for (lo, hi) in runs {
                    let (lo, hi) = (lo - widen, hi + widen);
                    match wide.last_mut() {
                        Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                        _ => wide.push((lo, hi)),
                    }
                }
                let s = Arc::new((wide, coarse, rays));
                self.supports.lock().unwrap_or_else(|e| e.into_inner()).insert(key, s.clone());
                Ok(s)
            }
        }
    }

    /// The traced `FOV_sim` of the flat nominal lens as an angle from `o` at the smallest check κT
    /// (what a rigid array keeps: its footprint does not change, so at a finite distance its angle is
    /// eq 1 of the flat footprint at each κ).
    pub fn flat_footprint(&self) -> Result<FovSim, EvalError> {
        let probe = LensSystem::flat(self.cell, self.eta, self.aperture, 1)?;
        let sys = LensSystem::flat(self.cell, self.eta, self.aperture, ring_for(&probe))?;
        Ok(fov_sim(&sys, &self.fov)?)
    }

    /// Scene coordinate → angle from `o` at `kappa_t` (public for the rigid-array curve).
    pub fn angle_at(&self, coord: f64, kappa_t: f64) -> f64 {
        self.angle(coord, kappa_t / self.cell.thickness())
    }
}

/// The loosest traced sampling accuracy (relative error of `FOV_sim`) the budget may leave: above it the
/// support's coarse step, not the sampling, would set the error.
pub const MAX_REL_TOL: f64 = 2e-2;

/// The front rung chosen for one lens kind at one κT.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontRung {
    pub front: FrontModel,
    /// Added to the traced edges `[lo, hi]` (scene coordinates): the exact − rung difference at level 1
    /// when the rung is the cheaper front corrected; zero otherwise.
    pub correction: [f64; 2],
    /// Stated error of an edge against the exact front (fraction of `FOV_des`).
    pub error: f64,
    /// The sampling accuracy (`FovOptions::rel_tol`) the budget leaves.
    pub rel_tol: f64,
    /// The machined cavity's effect, added to every traced edge of this lens kind and κT.
    pub machined: Option<MachinedEffect>,
    pub why: String,
}

/// What the simulated machined cavity does to a nominal lens's footprint edges (scene coordinates),
/// traced on the exact front with and without it on the same rays: the deterministic part of the
/// as-molded deviation, taken as the same for every deviated lens of the kind (a first-order
/// assumption, not measured: the deviations move a lens by hundredths of a mm; the residual is microns
/// on interior cells, but up to 0.38 mm in the wall band of the outermost cell on the default spec).
#[derive(Debug, Clone, PartialEq)]
pub struct MachinedEffect {
    /// Added to `[lo, hi]`: the level-2 difference.
    pub shift: [f64; 2],
    /// Stated error of the shift per edge (fraction of `FOV_des`): twice its change from level 1.
    pub error: f64,
    /// The level-2 edges `[lo, hi]` of the ideal and of the machined lens.
    pub ideal: [f64; 2],
    pub machined: [f64; 2],
}

/// Refinement level of the common-random-numbers rung: coordinate step a quarter of the support
/// search's, 76² rays per tile (a few M rays per footprint); its difference from the adaptive
/// `FOV_sim` is calibrated out at the nominal and measured on samples by the check.
pub const CRN_LEVEL: u32 = 1;

/// PSF samples and pupil-integral tolerance of the model rung: the model's own discretization error at
/// these settings is below 1e-4 of the width (against 1601 samples at 1e-6, the gap study's check).
const MODEL_SAMPLES: usize = 401;
const MODEL_TOL: f64 = 1e-5;

/// Normalized coordinates of a lens's deviations, in the order of [`AXES`]: each in `[−1, 1]` over its
/// bound (the response surface's variables).
pub const AXES: usize = 8;

/// Axis names (reports, errors).
pub const AXIS_NAMES: [&str; AXES] = ["depth", "radius", "offset", "hole", "index", "poisson", "sheet", "scale"];

/// The half-ranges of the axes for one lens (0 = the axis is off), centred on the nominal, and the two
/// normalized points besides 0 where the model is evaluated for each axis (±1, except for a Poisson
/// range the nominal sits at an end of, which cannot be crossed: ν < 0.5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ranges {
    pub half: [f64; AXES],
    pub nodes: [[f64; 2]; AXES],
    pub poisson_nominal: f64,
}

impl Ranges {
    /// The deviation at normalized coordinates `u` (the inverse of [`Ranges::coords`]).
    pub fn deviation(&self, u: &[f64; AXES], base: &LensDeviation) -> LensDeviation {
        let h = &self.half;
        let mut d = *base;
        d.form.depth = u[0] * h[0];
        d.form.radius = u[1] * h[1];
        d.offset_along = u[2] * h[2];
        d.d_hole = u[3] * h[3];
        d.d_eta = u[4] * h[4];
        d.poisson = self.poisson_nominal + u[5] * h[5];
        d.d_sheet = u[6] * h[6];
        d.scale = 1.0 + u[7] * h[7];
        d
    }

    pub fn coords(&self, d: &LensDeviation) -> [f64; AXES] {
        let h = &self.half;
        let q = |v: f64, half: f64| if half > 0.0 { v / half } else { 0.0 };
        [
            q(d.form.depth, h[0]),
            q(d.form.radius, h[1]),
            q(d.offset_along, h[2]),
            q(d.d_hole, h[3]),
            q(d.d_eta, h[4]),
            q(d.poisson - self.poisson_nominal, h[5]),
            q(d.d_sheet, h[6]),
            q(d.scale - 1.0, h[7]),
        ]
    }
}

/// A diagonal quadratic response `v(u) = v₀ + Σ aᵢuᵢ + bᵢuᵢ²` of one footprint edge, from the model at
/// `u = 0` and `uᵢ = ±1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quadratic {
    pub v0: f64,
    pub a: [f64; AXES],
    pub b: [f64; AXES],
}

impl Quadratic {
    /// Through `v0` at 0 and `values[i][n]` at `nodes[i][n]` on each axis (distinct, nonzero nodes).
    pub fn from_nodes(v0: f64, nodes: &[[f64; 2]; AXES], values: &[[f64; 2]; AXES]) -> Self {
        let mut a = [0.0; AXES];
        let mut b = [0.0; AXES];
        for i in 0..AXES {
            let ([u1, u2], [v1, v2]) = (nodes[i], values[i]);
            let (d1, d2) = (v1 - v0, v2 - v0);
            // d = a u + b u²  at both nodes.
            let det = u1 * u2 * u2 - u2 * u1 * u1;
            if det != 0.0 {
                a[i] = (d1 * u2 * u2 - d2 * u1 * u1) / det;
                b[i] = (u1 * d2 - u2 * d1) / det;
            }
        }
        Self { v0, a, b }
    }
    pub fn at(&self, u: &[f64; AXES]) -> f64 {
        self.a.iter().zip(&self.b).zip(u).fold(self.v0, |v, ((a, b), u)| v + a * u + b * u * u)
    }
}

/// The response surface of one lens kind at one κT: both footprint edges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    pub lo: Quadratic,
    pub hi: Quadratic,
}

impl Surface {
    pub fn at(&self, u: &[f64; AXES]) -> Interval {
        Interval { lo: self.lo.at(u), hi: self.hi.at(u) }
    }
}
