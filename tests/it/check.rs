//! `lensmold check`: it can fail, each way the issue names (a loose mold tolerance fails the tolerance
//! verdict, a 1 mm hole the design by overlap, a 0.2 mm hole the design by gaps); it is deterministic
//! for a seed; bad `[tolerance]`/`[check]` keys are one clear error each with exit code 2 and nothing on
//! disk. Small, centre-lens checks keep this topic to about a minute.

use crate::cli_util::Dir;
use lensmold::pipeline::check::check;
use lensmold::run::Silent;
use lensmold::spec::Spec;

/// The paper's lens in a small array, checked at the centre lens over [0.05, 0.085] at 120 mm, with
/// `extra` TOML appended (later keys of a section override nothing: the sections are new). These test
/// the verdicts' logic on designs far from the pass line, so a loose `check.accuracy` (0.1 of FOV_des)
/// keeps them on cheap front rungs.
fn spec_text(mold_tolerance: f64, hole: f64, tolerance_section: &str) -> String {
    spec_text_at(mold_tolerance, hole, tolerance_section, 0.1)
}

fn spec_text_at(mold_tolerance: f64, hole: f64, tolerance_section: &str, accuracy: f64) -> String {
    format!(
        "name = \"chk\"\n[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n\
         [aperture]\nhole_diameter = {hole}\n[mold]\ntolerance = {mold_tolerance}\n[mesh]\nmax_deviation = 0.005\n\
         [check]\nlenses = [\"centre\"]\nkappa_t = [0.05, 0.085]\nscene_distance = 120\nsamples = 40\nmax_samples = 80\n\
         accuracy = {accuracy}\n[tolerance]\n{tolerance_section}\n"
    )
}

fn run_cli(text: &str) -> (crate::cli_util::Outcome, serde_json::Value, Dir) {
    let dir = Dir::new();
    dir.create("s.toml", text);
    let out = dir.command().args(["check", "s.toml", "-o", "out", "--quiet"]).run();
    let json: serde_json::Value = serde_json::from_slice(&dir.read("out/check.json")).expect("check.json is JSON");
    (out, json, dir)
}

