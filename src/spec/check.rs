//! `[tolerance]` (what a real mold, cast and glue-up may deviate by) and `[check]` (what "the adaptation
//! holds" means and how hard `lensmold check` looks). Every default is argued where it is set; the
//! distributions are stated in [`crate::tolerance::deviation`].

use serde::Serialize;

use super::optics::{kappa_t_rule, read_scene_distance};
use super::read::Reader;
use crate::fabrication::rules::SHRINKAGE_ERROR;
use crate::num::shortest;

/// `[tolerance]`: ± bounds of every deviation of the as-molded, as-assembled array. Each is drawn
/// uniformly within its bound (the form error's peak too, see `tolerance::deviation`); a bound of 0
/// switches the deviation off.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ToleranceSpec {
    /// Correlation length (mm) of the random part of each dimple's form error. Default 2 mm: a finishing
    /// ball of 3–6 mm and the machine's thermal drift make errors that vary over millimetres, not
    /// over the 0.1–0.3 mm stepover (that part is the deterministic scallop).
    pub form_correlation: f64,
    /// Include the machined cavity in the cast surface: `lensmold build`'s toolpaths cut in its
    /// simulation, each checked lens's cell traced as the deterministic part of its front (scallops
    /// included); the random form error gets the zone its largest residual leaves.
    pub scallop: bool,
    /// ± dimple position error per axis (mm): machine positioning of a vertical machining centre.
    pub position: f64,
    /// ± uncertainty of the cure shrinkage (linear fraction): the cast shrinks by the sample's value
    /// while the mold was scaled for the nominal one.
    pub shrinkage: f64,
    /// ± refractive-index scatter between batches.
    pub refractive_index: f64,
    /// Range of the Poisson ratio (the paper: 0.48–0.49), drawn uniformly in it.
    pub poisson_ratio: [f64; 2],
    /// ± hole-diameter error of the aperture sheet (mm).
    pub hole_diameter: f64,
    /// ± thickness error of the aperture-sheet stock (mm).
    pub sheet_thickness: f64,
    /// ± glue-up offset of the aperture sheet against the array, per axis (mm).
    pub registration: f64,
    /// ± glue-up rotation of the aperture sheet against the array (degrees).
    pub registration_rotation: f64,
    /// Compensator: ± error of the shrinkage measured on the cast part when the sheet is cut to it.
    pub measured_shrinkage: f64,
    /// Compensator: ± offset per axis left after registering the sheet on the fiducials (mm); the
    /// rotation left is this over the fiducials' half-span.
    pub fiducial_registration: f64,
}

impl Default for ToleranceSpec {
    fn default() -> Self {
        Self {
            form_correlation: 2.0,
            scallop: true,
            position: 0.01,
            shrinkage: SHRINKAGE_ERROR,
            // Silicone grades quote the index to ±0.005 between lots (mix ratio and cure).
            refractive_index: 0.005,
            poisson_ratio: [0.48, 0.49],
            // A laser-cut or drilled 0.5 mm hole: ±0.02 mm.
            hole_diameter: 0.02,
            // Metal or laminated sheet stock of 2 mm: ±0.05 mm.
            sheet_thickness: 0.05,
            // Glue-up by hand against a jig: ±0.1 mm and ±0.05°.
            registration: 0.1,
            registration_rotation: 0.05,
            // Measuring a 231 mm cast with a calliper to ±0.1 mm: ±0.0005 in the shrinkage.
            measured_shrinkage: 0.0005,
            // Fiducials aligned under a loupe: ±0.02 mm.
            fiducial_registration: 0.02,
        }
    }
}

/// Which lens of the array the check evaluates (with its neighbour: the criterion is about pairs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum LensSite {
    /// The centre lens: an interior lens (unit-cell mechanics).
    Centre,
    /// The outermost lens along the bend and its inner neighbour (FEM strip with free ends).
    Edge,
}

impl LensSite {
    pub fn name(self) -> &'static str {
        match self {
            LensSite::Centre => "centre",
            LensSite::Edge => "edge",
        }
    }
}

