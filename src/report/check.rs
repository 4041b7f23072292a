//! The `lensmold check` report: `check.json` (stable, documented field names), from which `check.md`
//! and the self-contained `check.html` are rendered ([`super::check_doc`]).
//!
//! JSON fields (angles in degrees, lengths in mm; a *margin* is dimensionless, in units of `FOV_des`:
//! `≥ 0` passes, see [`crate::tolerance::criterion`]):
//! - `spec_name`; `verdict`: `"pass"` (both verdicts pass), `"fail"` (one fails), `"inconclusive"` (none
//!   fails and the Monte Carlo could not decide within its sample cap); `seed` (of every random draw).
//! - `criterion`: `scene_distance_mm` (`null` = infinity), `kappa_t[]` (the design curvature range as
//!   evaluated), `gap` and `overlap` (the tolerances on `FOV_sim/FOV_des`: pass when
//!   `1 − gap ≤ ratio ≤ 1 + overlap` for every adjacent lens pair), `min_yield`, `fov_energy`, `lenses[]`
//!   (`"centre"`, `"edge"`), `accuracy` (the margin resolution the traced footprints are chosen for,
//!   fraction of `FOV_des`: `check.accuracy`).
//! - `design`: the nominal design. `pass`; `kappa_t[]`; `fov_des_deg[]` (wκ); `fov_fix_deg` (the flat
//!   lens's traced `FOV_sim`, what a rigid array keeps, as an angle from `o`); `lenses[]`, one per lens
//!   evaluated: `lens`, `fov_sim_deg[]` (traced, per κT, angle from `o`), `ratio_low[]`/`ratio_high[]`
//!   (the pair's boundary ratio ρ per κT; one boundary per pair, so both carry the same ρ, tested
//!   against `1 − gap` and `1 + overlap`), `margin[]` (per κT), `margin_error[]` (its stated error:
//!   both lenses' sampling, front rung and machined-cavity errors), `refined[]` (whether the pair was
//!   traced again at `check.accuracy` because its coarse margin, sampling 4x looser, lay within its
//!   error of the pass line), `worst_margin`, `limiting_kappa_t`, `pass`; `limiting_lens`; `scene_scan[]`: {`distance_mm`, `margin_centre`,
//!   `margin_edge` (`null` when not evaluated), `pass`} from the two-stop model calibrated on the trace;
//!   `adapts_mm[]`: the distance intervals [from, to] where the scan passes; `pairs[]`, every boundary of
//!   the FEM strip along the bend from its free face to its middle (the strip is symmetric), at every
//!   κT: {`columns` [a, b] (the columns it lies between, 1-based from the free face), `kappa_t`,
//!   `ratio`, `margin`, `margin_error` (both lenses' sampling and machined-cavity errors; the exact front
//!   with the lenses' real neighbours, each lens carrying the machined shift of its checked kind),
//!   `refined`, `traced` (`false`: inward of the last traced boundaries, which agreed with the centre
//!   pair at every κT within both errors, the centre pair's figures)}, empty when the strip is not
//!   modelled (no edge pair); `adapting`: {`lenses` (along the bend), `per_kappa_t[]` {`kappa_t`,
//!   `columns[]` (runs [first, last] of the columns whose boundaries on both sides pass), `fraction`},
//!   `columns[]` and `fraction` (the columns that adapt at every κT)}. The design passes when every
//!   checked pair and every boundary passes at every κT.
//! - `tolerance`: `pass`, `status` (`"pass"`, `"fail"`, `"inconclusive"`), `samples`, `passed`, `yield`,
//!   `yield_ci95` [lo, hi] (Wilson score interval), `min_yield`, `machined_max_mm` (the simulated
//!   machined cavity's largest residual under the lenses, on the lens; 0 without it), `form_zone_mm`
//!   (what that leaves the random form error: `mold.tolerance − machined_max_mm`, 0 when negative),
//!   `machined_exceeds_tolerance` (then `status` is `"fail"` whatever the samples: no mold these
//!   programs cut is inside the tolerance), `margins[]` (worst margin of every
//!   sample, in draw order), `worst_case` {`margin_predicted`, `margin_traced`, `deviations[]`
//!   {`parameter`, `value`}}, `compensated` (the same samples after the assembly compensators:
//!   `samples`, `passed`, `yield`, `yield_ci95`, `compensators[]` (what was adjusted)), `band[]` per lens
//!   {`lens`, `kappa_t[]`, `fov_lo_deg[]`, `fov_hi_deg[]`: the 2.5–97.5 % range of the samples'
//!   `FOV_sim`}.
//! - `sensitivity[]`, one per deviation, sorted by damage: `parameter`, `unit`, `bound` (the ± bound, or
//!   the range half-width), `delta_margin_low`, `delta_margin_high` (change of the worst margin at the
//!   low and high end of the bound, one at a time), `distribution`.
//! - `top_deviations[]`: the three most damaging parameter names.
//! - `mesh_trace`: the exported `lens-array.stl` traced through its facets against the exact front:
//!   {`kappa_t`, `fov_sim_exact_deg`, `fov_sim_mesh_deg`, `bound_deg`}, or `null` when not run.
//! - `machined[]`: the simulated machined cavity of `lensmold build` (scallops included), the
//!   deterministic part of the as-molded front, per checked lens kind at the largest κT: {`lens` (kind),
//!   `cell` [column, row] of the array, `dimple` [column, row] of its dimple in the mold's field (the
//!   mold frame of `build.json`'s `machining.simulation`, trim rings included), `kappa_t`, `source` ("cutting simulation"), `max_residual_mm`,
//!   `rms_residual_mm` (the cavity residual over the cell, on the lens), `max_slope_rad`,
//!   `fov_sim_ideal_deg`, `fov_sim_machined_deg` (the nominal traced on the exact front without and with
//!   it, same rays), `shift_deg` [lo, hi] (what it moves the footprint's edges: every traced lens of the
//!   kind carries it, at every κT), `shift_error` (its stated error, fraction of FOV_des), `bound_deg`
//!   (what the residual's slope can move, as for `mesh_trace`)}; empty when no programs could be planned
//!   or `tolerance.scallop = false`.
//! - `shortcuts[]`: every cheap rung the check used instead of the full path, with its error measured
//!   against the full path on samples: {`name`, `replaces`, `error`, `unit`, `measured_on`, `redone`
//!   (samples re-done on the full path because they were within that error of the pass line)}.
//! - `methods[]`: the front rung and sampling of every traced lens and κT, chosen within `accuracy`:
//!   {`lens` (`"interior"`, `"edge-outer"`, `"edge-inner"`), `kappa_t`, `front` (`"fitted-sphere"`,
//!   `"surrogate"`, `"exact"`), `corrected` (the cheaper front plus its measured level-1 difference from
//!   the exact front), `correction_deg` [lo, hi] (that difference on each footprint edge, angle from
//!   `o`), `front_error` (stated error of an edge against the exact front, fraction of `FOV_des`),
//!   `machined_error` (stated error of the machined cavity's edge shift, see `machined[]`; 0 without it),
//!   `rel_tol` (the sampling accuracy the rest of the budget leaves), `why` (every rung tried and its
//!   measured error)}.
//! - `psf`: the PSF of the worst case's limiting lens, the first lens of the pair where its margin is
//!   lowest, at that κT, nominal vs the worst case: {`site` (the pair, as `design.lenses[].site`),
//!   `lens` (its kind, as `methods[].lens`), `kappa_t`, `angle_deg[]`, `nominal[]`, `worst[]`}.
//! - `render`: what the sheet captures (the `lensmold render` model, [`crate::imaging`]) at the check's
//!   scene distance and its highest κT, uniform bend, the built-in two sinusoids at their default
//!   frequencies, for the nominal design and for the worst Monte Carlo sample (the lowest margin),
//!   re-traced: {`kappa_t`, `scene_distance_mm`, `unit` (`deg` at infinity, `mm` of scene arc at a finite
//!   distance), `frequencies` `[low, high]` (cycles per `unit`), `nyquist` (the bent array's, same unit),
//!   `nominal` and `worst_sample`, each {`adaptive`, `rigid`: {`aliasing` (share of the captured signal
//!   energy that is alias, [0, 1]), `contrast[]` {`frequency`, `kept`, `appears_at`}}}, with the worst
//!   sample's `index` (its draw) and `margin`; `rays` (traced for its PSFs), `column_lens[]` (per
//!   column of the adaptive array, left to right, the traced lens whose PSF it takes, as
//!   `methods[].lens`: the strip's outermost and next lenses where the check traces them, mirrored at
//!   the far end, the interior lens elsewhere; the rigid array's lenses all take the flat lens's;
//!   `contrast[].kept` is the centre column's lens's), `png` (`render.png`, the sheet: scene, then the
//!   nominal and the worst sample, adaptive left, rigid right)}, or `null`.
//! - `timings_ms`: wall-clock per stage; `cpu_ms`: the process's CPU time over each (ms, every thread,
//!   `null` where the platform does not say; near `timings_ms`, the stage kept one core busy). The
//!   only run-dependent content.