fn margins(j: &serde_json::Value) -> Vec<f64> {
    j["design"]["lenses"][0]["ratio_low"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
}

#[test]
fn a_one_millimetre_mold_tolerance_fails_the_tolerance_verdict() {
    // Without the machined cavity: a 1 mm tolerance lets the finishing raster leave 0.2 mm scallops, and
    // the lens they cast fails the design already (ratio 0.76 at κT 0.05); this is about the form zone.
    let (out, j, _dir) = run_cli(&spec_text(1.0, 0.5, "scallop = false"));
    assert_eq!(out.code, Some(1), "exit 1 for a failed check: {}", out.stderr);
    assert_eq!(j["design"]["pass"], true, "the nominal design passes here: {}", j["design"]);
    assert_eq!(j["tolerance"]["status"], "fail", "{}", j["tolerance"]["yield_ci95"]);
    assert_eq!(j["verdict"], "fail");
    // A ±1 mm form zone moves the radius by millimetres: the form error leads the tornado.
    assert!(j["top_deviations"][0].as_str().unwrap().starts_with("form."), "{}", j["top_deviations"]);
    assert!(out.stdout.contains("tolerance: fail"), "{}", out.stdout);
}

#[test]
fn a_one_millimetre_hole_fails_the_design_by_overlap() {
    // The design criterion alone: the deviations off, and the machined cavity too (its traced shifts are
    // the costliest part of a check, and `the_machined_cavity_…` and the default run test them).
    let off = "position = 0\nshrinkage = 0\nrefractive_index = 0\nhole_diameter = 0\nsheet_thickness = 0\nregistration = 0\nregistration_rotation = 0\nscallop = false";
    // At the top of the range only, where the overlap is largest. A 1 mm hole (twice the paper's)
    // already overlaps (ratio ~10, against 1.25), at a fifth of the cost of the 3 mm hole this test
    // used (a wide PSF costs rays at every stage: 13 s against 74 s for the command).
    let text = spec_text(0.05, 1.0, off).replace("kappa_t = [0.05, 0.085]", "kappa_t = [0.085]");
    let (out, j, _dir) = run_cli(&text);
    assert_eq!(out.code, Some(1));
    assert_eq!(j["design"]["pass"], false);
    let overlap = j["criterion"]["overlap"].as_f64().unwrap();
    // Overlap: FOV_sim/FOV_des above 1 + overlap somewhere in the range.
    assert!(margins(&j).iter().any(|&r| r > 1.0 + overlap), "{:?}", margins(&j));
}

#[test]
fn a_point_two_millimetre_hole_fails_the_design_by_gaps() {
    // The design criterion alone: the deviations off, and the machined cavity too (its traced shifts are
    // the costliest part of a check, and `the_machined_cavity_…` and the default run test them).
    let off = "position = 0\nshrinkage = 0\nrefractive_index = 0\nhole_diameter = 0\nsheet_thickness = 0\nregistration = 0\nregistration_rotation = 0\nscallop = false";
    let (out, j, _dir) = run_cli(&spec_text(0.05, 0.2, off));
    assert_eq!(out.code, Some(1));
    assert_eq!(j["design"]["pass"], false);
    let gap = j["criterion"]["gap"].as_f64().unwrap();
    assert!(margins(&j).iter().any(|&r| r < 1.0 - gap), "{:?}", margins(&j));
}

#[test]
fn the_same_seed_gives_the_same_report_apart_from_timings() {
    let spec = Spec::from_toml(&spec_text(0.05, 0.5, "")).unwrap();
    let strip = |mut v: serde_json::Value| {
        v.as_object_mut().unwrap().remove("timings_ms");
        v.as_object_mut().unwrap().remove("cpu_ms");
        v
    };
    let a = check(&spec, &mut Silent).unwrap();
    let b = check(&spec, &mut Silent).unwrap();
    let (ja, jb) = (strip(serde_json::to_value(&a.report).unwrap()), strip(serde_json::to_value(&b.report).unwrap()));
    assert_eq!(ja, jb);
    // The prototype's centre lens at 120 mm over [0.05, 0.085] keeps its adaptation at the default
    // tolerances (margins ~0.1 against sensitivities of a few hundredths).
    assert!(a.report.design.pass);
    assert!(a.report.tolerance.samples >= 40);
    // What the sheet captures at the highest κT, nominal and worst sample: the rigid array (the flat
    // lens's PSF) aliases the high sinusoid more than the adaptive one (the bent lens's wider PSF).
    let j = &ja["render"];
    assert_eq!(j["kappa_t"], 0.085);
    assert_eq!(j["scene_distance_mm"], 120.0);
    let worst = j["worst_sample"]["index"].as_u64().unwrap() as usize;
    let margins = &ja["tolerance"]["margins"];
    let lowest = margins.as_array().unwrap().iter().map(|m| m.as_f64().unwrap()).fold(f64::INFINITY, f64::min);
    assert_eq!(margins[worst].as_f64().unwrap(), lowest, "the worst sample is the lowest margin's");
    for design in ["nominal", "worst_sample"] {
        let fig = |array: &str| j[design][array]["aliasing"].as_f64().unwrap();
        assert!(fig("rigid") > fig("adaptive") && fig("adaptive") >= 0.0 && fig("rigid") <= 1.0, "{design}: {}", j);
        // The contrast each array keeps at each frequency: the flat lens keeps more of the high one.
        let kept = |array: &str| j[design][array]["contrast"][1]["kept"].as_f64().unwrap();
        assert!(kept("rigid") > kept("adaptive"), "{design}");
    }
    // The real command's check.html in Chromium: every plot drawn, in a page that fits the window.
    let html = a.files.iter().find(|f| f.name == "check.html").expect("check.html is written");
    let shots = Dir::new();
    let real = &crate::check_doc::REAL_PAGE;
    let shot = crate::check_doc::shoot(&shots, std::str::from_utf8(&html.bytes).expect("check.html is UTF-8"), real);
    let bad = crate::check_doc::render_failures(&shot, real);
    assert!(bad.is_empty(), "the real check.html: {bad:?}\n{shot:#}");
    // render.png ships beside check.json and reads back in Pillow: scene + two rows of two panels.
    let png = a.files.iter().find(|f| f.name == "render.png").expect("render.png is written");
    let dir = crate::cli_util::Dir::new();
    std::fs::write(dir.path().join("render.png"), &png.bytes).unwrap();
    let path = dir.path().join("render.png");
    let r = crate::interop::run_python_check("check_png.py", &[&path])["files"][path.to_str().unwrap()].clone();
    assert_eq!((r["mode"].as_str(), r["srgb"].as_bool()), (Some("L"), Some(true)), "{r}");
    let size: Vec<u64> = r["size"].as_array().unwrap().iter().map(|v| v.as_u64().unwrap()).collect();
    assert!(size[0] > 2 * 176 && size[1] > 3 * 176, "{size:?}");
}

#[test]
fn bad_check_and_tolerance_keys_are_one_error_each_naming_the_key() {
    let cases = [
        ("[check]\nkappa_t = [0]\n", "check.kappa_t[0]"),
        ("[check]\nlenses = [\"middle\"]\n", "check.lenses[0]"),
        ("[check]\ngap = 1.5\n", "check.gap"),
        ("[check]\nscene_distance = 10\n", "check.scene_distance"),
        ("[check]\nsamples = 100\nmax_samples = 50\n", "check.max_samples"),
        ("[check]\naccuracy = 0.5\n", "check.accuracy"),
        ("[tolerance]\npoisson_ratio = [0.3, 0.4]\n", "tolerance.poisson_ratio"),
        ("[tolerance]\nshrinkage = -0.01\n", "tolerance.shrinkage"),
        ("[tolerance]\nform_correlation = 0\n", "tolerance.form_correlation"),
    ];
    for (section, key) in cases {
        let dir = Dir::new();
        let text = format!(
            "name = \"bad\"\n[array]\nrows = 2\ncols = 2\npitch = 7\nlens_radius = 7.5\nthickness = 23\n{section}"
        );
        dir.create("s.toml", text);
        let out = dir.command().args(["check", "s.toml", "-o", "out"]).run();
        assert_eq!(out.code, Some(2), "{section}: {}", out.stderr);
        assert!(out.stderr.contains(key), "{section}: the error names {key}: {}", out.stderr);
        assert_eq!(out.stderr.matches("error:").count(), 1, "{}", out.stderr);
        assert_eq!(dir.files(), vec!["s.toml".to_string()], "nothing written for {section}");
    }
}

/// The edge pair is the outermost two lenses along the bend, traced in the FEM strip: listing it
/// needs two lenses there in the array and in the strip, a spec rule named with its key and its fix;
/// left out, `check.lenses` checks the edge pair only where there is one.
#[test]
fn the_edge_pair_needs_two_lenses_along_the_bend() {
    use lensmold::spec::LensSite;
    let spec = |cols: u32, rest: &str| {
        Spec::from_toml(&format!(
            "[array]\nrows = 1\ncols = {cols}\npitch = 7\nlens_radius = 7.5\nthickness = 23\n{rest}"
        ))
    };
    for (cols, rest, needle) in [
        (1, "[check]\nlenses = [\"edge\"]\n", "array.cols = 1"),
        (2, "[mechanics]\nstrip_lenses = 1\n[check]\nlenses = [\"centre\", \"edge\"]\n", "mechanics.strip_lenses >= 2"),
    ] {
        let err = format!("{:#}", spec(cols, rest).unwrap_err());
        assert!(err.contains("check.lenses") && err.contains(needle), "{err}");
    }
    assert_eq!(spec(1, "").unwrap().check().lenses, [LensSite::Centre]);
    assert_eq!(spec(2, "[mechanics]\nstrip_lenses = 1\n").unwrap().check().lenses, [LensSite::Centre]);
    assert_eq!(spec(2, "").unwrap().check().lenses, [LensSite::Centre, LensSite::Edge]);
}

/// Model no more than the verdict needs: a looser `check.accuracy` picks a cheaper (or the same) front
/// rung for the centre lens at κT 0.085, the loose one is cheaper than the exact front, and its traced
/// footprint edges lie within their stated error (front + machined cavity + sampling) of an exact-front
/// trace of the machined lens four times finer than the loose sampling.
#[test]
fn a_looser_check_accuracy_picks_cheaper_fronts_and_the_stated_error_holds() {
    use lensmold::fabrication::cam::{front::CellFront, machine};
    use lensmold::optics::psf::{fov_sim, FovOptions};
    use lensmold::optics::FrontModel;
    use lensmold::pipeline::check::plan;
    use lensmold::tolerance::deviation::LensDeviation;
    use lensmold::tolerance::evaluate::LensKind;
    let kt = 0.085;
    let rank = |r: &lensmold::tolerance::evaluate::FrontRung| {
        let base = match r.front {
            FrontModel::FittedSphere => 0,
            FrontModel::Surrogate => 2,
            _ => 4,
        };
        base + usize::from(r.correction != [0.0; 2])
    };
    let mut chosen = Vec::new();
    for accuracy in [0.1, 0.01] {
        let spec = Spec::from_toml(&spec_text_at(0.05, 0.5, "", accuracy)).unwrap();
        let (ctx, _) = plan(&spec).unwrap();
        let rung = ctx.choose_front(LensKind::Interior, kt, 0.0).unwrap();
        chosen.push((ctx, rung));
    }
    let (loose, tight) = (&chosen[0], &chosen[1]);
    assert!(rank(&loose.1) <= rank(&tight.1), "loose {:?} vs tight {:?}", loose.1, tight.1);
    assert!(rank(&loose.1) < 4, "at accuracy 0.1 a cheaper front than the exact one fits: {}", loose.1.why);
    assert!(loose.1.error <= 0.25 * 0.1 && tight.1.error <= 0.25 * 0.01);

    // The reference: the exact front carrying the centre cell's machined cavity (the build's programs cut
    // in their simulation), traced adaptively four times finer. The check's traced edges carry the
    // machined cavity as a shift measured once on the nominal; both its error and the front's are stated.
    let ctx = &loose.0;
    let spec = Spec::from_toml(&spec_text_at(0.05, 0.5, "", 0.1)).unwrap();
    let m = machine(&spec.job()).unwrap();
    let a = spec.array();
    let (di, dj) = lensmold::geometry::array::mold_cell(&spec.design(), a.cols / 2, a.rows / 2);
    let field = CellFront::new(&m, spec.cavity_scale(), di, dj).field();
    let machined = loose.1.machined.as_ref().expect("tolerance.scallop = true: the machined cavity is in the check");
    let nominal = LensDeviation::nominal(ctx.poisson);
    let (got, sim) = ctx.traced(LensKind::Interior, &nominal, kt, 0.0).unwrap();
    let exact = ctx.system_with(LensKind::Interior, &nominal, kt, FrontModel::Exact).unwrap().with_front_field(field);
    let reference = fov_sim(&exact.unwrap(), &FovOptions { rel_tol: 0.25 * loose.1.rel_tol, ..ctx.fov }).unwrap();
    let fov_des = ctx.cell.pitch() * kt / ctx.cell.thickness();
    let angle = |c: f64| ctx.angle_at(c, kt);
    println!(
        "front {} error {:.4}, machined shift {:+.5} / {:+.5} ({:+.4} / {:+.4} of FOV_des) stated {:.4}",
        loose.1.front.name(),
        loose.1.error,
        machined.shift[0],
        machined.shift[1],
        angle(machined.shift[0]) / fov_des,
        angle(machined.shift[1]) / fov_des,
        machined.error
    );
    let allowed = loose.1.error
        + machined.error
        + (sim.est_rel_error * angle(sim.width) + reference.est_rel_error * angle(reference.width)) / fov_des;
    for (edge, g, r) in [("lo", got.lo, angle(reference.lo)), ("hi", got.hi, angle(reference.hi))] {
        let err = (g - r).abs() / fov_des;
        assert!(
            err <= allowed,
            "{edge}: {err:.4} of FOV_des from the exact front > stated {allowed:.4} ({})",
            loose.1.why
        );
    }
}

/// The exported `lens-array.stl`, read back from `lensmold build`'s files, traces like the exact lens:
/// its centre cell's facets against the exact front on the same rays, flat and bent, within the bound
/// the mesh deviation implies; a ten times coarser STL moves FOV_sim more.
#[test]
fn the_exported_stl_traces_like_the_exact_lens_within_its_bound() {
    use lensmold::pipeline::build::{build, BuildOptions};
    use lensmold::pipeline::check::plan;
    use lensmold::tolerance::evaluate::LensKind;
    use lensmold::tolerance::mesh_trace::{facet_direction_bound, field, FacetField};
    let mut diffs = Vec::new();
    for dev in [0.005, 0.05] {
        let text = format!(
            "name = \"stl\"\n[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n\
             [mold]\ntolerance = 0.05\n[mesh]\nmax_deviation = {dev}\n[check]\nscene_distance = \"infinity\"\n"
        );
        let spec = Spec::from_toml(&text).unwrap();
        let b = build(&spec, &BuildOptions { timestamp_secs: 0 }, &mut Silent).unwrap();
        let stl = &b.files.iter().find(|f| f.name == "lens-array.stl").expect("the build writes lens-array.stl").bytes;
        let back = stl_io::read_stl(&mut std::io::Cursor::new(stl)).unwrap();
        let tris: Vec<[glam::DVec3; 3]> = back
            .faces
            .iter()
            .map(|f| f.vertices.map(|i| glam::DVec3::from(back.vertices[i].0.map(|c| c as f64))))
            .collect();
        let (ctx, _) = plan(&spec).unwrap();
        let bound = 2.0 * facet_direction_bound(dev, 7.5, 1.41);
        for kt in [0.0, 0.085] {
            let facets = FacetField::new(&tris, ctx.cell, 10.5, 10.5);
            assert!(facets.facets() > 50, "the centre cell's front facets are found: {}", facets.facets());
            let (exact, mesh) = ctx.field_effect(LensKind::Interior, kt, field(facets), 0.0, false).unwrap();
            let d = ((mesh.hi - mesh.lo) - (exact.hi - exact.lo)).abs();
            println!(
                "max_deviation {dev}, κT {kt}: FOV_sim exact {:.4}°, STL {:.4}°, bound {:.4}°",
                (exact.hi - exact.lo).to_degrees(),
                (mesh.hi - mesh.lo).to_degrees(),
                bound.to_degrees()
            );
            assert!(d <= bound, "κT {kt}, deviation {dev}: |Δ FOV_sim| {d} exceeds the bound {bound}");
            diffs.push(d);
        }
    }
    assert!(diffs[2] + diffs[3] > diffs[0] + diffs[1], "a coarser STL moves FOV_sim more: {diffs:?}");
}

/// The simulated machined cavity (the toolpaths of `lensmold build`, scallops included) as the centre
/// lens's front error traces like the exact lens within what the residual's slope implies: the
/// facet bound of `mesh_trace` with the residual's largest slope σ for the facets' tilt, `(η − 1)·σ`
/// per footprint edge; and the residual is there (a scallop, not zero) and within the scallop budget.
#[test]
fn the_machined_cavity_traces_like_the_exact_lens_within_its_slope_bound() {
    use lensmold::fabrication::cam::{front::CellFront, machine};
    use lensmold::optics::trace::FrontField;
    use lensmold::pipeline::check::plan;
    use lensmold::tolerance::evaluate::LensKind;
    let text = "name = \"machined\"\n[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n\
                [check]\nscene_distance = \"infinity\"\n";
    let spec = Spec::from_toml(text).unwrap();
    let m = machine(&spec.job()).unwrap();
    // The centre lens's dimple: (2, 2) of the 5 x 5 field with the default trim ring.
    let (di, dj) = lensmold::geometry::array::mold_cell(&spec.design(), 1, 1);
    assert_eq!((di, dj), (2, 2));
    let front = CellFront::new(&m, spec.cavity_scale(), di, dj);
    let budget = 0.2 * spec.mold().tolerance;
    assert!(front.max_residual > 0.1 * budget && front.max_residual <= budget + m.simulation.error, "{front:?}");
    // The lens is thinner where the cavity kept material: δ at the cell centre is minus the residual there.
    let c = m.cavity.field.centre(di, dj);
    let r = m.simulation.field.residual(&m.cavity, c.x, c.y);
    assert!((front.height(0.0, 0.0) + r).abs() < 1e-12, "{} vs {r}", front.height(0.0, 0.0));
    let (ctx, _) = plan(&spec).unwrap();
    let bound = 2.0 * (ctx.eta - 1.0) * front.max_slope;
    for kt in [0.0, 0.085] {
        let (ideal, machined) = ctx
            .field_effect(LensKind::Interior, kt, CellFront::new(&m, spec.cavity_scale(), di, dj).field(), 0.0, false)
            .unwrap();
        let d = ((machined.hi - machined.lo) - (ideal.hi - ideal.lo)).abs();
        println!(
            "κT {kt}: FOV_sim ideal {:.4}°, machined {:.4}°, bound {:.4}° (max residual {:.5} mm, slope {:.4})",
            (ideal.hi - ideal.lo).to_degrees(),
            (machined.hi - machined.lo).to_degrees(),
            bound.to_degrees(),
            front.max_residual,
            front.max_slope
        );
        assert!(d <= bound, "κT {kt}: |Δ FOV_sim| {d} exceeds the bound {bound}");
    }
}

/// A bound no grid meets (1 nm) fails the exported-mesh trace with the
/// tessellator's own error as its source, not its text flattened into a string.
#[test]
fn the_stl_traces_failure_keeps_the_tessellators_error_as_its_source() {
    use lensmold::geometry::cell::LensCell;
    use lensmold::geometry::tessellate::TessError;
    use lensmold::pipeline::check::{stl_triangles, StlError};
    let cell = LensCell::new(7.0, 7.5, 23.0).unwrap();
    let err = stl_triangles(cell, 1e-9).unwrap_err();
    assert!(matches!(err, StlError::Tessellate(TessError::Unreachable { .. })), "{err:?}");
    let source = std::error::Error::source(&err).expect("a source");
    assert!(source.is::<TessError>(), "{source}");
    assert!(!err.to_string().contains(&source.to_string()), "the message leaves the cause to {{:#}}: {err}");
}

/// Every boundary along the bend of a 17-lens strip at κT 0.085, without the machined cavity, checked
/// with the edge pair alone, so no centre pair to settle on and every lens to the middle is traced: the
/// outermost boundary is the edge pair (its traces), and the middle boundary, eight lenses from the free
/// face, is the centre pair of a separate check of the unit cell — a different FEM model (periodic sides
/// against free faces) — within both stated errors and the 2 % of FOV_des the strip's interior is from
/// the cell there. The adapting columns are those whose boundaries pass.
#[test]
fn every_boundary_along_the_bend_runs_from_the_edge_pair_to_the_centre_pair() {
    let unit = spec_text(0.05, 0.5, "scallop = false").replace("kappa_t = [0.05, 0.085]", "kappa_t = [0.085]");
    let strip = unit
        .replace("rows = 3\ncols = 3", "rows = 3\ncols = 17")
        .replace("lenses = [\"centre\"]", "lenses = [\"edge\"]")
        + "[mechanics]\nstrip_lenses = 17\n";
    let (_, j, dir) = run_cli(&strip);
    let (_, cell, _cell_dir) = run_cli(&unit);
    let pairs = j["design"]["pairs"].as_array().expect("design.pairs");
    assert_eq!(pairs.len(), 8, "{pairs:?}");
    let f = |v: &serde_json::Value, k: &str| v[k].as_f64().unwrap();
    for (i, p) in pairs.iter().enumerate() {
        assert_eq!(p["columns"], serde_json::json!([i + 1, i + 2]));
        assert_eq!((f(p, "kappa_t"), &p["traced"]), (0.085, &serde_json::json!(true)), "{p}");
    }
    let site = |j: &serde_json::Value, name: &str| {
        j["design"]["lenses"].as_array().unwrap().iter().find(|l| l["lens"] == name).unwrap().clone()
    };
    let (edge, centre) = (site(&j, "edge"), site(&cell, "centre"));
    let (m_edge, e_edge) = (edge["margin"][0].as_f64().unwrap(), edge["margin_error"][0].as_f64().unwrap());
    let (m_centre, e_centre) = (centre["margin"][0].as_f64().unwrap(), centre["margin_error"][0].as_f64().unwrap());
    let (outer, middle) = (&pairs[0], &pairs[7]);
    assert_eq!(f(outer, "margin"), m_edge, "the outermost boundary is the edge pair ({e_edge})");
    assert!(
        (f(middle, "margin") - m_centre).abs() <= f(middle, "margin_error") + e_centre + 0.02,
        "middle boundary {} ± {} against the unit cell's centre pair {m_centre} ± {e_centre}",
        f(middle, "margin"),
        f(middle, "margin_error")
    );
    // The adapting columns: a column adapts when its boundaries pass (mirrored about the middle).
    let pass: Vec<bool> = pairs.iter().map(|p| f(p, "margin") >= 0.0).collect();
    let at = |b: usize| pass[b.min(15 - b)];
    let adapts: Vec<bool> = (0..17).map(|c| (c == 0 || at(c - 1)) && (c == 16 || at(c))).collect();
    let share = adapts.iter().filter(|&&a| a).count() as f64 / 17.0;
    assert_eq!(j["design"]["adapting"]["lenses"], 17);
    assert!(
        (j["design"]["adapting"]["fraction"].as_f64().unwrap() - share).abs() < 1e-12,
        "{}",
        j["design"]["adapting"]
    );
    let md = String::from_utf8(dir.read("out/check.md")).unwrap();
    assert!(md.contains("### Every lens along the bend") && md.contains("check-pairs.svg"), "{md}");
}