/// `[check]`: the criterion and the Monte Carlo.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CheckSpec {
    /// The design curvature range, as the κT values evaluated.
    pub kappa_t: Vec<f64>,
    /// Scene distance from the base (mm), `None` = infinity. Default: `optics.scene_distance`.
    pub scene_distance: Option<f64>,
    /// Gap tolerance: pass needs `FOV_sim/FOV_des ≥ 1 − gap` for every adjacent pair.
    pub gap: f64,
    /// Overlap tolerance: pass needs `FOV_sim/FOV_des ≤ 1 + overlap`.
    pub overlap: f64,
    /// The margin resolution (fraction of `FOV_des`) the traced footprints are chosen for: half to the
    /// front rung, half to the sampling. Default: a tenth of the tighter of `gap` and `overlap` (the
    /// margins the verdict has to tell apart are fractions of those), within [`ACCURACY_RANGE`].
    pub accuracy: f64,
    /// The tolerance verdict passes when the yield's 95 % interval lies above this.
    pub min_yield: f64,
    /// The checked pairs; default both, the centre alone when the array (`array.cols`) or the strip
    /// (`mechanics.strip_lenses`) has fewer than 2 lenses along the bend, which the edge pair needs.
    pub lenses: Vec<LensSite>,
    pub seed: u64,
    /// Monte Carlo batch size and cap.
    pub samples: u64,
    pub max_samples: u64,
}

/// The default design range: convex bending from a gentle κT = 0.0125 to the paper's maximum 0.085
/// (its Figs 6, 9 and 11). Concave bending (κT < 0) points the lenses' axes together, where FOV_des =
/// wκ is negative and "adjacent segments without gap" has no meaning; κT = 0 itself has FOV_des = 0.
pub const DEFAULT_CHECK_KAPPA_T: [f64; 4] = [0.0125, 0.025, 0.05, 0.085];

/// `check.accuracy`'s range: below 0.004 the sampling alone would need `rel_tol` < 1e-3 (minutes per
/// footprint); above 0.1 the check could not resolve the default gap tolerance.
pub const ACCURACY_RANGE: (f64, f64) = (0.004, 0.1);

/// `check.accuracy` when the spec leaves it out: a tenth of the tighter tolerance, kept in range.
pub fn default_accuracy(gap: f64, overlap: f64) -> f64 {
    (0.1 * gap.min(overlap)).clamp(ACCURACY_RANGE.0, 0.5 * ACCURACY_RANGE.1)
}

impl CheckSpec {
    fn defaults(scene_distance: Option<f64>) -> Self {
        Self {
            kappa_t: DEFAULT_CHECK_KAPPA_T.to_vec(),
            scene_distance,
            // A gap of 10 % of the pitch's field between two 85 % footprints still lies where the PSFs'
            // 15 % tails fall (7.5 % of the energy each side); how wide those tails are is not measured
            // by the check, so this is a stated allowance, not a derived one.
            gap: 0.10,
            // 25 % overlap: the box-PSF contrast at half the array's Nyquist frequency falls from
            // sinc(1/4) = 0.90 to sinc(1.25/4) = 0.85, a blur a viewer barely notices.
            overlap: 0.25,
            accuracy: default_accuracy(0.10, 0.25),
            // Nine good arrays in ten castings.
            min_yield: 0.9,
            lenses: vec![LensSite::Centre, LensSite::Edge],
            seed: 0x5EED_C4EC,
            samples: 200,
            max_samples: 2000,
        }
    }
}

