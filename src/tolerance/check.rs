//! `lensmold check` as a computation: the design verdict, the scene-distance scan, the one-at-a-time
//! sensitivities, the worst-case corner, the Monte Carlo yield before and after the compensators, and
//! the measured error of every shortcut. Plain data in, plain data out ([`Check`]); no IO.
//!
//! Stages, in the order [`run`] times them (`check.json` `timings_ms`):
//! 0. *Front rungs*: per lens kind and κT, the cheapest front whose footprint edges are within a
//!    quarter of `check.accuracy` of the exact front's ([`Context::choose_front`]), with the machined
//!    cavity's measured edge shift.
//! 1. *Nominal*: each evaluated lens traced at every κT on its rung, coarse first and again at the
//!    rung's accuracy only for a pair within its stated error of the pass line (the design verdict);
//!    the two-stop model and the common-random-numbers level trace of the same lens beside it.
//! 2. *Scene scan*: the model's margins at scene distances from 3T to infinity, scaled by the traced /
//!    model ratio at the design distance.
//! 3. *Response surfaces*: per lens of each pair and κT, the common-random-numbers level trace
//!    ([`Context::traced_level`]: fitted sphere, fixed level, the nominal's support and seed) at the
//!    two nodes of every axis of [`evaluate::AXES`] (`Ranges` spans each deviation's whole range at
//!    that lens), shifted by the nominal's traced − level difference: a diagonal quadratic per edge.
//! 4. *Residual form error*: each dimple's random residual traced on a few shapes, its largest effect
//!    the error the surfaces carry by leaving it out. *Sensitivities* (the tornado): each
//!    [`Parameter`] at its low and high end, the others nominal, on the surfaces. *Worst case*: every
//!    parameter at the end that hurts most, traced (coarse first).
//! 5. *Monte Carlo*: seeded samples on the surfaces in batches until the yield's 95 % interval is
//!    decisive or the cap is reached.
//! 6. *Verifying the shortcuts*: the surfaces against the level trace on probed samples (the lowest and
//!    the first drawn), the level trace against the adaptive trace on two of them; samples within
//!    either error of the pass line re-done on the finer path.

use rayon::prelude::*;

use super::criterion::{wilson95, Criterion};
use super::deviation::{Bounds, LensDeviation, LensDraw, LensPlace, Parameter, Sample, PARAMETERS};
use super::evaluate::{
    Context, EvalError, FrontRung, Interval, LensKind, Quadratic, Ranges, Surface, AXES, MAX_REL_TOL,
};
use crate::optics::psf::{FovSim, Psf, Scene, Support};
use crate::run::{Progress, Timings};

/// One evaluated pair of adjacent lenses: A, and B one pitch further along the bend.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    pub name: &'static str,
    pub kinds: [LensKind; 2],
    pub places: [LensPlace; 2],
}

/// The check's inputs besides the evaluation context.
#[derive(Debug, Clone)]
pub struct Plan {
    pub sites: Vec<Site>,
    pub kappa_t: Vec<f64>,
    pub criterion: Criterion,
    pub bounds: Bounds,
    pub nominal_shrinkage: f64,
    pub min_yield: f64,
    pub seed: u64,
    pub batch: usize,
    pub max_samples: usize,
    /// Scene distances of the scan (mm; `None` = infinity).
    pub scan: Vec<Option<f64>>,
    /// The cells of the simulated machined cavity each lens kind's front carries (empty: none).
    pub machined: Vec<MachinedCell>,
}

/// One lens kind's cell of the simulated machined cavity (its residual, mm of the cast lens).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachinedCell {
    pub kind: LensKind,
    /// Column and row in the array.
    pub cell: [u32; 2],
    /// Its dimple's column and row in the mold's field (inside the trim rings, demolded by a half turn).
    pub dimple: [u32; 2],
    pub max_residual: f64,
    pub rms_residual: f64,
    /// Largest slope of the residual (rad).
    pub max_slope: f64,
}

/// The nominal footprint of one lens of one site at every κT.
#[derive(Debug, Clone)]
pub struct LensResult {
    pub site: &'static str,
    pub fov_sim: Vec<f64>,
    pub ratio: Vec<f64>,
    pub margin: Vec<f64>,
    pub worst_margin: f64,
    pub limiting_kappa_t: f64,
    /// Per κT: the margin's stated error (both lenses' edges: sampling, front rung, machined cavity).
    pub margin_error: Vec<f64>,
    /// Per κT: whether the pair was traced again at the rung's accuracy (its coarse margin lay within
    /// its coarse error of the pass line), or kept the coarse pass ([`COARSE`]).
    pub refined: Vec<bool>,
}

/// One boundary of the strip along the bend at one κT: between lens `lens` (counted from the free face,
/// 0-based) and the next one inward, both traced on the exact front with their real neighbours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StripPair {
    pub lens: usize,
    pub kappa_t: f64,
    pub ratio: f64,
    pub margin: f64,
    /// The margin's stated error: both lenses' sampling and machined-cavity shifts.
    pub margin_error: f64,
    /// Whether it was traced again at `check.accuracy` (the coarse margin lay within its error of the
    /// pass line): its lenses past the edge pair, or, for boundary 1/2, the edge pair as the nominal
    /// stage refined it.
    pub refined: bool,
    /// Traced; `false`: past the boundaries that settled on the centre pair, taken as its.
    pub traced: bool,
}

/// The nominal design's coarse pass: each lens's sampling accuracy loosened this many times (the
/// margins far from the pass line need no more; the others are traced again at the rung's accuracy).
pub const COARSE: f64 = 4.0;

#[derive(Debug, Clone)]
pub struct ScenePoint {
    pub distance: Option<f64>,
    /// Worst margin per site (plan order).
    pub margins: Vec<f64>,
}

#[derive(Debug, Clone)]
pub struct Sensitivity {
    pub parameter: Parameter,
    pub bound: f64,
    pub low: f64,
    pub high: f64,
}

#[derive(Debug, Clone)]
pub struct Yield {
    pub samples: usize,
    pub passed: usize,
    pub ci95: [f64; 2],
}

impl Yield {
    pub fn value(&self) -> f64 {
        if self.samples == 0 {
            0.0
        } else {
            self.passed as f64 / self.samples as f64
        }
    }
}

#[derive(Debug, Clone)]
pub struct Shortcut {
    pub name: &'static str,
    pub replaces: &'static str,
    pub error: f64,
    pub unit: &'static str,
    pub measured_on: usize,
    pub redone: usize,
}

/// The PSF of the worst case's limiting lens (the first lens of the pair and κT where its margin is
/// lowest), nominal against the worst case, on the nominal's coordinates (angles from `o`, rad).
#[derive(Debug, Clone)]
pub struct PsfCompare {
    /// The pair (`Site::name`) and the lens of it.
    pub site: &'static str,
    pub lens: LensKind,
    pub kappa_t: f64,
    pub angle: Vec<f64>,
    pub nominal: Vec<f64>,
    pub worst: Vec<f64>,
}

