//! The documents of the example report: the verdicts and their numbers in `check.md`, the same
//! content in a self-contained `check.html`, every plot with its data, deterministic bytes.

use super::example::report;
use super::plots::PLOTS;
use super::text::{distance, g, pct, pct0};
use super::*;
use crate::report::check::*;

/// A small PNG to embed (its bytes only matter as bytes).
const PNG: &[u8] = b"\x89PNG\r\n\x1a\n-not-decoded-";

#[test]
fn markdown_carries_the_verdicts_and_their_numbers() {
    let md = markdown(&report());
    assert!(md.starts_with("# sims2016: tolerance check\n"));
    for want in [
        "**Verdict: PASS.** The nominal design adapts",
        // design: the edge lens limits at κT 0.5, margin 1.3 − 1.279 = 0.021, overlap side
        "worst margin +2.10 % at κT = 0.5 (edge lens, overlap side)",
        "overlap: ratio 1.279 against ≤ 1.3",
        "The limiting lens is the edge lens",
        // tolerance: yield, interval, min_yield, before and after compensation
        "yield 96.0 % of 400 samples, 95 % interval 93.7 %–97.5 %, against min_yield 90.0 %",
        "384 of 400 samples keep the adaptation",
        "its lower end 93.7 % is at least min_yield 90.0 %: **pass**",
        "yield 99.5 % of 400 samples, 95 % interval 98.2 %–99.9 % (sheet cut to the measured shrinkage)",
        "(+3.5 points over the uncompensated yield)",
        "margin −3.10 % predicted from the sensitivities, −2.70 % traced in full",
        // the three most damaging, in order, with their numbers
        "1. `aperture.hole_diameter` (±0.02 mm, uniform): the worst margin changes by −1.80 % at the low end of the bound, +1.50 % at the high end.",
        "2. `material.refractive_index`",
        "3. `shrinkage`",
        "| `position` | ±0.01 mm | uniform | −0.10 % | −0.10 % |",
        // scene scan
        "adapts at scene distances 300 mm to infinity",
        "| infinity | +12.00 % | not evaluated | pass |",
        // shortcuts, mesh trace, criterion
        "| two-stop model | exact-front trace | 0.004 margin | 24 samples | 3 |",
        "FOV_sim 19.7810° against 19.7700° for the exact front, a difference of 0.011°, within the bound ±0.02°",
        "`1 − gap ≤ FOV_sim/FOV_des ≤ 1 + overlap`, here 0.95 ≤ ratio ≤ 1.3",
        "for the centre and edge lenses, at a scene distance of 500 mm",
        "seed 7",
        "](check-fov.svg)",
        "](check-tornado.svg)",
        "](check-margins.svg)",
        "](check-psf.svg)",
        // what the sheet captures, nominal and worst sample
        "At κT = 0.5 and the scene at 120 mm, two sinusoids of 0.0125 and 0.0625 cycles/mm (the bent array's \
         Nyquist frequency is 0.0500)",
        "The worst sample is Monte Carlo draw 7 (margin −2.00 %), re-traced.",
        "| nominal | 0.004 | 0.31 | 0.97 / 0.3 | 0.97 / 0.7 |",
        "| worst sample | 0.006 | 0.33 | 0.97 / 0.35 | 0.97 / 0.72 |",
        "](render.png)",
    ] {
        assert!(md.contains(want), "check.md lacks {want:?}:\n{md}");
    }
    let top = md.find("## The three most damaging").unwrap();
    assert!(top < md.find("## Sensitivity").unwrap() && md.find("## Criterion").unwrap() > top);
    assert!(!md.contains("1234"), "timings make the document run-dependent");
}