pub(super) fn read_tolerance(r: &mut Reader, poisson: f64, pitch: f64) -> ToleranceSpec {
    let s = "tolerance";
    let d = ToleranceSpec::default();
    let bound = |r: &mut Reader, key: &str, default: f64, unit: &str, max: f64, why: &str| -> f64 {
        let v = r.f64_or(s, key, default);
        r.check(
            s,
            key,
            v,
            v.is_finite() && v >= 0.0 && v <= max,
            format!("must be a ± bound in [0, {}] {unit} ({why}); 0 switches it off", shortest(max)),
        );
        v
    };
    let half_pitch = if pitch.is_finite() && pitch > 0.0 { 0.5 * pitch } else { f64::INFINITY };
    let position =
        bound(r, "position", d.position, "mm", half_pitch / 10.0, "a dimple offset beyond that is a blunder");
    let shrinkage = bound(r, "shrinkage", d.shrinkage, "(linear fraction)", 0.05, "0.005 = ±0.5 %");
    let refractive_index = bound(r, "refractive_index", d.refractive_index, "", 0.1, "batch-to-batch index scatter");
    let hole_diameter = bound(r, "hole_diameter", d.hole_diameter, "mm", 1.0, "laser or drill error");
    let sheet_thickness = bound(r, "sheet_thickness", d.sheet_thickness, "mm", 1.0, "sheet stock error");
    let registration = bound(r, "registration", d.registration, "mm", half_pitch, "glue-up offset per axis");
    let registration_rotation =
        bound(r, "registration_rotation", d.registration_rotation, "degrees", 5.0, "glue-up rotation");
    let measured_shrinkage = bound(
        r,
        "measured_shrinkage",
        d.measured_shrinkage,
        "(linear fraction)",
        0.05,
        "the compensator's measurement error",
    );
    let fiducial_registration = bound(
        r,
        "fiducial_registration",
        d.fiducial_registration,
        "mm",
        half_pitch,
        "the offset left after registering on the fiducials",
    );
    let form_correlation = r.f64_or(s, "form_correlation", d.form_correlation);
    r.check(
        s,
        "form_correlation",
        form_correlation,
        form_correlation.is_finite() && form_correlation > 0.0,
        "must be a correlation length > 0 mm (2 mm: errors that vary over millimetres)",
    );
    let scallop = r.bool_or(s, "scallop", d.scallop);
    let poisson_ratio = match r.f64_list_or(s, "poisson_ratio", &d.poisson_ratio, "[min, max], e.g. [0.48, 0.49]") {
        Some(v) if v.len() == 2 => {
            let ok = v.iter().all(|x| x.is_finite() && *x > -1.0 && *x < 0.5) && v[0] <= v[1];
            let covers = v[0] <= poisson && poisson <= v[1];
            if !ok {
                r.problem(
                    "tolerance.poisson_ratio",
                    Some(format!("[{}, {}]", shortest(v[0]), shortest(v[1]))),
                    "must be [min, max] with -1 < min <= max < 0.5; fix: e.g. [0.48, 0.49] (the paper's range)",
                );
            } else if !covers {
                r.problem(
                    "tolerance.poisson_ratio",
                    Some(format!("[{}, {}]", shortest(v[0]), shortest(v[1]))),
                    format!(
                        "must contain material.poisson_ratio = {}; widen the range or change the material",
                        shortest(poisson)
                    ),
                );
            }
            [v[0], v[1]]
        }
        Some(v) => {
            r.problem(
                "tolerance.poisson_ratio",
                Some(format!("{} values", v.len())),
                "must be two numbers [min, max]; fix: e.g. [0.48, 0.49]",
            );
            d.poisson_ratio
        }
        None => d.poisson_ratio,
    };
    ToleranceSpec {
        form_correlation,
        scallop,
        position,
        shrinkage,
        refractive_index,
        poisson_ratio,
        hole_diameter,
        sheet_thickness,
        registration,
        registration_rotation,
        measured_shrinkage,
        fiducial_registration,
    }
}