/// The front rung chosen for one lens kind at one κT.
#[derive(Debug, Clone)]
pub struct KindRung {
    pub kind: LensKind,
    pub kappa_t: f64,
    pub rung: FrontRung,
}

/// One traced level of a response surface: the lens (`site`, `lens` of its pair), the κT index, the
/// axis of [`AXES`] and which of its two nodes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SurfaceNode {
    site: usize,
    lens: usize,
    k: usize,
    axis: usize,
    node: usize,
}

/// One lens kind's nominal trace at the check's highest κT.
#[derive(Debug, Clone)]
pub struct TopLens {
    pub kind: LensKind,
    /// The largest hole offset its site sees (the support a re-trace of a deviated lens of this kind
    /// shares, [`Context::traced_loose`]).
    pub max_offset: f64,
    pub psf: Psf,
}

/// Everything the report needs.
#[derive(Debug, Clone)]
pub struct Check {
    pub kappa_t: Vec<f64>,
    pub fov_des: Vec<f64>,
    /// The flat lens's footprint width as an angle from `o`, per κT (what a rigid array keeps).
    pub fov_fix: Vec<f64>,
    pub lenses: Vec<LensResult>,
    pub scan: Vec<ScenePoint>,
    pub sensitivity: Vec<Sensitivity>,
    pub worst_case: Vec<(Parameter, f64)>,
    pub worst_predicted: f64,
    pub worst_traced: f64,
    pub margins: Vec<f64>,
    pub raw: Yield,
    pub compensated: Yield,
    /// Per site: per κT, 2.5 % and 97.5 % quantiles of lens A's footprint width.
    pub band: Vec<(Vec<f64>, Vec<f64>)>,
    pub shortcuts: Vec<Shortcut>,
    /// The front rung of every lens kind at every κT (in the order chosen).
    pub fronts: Vec<KindRung>,
    pub psf: PsfCompare,
    /// Every checked lens kind's nominal, as traced, at the highest κT (the render's).
    pub top: Vec<TopLens>,
    /// Every boundary of the strip from its free face to its middle (the strip is symmetric) at every
    /// κT ([`strip_pairs`]; empty when the plan has no edge pair, so no strip).
    pub pairs: Vec<StripPair>,
    /// The strip's lenses along the bend.
    pub strip_lenses: usize,
}

impl Check {
    /// The design verdict: every checked pair and every boundary of the strip at every κT.
    pub fn design_pass(&self) -> bool {
        self.lenses.iter().all(|l| l.worst_margin >= 0.0) && self.pairs.iter().all(|p| p.margin >= 0.0)
    }
}

/// Every boundary of the nominal strip along the bend, from the free face to the middle (the strip is
/// symmetric: boundary `i` and `n − 2 − i` are mirror images), at every κT. The outermost two lenses
/// are the edge pair's nominal traces (`edge`, as the design verdict took them: boundary 1/2 is that
/// pair, refined as that stage refines it). The next lenses inward are traced on the exact front with
/// their real neighbours, on the union of the checked lenses' supports, each carrying the interior
/// lens's machined-cavity shift: coarse first, at [`COARSE`] times the sampling a lens as wide as
/// `FOV_des` needs for half of `check.accuracy` per pair, and again at that accuracy (for its own
/// width) where a boundary's margin lies within its stated error of the pass line.
/// Inward the strip becomes the unit cell: once the last [`SETTLED`] traced boundaries are the centre
/// pair's at every κT within both stated errors, the boundaries further in are taken as the centre
/// pair's (`traced: false`), and no more lenses are traced.
#[allow(clippy::too_many_arguments)] // the check's context and plan, and what its earlier stages found
fn strip_pairs(
    ctx: &Context,
    plan: &Plan,
    fronts: &[KindRung],
    max_offset: &[f64],
    fov_des: &[f64],
    centre: Option<&LensResult>,
    edge: Option<(&[Vec<Traced>; 2], &LensResult)>,
    progress: &mut dyn Progress,
) -> Result<Vec<StripPair>, CheckError> {
    let n = ctx.strip_lenses;
    let Some((edge, edge_result)) = edge.filter(|_| n >= 2) else { return Ok(Vec::new()) };
    let half = n / 2;
    let nk = plan.kappa_t.len();
    let mut kinds: Vec<(LensKind, f64)> = Vec::new();
    for (i, site) in plan.sites.iter().enumerate() {
        for &k in &site.kinds {
            if !kinds.iter().any(|&(kk, _)| kk == k) {
                kinds.push((k, max_offset[i]));
            }
        }
    }
    let supports: Vec<Support> =
        plan.kappa_t.iter().map(|&kt| ctx.strip_support(&kinds, kt)).collect::<Result<_, _>>()?;
    // The machined cavity of lens i's checked kind: (shift, stated error per edge).
    let interior =
        if kinds.iter().any(|k| k.0 == LensKind::Interior) { LensKind::Interior } else { LensKind::EdgeInner };
    let machined = |i: usize, k: usize| {
        let kind = [LensKind::EdgeOuter, LensKind::EdgeInner].get(i).copied().unwrap_or(interior);
        fronts
            .iter()
            .find(|f| f.kind == kind && f.kappa_t == plan.kappa_t[k])
            .and_then(|f| f.rung.machined.as_ref())
            .map_or(([0.0; 2], 0.0), |m| (m.shift, m.error))
    };
    // Sampling per lens: half of a pair's accuracy budget for one lens, relative to its width.
    let tol = |width: f64, k: usize| (0.5 * ctx.accuracy * fov_des[k] / width).min(MAX_REL_TOL);
    let coarse = |k: usize| (COARSE * tol(fov_des[k], k)).min(MAX_REL_TOL);
    // Lens, κT index and sampling accuracy per job.
    let trace = |jobs: &[(usize, usize, f64)]| -> Result<Vec<(Interval, FovSim)>, CheckError> {
        Ok(jobs
            .par_iter()
            .map(|&(i, k, rel)| ctx.strip_traced(i, plan.kappa_t[k], &supports[k], rel, machined(i, k).0))
            .collect::<Result<_, _>>()?)
    };
    // The edge pair's lenses also carry their front rung's stated error.
    let rung_error = |i: usize, k: usize| {
        let kind = [LensKind::EdgeOuter, LensKind::EdgeInner][i];
        fronts.iter().find(|f| f.kind == kind && f.kappa_t == plan.kappa_t[k]).map_or(0.0, |f| f.rung.error)
    };
    let error = |t: &(Interval, FovSim), i: usize, k: usize| {
        t.1.est_rel_error * (t.0.hi - t.0.lo) / fov_des[k]
            + machined(i, k).1
            + if i < 2 { rung_error(i, k) } else { 0.0 }
    };
    let pair = |lens: &[Vec<(Interval, FovSim)>], i: usize, k: usize| {
        let (a, b) = (&lens[i][k], &lens[i + 1][k]);
        let ratio = Criterion::ratio(a.0, b.0, fov_des[k]);
        (ratio, plan.criterion.margin(ratio), error(a, i, k) + error(b, i + 1, k))
    };
    progress.stage("pairs along the bend (traced)", Some(((half + 1) * nk) as u64));
    // From the edge pair inward, two lenses at a time.
    let mut lens: Vec<Vec<(Interval, FovSim)>> = vec![edge[0].clone(), edge[1].clone()];
    for (i, k) in (0..2).flat_map(|i| (0..nk).map(move |k| (i, k))) {
        progress.step(&format!("lens {} at κT {}: the edge pair's", i + 1, plan.kappa_t[k]));
    }
    let settled = |lens: &[Vec<(Interval, FovSim)>]| {
        let Some(c) = centre else { return false };
        let m = lens.len();
        m > SETTLED + 1
            && (m - 1 - SETTLED..m - 1).all(|b| {
                (0..nk).all(|k| {
                    let (_, margin, e) = pair(lens, b, k);
                    (margin - c.margin[k]).abs() <= e + c.margin_error[k]
                })
            })
    };
    while lens.len() <= half && !settled(&lens) {
        let from = lens.len();
        let to = (from + 2).min(half + 1);
        let jobs: Vec<(usize, usize, f64)> = (from..to).flat_map(|i| (0..nk).map(move |k| (i, k, coarse(k)))).collect();
        let traced = trace(&jobs)?;
        for (&(i, k, _), t) in jobs.iter().zip(traced) {
            progress.step(&format!("lens {} at κT {}", i + 1, plan.kappa_t[k]));
            if k == 0 {
                lens.push(Vec::with_capacity(nk));
            }
            lens[i].push(t);
        }
    }
    let traced_pairs = lens.len() - 1;
    for i in lens.len()..=half {
        for &kt in &plan.kappa_t {
            progress.step(&format!("lens {} at κT {kt}: the centre pair's", i + 1));
        }
    }
    let mut again: Vec<(usize, usize)> = Vec::new();
    let mut refined = vec![vec![false; nk]; traced_pairs];
    for (i, row) in refined.iter_mut().enumerate() {
        for (k, r) in row.iter_mut().enumerate() {
            let (_, m, e) = pair(&lens, i, k);
            if i == 0 {
                // The edge pair, as the nominal stage refined it.
                *r = edge_result.refined[k];
            } else if m.abs() <= e {
                *r = true;
                for j in [i, i + 1].into_iter().filter(|&j| j >= 2) {
                    if !again.contains(&(j, k)) {
                        again.push((j, k));
                    }
                }
            }
        }
    }
    let jobs: Vec<(usize, usize, f64)> =
        again.iter().map(|&(i, k)| (i, k, tol(lens[i][k].0.hi - lens[i][k].0.lo, k))).collect();
    let fine = trace(&jobs)?;
    for (&(i, k), t) in again.iter().zip(fine) {
        lens[i][k] = t;
    }
    let mut out = Vec::with_capacity(half * nk);
    for i in 0..half {
        for (k, &kappa_t) in plan.kappa_t.iter().enumerate() {
            // Past the traced boundaries (which settled on the centre pair: without one, every lens
            // to the middle is traced), the centre pair's figures.
            out.push(match centre.filter(|_| i >= traced_pairs) {
                None => {
                    let (ratio, margin, margin_error) = pair(&lens, i, k);
                    StripPair {
                        lens: i,
                        kappa_t,
                        ratio,
                        margin,
                        margin_error,
                        refined: refined.get(i).is_some_and(|r| r[k]),
                        traced: true,
                    }
                }
                Some(c) => StripPair {
                    lens: i,
                    kappa_t,
                    ratio: c.ratio[k],
                    margin: c.margin[k],
                    margin_error: c.margin_error[k],
                    refined: c.refined[k],
                    traced: false,
                },
            });
        }
    }
    Ok(out)
}

