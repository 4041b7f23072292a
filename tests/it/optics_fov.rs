//! The tracer against the two-stop model where that model is exact, and the finite scene distance.
//!
//! `optics::stops` with paraxial rays is the exact first-order radiometry of a cell and its hole:
//! for a small cell (`w ≪ R`) the aberrations it ignores are far below the sampling noise, so the
//! traced PSF of light entering the centre lens (power − cross-talk) must match it point by point and
//! in its 85 % width. The expected values come from the model's closed-form geometry (disks in the
//! pupil), which shares no code with the tracer.

use lensmold::geometry::cell::LensCell;
use lensmold::mechanics::analytic::Analytic;
use lensmold::mechanics::DeformationModel;
use lensmold::optics::psf::{self, equal_tail, ScanAxis, Scene};
use lensmold::optics::stops::{Rays, StopModel};
use lensmold::optics::{Aperture, FrontModel, LensSystem};

const ETA: f64 = 1.41;

struct Case {
    name: &'static str,
    sys: LensSystem,
    model: StopModel,
    aberrated: StopModel,
}

fn flat_case(name: &'static str, w: f64, r: f64) -> Case {
    let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
    let cell = LensCell::new(w, r, 23.0).unwrap();
    Case {
        name,
        sys: LensSystem::flat(cell, ETA, ap, 1).unwrap(),
        model: StopModel::new(w, ETA, &ap, 0.0, 23.0, r, Rays::Paraxial).unwrap(),
        aberrated: StopModel::new(w, ETA, &ap, 0.0, 23.0, r, Rays::Isoplanatic).unwrap(),
    }
}

fn bent_case(name: &'static str, w: f64, r: f64, kappa_t: f64) -> Case {
    let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
    let cell = LensCell::new(w, r, 23.0).unwrap();
    let d = Analytic.deform(&cell, kappa_t / 23.0).unwrap();
    Case {
        name,
        sys: LensSystem::deformed(cell, ETA, ap, &d, FrontModel::FittedSphere, 1).unwrap(),
        model: StopModel::deformed(w, ETA, &ap, &d, Rays::Paraxial).unwrap(),
        aberrated: StopModel::deformed(w, ETA, &ap, &d, Rays::Isoplanatic).unwrap(),
    }
}

/// Traced centre-lens PSF (power − cross-talk) and the two models' PSFs on a grid over the model's
/// support, and the three 85 % widths.
struct Compared {
    l1: f64,
    l1_aberrated: f64,
    width_traced: f64,
    width_model: f64,
    width_aberrated: f64,
}

fn compare(c: &Case, scene: Scene) -> Compared {
    let half = c.model.support(scene);
    let coords: Vec<f64> = (0..161).map(|i| -half + 2.0 * half * i as f64 / 160.0).collect();
    let traced = psf::scan(&c.sys, scene, ScanAxis::Bending, &coords, 192, 11);
    let centre: Vec<f64> = traced.power.iter().zip(&traced.crosstalk).map(|(p, x)| p - x).collect();
    let model = c.model.psf(scene, &coords, 1e-9);
    let aberr = c.aberrated.psf(scene, &coords, 1e-9);
    let l1 = |p: &[f64]| p.iter().zip(&model).map(|(a, b)| (a - b).abs()).sum::<f64>() / model.iter().sum::<f64>();
    let width = |p: &[f64]| {
        let (a, b) = equal_tail(&coords, p, 0.85).unwrap();
        b - a
    };
    let r = Compared {
        l1: l1(&centre),
        l1_aberrated: l1(&aberr),
        width_traced: width(&centre),
        width_model: width(&model),
        width_aberrated: width(&aberr),
    };
    eprintln!(
        "{} ({scene:?}): L1 |Δ|/∫P traced {:.2e} (isoplanatic {:.2e}); width traced {:.6} model {:.6} ({:+.2e}), isoplanatic {:+.2e}",
        c.name,
        r.l1,
        r.l1_aberrated,
        r.width_traced,
        r.width_model,
        r.width_traced / r.width_model - 1.0,
        r.width_aberrated / r.width_model - 1.0
    );
    r
}

/// Tolerances for a 0.7 mm cell under R = 6–7.5 (w/R ≤ 0.12). The model ignores aberrations, which
/// scale like (w/R)²: at w = 1 the traced widths differ from it by up to 2.5e-3, at w = 0.7 by up to
/// 1e-3 (the isoplanatic model attributes about half of that to spherical aberration, the rest is
/// field-dependent); the stratified 192² sampling adds ~3e-4. Bounds: 2e-3 on the width, 3e-3 on the
/// L1 distance of the PSFs (a 1 % error in a stop's first-order coefficient moves both by ≳ 5e-3).
const WIDTH_TOL: f64 = 2e-3;
const L1_TOL: f64 = 3e-3;

