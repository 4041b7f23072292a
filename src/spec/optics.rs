//! `[optics]`: how `lensmold trace` samples the optics. Each key has a `lensmold trace` flag that
//! overrides it; the rules live here once and are used for both (a flag's message names the flag).
//!
//! The defaults are the optics module's own ([`DEFAULT_KAPPA_T`], [`FovOptions::default`],
//! [`FrontModel::default`]), so the spec, the CLI and the library agree by construction.

use serde::Serialize;

use super::read::Reader;
use crate::mechanics::{check_kappa_t, KAPPA_T_RULE};
use crate::num::shortest;
use crate::optics::ladder::DEFAULT_FOV_BUDGET_DEG;
use crate::optics::psf::FovOptions;
use crate::optics::sweep::DEFAULT_KAPPA_T;
use crate::optics::FrontModel;

/// `[optics]` as validated.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OpticsSpec {
    /// Normalized curvatures κT of the sweep, each `> -0.5`.
    pub kappa_t: Vec<f64>,
    /// Scene distance from the base (mm); `None` is infinity (plane waves). Serialized as `null`.
    pub scene_distance: Option<f64>,
    /// Energy fraction inside `FOV_sim`, in (0, 1).
    pub fov_energy: f64,
    /// Target relative accuracy of `FOV_sim`, in (0, 1).
    pub rel_tol: f64,
    /// Front surface of the deformed lens: `exact` or `fitted-sphere`.
    #[serde(serialize_with = "front_name")]
    pub front: FrontModel,
    /// Seed of the jittered ray sampling (results are deterministic for a seed).
    pub seed: u64,
    /// Ray budget of one `FOV_sim` (support search and all levels); exceeding it is an error.
    pub max_rays: u64,
    /// Weight detected rays by their Fresnel transmittance (unpolarized); off: unit transmission.
    pub fresnel: bool,
    /// Accuracy budget of `FOV_sim` (degrees): the front and the ray sampling are chosen per κT to fit
    /// it (`optics::ladder`). `None` (`"none"`, or `front`/`rel_tol` set without it): use `front` and
    /// `rel_tol` as given.
    pub fov_budget: Option<f64>,
}

impl Default for OpticsSpec {
    fn default() -> Self {
        let f = FovOptions::default();
        Self {
            kappa_t: DEFAULT_KAPPA_T.to_vec(),
            scene_distance: None,
            fov_energy: f.energy,
            rel_tol: f.rel_tol,
            front: FrontModel::default(),
            seed: f.seed,
            max_rays: f.max_rays,
            fresnel: false,
            fov_budget: Some(DEFAULT_FOV_BUDGET_DEG),
        }
    }
}

/// `build.json` names the front as the CLI and reports do (the optics enum derives no serde).
fn front_name<S: serde::Serializer>(front: &FrontModel, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(front.name())
}

/// Rule for one κT: eq 7's domain, the mechanics' own rule ([`check_kappa_t`]). `Err` is its message
/// with the fix.
pub fn kappa_t_rule(kt: f64) -> Result<(), String> {
    check_kappa_t(kt).map_err(|_| format!("{KAPPA_T_RULE}; fix: use values such as [0, 0.05, 0.085]"))
}

/// Smallest finite scene distance (mm from the base): twice the lens thickness, because the apex of
/// a bent lens rises up to `2T` (eq 7 at κT → −0.5) and the sources must lie above every traced front.
pub fn min_scene_distance(thickness: f64) -> f64 {
    2.0 * thickness
}

/// Rule for a finite scene distance `z` (mm from the base) for lenses of thickness `thickness`.
pub fn scene_distance_rule(z: f64, thickness: f64) -> Result<(), String> {
    let min = if thickness.is_finite() && thickness > 0.0 { min_scene_distance(thickness) } else { 0.0 };
    if z.is_finite() && z > min {
        Ok(())
    } else {
        Err(format!(
            "must be a distance in mm from the base greater than {} (2 x array.thickness: a bent lens's apex rises up to \
             that and the scene must lie above it), or \"infinity\"; fix: e.g. 200, or \"infinity\" for plane waves",
            shortest(min)
        ))
    }
}

/// Rule for the energy fraction of `FOV_sim`.
pub fn fov_energy_rule(v: f64) -> Result<(), String> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err("must be in (0, 1): the fraction of the PSF energy inside FOV_sim; fix: use 0.85, the paper's choice"
            .into())
    }
}

/// Rule for the target relative accuracy of `FOV_sim`.
pub fn rel_tol_rule(v: f64) -> Result<(), String> {
    if v > 0.0 && v < 1.0 {
        Ok(())
    } else {
        Err("must be in (0, 1): the target relative accuracy of FOV_sim; fix: use 1e-3 (3e-3 costs about a third)"
            .into())
    }
}