/// A traced lens: its footprint (angles from `o`) and its `FOV_sim`.
type Traced = (Interval, FovSim);

/// Traced boundaries of the strip that must agree with the centre pair before the rest are taken as
/// its ([`strip_pairs`]).
pub const SETTLED: usize = 2;

/// Errors of a check.
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    #[error("evaluating a lens failed")]
    Eval(#[from] EvalError),
}

/// Per site, lens, κT: the model's and the trace's nominal footprint.
struct Nominal {
    /// Per site: the largest hole offset its lenses see (the level rung's support is widened by it).
    max_offset: Vec<f64>,
    model: Vec<[Vec<Interval>; 2]>,
    level: Vec<[Vec<Interval>; 2]>,
    traced: Vec<[Vec<(Interval, FovSim)>; 2]>,
}

fn pitch_angle(ctx: &Context, kappa_t: f64, scale: f64) -> f64 {
    ctx.cell.pitch() * scale * kappa_t / ctx.cell.thickness()
}

/// Per-site worst margin and the κT index where it occurs, from footprints `[lens][κT]`.
fn site_margin(ctx: &Context, plan: &Plan, a: &[Interval], b: &[Interval], scale: f64) -> (f64, usize) {
    let mut worst = (f64::INFINITY, 0);
    for (k, &kt) in plan.kappa_t.iter().enumerate() {
        let m = plan.criterion.margin(Criterion::ratio(a[k], b[k], pitch_angle(ctx, kt, scale)));
        if m < worst.0 {
            worst = (m, k);
        }
    }
    worst
}

/// A sample's lens deviations `[site][lens]`.
fn deviations(plan: &Plan, s: &Sample, compensated: bool) -> Vec<[LensDeviation; 2]> {
    (0..plan.sites.len())
        .map(|i| [0, 1].map(|j| s.lens(i, j, plan.sites[i].places[j], plan.nominal_shrinkage, compensated)))
        .collect()
}

/// Calibrated response surfaces `[site][lens][κT]`.
struct Surfaces {
    ranges: Vec<[Ranges; 2]>,
    surf: Vec<[Vec<Surface>; 2]>,
}

impl Surfaces {
    fn intervals(&self, site: usize, lens: usize, d: &LensDeviation) -> Vec<Interval> {
        let u = self.ranges[site][lens].coords(d);
        self.surf[site][lens].iter().map(|s| s.at(&u)).collect()
    }

    /// Worst margin over sites and κT, and the (site, κT) where it occurs.
    fn margin(&self, ctx: &Context, plan: &Plan, devs: &[[LensDeviation; 2]]) -> (f64, usize, usize) {
        let mut worst = (f64::INFINITY, 0, 0);
        for (i, d) in devs.iter().enumerate() {
            let (a, b) = (self.intervals(i, 0, &d[0]), self.intervals(i, 1, &d[1]));
            let (m, k) = site_margin(ctx, plan, &a, &b, d[0].scale);
            if m < worst.0 {
                worst = (m, i, k);
            }
        }
        worst
    }
}