#[test]
fn small_cell_psf_matches_the_paraxial_two_stop_model() {
    // Focused flat (the detector at the paraxial focus: the detector stop is a near-jump and the base
    // stop vignettes the edges), defocused flat (both stop disks move through the pupil), and bent.
    for c in [
        flat_case("flat, focused", 0.7, 7.5),
        flat_case("flat, defocused", 0.7, 6.0),
        bent_case("κT 0.085", 0.7, 7.5, 0.085),
    ] {
        let r = compare(&c, Scene::Infinite);
        assert!((r.width_traced / r.width_model - 1.0).abs() < WIDTH_TOL, "{}: width", c.name);
        assert!(r.l1 < L1_TOL, "{}: L1 {}", c.name, r.l1);
    }
}

#[test]
fn finite_scene_flat_lens_arc_width_and_eq1_angle() {
    // Flat sheet, scene at z: the PSF lives in scene arc s; its width grows with z (a constant angle
    // seen from the lens) and the angle from o (eq 1) is 0. The arc width must match the model.
    let c = flat_case("flat, focused", 0.7, 7.5);
    let mut widths = Vec::new();
    for z in [200.0, 1000.0] {
        let r = compare(&c, Scene::Finite(z));
        assert!((r.width_traced / r.width_model - 1.0).abs() < WIDTH_TOL, "z {z}: width");
        assert!(r.l1 < L1_TOL, "z {z}: L1 {}", r.l1);
        widths.push(r.width_traced);
    }
    // Arc width ∝ (z − T') for a lens focused at infinity: the detector term dL/B_d dominates.
    let ratio = widths[1] / widths[0];
    assert!((ratio - 977.0 / 177.0).abs() < 0.05 * ratio, "{ratio}");
    // The whole FOV_sim path at a finite distance: eq 1 gives 0 from o, and the centre-lens part of
    // the PSF it chose (its own support and levels) has the model's arc width. (FOV_sim itself is wider
    // here: a 0.7 mm cell's neighbours send light into the centre hole.)
    let sim =
        psf::fov_sim(&c.sys, &psf::FovOptions { rel_tol: 1e-2, scene: Scene::Finite(200.0), ..Default::default() })
            .unwrap();
    assert_eq!(sim.angle, 0.0);
    assert!(sim.width > 0.0);
    let centre: Vec<f64> = sim.psf.power.iter().zip(&sim.psf.crosstalk).map(|(p, x)| p - x).collect();
    let (a, b) = equal_tail(&sim.psf.coords, &centre, 0.85).unwrap();
    let m = c.model.fov(Scene::Finite(200.0), 0.85, 1601, 1e-9).unwrap();
    eprintln!("FOV_sim path at z 200: centre width {} mm, model {} mm, FOV_sim {} mm", b - a, m.width, sim.width);
    assert!(((b - a) / m.width - 1.0).abs() < 1e-2 + WIDTH_TOL, "{} vs {}", b - a, m.width);
}

#[test]
fn finite_scene_converges_to_infinity_at_the_model_rate() {
    // Bent small cell: the angle from o at distance z approaches the plane-wave angle from below,
    // e(z) = angle(z) − angle(∞) ∝ 1/z (the source vergence 1/(z − T') adds B_d/(z − T') to A_d). The
    // traced e(z) must follow the model's within the width tolerance of both terms.
    let c = bent_case("κT 0.085", 0.7, 7.5, 0.085);
    let kappa = 0.085 / 23.0;
    let angle = |w: f64, scene: Scene| match scene {
        Scene::Infinite => w,
        Scene::Finite(z) => lensmold::optics::closed::eq1_fov(w, z, kappa),
    };
    let inf = compare(&c, Scene::Infinite);
    let (t_inf, m_inf) = (inf.width_traced, inf.width_model);
    for z in [500.0, 2000.0] {
        let r = compare(&c, Scene::Finite(z));
        let (et, em) =
            (angle(r.width_traced, Scene::Finite(z)) - t_inf, angle(r.width_model, Scene::Finite(z)) - m_inf);
        eprintln!("z {z}: e traced {et:.4e} rad, model {em:.4e} rad ({:+.2e} of FOV(∞))", em / m_inf);
        assert!(em < 0.0, "approach from below");
        assert!((et - em).abs() < 2.0 * WIDTH_TOL * m_inf, "z {z}: e traced {et} vs model {em}");
    }
}