#[test]
fn a_failing_report_says_what_failed() {
    let mut r = report();
    r.verdict = Verdict::Inconclusive;
    r.design.pass = false;
    r.design.lenses[1].pass = false;
    r.tolerance.status = Verdict::Inconclusive;
    r.mesh_trace = None;
    r.design.adapts_mm.clear();
    let md = markdown(&r);
    let mut one = r.clone();
    one.design.adapts_mm = vec![[200.0, 200.0], [400.0, 600.0]];
    let one = markdown(&one);
    assert!(one.contains("the nominal design adapts at scene distances 200 mm, 400 mm to 600 mm."), "{one}");
    for want in [
        "**Verdict: INCONCLUSIVE.** The nominal design does not adapt; and the Monte Carlo could not decide",
        "The nominal design does NOT adapt over κT 0.1–0.5",
        "it straddles min_yield 90.0 % and the sample cap was reached: **inconclusive**",
        "the nominal design adapts at no scene distance in the scanned range.",
        "## The exported mesh, traced\n\nNot run in this check.",
    ] {
        assert!(md.contains(want), "check.md lacks {want:?}:\n{md}");
    }
    // A machined cavity beyond the tolerance fails the verdict by itself and says so.
    let mut over = report();
    over.verdict = Verdict::Fail;
    over.tolerance.status = Verdict::Fail;
    (over.tolerance.machined_max_mm, over.tolerance.form_zone_mm) = (0.41, 0.0);
    over.tolerance.machined_exceeds_tolerance = true;
    let md = markdown(&over);
    for want in [
        "**Verdict: FAIL.** The simulated machined cavity alone exceeds mold.tolerance under the lenses.",
        "- **fail before sampling**: the simulated machined cavity alone leaves 0.41 mm under the lenses",
        "against min_yield 90.0 % it does not decide the verdict here (above): **fail**",
    ] {
        assert!(md.contains(want), "check.md lacks {want:?}:\n{md}");
    }
}

#[test]
fn html_is_self_contained_and_shows_the_same_content() {
    let r = report();
    let h = html(&r, Some(PNG));
    assert!(h.starts_with("<!DOCTYPE html>") && h.trim_end().ends_with("</html>"));
    for banned in ["http:", "https:", "<script", "@import", "<link", "xmlns"] {
        assert!(!h.contains(banned), "check.html contains {banned:?}");
    }
    // The one image is render.png's bytes as a data URI: no other source, no file reference.
    use base64::Engine as _;
    let uri = format!(
        "<img alt=\"render\" src=\"data:image/png;base64,{}\">",
        base64::engine::general_purpose::STANDARD.encode(PNG)
    );
    assert_eq!((h.matches("src=").count(), h.matches("<img").count(), h.matches(&uri).count()), (1, 1, 1));
    assert!(!h.contains("src=\"render.png\""));
    // Every url( is a reference to a clip path of the page itself, and every clip id is unique.
    assert_eq!(h.matches("url(").count(), h.matches("url(#").count());
    let ids: Vec<&str> = h.split("<clipPath id=\"").skip(1).map(|s| &s[..s.find('"').unwrap()]).collect();
    let mut unique = ids.clone();
    unique.dedup();
    assert_eq!(ids.len(), 3, "the three line plots clip");
    assert_eq!(unique.len(), ids.len(), "{ids:?}");
    assert_eq!(h.matches("<svg").count(), PLOTS.len());
    assert_eq!(h.matches("</svg>").count(), PLOTS.len());
    for want in [
        "<strong>Verdict: PASS.</strong>",
        "<table>",
        "worst margin +2.10 % at κT = 0.5 (edge lens, overlap side)",
        "<code>1 − gap ≤ FOV_sim/FOV_des ≤ 1 + overlap</code>",
        "<span class=\"caption\">Sensitivity: change of the worst margin",
    ] {
        assert!(h.contains(want), "check.html lacks {want:?}");
    }
    // The same text as check.md: every table row of it becomes a row here.
    let md = markdown(&r);
    let md_rows = md.lines().filter(|l| l.starts_with("| ") && !l.starts_with("| ---")).count();
    assert_eq!(h.matches("<tr>").count(), md_rows);
}