/// A sample's worst margin at `site` on the common-random-numbers trace (every κT), calibrated to the
/// adaptive trace at the nominal; with the κT index where it occurs.
fn level_margin(
    ctx: &Context,
    plan: &Plan,
    nom: &Nominal,
    devs: &[[LensDeviation; 2]],
    i: usize,
) -> Result<(f64, usize, usize), EvalError> {
    let site = &plan.sites[i];
    let fp: Vec<Vec<Interval>> = (0..2)
        .map(|j| {
            plan.kappa_t
                .par_iter()
                .enumerate()
                .map(|(k, &kt)| {
                    let m = ctx.traced_level(site.kinds[j], &devs[i][j], kt, nom.max_offset[i])?;
                    let (t, m0) = (nom.traced[i][j][k].0, nom.level[i][j][k]);
                    Ok(Interval { lo: m.lo + t.lo - m0.lo, hi: m.hi + t.hi - m0.hi })
                })
                .collect::<Result<Vec<_>, EvalError>>()
        })
        .collect::<Result<_, _>>()?;
    let (m, k) = site_margin(ctx, plan, &fp[0], &fp[1], devs[i][0].scale);
    Ok((m, i, k))
}

/// The traced margin of a sample at one site and κT.
fn traced_margin(
    ctx: &Context,
    plan: &Plan,
    nom: &Nominal,
    devs: &[[LensDeviation; 2]],
    site: usize,
    k: usize,
) -> Result<(f64, FovSim), EvalError> {
    let (m, sim, _) = traced_margin_loose(ctx, plan, nom, devs, site, k, 1.0)?;
    Ok((m, sim))
}

/// [`traced_margin`] with the sampling loosened `loosen` times ([`Context::traced_loose`]), and the
/// margin's stated sampling error (both lenses' edges, margin units).
fn traced_margin_loose(
    ctx: &Context,
    plan: &Plan,
    nom: &Nominal,
    devs: &[[LensDeviation; 2]],
    site: usize,
    k: usize,
    loosen: f64,
) -> Result<(f64, FovSim, f64), EvalError> {
    let kt = plan.kappa_t[k];
    let s = &plan.sites[site];
    let (a, b) = rayon::join(
        || ctx.traced_loose(s.kinds[0], &devs[site][0], kt, nom.max_offset[site], loosen),
        || ctx.traced_loose(s.kinds[1], &devs[site][1], kt, nom.max_offset[site], loosen),
    );
    let (a, b) = (a?, b?);
    let pitch = pitch_angle(ctx, kt, devs[site][0].scale);
    let m = plan.criterion.margin(Criterion::ratio(a.0, b.0, pitch));
    // Sampling, and the rung's front and machined-cavity errors (cached: chosen in stage 0).
    let mut e = 0.0;
    for (t, kind) in [(&a, s.kinds[0]), (&b, s.kinds[1])] {
        let r = ctx.choose_front(kind, kt, nom.max_offset[site])?;
        e += t.1.est_rel_error * (t.0.hi - t.0.lo) / pitch + r.error + r.machined.as_ref().map_or(0.0, |m| m.error);
    }
    Ok((m, a.1, e))
}

/// Apply one parameter at normalized end `e` (−1 or +1) to a nominal sample.
fn one_at_a_time(plan: &Plan, p: Parameter, e: f64, nominal: &Sample) -> Sample {
    let b = &plan.bounds;
    let mut s = nominal.clone();
    let zone = b.zone;
    // Every lens of every pair, with its place in the pair.
    let each_lens = |s: &mut Sample, f: &dyn Fn(usize, &mut LensDraw)| {
        for pair in s.lenses.iter_mut() {
            for (j, l) in pair.iter_mut().enumerate() {
                f(j, l);
            }
        }
    };
    match p {
        Parameter::FormDepth => each_lens(&mut s, &|_, l| l.form.depth = e * zone),
        Parameter::FormRadius => each_lens(&mut s, &|_, l| l.form.radius = e * zone),
        // Opposite dimple offsets on the two lenses: the largest change of their spacing.
        Parameter::Position => each_lens(&mut s, &|j, l| l.position[0] = if j == 0 { e } else { -e } * b.position),
        Parameter::HoleDiameter => each_lens(&mut s, &|_, l| l.d_hole = e * b.hole_diameter),
        // The residual form error has no end: a random shape per dimple, traced in a stage of its own.
        Parameter::FormResidual => {}
        Parameter::Shrinkage => s.d_shrinkage = e * b.shrinkage,
        Parameter::RefractiveIndex => s.d_eta = e * b.refractive_index,
        Parameter::PoissonRatio => s.poisson = if e < 0.0 { b.poisson[0] } else { b.poisson[1] },
        Parameter::SheetThickness => s.d_sheet = e * b.sheet_thickness,
        Parameter::Registration => s.registration = [e * b.registration, 0.0],
        Parameter::RegistrationRotation => s.rotation = e * b.rotation,
    }
    s
}

fn nominal_sample(plan: &Plan, poisson: f64) -> Sample {
    use super::deviation::Form;
    let zero =
        LensDraw { form: Form { depth: 0.0, radius: 0.0, residual: 0.0, seed: 0 }, position: [0.0; 2], d_hole: 0.0 };
    Sample {
        index: u64::MAX,
        d_shrinkage: 0.0,
        d_eta: 0.0,
        poisson,
        d_sheet: 0.0,
        registration: [0.0; 2],
        rotation: 0.0,
        measured_shrinkage_error: 0.0,
        fiducial: [0.0; 2],
        fiducial_rotation: 0.0,
        lenses: vec![[zero; 2]; plan.sites.len()],
    }
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x - x.floor());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] * (1.0 - f) + sorted[j] * f
}