#[test]
fn fov_gap_study_finds_where_fov_sim_meets_fov_des() {
    // A reduced study (three model κT, one aperture, two traced points): the model's z* — the scene
    // distance at which its FOV from o equals FOV_des = wκ — is where the tracer's FOV_sim meets
    // FOV_des too (within 5 %), while at infinity FOV_sim is more than twice FOV_des. The report and
    // its plots render from it.
    use lensmold::optics::gap::{study, GapConfig};
    use lensmold::report::gap::GapReport;
    let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
    let ap = Aperture::new(2.0, 0.5, 1.0).unwrap();
    let fov = psf::FovOptions { rel_tol: 3e-2, ..Default::default() };
    let mut cfg = GapConfig::new(cell, ETA, ap, FrontModel::FittedSphere, fov);
    cfg.traced_kappa_t = vec![0.085];
    cfg.traced_distances = vec![];
    cfg.model_kappa_t = vec![0.0, 0.0425, 0.085];
    cfg.model_distances = vec![];
    cfg.holes = vec![0.5];
    cfg.sheets = vec![2.0];
    cfg.trace_best = false;
    let mut messages = 0;
    let s = study(&cfg, &Analytic, |_| messages += 1).unwrap();
    let z = s.z_design.expect("z* exists for the prototype");
    assert_eq!(messages, lensmold::optics::gap::study_steps(&cfg), "the progress count is the study's");
    assert!(z > 50.0 && z < 500.0, "{z}");
    let des: f64 = 7.0 * 0.085 / 23.0;
    let at = |d: Option<f64>| s.traced.iter().find(|p| p.distance == d).unwrap();
    let (near, inf) = (at(Some(z)), at(None));
    eprintln!(
        "z* {z} mm: FOV_sim {:.4}° (model {:.4}°), at infinity {:.4}°, FOV_des {:.4}°",
        near.fov_sim.to_degrees(),
        near.isoplanatic.to_degrees(),
        inf.fov_sim.to_degrees(),
        des.to_degrees()
    );
    assert!((near.fov_sim / des - 1.0).abs() < 0.05);
    assert!(inf.fov_sim > 2.0 * des);
    // The isoplanatic model follows the tracer within 5 % at both distances.
    for p in [near, inf] {
        assert!((p.isoplanatic / p.fov_sim - 1.0).abs() < 0.05, "{p:?}");
    }
    let r = GapReport::new("t", &cfg, &s);
    for plot in [r.scene_plot(), r.model_plot(), r.aperture_plot()] {
        let [svg, json] = plot.files("p.svg", "p.json");
        assert!(String::from_utf8(svg.bytes).unwrap().starts_with("<svg"));
        let data: serde_json::Value = serde_json::from_slice(&json.bytes).unwrap();
        assert_eq!(data["series"].as_array().unwrap().len(), plot.series.len());
    }
    let v: serde_json::Value = serde_json::from_slice(&serde_json::to_vec(&r).unwrap()).unwrap();
    assert_eq!(
        (v["front"].as_str(), v["rel_tol"].as_f64(), v["fov_energy"].as_f64()),
        (Some("fitted-sphere"), Some(3e-2), Some(0.85))
    );
    let table = r.table();
    assert!(table.starts_with("lensmold trace --study fov-gap: t (model analytic, fitted-sphere front"), "{table}");
    assert!(table.contains("1. scene distance") && table.contains("3. aperture scan"), "{table}");
    assert_eq!(v["z_design_mm"], z);
    assert_eq!(v["apertures"].as_array().unwrap().len(), 1);
}

/// `fov_sim_within` on a borrowed support: on the system's own support it is `fov_sim` without the
/// search (same levels, same rays, the same width to the bit); on a support that cuts the PSF (one
/// narrow run about the main lobe's centre) its run ends are lit, and it must search afresh and give
/// `fov_sim`'s answer, not the truncated one.
#[test]
fn a_borrowed_support_is_used_only_while_its_ends_stay_dark() {
    let c = bent_case("bent", 7.0, 7.5, 0.05);
    let opts = psf::FovOptions { rel_tol: 5e-3, ..Default::default() };
    let own = psf::support(&c.sys, &opts).unwrap();
    let full = psf::fov_sim(&c.sys, &opts).unwrap();
    let within = psf::fov_sim_within(&c.sys, &opts, &own, &[]).unwrap();
    assert_eq!((within.lo, within.hi, within.level), (full.lo, full.hi, full.level));
    assert_eq!(within.rays_total + own.2, full.rays_total, "the search's rays are not counted twice");
    let mid = 0.5 * (full.lo + full.hi);
    let cut = (vec![(mid - 0.1 * full.width, mid + 0.1 * full.width)], own.1, 0);
    let refound = psf::fov_sim_within(&c.sys, &opts, &cut, &[]).unwrap();
    assert_eq!((refound.lo, refound.hi), (full.lo, full.hi), "a cut support was trusted");
}