pub(super) fn read_check(
    r: &mut Reader,
    thickness: f64,
    optics_scene: Option<f64>,
    cols: u32,
    strip_lenses: u32,
) -> CheckSpec {
    let s = "check";
    let d = CheckSpec::defaults(optics_scene);
    let kappa_t = r
        .f64_list_or(s, "kappa_t", &d.kappa_t, "the design curvature range, e.g. [0.0125, 0.025, 0.05, 0.085]")
        .unwrap_or_default();
    if kappa_t.is_empty() && !r.problems.iter().any(|p| p.key.starts_with("check.kappa_t")) {
        r.problem("check.kappa_t", Some("[]".into()), "must list at least one curvature; fix: e.g. [0.025, 0.085]");
    }
    for (i, &kt) in kappa_t.iter().enumerate() {
        if let Err(m) = kappa_t_rule(kt) {
            r.problem(&format!("check.kappa_t[{i}]"), Some(shortest(kt)), m);
        } else if kt <= 0.0 {
            r.problem(
                &format!("check.kappa_t[{i}]"),
                Some(shortest(kt)),
                "must be > 0: the criterion compares FOV_sim with FOV_des = wκ, which is 0 when flat and negative when \
                 concave; fix: list convex curvatures such as [0.0125, 0.085]",
            );
        }
    }
    let scene_distance =
        if r.value(s, "scene_distance").is_some() { read_scene_distance(r, s, thickness) } else { d.scene_distance };
    let frac = |r: &mut Reader, key: &str, default: f64, why: &str| -> f64 {
        let v = r.f64_or(s, key, default);
        r.check(s, key, v, (0.0..1.0).contains(&v), format!("must be a fraction in [0, 1) ({why})"));
        v
    };
    let gap = frac(r, "gap", d.gap, "0.1: FOV_sim may fall 10 % short of FOV_des");
    let overlap = r.f64_or(s, "overlap", d.overlap);
    r.check(
        s,
        "overlap",
        overlap,
        (0.0..=10.0).contains(&overlap),
        "must be a fraction in [0, 10] (0.25: FOV_sim may exceed FOV_des by 25 %)",
    );
    let accuracy = r.f64_or(s, "accuracy", default_accuracy(gap, overlap));
    r.check(
        s,
        "accuracy",
        accuracy,
        (ACCURACY_RANGE.0..=ACCURACY_RANGE.1).contains(&accuracy),
        format!(
            "must be in [{}, {}] (fraction of FOV_des the traced margins resolve; default a tenth of the tighter of \
             gap and overlap)",
            ACCURACY_RANGE.0, ACCURACY_RANGE.1
        ),
    );
    let min_yield = r.f64_or(s, "min_yield", d.min_yield);
    r.check(
        s,
        "min_yield",
        min_yield,
        min_yield.is_finite() && min_yield > 0.0 && min_yield < 1.0,
        "must be a fraction in (0, 1) (0.9: nine good arrays in ten)",
    );
    // The edge pair is the outermost two lenses along the bend, traced in the fem-strip's edge lens.
    let edge_fits = cols >= 2 && strip_lenses >= 2;
    let lenses = match r.value(s, "lenses") {
        None if edge_fits => d.lenses.clone(),
        None => vec![LensSite::Centre],
        Some(toml::Value::Array(items)) if !items.is_empty() => {
            let mut out = Vec::new();
            for (i, v) in items.iter().enumerate() {
                match v.as_str() {
                    Some("centre") => out.push(LensSite::Centre),
                    Some("edge") => out.push(LensSite::Edge),
                    _ => r.problem(
                        &format!("check.lenses[{i}]"),
                        Some(Reader::fmt_value(v)),
                        "must be \"centre\" or \"edge\"",
                    ),
                }
            }
            out.dedup();
            if out.contains(&LensSite::Edge) && cols < 2 {
                r.problem(
                    "check.lenses",
                    Some(Reader::fmt_value(&items.clone().into())),
                    format!("\"edge\" needs at least 2 lenses along the bend (array.cols = {cols}); fix: [\"centre\"]"),
                );
            } else if out.contains(&LensSite::Edge) && strip_lenses < 2 {
                r.problem(
                    "check.lenses",
                    Some(Reader::fmt_value(&items.clone().into())),
                    format!("\"edge\" needs mechanics.strip_lenses >= 2 (it is {strip_lenses}); fix: raise mechanics.strip_lenses or [\"centre\"]"),
                );
            }
            out
        }
        Some(v) => {
            r.problem(
                "check.lenses",
                Some(Reader::fmt_value(v)),
                "must be a non-empty list of \"centre\" and \"edge\"; fix: [\"centre\", \"edge\"]",
            );
            d.lenses.clone()
        }
    };
    let seed = r.u64_or(s, "seed", d.seed, 0, "any seed; the check is deterministic for a seed").unwrap_or(d.seed);
    let samples = r.u64_or(s, "samples", d.samples, 10, "Monte Carlo samples per batch").unwrap_or(d.samples);
    let max_samples =
        r.u64_or(s, "max_samples", d.max_samples, 10, "the Monte Carlo's sample cap").unwrap_or(d.max_samples);
    if max_samples < samples {
        r.problem(
            "check.max_samples",
            Some(max_samples.to_string()),
            format!("must be at least check.samples = {samples}; raise check.max_samples"),
        );
    }
    if max_samples > 100_000 {
        r.problem("check.max_samples", Some(max_samples.to_string()), "must be at most 100000");
    }
    CheckSpec { kappa_t, scene_distance, gap, overlap, accuracy, min_yield, lenses, seed, samples, max_samples }
}