/// Run the check.
pub fn run(
    ctx: &Context,
    plan: &Plan,
    timings: &mut Timings,
    progress: &mut dyn Progress,
) -> Result<Check, CheckError> {
    let nk = plan.kappa_t.len();
    let nominal_dev = LensDeviation::nominal(ctx.poisson);

    // 0. The front rung of every lens kind at every κT, measured against the exact front.
    timings.lap("front rungs (against the exact front)");
    let max_offset: Vec<f64> = plan
        .sites
        .iter()
        .map(|site| site.places.iter().map(|&p| lens_ranges(ctx, plan, p).half[2]).fold(0.0, f64::max))
        .collect();
    let mut jobs: Vec<(LensKind, f64, f64)> = Vec::new();
    for (i, site) in plan.sites.iter().enumerate() {
        for kind in site.kinds {
            for &kt in &plan.kappa_t {
                if !jobs.iter().any(|j| j.0 == kind && j.1 == kt) {
                    jobs.push((kind, kt, max_offset[i]));
                }
            }
        }
    }
    progress.stage("front rungs (against the exact front)", Some(jobs.len() as u64));
    // In parallel across lenses and κT (each scan is parallel over its coordinates too, but the
    // coarse levels have too few of them to keep both cores busy).
    let rungs: Vec<FrontRung> =
        jobs.par_iter().map(|&(kind, kt, off)| ctx.choose_front(kind, kt, off)).collect::<Result<_, _>>()?;
    let mut fronts = Vec::new();
    for ((kind, kt, _), rung) in jobs.into_iter().zip(rungs) {
        progress.step(&format!("{kind:?} at κT {kt}: {}", rung.front.name()));
        fronts.push(KindRung { kind, kappa_t: kt, rung });
    }

    // 1. Nominal: traced and model footprints of every lens.
    timings.lap("nominal design (traced)");
    progress.stage("nominal design (traced)", Some((plan.sites.len() * 2 * nk) as u64));
    let mut nom = Nominal { max_offset: Vec::new(), model: Vec::new(), level: Vec::new(), traced: Vec::new() };
    for (i, site) in plan.sites.iter().enumerate() {
        let max_offset = max_offset[i];
        nom.max_offset.push(max_offset);
        let mut traced: [Vec<(Interval, FovSim)>; 2] = [Vec::new(), Vec::new()];
        let mut model: [Vec<Interval>; 2] = [Vec::new(), Vec::new()];
        let mut level: [Vec<Interval>; 2] = [Vec::new(), Vec::new()];
        for j in 0..2 {
            // Two lenses of one kind have one nominal (the centre pair): traced once.
            if j == 1 && site.kinds[1] == site.kinds[0] {
                traced[1] = traced[0].clone();
                model[1] = model[0].clone();
                level[1] = level[0].clone();
                for _ in &plan.kappa_t {
                    progress.step(&format!("{} lens 2 = lens 1", site.name));
                }
                continue;
            }
            let kind = site.kinds[j];
            let per_kt: Vec<_> = plan
                .kappa_t
                .par_iter()
                .map(|&kt| -> Result<_, EvalError> {
                    Ok((
                        ctx.traced_loose(kind, &nominal_dev, kt, max_offset, COARSE)?,
                        ctx.model(kind, &nominal_dev, kt)?,
                        ctx.traced_level(kind, &nominal_dev, kt, max_offset)?,
                    ))
                })
                .collect::<Result<_, _>>()?;
            for (&kt, (t, m, l)) in plan.kappa_t.iter().zip(per_kt) {
                traced[j].push(t);
                model[j].push(m);
                level[j].push(l);
                progress.step(&format!("{} lens {} at κT {kt}", site.name, j + 1));
            }
        }
        nom.traced.push(traced);
        nom.model.push(model);
        nom.level.push(level);
    }
    let fov_des: Vec<f64> = plan.kappa_t.iter().map(|&kt| pitch_angle(ctx, kt, 1.0)).collect();
    // 1b. Fine where the verdict needs it: a pair whose coarse margin lies within its stated error of
    // the pass line has both lenses traced again at the rung's accuracy; the others keep the coarse
    // footprints, and the error they carry is stated with their margin.
    let rung_of = |kind: LensKind, kt: f64| {
        fronts.iter().find(|f| f.kind == kind && f.kappa_t == kt).map(|f| &f.rung).expect("a rung per lens kind and κT")
    };
    // Stated error of one lens's edge (margin units): sampling, front rung and machined cavity.
    let edge_error = |t: &(Interval, FovSim), kind: LensKind, k: usize| {
        let r = rung_of(kind, plan.kappa_t[k]);
        t.1.est_rel_error * (t.0.hi - t.0.lo) / fov_des[k] + r.error + r.machined.as_ref().map_or(0.0, |m| m.error)
    };
    let pair_error = |nom: &Nominal, i: usize, k: usize| {
        let kinds = plan.sites[i].kinds;
        edge_error(&nom.traced[i][0][k], kinds[0], k) + edge_error(&nom.traced[i][1][k], kinds[1], k)
    };
    let pair_margin = |nom: &Nominal, i: usize, k: usize| {
        plan.criterion.margin(Criterion::ratio(nom.traced[i][0][k].0, nom.traced[i][1][k].0, fov_des[k]))
    };
    let mut refine: Vec<(usize, usize, usize)> = Vec::new();
    for (i, site) in plan.sites.iter().enumerate() {
        for k in 0..nk {
            if pair_margin(&nom, i, k).abs() <= pair_error(&nom, i, k) {
                refine.push((i, 0, k));
                if site.kinds[1] != site.kinds[0] {
                    refine.push((i, 1, k));
                }
            }
        }
    }
    let fine: Vec<(Interval, FovSim)> = refine
        .par_iter()
        .map(|&(i, j, k)| ctx.traced(plan.sites[i].kinds[j], &nominal_dev, plan.kappa_t[k], nom.max_offset[i]))
        .collect::<Result<_, _>>()?;
    let mut refined = vec![vec![false; nk]; plan.sites.len()];
    for (&(i, j, k), t) in refine.iter().zip(fine) {
        refined[i][k] = true;
        if plan.sites[i].kinds[1] == plan.sites[i].kinds[0] {
            nom.traced[i][1][k] = t.clone();
        }
        nom.traced[i][j][k] = t;
    }
    let lenses: Vec<LensResult> = plan
        .sites
        .iter()
        .enumerate()
        .map(|(i, site)| {
            let (a, b): (Vec<Interval>, Vec<Interval>) =
                (nom.traced[i][0].iter().map(|t| t.0).collect(), nom.traced[i][1].iter().map(|t| t.0).collect());
            let ratio: Vec<f64> = (0..nk).map(|k| Criterion::ratio(a[k], b[k], fov_des[k])).collect();
            let margin: Vec<f64> = ratio.iter().map(|&r| plan.criterion.margin(r)).collect();
            let (k, worst) =
                margin.iter().enumerate().fold((0, f64::INFINITY), |acc, (k, &m)| if m < acc.1 { (k, m) } else { acc });
            LensResult {
                margin_error: (0..nk).map(|k| pair_error(&nom, i, k)).collect(),
                refined: refined[i].clone(),
                site: site.name,
                fov_sim: a.iter().map(|x| x.hi - x.lo).collect(),
                ratio,
                margin,
                worst_margin: worst,
                limiting_kappa_t: plan.kappa_t[k],
            }
        })
        .collect();
    let flat = ctx.flat_footprint()?;
    let fov_fix: Vec<f64> = plan.kappa_t.iter().map(|&kt| ctx.angle_at(flat.width, kt)).collect();

    // 1c. Every boundary of the strip along the bend (traced).
    timings.lap("pairs along the bend (traced)");
    let centre = plan.sites.iter().position(|s| s.kinds == [LensKind::Interior; 2]).map(|i| &lenses[i]);
    let edge = plan
        .sites
        .iter()
        .position(|s| s.kinds == [LensKind::EdgeOuter, LensKind::EdgeInner])
        .map(|i| (&nom.traced[i], &lenses[i]));
    let pairs = strip_pairs(ctx, plan, &fronts, &nom.max_offset, &fov_des, centre, edge, progress)?;

    // 2. Scene scan on the calibrated model: ratio scaled by traced/model at the design distance.
    timings.lap("scene-distance scan (model)");
    progress.stage("scene-distance scan (model)", Some(plan.scan.len() as u64));
    let mut scan = Vec::new();
    for &z in &plan.scan {
        let scene = z.map_or(Scene::Infinite, Scene::Finite);
        let mut margins = Vec::new();
        for (i, site) in plan.sites.iter().enumerate() {
            let fps: Vec<[Interval; 2]> = plan
                .kappa_t
                .par_iter()
                .map(|&kt| -> Result<[Interval; 2], EvalError> {
                    Ok([
                        ctx.model_at(site.kinds[0], &nominal_dev, kt, scene)?,
                        ctx.model_at(site.kinds[1], &nominal_dev, kt, scene)?,
                    ])
                })
                .collect::<Result<_, _>>()?;
            let mut worst = f64::INFINITY;
            for k in 0..nk {
                let here = Criterion::ratio(fps[k][0], fps[k][1], fov_des[k]);
                let design_model = Criterion::ratio(nom.model[i][0][k], nom.model[i][1][k], fov_des[k]);
                let r = here * lenses[i].ratio[k] / design_model;
                worst = worst.min(plan.criterion.margin(r));
            }
            margins.push(worst);
        }
        scan.push(ScenePoint { distance: z, margins });
        progress.step(&z.map_or("infinity".to_string(), |z| format!("{z} mm")));
    }

    // 3. Response surfaces on the common-random-numbers level trace, shifted to the adaptive trace at
    // u = 0.
    // Both lenses of a pair get the wider of their two ranges, so a pair of like lenses shares one surface.
    let ranges: Vec<[Ranges; 2]> = plan
        .sites
        .iter()
        .map(|site| {
            let [a, b] = site.places.map(|p| lens_ranges(ctx, plan, p));
            let wide = if a.half[2] >= b.half[2] { a } else { b };
            [wide, wide]
        })
        .collect();
    let shared = |i: usize| plan.sites[i].kinds[0] == plan.sites[i].kinds[1];
    let jobs: Vec<SurfaceNode> = (0..plan.sites.len())
        .flat_map(|site| {
            (0..2).flat_map(move |lens| {
                (0..nk).flat_map(move |k| {
                    (0..AXES).flat_map(move |axis| (0..2).map(move |node| SurfaceNode { site, lens, k, axis, node }))
                })
            })
        })
        .filter(|n| ranges[n.site][n.lens].half[n.axis] > 0.0 && !(n.lens == 1 && shared(n.site)))
        .collect();
    timings.lap("response surfaces (traced, common random numbers)");
    progress.stage("response surfaces (traced, common random numbers)", Some(jobs.len() as u64));
    let values: Vec<Interval> = jobs
        .par_iter()
        .map(|n| {
            let range = &ranges[n.site][n.lens];
            let mut u = [0.0; AXES];
            u[n.axis] = range.nodes[n.axis][n.node];
            ctx.traced_level(
                plan.sites[n.site].kinds[n.lens],
                &range.deviation(&u, &nominal_dev),
                plan.kappa_t[n.k],
                nom.max_offset[n.site],
            )
        })
        .collect::<Result<_, _>>()?;
    progress.step("done");
    let mut surf: Vec<[Vec<Surface>; 2]> = Vec::new();
    #[allow(clippy::needless_range_loop)] // i indexes the sites, the nominal and the ranges alike
    for i in 0..plan.sites.len() {
        let mut pair: [Vec<Surface>; 2] = [Vec::new(), Vec::new()];
        for (j, slot) in pair.iter_mut().enumerate() {
            let j = if shared(i) { 0 } else { j };
            for k in 0..nk {
                let m0 = nom.level[i][j][k];
                let t = nom.traced[i][j][k].0;
                // Level values shifted by the adaptive − level difference at the nominal.
                let (mut lo, mut hi) = ([[t.lo; 2]; AXES], [[t.hi; 2]; AXES]);
                for (n, v) in jobs.iter().zip(&values) {
                    if (n.site, n.lens, n.k) == (i, j, k) {
                        lo[n.axis][n.node] = v.lo + t.lo - m0.lo;
                        hi[n.axis][n.node] = v.hi + t.hi - m0.hi;
                    }
                }
                let nodes = &ranges[i][j].nodes;
                slot.push(Surface {
                    lo: Quadratic::from_nodes(t.lo, nodes, &lo),
                    hi: Quadratic::from_nodes(t.hi, nodes, &hi),
                });
            }
        }
        surf.push(pair);
    }
    let surfaces = Surfaces { ranges, surf };

    // 4. Sensitivities and the worst case.
    let nominal = nominal_sample(plan, ctx.poisson);
    let m_nom = surfaces.margin(ctx, plan, &deviations(plan, &nominal, false)).0;
    let mut sensitivity: Vec<Sensitivity> = PARAMETERS
        .iter()
        .filter(|&&p| p != Parameter::FormResidual && plan.bounds.bound(p) > 0.0)
        .map(|&p| {
            let at = |e: f64| {
                surfaces.margin(ctx, plan, &deviations(plan, &one_at_a_time(plan, p, e, &nominal), false)).0 - m_nom
            };
            Sensitivity { parameter: p, bound: plan.bounds.bound(p), low: at(-1.0), high: at(1.0) }
        })
        .collect();
    // The residual form error is not on the surfaces (its shape is random per dimple): its effect on
    // the margin is traced (surrogate front, common random numbers) for RESIDUAL_SHAPES shapes at ± the
    // full zone on both lenses of each site at the nominal's limiting κT. Shape 0 is its tornado row;
    // the largest effect is the error the surfaces carry by leaving it out.
    timings.lap("residual form error (traced)");
    progress.stage("residual form error (traced)", Some((plan.sites.len() * RESIDUAL_SHAPES * 2) as u64));
    let zone = plan.bounds.zone;
    let mut residual_error: f64 = 0.0;
    let mut residual_row = (0.0f64, 0.0f64);
    let mut residual_runs = 0;
    if zone > 0.0 {
        let worst_site = (0..plan.sites.len())
            .min_by(|&a, &b| lenses[a].worst_margin.total_cmp(&lenses[b].worst_margin))
            .unwrap_or(0);
        for (i, site) in plan.sites.iter().enumerate() {
            let k = plan.kappa_t.iter().position(|&kt| kt == lenses[i].limiting_kappa_t).unwrap_or(0);
            let kt = plan.kappa_t[k];
            let r0 = lenses[i].ratio[k];
            for shape_i in 0..RESIDUAL_SHAPES {
                let res = ctx.shape.residual(plan.seed ^ (0xE5_1D0 + shape_i as u64));
                for (e, amp) in [(-1.0, -zone), (1.0, zone)] {
                    let (_, dhi) = ctx.residual_effect(site.kinds[0], kt, &res, amp, nom.max_offset[i])?;
                    let (dlo, _) = ctx.residual_effect(site.kinds[1], kt, &res, amp, nom.max_offset[i])?;
                    let dm = plan.criterion.margin(r0 + (dhi - dlo) / fov_des[k]) - plan.criterion.margin(r0);
                    residual_error = residual_error.max(dm.abs());
                    residual_runs += 1;
                    if shape_i == 0 && i == worst_site {
                        if e < 0.0 {
                            residual_row.0 = dm;
                        } else {
                            residual_row.1 = dm;
                        }
                    }
                    progress.step(&format!("{} shape {shape_i}: Δmargin {dm:+.4}", site.name));
                }
            }
        }
        sensitivity.push(Sensitivity {
            parameter: Parameter::FormResidual,
            bound: zone,
            low: residual_row.0,
            high: residual_row.1,
        });
    }
    sensitivity.sort_by(|a, b| a.low.min(a.high).total_cmp(&b.low.min(b.high)));
    let mut worst_sample = nominal.clone();
    let mut worst_case = Vec::new();
    // The residual form error has no end to set (its shape is random): the corner leaves it nominal.
    for s in sensitivity.iter().filter(|s| s.parameter != Parameter::FormResidual) {
        let e = if s.low < s.high { -1.0 } else { 1.0 };
        worst_case.push((s.parameter, e * s.bound));
        let one = one_at_a_time(plan, s.parameter, e, &nominal);
        merge(&mut worst_sample, &one, s.parameter);
    }
    let worst_devs = deviations(plan, &worst_sample, false);
    let (worst_predicted, wi, wk) = surfaces.margin(ctx, plan, &worst_devs);
    timings.lap("worst case (traced)");
    progress.stage("worst case (traced)", Some(1));
    // Coarse first; at the rung's accuracy only if the coarse margin lies within its error of the line.
    let (worst_traced, worst_sim) = {
        let coarse = traced_margin_loose(ctx, plan, &nom, &worst_devs, wi, wk, COARSE)?;
        if coarse.0.abs() <= coarse.2 {
            let (m, sim, _) = traced_margin_loose(ctx, plan, &nom, &worst_devs, wi, wk, 1.0)?;
            (m, sim)
        } else {
            (coarse.0, coarse.1)
        }
    };
    progress.step(&format!("margin {worst_traced:.3}"));

    // 5. Monte Carlo on the surfaces, batch by batch.
    let mut samples: Vec<Sample> = Vec::new();
    let mut margins: Vec<f64> = Vec::new();
    let mut comp: Vec<f64> = Vec::new();
    timings.lap("monte carlo (response surfaces)");
    progress.stage("monte carlo (response surfaces)", Some(plan.max_samples as u64));
    let shape = &ctx.shape;
    while samples.len() < plan.max_samples {
        let start = samples.len() as u64;
        let n = plan.batch.min(plan.max_samples - samples.len()) as u64;
        let batch: Vec<(Sample, f64, f64)> = (start..start + n)
            .into_par_iter()
            .map(|idx| {
                let s = Sample::draw(plan.seed, idx, plan.sites.len(), &plan.bounds, shape);
                let m = surfaces.margin(ctx, plan, &deviations(plan, &s, false)).0;
                let c = surfaces.margin(ctx, plan, &deviations(plan, &s, true)).0;
                (s, m, c)
            })
            .collect();
        for (s, m, c) in batch {
            samples.push(s);
            margins.push(m);
            comp.push(c);
        }
        let passed = margins.iter().filter(|&&m| m >= 0.0).count();
        let so_far = Yield { samples: margins.len(), passed, ci95: wilson95(passed, margins.len()) };
        progress.step(&format!("{} samples, yield {:.3}", so_far.samples, so_far.value()));
        if so_far.ci95[0] >= plan.min_yield || so_far.ci95[1] < plan.min_yield {
            break;
        }
    }

    // Surface → common-random-numbers trace: measured on the lowest and the first samples; the
    // samples within that error of the pass line are re-done on the trace.
    timings.lap("verifying the shortcuts");
    progress.stage("verifying the shortcuts", None);
    let mut order: Vec<usize> = (0..margins.len()).collect();
    order.sort_by(|&a, &b| margins[a].total_cmp(&margins[b]));
    let mut probe: Vec<usize> = order.iter().take(PROBES / 2).copied().collect();
    let first: Vec<usize> = (0..margins.len()).filter(|i| !probe.contains(i)).take(PROBES / 2).collect();
    probe.extend(first);
    // On the trace, at the site the surface finds limiting (the other site's margin is further from
    // the line by construction; the surface error is measured where it matters).
    let level_of = |i: usize| {
        let devs = deviations(plan, &samples[i], false);
        let site = surfaces.margin(ctx, plan, &devs).1;
        level_margin(ctx, plan, &nom, &devs, site)
    };
    let mut checked: Vec<(usize, (f64, usize, usize))> = Vec::new();
    for &i in &probe {
        checked.push((i, level_of(i)?));
    }
    let surface_error = checked.iter().map(|&(i, m)| (m.0 - margins[i]).abs()).fold(0.0, f64::max);
    let mut redone = 0;
    for &i in &order {
        if redone >= REDO_LEVEL_CAP || margins[i] > surface_error {
            break;
        }
        if margins[i].abs() <= surface_error && !probe.contains(&i) {
            checked.push((i, level_of(i)?));
            redone += 1;
        }
    }
    for &(i, m) in &checked {
        margins[i] = m.0;
    }
    progress.step(&format!("surface error {surface_error:.4}, {redone} re-done on the trace"));

    // Common-random-numbers trace → adaptive FOV_sim: two probed samples at their limiting site and κT.
    let mut trace_error: f64 = 0.0;
    let mut tprobe = Vec::new();
    for &(i, (m_level, si, k)) in checked.iter().take(2) {
        let devs = deviations(plan, &samples[i], false);
        let (m_traced, _) = traced_margin(ctx, plan, &nom, &devs, si, k)?;
        trace_error = trace_error.max((m_level - m_traced).abs());
        margins[i] = m_traced;
        tprobe.push(i);
    }
    let mut traced_redone = 0;
    for &(i, (m_level, si, k)) in checked.iter().skip(2) {
        if traced_redone >= REDO_TRACE_CAP {
            break;
        }
        if m_level.abs() <= trace_error {
            let devs = deviations(plan, &samples[i], false);
            margins[i] = traced_margin(ctx, plan, &nom, &devs, si, k)?.0;
            traced_redone += 1;
        }
    }
    progress.step(&format!("level error {trace_error:.4}, {traced_redone} re-traced"));
    let passed = margins.iter().filter(|&&m| m >= 0.0).count();
    let raw = Yield { samples: margins.len(), passed, ci95: wilson95(passed, margins.len()) };
    let cpassed = comp.iter().filter(|&&m| m >= 0.0).count();
    let compensated = Yield { samples: comp.len(), passed: cpassed, ci95: wilson95(cpassed, comp.len()) };

    // The band of lens A's footprint width per site and κT over the samples (surfaces).
    let band = (0..plan.sites.len())
        .map(|i| {
            let mut lo = Vec::new();
            let mut hi = Vec::new();
            for k in 0..nk {
                let mut w: Vec<f64> = samples
                    .iter()
                    .map(|s| {
                        let d = s.lens(i, 0, plan.sites[i].places[0], plan.nominal_shrinkage, false);
                        let f = surfaces.intervals(i, 0, &d)[k];
                        f.hi - f.lo
                    })
                    .collect();
                w.sort_by(f64::total_cmp);
                lo.push(quantile(&w, 0.025));
                hi.push(quantile(&w, 0.975));
            }
            (lo, hi)
        })
        .collect();

    // The PSF of the worst case against the nominal at the same site and κT (lens A).
    let nominal_psf: &Psf = &nom.traced[wi][0][wk].1.psf;
    let worst_psf = &worst_sim.psf;
    let angle = |c: f64| ctx.angle_at(c, plan.kappa_t[wk]);
    let psf = PsfCompare {
        site: plan.sites[wi].name,
        lens: plan.sites[wi].kinds[0],
        kappa_t: plan.kappa_t[wk],
        angle: nominal_psf.coords.iter().map(|&c| angle(c)).collect(),
        nominal: nominal_psf.power.clone(),
        worst: nominal_psf.coords.iter().map(|&c| interp(&worst_psf.coords, &worst_psf.power, c)).collect(),
    };

    let top_k = (0..nk).fold(0, |a, k| if plan.kappa_t[k] > plan.kappa_t[a] { k } else { a });
    let mut top: Vec<TopLens> = Vec::new();
    for (i, site) in plan.sites.iter().enumerate() {
        for (j, &kind) in site.kinds.iter().enumerate() {
            if !top.iter().any(|t| t.kind == kind) {
                top.push(TopLens { kind, max_offset: nom.max_offset[i], psf: nom.traced[i][j][top_k].1.psf.clone() });
            }
        }
    }

    let shortcuts = vec![
        Shortcut {
            name: "response surface (diagonal quadratic)",
            replaces: "tracing every sample (common random numbers, level 1)",
            error: surface_error,
            unit: "margin (FOV_des)",
            measured_on: probe.len(),
            redone,
        },
        Shortcut {
            name: "residual form error left off the surfaces",
            replaces: "tracing each dimple's residual form error (surrogate front)",
            error: residual_error,
            unit: "margin (FOV_des)",
            measured_on: residual_runs,
            redone: 0,
        },
        Shortcut {
            name: "common-random-numbers trace (level 1), calibrated",
            replaces: "adaptive FOV_sim to rel_tol of every sample",
            error: trace_error,
            unit: "margin (FOV_des)",
            measured_on: tprobe.len(),
            redone: traced_redone,
        },
    ];
    timings.close();
    Ok(Check {
        kappa_t: plan.kappa_t.clone(),
        fov_des,
        fov_fix,
        lenses,
        scan,
        sensitivity,
        worst_case,
        worst_predicted,
        worst_traced,
        margins,
        raw,
        compensated,
        band,
        shortcuts,
        fronts,
        psf,
        top,
        pairs,
        strip_lenses: ctx.strip_lenses,
    })
}

