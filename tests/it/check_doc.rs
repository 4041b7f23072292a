//! `check.html` in a real browser: headless Chromium (Debian's `chromium`, installed by `tests/run`)
//! renders the page written from a `CheckReport` made here, and `tests/interop/check_html_shot.py`
//! measures the screenshot with Pillow. Each plot carries a colour no other plot uses (the centre
//! lens's Monte Carlo band, the histogram bars, the nominal PSF's fill, the tornado bars), so the
//! pixels tell that every plot was drawn, and where. The report's values are plausible, not physics:
//! this is about rendering. The same check run on a page with two plots broken must fail on exactly
//! those two, or it would prove nothing.

use lensmold::optics::FrontModel;
use lensmold::report::check::*;
use lensmold::report::check_doc::{colour, html};
use lensmold::report::plot::FILL_OPACITY;
use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::run_python_check;

/// Tall enough for the whole page at 1400 px wide (with this report it ends near 4 900 px).
const WINDOW: (u32, u32) = (1400, 6000);

/// The plots' identifying colours, in page order, each with the opacity it is drawn at and the fewest
/// pixels that count as drawn. Chromium 156 drew, with this report: the centre band alone 7 141 px,
/// histogram bars 50 539, the PSF fill 30 457, tornado bars 7 306 and 6 591; the minimums are a
/// third of those or less, and above what a legend swatch (24 x 12 = 288 px) shows on its own (the
/// broken band below leaves 318).
const PLOT_COLOURS: [(&str, &str, f64, u64); 5] = [
    ("fov band", colour::CENTRE, FILL_OPACITY, 2000),
    ("margin histogram", colour::HISTOGRAM, 1.0, 10_000),
    ("psf fill", colour::PSF_NOMINAL, FILL_OPACITY, 8000),
    ("tornado low", colour::TORNADO_LOW, 1.0, 2000),
    ("tornado high", colour::TORNADO_HIGH, 1.0, 2000),
];

