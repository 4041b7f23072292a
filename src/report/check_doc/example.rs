//! The one example report the check's documents are tested on: this module's unit tests read its
//! numbers back from `check.md`, `tests/it/check_doc.rs` screenshots its `check.html` in Chromium.
//! Plausible, not physics: a passing report, gap 0.05, overlap 0.3; the edge lens limits at κT 0.5 on
//! the overlap side (ratio 1.279 against ≤ 1.3: margin +0.021).

use super::RENDER_PNG;
use crate::optics::FrontModel;
use crate::report::check::*;
use crate::report::render::ContrastRow;

/// The example report.
pub fn report() -> CheckReport {
    let k = vec![0.1, 0.2, 0.3, 0.4, 0.5];
    let des: Vec<f64> = k.iter().map(|k| 57.3 * k).collect();
    let lens = |name: &str, ratio: [f64; 5]| {
        let margin: Vec<f64> = ratio.iter().map(|r| (r - 0.95).min(1.3 - r)).collect();
        let (i, worst) =
            margin.iter().enumerate().fold((0, f64::INFINITY), |b, (i, &m)| if m < b.1 { (i, m) } else { b });
        LensRow {
            lens: name.into(),
            fov_sim_deg: des.iter().zip(ratio).map(|(d, r)| d * r).collect(),
            ratio_low: ratio.to_vec(),
            ratio_high: ratio.to_vec(),
            margin,
            worst_margin: worst,
            limiting_kappa_t: k[i],
            pass: worst >= 0.0,
            margin_error: vec![0.004; 5],
            refined: vec![false; 5],
        }
    };
    let sens = |p: &str, b: f64, lo: f64, hi: f64| SensitivityRow {
        parameter: p.into(),
        unit: "mm".into(),
        bound: b,
        delta_margin_low: lo,
        delta_margin_high: hi,
        distribution: "uniform".into(),
    };
    let band = |lens: &str, hi: [f64; 5]| BandRow {
        lens: lens.into(),
        kappa_t: k.clone(),
        fov_lo_deg: des.iter().zip(hi).map(|(d, h)| d * (h - 0.08)).collect(),
        fov_hi_deg: des.iter().zip(hi).map(|(d, h)| d * h).collect(),
    };
    CheckReport {
        spec_name: "sims2016".into(),
        verdict: Verdict::Pass,
        seed: 7,
        criterion: CriterionRow {
            scene_distance_mm: Some(500.0),
            kappa_t: k.clone(),
            gap: 0.05,
            overlap: 0.3,
            min_yield: 0.9,
            fov_energy: 0.85,
            lenses: vec!["centre".into(), "edge".into()],
            accuracy: 0.01,
        },
        design: DesignRow {
            pass: true,
            kappa_t: k.clone(),
            fov_des_deg: des.clone(),
            fov_fix_deg: 12.5,
            lenses: vec![lens("centre", [1.10, 1.12, 1.15, 1.18, 1.20]), lens("edge", [1.05, 1.10, 1.17, 1.24, 1.279])],
            limiting_lens: "edge".into(),
            scene_scan: vec![
                SceneRow { distance_mm: Some(100.0), margin_centre: Some(-0.1), margin_edge: Some(-0.2), pass: false },
                SceneRow { distance_mm: Some(500.0), margin_centre: Some(0.1), margin_edge: Some(0.021), pass: true },
                SceneRow { distance_mm: None, margin_centre: Some(0.12), margin_edge: None, pass: true },
            ],
            adapts_mm: vec![[300.0, f64::INFINITY]],
            // A 7-lens strip, every boundary passing: the outermost one at the edge pair's margins, the
            // middle one at the centre pair's.
            pairs: (0..3)
                .flat_map(|b| {
                    let k = k.clone();
                    (0..5).map(move |i| {
                        let m = [
                            [0.05, 0.10, 0.13, 0.06, 0.021],
                            [0.08, 0.12, 0.14, 0.09, 0.06],
                            [0.1, 0.13, 0.15, 0.12, 0.1],
                        ][b][i];
                        PairRow {
                            columns: [b + 1, b + 2],
                            kappa_t: k[i],
                            ratio: 1.3 - m,
                            margin: m,
                            margin_error: 0.004,
                            refined: false,
                            traced: b < 2,
                        }
                    })
                })
                .collect(),
            adapting: AdaptingRow {
                lenses: 7,
                per_kappa_t: k
                    .iter()
                    .map(|&kt| AdaptingAt { kappa_t: kt, columns: vec![[1, 7]], fraction: 1.0 })
                    .collect(),
                columns: vec![[1, 7]],
                fraction: 1.0,
            },
        },
        tolerance: ToleranceRow {
            pass: true,
            status: Verdict::Pass,
            samples: 400,
            passed: 384,
            yield_: 0.96,
            yield_ci95: [0.9366, 0.9751],
            min_yield: 0.9,
            machined_max_mm: 0.0093,
            form_zone_mm: 0.0407,
            machined_exceeds_tolerance: false,
            margins: (0..400).map(|i| 0.05 - 0.0002 * (i as f64)).collect(),
            worst_case: WorstCaseRow {
                margin_predicted: -0.031,
                margin_traced: -0.027,
                deviations: vec![DeviationValue { parameter: "aperture.hole_diameter".into(), value: 0.02 }],
            },
            compensated: CompensatedRow {
                samples: 400,
                passed: 398,
                yield_: 0.995,
                yield_ci95: [0.982, 0.9986],
                compensators: vec!["sheet cut to the measured shrinkage".into()],
            },
            // Apart from each other in places, so each band shows alone somewhere (the screenshot
            // test looks for the centre lens's band colour on its own).
            band: vec![band("centre", [1.00, 1.02, 1.04, 1.06, 1.08]), band("edge", [1.10, 1.15, 1.21, 1.27, 1.3])],
        },
        sensitivity: vec![
            sens("aperture.hole_diameter", 0.02, -0.018, 0.015),
            sens("material.refractive_index", 0.003, 0.009, -0.01),
            sens("shrinkage", 0.002, -0.004, 0.003),
            sens("position", 0.01, -0.001, -0.001),
        ],
        top_deviations: vec!["aperture.hole_diameter".into(), "material.refractive_index".into(), "shrinkage".into()],
        mesh_trace: Some(MeshTraceRow {
            kappa_t: 0.3,
            fov_sim_exact_deg: 19.77,
            fov_sim_mesh_deg: 19.781,
            bound_deg: 0.02,
        }),
        machined: Vec::new(),
        shortcuts: vec![ShortcutRow {
            name: "two-stop model".into(),
            replaces: "exact-front trace".into(),
            error: 0.004,
            unit: "margin".into(),
            measured_on: 24,
            redone: 3,
        }],
        methods: vec![MethodRow {
            lens: "interior".into(),
            kappa_t: 0.3,
            front: FrontModel::FittedSphere,
            corrected: true,
            correction_deg: [-0.01, 0.02],
            front_error: 0.002,
            machined_error: 0.0,
            rel_tol: 2.5e-3,
            why: "fitted-sphere corrected".into(),
        }],
        psf: PsfCompareRow {
            site: "edge".into(),
            lens: "edge-outer".into(),
            kappa_t: 0.5,
            angle_deg: (0..41).map(|i| -20.0 + i as f64).collect(),
            nominal: (0..41).map(|i| (-((i as f64 - 20.0) / 6.0).powi(2)).exp()).collect(),
            worst: (0..41).map(|i| 0.8 * (-((i as f64 - 21.0) / 7.0).powi(2)).exp()).collect(),
        },
        render: Some(CheckRenderRow {
            kappa_t: 0.5,
            scene_distance_mm: Some(120.0),
            unit: "mm".into(),
            frequencies: [0.0125, 0.0625],
            nyquist: 0.05,
            nominal: RenderedDesign { adaptive: capture(0.004, 0.3), rigid: capture(0.31, 0.7) },
            worst_sample: WorstSampleRender {
                index: 7,
                margin: -0.02,
                adaptive: capture(0.006, 0.35),
                rigid: capture(0.33, 0.72),
            },
            rays: 1000,
            column_lens: ["edge-outer", "edge-inner", "interior", "edge-inner", "edge-outer"]
                .map(String::from)
                .to_vec(),
            png: RENDER_PNG.into(),
        }),
        timings_ms: vec![("trace".into(), 1234)],
        cpu_ms: vec![("trace".into(), Some(2300))],
    }
}

fn capture(aliasing: f64, high: f64) -> CaptureRow {
    let row = |frequency, kept| ContrastRow { frequency, kept, appears_at: Some(frequency) };
    CaptureRow { aliasing, contrast: vec![row(0.0125, 0.97), row(0.0625, high)] }
}