#[test]
fn every_plot_ships_with_its_json_data() {
    let files = plots(&report());
    let names: Vec<&str> = files.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(files.len(), 2 * PLOTS.len(), "{names:?}");
    for stem in PLOTS.iter().map(|p| p.stem) {
        let svg = files.iter().find(|f| f.name == format!("{stem}.svg")).unwrap_or_else(|| panic!("no {stem}.svg"));
        let json = files.iter().find(|f| f.name == format!("{stem}.json")).unwrap_or_else(|| panic!("no {stem}.json"));
        let text = std::str::from_utf8(&svg.bytes).unwrap();
        assert!(text.starts_with("<svg") && text.trim_end().ends_with("</svg>"), "{stem}.svg");
        let v: serde_json::Value = serde_json::from_slice(&json.bytes).unwrap();
        assert!(v["title"].is_string(), "{stem}.json: {v}");
    }
    let json = |name: &str| -> serde_json::Value {
        serde_json::from_slice(&files.iter().find(|f| f.name == name).unwrap().bytes).unwrap()
    };
    // The data are the report's numbers (in % of FOV_des where the axis says so).
    let tornado = json("check-tornado.json");
    assert!((tornado["series"][0]["values"][0].as_f64().unwrap() + 1.8).abs() < 1e-12, "{tornado}");
    assert_eq!(tornado["categories"][0], "aperture.hole_diameter (±0.02 mm)");
    let margins = json("check-margins.json");
    assert_eq!(margins["counts"].as_array().unwrap().iter().map(|c| c.as_u64().unwrap()).sum::<u64>(), 400);
    assert_eq!(margins["bins"], 20);
    let fov = json("check-fov.json");
    assert_eq!(fov["series"][0]["style"], "fill");
    assert_eq!(fov["series"][0]["colour"], colour::CENTRE);
}

#[test]
fn output_is_deterministic() {
    let r = report();
    assert_eq!(markdown(&r), markdown(&r));
    assert_eq!(html(&r, Some(PNG)), html(&r, Some(PNG)));
    assert_eq!(plots(&r), plots(&r));
    let mut later = r.clone();
    later.timings_ms = vec![("trace".into(), 99999)];
    later.cpu_ms = vec![("trace".into(), None)];
    assert_eq!(html(&r, Some(PNG)), html(&later, Some(PNG)), "timings must not reach the document");
}

#[test]
fn an_empty_or_degenerate_report_still_renders() {
    let mut r = report();
    r.design.kappa_t.clear();
    r.design.lenses.clear();
    r.design.scene_scan.clear();
    r.sensitivity.clear();
    r.top_deviations.clear();
    r.shortcuts.clear();
    r.tolerance.band.clear();
    r.tolerance.margins = vec![f64::NAN, 0.01];
    r.tolerance.yield_ci95 = [f64::NAN, f64::INFINITY];
    r.psf = PsfCompareRow {
        site: String::new(),
        lens: String::new(),
        kappa_t: f64::NAN,
        angle_deg: vec![],
        nominal: vec![],
        worst: vec![],
    };
    let md = markdown(&r);
    assert!(md.contains("No deviation was evaluated.") && md.contains("Every sample went the full path"));
    assert!(md.contains("no lens evaluated"), "{md}");
    assert_eq!(html(&r, Some(PNG)).matches("<svg").count(), PLOTS.len());
    assert_eq!(plots(&r).len(), 2 * PLOTS.len());
}

#[test]
fn numbers_read_as_written() {
    assert_eq!(g(0.5), "0.5");
    assert_eq!(g(19.781), "19.78");
    assert_eq!(g(0.0004), "0.0004");
    assert_eq!(g(0.00123), "0.00123");
    assert_eq!(g(f64::INFINITY), "∞");
    assert_eq!(g(-0.0), "0");
    assert_eq!(g(-0.04), "−0.04");
    assert_eq!(pct(-0.031), "−3.10 %");
    assert_eq!(pct0(0.9366), "93.7 %");
    assert_eq!(distance(None), "infinity");
}

/// The render section names the lens each column takes, columns counted from 1, as runs and pairs.
#[test]
fn the_render_says_which_lens_each_column_takes() {
    let lens = ["edge-outer", "edge-inner", "interior", "interior", "interior", "edge-inner", "edge-outer"];
    let text = super::sections::column_lenses(&lens.map(String::from));
    assert!(
        text.contains(
            "columns 1 and 7 the edge-outer lens's, columns 2 and 6 the edge-inner lens's, columns 3–5 the interior lens's"
        ),
        "{text}"
    );
    assert!(super::sections::column_lenses(&["interior".to_string()]).contains("column 1 the interior lens's"));
}