/// Samples re-done on the model, and on the trace, at most.
const REDO_LEVEL_CAP: usize = 12;
const REDO_TRACE_CAP: usize = 4;
/// Samples the surface is checked on (half the lowest, half the first drawn).
const PROBES: usize = 6;
/// Residual form-error shapes traced.
const RESIDUAL_SHAPES: usize = 2;

/// Copy parameter `p`'s value from `from` into `into`.
fn merge(into: &mut Sample, from: &Sample, p: Parameter) {
    let each_lens = |into: &mut Sample, f: &dyn Fn(&mut LensDraw, &LensDraw)| {
        for (a, b) in into.lenses.iter_mut().zip(&from.lenses) {
            for (x, y) in a.iter_mut().zip(b) {
                f(x, y);
            }
        }
    };
    match p {
        Parameter::Shrinkage => into.d_shrinkage = from.d_shrinkage,
        Parameter::RefractiveIndex => into.d_eta = from.d_eta,
        Parameter::PoissonRatio => into.poisson = from.poisson,
        Parameter::SheetThickness => into.d_sheet = from.d_sheet,
        Parameter::Registration => into.registration = from.registration,
        Parameter::RegistrationRotation => into.rotation = from.rotation,
        Parameter::FormDepth => each_lens(into, &|x, y| x.form.depth = y.form.depth),
        Parameter::FormRadius => each_lens(into, &|x, y| x.form.radius = y.form.radius),
        Parameter::Position => each_lens(into, &|x, y| x.position = y.position),
        Parameter::HoleDiameter => each_lens(into, &|x, y| x.d_hole = y.d_hole),
        // The residual form error is not on the response surfaces: nothing of it to merge.
        Parameter::FormResidual => {}
    }
}