/// A deterministic stand-in for normal draws (Box–Muller on a Weyl sequence): a histogram with a shape.
fn normalish(i: usize) -> f64 {
    let u1 = ((i as f64 + 0.5) * 0.618_033_988_749_895).fract();
    let u2 = ((i as f64 + 0.5) * 0.414_213_562_373_095).fract();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn report() -> CheckReport {
    let k: Vec<f64> = (0..7).map(|i| 0.05 + 0.075 * i as f64).collect();
    let des: Vec<f64> = k.iter().map(|k| 48.0 * k).collect();
    let (gap, overlap) = (0.05, 0.25);
    let lens = |name: &str, ratio: &dyn Fn(f64) -> f64| {
        let r: Vec<f64> = k.iter().map(|&k| ratio(k)).collect();
        let margin: Vec<f64> = r.iter().map(|r| (r - (1.0 - gap)).min(1.0 + overlap - r)).collect();
        let i = (0..margin.len()).min_by(|&a, &b| margin[a].total_cmp(&margin[b])).unwrap();
        LensRow {
            lens: name.into(),
            fov_sim_deg: des.iter().zip(&r).map(|(d, r)| d * r).collect(),
            ratio_low: r.clone(),
            ratio_high: r,
            worst_margin: margin[i],
            limiting_kappa_t: k[i],
            pass: margin[i] >= 0.0,
            margin_error: vec![0.004; k.len()],
            refined: vec![false; k.len()],
            margin,
        }
    };
    let centre = lens("centre", &|k| 1.08 + 0.1 * k);
    let edge = lens("edge", &|k| 1.02 + 0.35 * k);
    let parameters = [
        ("mold.cavity_form", "mm", 0.05),
        ("aperture.hole_diameter", "mm", 0.02),
        ("material.refractive_index", "", 0.003),
        ("material.shrinkage", "", 0.002),
        ("registration.rotation", "deg", 0.2),
        ("registration.x", "mm", 0.05),
        ("registration.y", "mm", 0.05),
        ("aperture.sheet_thickness", "mm", 0.01),
        ("mold.dimple_position", "mm", 0.01),
        ("material.poisson_ratio", "", 0.005),
        ("mold.scallop", "mm", 0.002),
    ];
    let sensitivity: Vec<SensitivityRow> = parameters
        .iter()
        .enumerate()
        .map(|(i, &(p, unit, bound))| {
            let size = 0.03 / (1.0 + i as f64);
            SensitivityRow {
                parameter: p.into(),
                unit: unit.into(),
                bound,
                delta_margin_low: if i % 3 == 1 { 0.6 * size } else { -size },
                delta_margin_high: if i % 3 == 1 { -size } else { 0.7 * size },
                distribution: if i % 2 == 0 { "truncated normal" } else { "uniform" }.into(),
            }
        })
        .collect();
    let margins: Vec<f64> = (0..600).map(|i| 0.02 + 0.015 * normalish(i)).collect();
    let passed = margins.iter().filter(|m| **m >= 0.0).count();
    let band = |row: &LensRow, lo: f64, hi: f64| BandRow {
        lens: row.lens.clone(),
        kappa_t: k.clone(),
        fov_lo_deg: row.fov_sim_deg.iter().map(|f| f * lo).collect(),
        fov_hi_deg: row.fov_sim_deg.iter().map(|f| f * hi).collect(),
    };
    let angles: Vec<f64> = (0..121).map(|i| -15.0 + 0.25 * i as f64).collect();
    let gauss = |a: f64, x: f64, s: f64| a * (-(x / s).powi(2)).exp();
    CheckReport {
        spec_name: "render-test".into(),
        verdict: Verdict::Pass,
        seed: 2016,
        criterion: CriterionRow {
            scene_distance_mm: Some(400.0),
            kappa_t: k.clone(),
            gap,
            overlap,
            min_yield: 0.8,
            fov_energy: 0.85,
            lenses: vec!["centre".into(), "edge".into()],
            accuracy: 0.02,
        },
        design: DesignRow {
            pass: true,
            kappa_t: k.clone(),
            fov_des_deg: des.clone(),
            fov_fix_deg: 9.0,
            limiting_lens: "edge".into(),
            scene_scan: [100.0, 200.0, 400.0, 800.0, 1600.0]
                .iter()
                .map(|&d| SceneRow {
                    distance_mm: Some(d),
                    margin_centre: Some(0.1 - 15.0 / d),
                    margin_edge: Some(0.05 - 15.0 / d),
                    pass: 0.05 - 15.0 / d >= 0.0,
                })
                .chain(std::iter::once(SceneRow {
                    distance_mm: None,
                    margin_centre: Some(0.1),
                    margin_edge: Some(0.05),
                    pass: true,
                }))
                .collect(),
            adapts_mm: vec![[300.0, f64::INFINITY]],
            lenses: vec![centre.clone(), edge.clone()],
        },
        tolerance: ToleranceRow {
            pass: true,
            status: Verdict::Pass,
            samples: margins.len(),
            passed,
            yield_: passed as f64 / margins.len() as f64,
            yield_ci95: [0.877, 0.925],
            min_yield: 0.8,
            machined_max_mm: 0.009,
            form_zone_mm: 0.041,
            machined_exceeds_tolerance: false,
            worst_case: WorstCaseRow {
                margin_predicted: -0.04,
                margin_traced: -0.035,
                deviations: parameters
                    .iter()
                    .take(3)
                    .map(|p| DeviationValue { parameter: p.0.into(), value: p.2 })
                    .collect(),
            },
            compensated: CompensatedRow {
                samples: margins.len(),
                passed: margins.len() - 6,
                yield_: 0.99,
                yield_ci95: [0.978, 0.995],
                compensators: vec!["aperture sheet cut to the measured shrinkage".into(), "sheet thickness".into()],
            },
            // Apart from each other in places, so each band shows alone somewhere.
            band: vec![band(&centre, 0.86, 1.0), band(&edge, 1.02, 1.1)],
            margins,
        },
        top_deviations: sensitivity.iter().take(3).map(|s| s.parameter.clone()).collect(),
        sensitivity,
        mesh_trace: Some(MeshTraceRow {
            kappa_t: 0.2,
            fov_sim_exact_deg: 10.412,
            fov_sim_mesh_deg: 10.418,
            bound_deg: 0.015,
        }),
        machined: Vec::new(),
        shortcuts: vec![
            ShortcutRow {
                name: "two-stop model".into(),
                replaces: "traced FOV_sim".into(),
                error: 0.004,
                unit: "margin".into(),
                measured_on: 32,
                redone: 5,
            },
            ShortcutRow {
                name: "linear response".into(),
                replaces: "a full trace per sample".into(),
                error: 0.002,
                unit: "margin".into(),
                measured_on: 32,
                redone: 11,
            },
        ],
        methods: vec![MethodRow {
            lens: "interior".into(),
            kappa_t: 0.5,
            front: FrontModel::Exact,
            corrected: false,
            correction_deg: [0.0, 0.0],
            front_error: 0.0,
            machined_error: 0.0,
            rel_tol: 0.01,
            why: "exact: the reference".into(),
        }],
        render: None,
        psf: PsfCompareRow {
            kappa_t: 0.5,
            nominal: angles.iter().map(|&a| gauss(1.0, a, 4.0)).collect(),
            worst: angles.iter().map(|&a| gauss(0.7, a - 1.5, 5.5)).collect(),
            angle_deg: angles.clone(),
        },
        timings_ms: vec![("total".into(), 1)],
    }
}

/// Chromium's screenshot of `page` (written into `dir`), measured for every plot colour.
fn shoot(dir: &Dir, page: &str) -> Value {
    let html = dir.create("check.html", page);
    let png = dir.path().join("shot.png");
    let mut args = vec![
        html.display().to_string(),
        png.display().to_string(),
        "--window".into(),
        format!("{},{}", WINDOW.0, WINDOW.1),
    ];
    for (name, c, alpha, _) in PLOT_COLOURS {
        args.extend(["--colour".into(), format!("{name}={c}@{alpha}")]);
    }
    run_python_check("check_html_shot.py", &args)
}

/// What is wrong with a screenshot: blank, too little text, or a plot's colour (nearly) missing.
fn render_failures(shot: &Value) -> Vec<String> {
    let mut bad = Vec::new();
    if shot["width"] != WINDOW.0 || shot["height"] != WINDOW.1 {
        bad.push(format!("screenshot is {}x{}", shot["width"], shot["height"]));
    }
    if shot["non_white"].as_f64().unwrap_or(0.0) < 0.02 {
        bad.push(format!("blank page: non-white fraction {}", shot["non_white"]));
    }
    if shot["dark"].as_u64().unwrap_or(0) < 20_000 {
        bad.push(format!("almost no text: {} dark pixels", shot["dark"]));
    }
    for (name, _, _, min) in PLOT_COLOURS {
        let count = shot["colours"][name]["count"].as_u64().unwrap_or(0);
        if count < min {
            bad.push(format!("{name}: {count} pixels < {min}"));
        }
    }
    bad
}

#[test]
fn check_html_renders_every_plot_in_chromium() {
    let dir = Dir::new();
    let shot = shoot(&dir, &html(&report(), None));
    let bad = render_failures(&shot);
    assert!(bad.is_empty(), "{bad:?}\n{shot:#}");
    let ink = shot["last_ink_row"].as_u64().unwrap();
    assert!(
        ink + 100 < u64::from(WINDOW.1),
        "the page runs past the window (ink down to row {ink}): make WINDOW taller"
    );
    // Each plot is drawn in its own place, in the page's order: FOV, margins, PSF, tornado.
    let bbox = |name: &str| -> [u64; 4] {
        let b = &shot["colours"][name]["bbox"];
        [0, 1, 2, 3].map(|i| b[i].as_u64().unwrap_or_else(|| panic!("{name} has no bbox: {shot:#}")))
    };
    let order: Vec<[u64; 4]> = ["fov band", "margin histogram", "psf fill", "tornado low"].map(bbox).to_vec();
    for pair in order.windows(2) {
        assert!(pair[0][3] < pair[1][1], "plots overlap or are out of order: {order:?}");
    }
    // A plot is at least half its drawn size on screen (720 x 460 px; its plot area 452 x 364).
    for [x0, y0, x1, y1] in &order[..3] {
        assert!(x1 - x0 > 200 && y1 - y0 > 100, "a plot drawn too small: {order:?}");
    }
}

#[test]
fn a_page_whose_plots_do_not_render_fails_the_screenshot_check() {
    let page = html(&report(), None);
    // Break two plots the ways an SVG writer can: the FOV band's outline unparsable (NaN points), and
    // the tornado chart's root element misspelt, so the browser draws none of its children.
    let fov_band = page.find(r#"<polygon"#).expect("the FOV band");
    let points = fov_band + page[fov_band..].find(r#"points=""#).unwrap() + r#"points=""#.len();
    let end = points + page[points..].find('"').unwrap();
    let mut broken = format!("{}NaN,NaN NaN,NaN{}", &page[..points], &page[end..]);
    let tornado = broken.rfind("<svg ").expect("the tornado chart is the last plot");
    broken.replace_range(tornado..tornado + 4, "<svgx");
    let dir = Dir::new();
    let bad = render_failures(&shoot(&dir, &broken));
    let names: Vec<&str> = bad.iter().map(|b| b.split(':').next().unwrap()).collect();
    assert_eq!(names, ["fov band", "tornado low", "tornado high"], "{bad:?}");
}