use std::fmt;

use serde::Serialize;

use crate::optics::FrontModel;

/// A verdict: `"pass"`, `"fail"` or `"inconclusive"` in `check.json` (ordered so that the worse of two
/// is their `max`: a failure decides, then an undecided Monte Carlo).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Verdict {
    Pass,
    Inconclusive,
    Fail,
}

impl Verdict {
    /// `Pass` or `Fail`.
    pub fn of(pass: bool) -> Self {
        if pass {
            Verdict::Pass
        } else {
            Verdict::Fail
        }
    }

    /// The name `check.json` and the documents use.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Pass => "pass",
            Verdict::Inconclusive => "inconclusive",
            Verdict::Fail => "fail",
        }
    }
}

impl fmt::Display for Verdict {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[derive(Debug, Clone, Serialize)]
pub struct CheckReport {
    pub spec_name: String,
    pub verdict: Verdict,
    pub seed: u64,
    pub criterion: CriterionRow,
    pub design: DesignRow,
    pub tolerance: ToleranceRow,
    pub sensitivity: Vec<SensitivityRow>,
    pub top_deviations: Vec<String>,
    pub mesh_trace: Option<MeshTraceRow>,
    pub machined: Vec<MachinedRow>,
    pub shortcuts: Vec<ShortcutRow>,
    pub methods: Vec<MethodRow>,
    pub psf: PsfCompareRow,
    pub render: Option<CheckRenderRow>,
    pub timings_ms: Vec<(String, u64)>,
    pub cpu_ms: Vec<(String, Option<u64>)>,
}

#[derive(Debug, Clone, Serialize)]
pub struct CriterionRow {
    pub scene_distance_mm: Option<f64>,
    pub kappa_t: Vec<f64>,
    pub gap: f64,
    pub overlap: f64,
    pub min_yield: f64,
    pub fov_energy: f64,
    pub lenses: Vec<String>,
    pub accuracy: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct MethodRow {
    pub lens: String,
    pub kappa_t: f64,
    #[serde(serialize_with = "super::front_name")]
    pub front: FrontModel,
    pub corrected: bool,
    pub correction_deg: [f64; 2],
    pub front_error: f64,
    /// Stated error of the machined cavity's edge shift (fraction of FOV_des; 0 without it).
    pub machined_error: f64,
    pub rel_tol: f64,
    pub why: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct DesignRow {
    pub pass: bool,
    pub kappa_t: Vec<f64>,
    pub fov_des_deg: Vec<f64>,
    pub fov_fix_deg: f64,
    pub lenses: Vec<LensRow>,
    pub limiting_lens: String,
    pub scene_scan: Vec<SceneRow>,
    pub adapts_mm: Vec<[f64; 2]>,
    pub pairs: Vec<PairRow>,
    pub adapting: AdaptingRow,
}

/// One boundary of the strip along the bend at one κT (`design.pairs[]`).
#[derive(Debug, Clone, Serialize)]
pub struct PairRow {
    /// The two columns the boundary lies between, counted from the free face (1-based).
    pub columns: [usize; 2],
    pub kappa_t: f64,
    pub ratio: f64,
    pub margin: f64,
    pub margin_error: f64,
    pub refined: bool,
    pub traced: bool,
}

/// Which lenses along the bend adapt (`design.adapting`).
#[derive(Debug, Clone, Serialize)]
pub struct AdaptingRow {
    /// The strip's lenses along the bend (0: no strip, nothing evaluated).
    pub lenses: usize,
    /// Per κT, the columns that adapt.
    pub per_kappa_t: Vec<AdaptingAt>,
    /// The columns that adapt at every κT, as runs [first, last] (1-based), and their share.
    pub columns: Vec<[usize; 2]>,
    pub fraction: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct AdaptingAt {
    pub kappa_t: f64,
    pub columns: Vec<[usize; 2]>,
    pub fraction: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct LensRow {
    pub lens: String,
    pub fov_sim_deg: Vec<f64>,
    pub ratio_low: Vec<f64>,
    pub ratio_high: Vec<f64>,
    pub margin: Vec<f64>,
    pub worst_margin: f64,
    pub limiting_kappa_t: f64,
    pub pass: bool,
    /// Per κT: the margin's stated error (both lenses' edges: sampling, front rung, machined cavity).
    pub margin_error: Vec<f64>,
    /// Per κT: whether the pair was traced again at the rung's accuracy (its coarse margin lay within
    /// its error of the pass line) or kept the coarse pass.
    pub refined: Vec<bool>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SceneRow {
    pub distance_mm: Option<f64>,
    pub margin_centre: Option<f64>,
    pub margin_edge: Option<f64>,
    pub pass: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct ToleranceRow {
    pub pass: bool,
    pub status: Verdict,
    pub samples: usize,
    pub passed: usize,
    #[serde(rename = "yield")]
    pub yield_: f64,
    pub yield_ci95: [f64; 2],
    pub min_yield: f64,
    pub machined_max_mm: f64,
    pub form_zone_mm: f64,
    pub machined_exceeds_tolerance: bool,
    pub margins: Vec<f64>,
    pub worst_case: WorstCaseRow,
    pub compensated: CompensatedRow,
    pub band: Vec<BandRow>,
}

#[derive(Debug, Clone, Serialize)]
pub struct WorstCaseRow {
    pub margin_predicted: f64,
    pub margin_traced: f64,
    pub deviations: Vec<DeviationValue>,
}

#[derive(Debug, Clone, Serialize)]
pub struct DeviationValue {
    pub parameter: String,
    pub value: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct CompensatedRow {
    pub samples: usize,
    pub passed: usize,
    #[serde(rename = "yield")]
    pub yield_: f64,
    pub yield_ci95: [f64; 2],
    pub compensators: Vec<String>,
}

#[derive(Debug, Clone, Serialize)]
pub struct BandRow {
    pub lens: String,
    pub kappa_t: Vec<f64>,
    pub fov_lo_deg: Vec<f64>,
    pub fov_hi_deg: Vec<f64>,
}

#[derive(Debug, Clone, Serialize)]
pub struct SensitivityRow {
    pub parameter: String,
    pub unit: String,
    pub bound: f64,
    pub delta_margin_low: f64,
    pub delta_margin_high: f64,
    pub distribution: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct MeshTraceRow {
    pub kappa_t: f64,
    pub fov_sim_exact_deg: f64,
    pub fov_sim_mesh_deg: f64,
    pub bound_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct MachinedRow {
    pub lens: String,
    pub cell: [u32; 2],
    pub dimple: [u32; 2],
    pub kappa_t: f64,
    pub source: String,
    pub max_residual_mm: f64,
    pub rms_residual_mm: f64,
    pub max_slope_rad: f64,
    pub fov_sim_ideal_deg: f64,
    pub fov_sim_machined_deg: f64,
    pub shift_deg: [f64; 2],
    pub shift_error: f64,
    pub bound_deg: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct ShortcutRow {
    pub name: String,
    pub replaces: String,
    pub error: f64,
    pub unit: String,
    pub measured_on: usize,
    pub redone: usize,
}

#[derive(Debug, Clone, Serialize)]
pub struct PsfCompareRow {
    /// The pair (`design.lenses[].site`) and its lens (`methods[].lens`).
    pub site: String,
    pub lens: String,
    pub kappa_t: f64,
    pub angle_deg: Vec<f64>,
    pub nominal: Vec<f64>,
    pub worst: Vec<f64>,
}

/// One array's capture in the check's render (the type `render.json`'s regions use).
pub use super::render::RegionArray as CaptureRow;

#[derive(Debug, Clone, Serialize)]
pub struct RenderedDesign {
    pub adaptive: CaptureRow,
    pub rigid: CaptureRow,
}

#[derive(Debug, Clone, Serialize)]
pub struct WorstSampleRender {
    pub index: usize,
    pub margin: f64,
    pub adaptive: CaptureRow,
    pub rigid: CaptureRow,
}

#[derive(Debug, Clone, Serialize)]
pub struct CheckRenderRow {
    pub kappa_t: f64,
    pub scene_distance_mm: Option<f64>,
    pub unit: String,
    pub frequencies: [f64; 2],
    pub nyquist: f64,
    pub nominal: RenderedDesign,
    pub worst_sample: WorstSampleRender,
    pub rays: u64,
    /// Per column of the array, left to right: the traced lens whose PSF it takes (an edge lens's
    /// mirrored at the far end), as `methods[].lens`.
    pub column_lens: Vec<String>,
    pub png: String,
}

impl CheckReport {
    /// `check.json`: pretty JSON with a trailing newline.
    pub fn to_json(&self) -> Vec<u8> {
        let mut v = serde_json::to_vec_pretty(self).expect("a report of plain fields always serializes");
        v.push(b'\n');
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `check.json` spells each verdict as it always has, and the worse of two verdicts is their `max`.
    #[test]
    fn verdicts_keep_their_names_and_the_worse_one_decides() {
        for (v, name) in [(Verdict::Pass, "pass"), (Verdict::Inconclusive, "inconclusive"), (Verdict::Fail, "fail")] {
            assert_eq!(serde_json::to_value(v).unwrap(), name);
            assert_eq!(v.to_string(), name);
        }
        assert_eq!(Verdict::of(true).max(Verdict::Inconclusive), Verdict::Inconclusive);
        assert_eq!(Verdict::of(false).max(Verdict::Inconclusive), Verdict::Fail);
        assert_eq!(Verdict::of(true).max(Verdict::Pass), Verdict::Pass);
    }

    /// A front serializes as its clap value name, the name `--front` takes.
    #[test]
    fn fronts_serialize_as_their_clap_names() {
        use clap::ValueEnum;
        for f in FrontModel::value_variants() {
            let mut json = Vec::new();
            super::super::front_name(f, &mut serde_json::Serializer::new(&mut json)).unwrap();
            let name = f.to_possible_value().unwrap().get_name().to_string();
            assert_eq!(String::from_utf8(json).unwrap(), format!("\"{name}\""));
        }
    }
}