/// Linear interpolation of `(x, y)` at `t`: 0 outside the samples and across a gap between two support
/// runs (a step over 4x the smallest), where the PSF was not sampled because it is dark.
fn interp(x: &[f64], y: &[f64], t: f64) -> f64 {
    if x.len() < 2 || t < x[0] || t > x[x.len() - 1] {
        return 0.0;
    }
    let step = x.windows(2).map(|w| w[1] - w[0]).filter(|d| *d > 0.0).fold(f64::INFINITY, f64::min);
    let i = x.partition_point(|&v| v <= t).clamp(1, x.len() - 1);
    let (x0, x1) = (x[i - 1], x[i]);
    if x1 - x0 > 4.0 * step {
        return 0.0;
    }
    let f = if x1 > x0 { (t - x0) / (x1 - x0) } else { 0.0 };
    y[i - 1] * (1.0 - f) + y[i] * f
}

/// The axes' half-ranges for a lens at `place`: every deviation's whole range there.
fn lens_ranges(ctx: &Context, plan: &Plan, place: LensPlace) -> Ranges {
    let b = &plan.bounds;
    let s = plan.nominal_shrinkage;
    // The largest hole − lens offset along the bend at this place (uncompensated).
    let offset =
        place.along.abs() * b.shrinkage / (1.0 - s) + b.registration + place.across.abs() * b.rotation + b.position;
    let nu = ctx.poisson;
    let (below, above) = (nu - b.poisson[0], b.poisson[1] - nu);
    let nu_half = below.max(above);
    let mut nodes = [[-1.0, 1.0]; AXES];
    if nu_half > 0.0 {
        // Two distinct points inside the range on the side(s) it extends to.
        nodes[5] = if below <= 0.0 {
            [0.5, 1.0]
        } else if above <= 0.0 {
            [-1.0, -0.5]
        } else {
            [-below / nu_half, above / nu_half]
        };
    }
    Ranges {
        half: [
            b.zone,
            b.zone,
            offset,
            b.hole_diameter,
            b.refractive_index,
            nu_half,
            b.sheet_thickness,
            b.shrinkage / (1.0 - s),
        ],
        nodes,
        poisson_nominal: nu,
    }
}