/// Rule for the accuracy budget of `FOV_sim` (degrees).
pub fn fov_budget_rule(v: f64) -> Result<(), String> {
    if v.is_finite() && v > 0.0 && v < 10.0 {
        Ok(())
    } else {
        Err(format!(
            "must be an accuracy in degrees of FOV_sim in (0, 10), or \"none\" to use optics.front and optics.rel_tol as \
             given; fix: use {DEFAULT_FOV_BUDGET_DEG} (7 % of FOV_des at κT 0.085), 0.3 for a quick look"
        ))
    }
}

/// Read and validate `[optics]`, recording every problem; `thickness` is `array.thickness` (NaN if
/// it was invalid, then only `> 0` is required of the scene distance).
pub(super) fn read(r: &mut Reader, thickness: f64) -> OpticsSpec {
    let s = "optics";
    let d = OpticsSpec::default();
    let check = |r: &mut Reader, key: &str, value: f64, rule: Result<(), String>| {
        if let Err(m) = rule {
            r.check(s, key, value, false, m);
        }
    };

    let kappa_t =
        r.f64_list_or(s, "kappa_t", &d.kappa_t, "normalized curvatures, e.g. [0, 0.05, 0.085]").unwrap_or_default();
    if r.value(s, "kappa_t").is_some()
        && kappa_t.is_empty()
        && !r.problems.iter().any(|p| p.key.starts_with("optics.kappa_t"))
    {
        r.problem(
            "optics.kappa_t",
            Some("[]".into()),
            "must list at least one curvature; fix: e.g. [0, 0.085], or remove the key for the default grid",
        );
    }
    for (i, &kt) in kappa_t.iter().enumerate() {
        if let Err(m) = kappa_t_rule(kt) {
            r.problem(&format!("optics.kappa_t[{i}]"), Some(shortest(kt)), m);
        }
    }

    let scene_distance = read_scene_distance(r, s, thickness);

    let fov_energy = r.f64_or(s, "fov_energy", d.fov_energy);
    check(r, "fov_energy", fov_energy, fov_energy_rule(fov_energy));
    let rel_tol = r.f64_or(s, "rel_tol", d.rel_tol);
    check(r, "rel_tol", rel_tol, rel_tol_rule(rel_tol));
    let front_message = format!(
        "must be {:?} (the deformation model's mapped surface) or {:?} (its fitted sphere, ~10x faster)",
        FrontModel::Exact.name(),
        FrontModel::FittedSphere.name()
    );
    let front = r.keyword_or(s, "front", d.front, &front_message);
    let seed = r.u64_or(s, "seed", d.seed, 0, "any seed; results are deterministic for a seed").unwrap_or(d.seed);
    let max_rays = r
        .u64_or(s, "max_rays", d.max_rays, 1, "the ray budget of one FOV_sim, support search and all levels")
        .unwrap_or(d.max_rays);
    let fresnel = r.bool_or(s, "fresnel", d.fresnel);
    // An explicit front or rel_tol is a request for that method: it turns the chooser off unless a
    // budget is given too (then the budget wins and they are ignored for the main trace).
    let explicit = r.value(s, "front").is_some() || r.value(s, "rel_tol").is_some();
    let fov_budget = match r.value(s, "fov_budget") {
        None if explicit => None,
        None => d.fov_budget,
        Some(toml::Value::String(w)) if w == "none" => None,
        Some(v @ toml::Value::String(_)) => {
            let m = fov_budget_rule(f64::NAN).unwrap_err();
            r.problem("optics.fov_budget", Some(Reader::fmt_value(v)), m);
            None
        }
        Some(_) => {
            let b = r.f64_or(s, "fov_budget", f64::NAN);
            check(r, "fov_budget", b, fov_budget_rule(b));
            Some(b)
        }
    };
    OpticsSpec { kappa_t, scene_distance, fov_energy, rel_tol, front, seed, max_rays, fresnel, fov_budget }
}

/// A `scene_distance` key of `section`: a number of mm by [`scene_distance_rule`], or `"infinity"`
/// (`None`); shared by `[optics]` and `[check]`.
pub(super) fn read_scene_distance(r: &mut Reader, section: &str, thickness: f64) -> Option<f64> {
    let key = format!("{section}.scene_distance");
    match r.value(section, "scene_distance") {
        None => None,
        Some(toml::Value::String(w)) if w == "infinity" => None,
        Some(v @ toml::Value::String(_)) => {
            let m = scene_distance_rule(f64::NAN, thickness).unwrap_err();
            r.problem(&key, Some(Reader::fmt_value(v)), format!("{m} (the only word accepted is \"infinity\")"));
            None
        }
        Some(_) => {
            let z = r.f64_or(section, "scene_distance", f64::NAN);
            if let Err(m) = scene_distance_rule(z, thickness) {
                r.check(section, "scene_distance", z, false, m);
            }
            Some(z)
        }
    }
}
