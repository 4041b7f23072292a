//! `lensmold bench --quick` from outside: on a 3x3 spec it writes the speed-accuracy JSON and chart,
//! with every family and every documented field; the tessellation rungs keep the mesher's promise
//! measured independently (the error the bench reports is checked here against the exact spheres from
//! the spec's numbers, on the triangles of `lensmold build`'s STL at the same bound); the chart is XML
//! whose log axes are labelled in decades (read back with Python's XML parser); bad flags and specs
//! exit 2 and write nothing. No timing assertions (a shared CI machine).

use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::run_python_check;

/// A 3x3 array of the paper's cell: small enough for the quick ladder to run in well under a minute.
const SPEC: &str = "name = \"b3\"\n[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

const FAMILIES: [&str; 5] = ["tessellation", "deformation", "front", "sampling", "closed-forms"];

/// The deviation of `lensmold build`'s `lens-array.stl` at `dev` from the exact spheres: corners and
/// a dense barycentric grid of every cap triangle (approaches the true value from below).
fn stl_deviation(dir: &Dir, dev: f64) -> f64 {
    let spec = format!("{SPEC}[mesh]\nmax_deviation = {dev}\n");
    let sub = format!("build-{dev}");
    dir.command().args(["build", "-", "-o", &sub, "--quiet"]).stdin(spec).run().assert_success();
    let bytes = dir.read(&format!("{sub}/lens-array.stl"));
    let stl = stl_io::read_stl(&mut std::io::Cursor::new(bytes)).unwrap();
    let (w, r, t) = (7.0, 7.5, 23.0);
    let mut worst = 0.0f64;
    for f in &stl.faces {
        let p: Vec<[f64; 3]> = f.vertices.iter().map(|&i| stl.vertices[i].0.map(|c| c as f64)).collect();
        let flat = |k: usize, v: f64| p.iter().all(|q| (q[k] - v).abs() < 2e-5);
        if flat(2, 0.0) || flat(0, 0.0) || flat(0, 3.0 * w) || flat(1, 0.0) || flat(1, 3.0 * w) {
            continue;
        }
        let m = [0, 1].map(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
        let o = [((m[0] / w).floor() + 0.5) * w, ((m[1] / w).floor() + 0.5) * w, t - r];
        let n = 24;
        for a in 0..=n {
            for b in 0..=n - a {
                let (u, v) = (a as f64 / n as f64, b as f64 / n as f64);
                let q: Vec<f64> = (0..3).map(|k| p[0][k] + (p[1][k] - p[0][k]) * u + (p[2][k] - p[0][k]) * v).collect();
                let d = ((q[0] - o[0]).powi(2) + (q[1] - o[1]).powi(2) + (q[2] - o[2]).powi(2)).sqrt();
                worst = worst.max((d - r).abs());
            }
        }
    }
    worst
}

#[test]
fn bench_quick_writes_every_family_and_an_honest_chart() {
    let dir = Dir::new();
    let spec = dir.create("b3.toml", SPEC);
    let out = dir.command().args(["bench", "--quick", "--quiet", "-o", "out"]).arg(&spec).run().assert_success();
    let stdout = out.stdout.clone();
    for f in FAMILIES {
        assert!(stdout.contains(&format!("\n{f}\n")), "table lacks {f}:\n{stdout}");
    }
    assert!(stdout.contains("cheapest within 1e-3"), "{stdout}");
    let json: Value = serde_json::from_slice(&dir.read("out/speed-accuracy.json")).unwrap();
    let points = json["points"].as_array().unwrap();
    for f in FAMILIES {
        assert!(points.iter().any(|p| p["family"] == f), "no {f} point");
        assert!(json["cheapest"].as_array().unwrap().iter().any(|c| c["family"] == f), "no cheapest {f}");
    }
    for p in points {
        for key in ["family", "method", "knob", "error_unit", "reference"] {
            assert!(p[key].as_str().is_some_and(|s| !s.is_empty()), "{key} of {p}");
        }
        let error = p["error"].as_f64().unwrap();
        assert!(error.is_finite() && error >= 0.0, "{p}");
        let (t, lo, hi) =
            (p["time_s"].as_f64().unwrap(), p["time_min_s"].as_f64().unwrap(), p["time_max_s"].as_f64().unwrap());
        assert!(t > 0.0 && lo > 0.0 && lo <= t && t <= hi, "{p}");
        assert!(p["repeats"].as_u64().unwrap() >= 1, "{p}");
    }
    // Tessellation: the mesher's promise, and the bench's error is the true one, measured here on the
    // build's own STL at the same bound (the bench measures the f32 coordinates the STL stores).
    let ours: Vec<&Value> =
        points.iter().filter(|p| p["family"] == "tessellation" && p["method"] == "lensmold structured grid").collect();
    assert!(ours.len() >= 2);
    for p in ours {
        let knob = p["knob"].as_str().unwrap();
        let dev: f64 = knob.split_whitespace().nth(1).unwrap().parse().unwrap();
        let error = p["error"].as_f64().unwrap();
        assert!(error <= dev, "{knob}: measured {error} > bound");
        assert!(error > 0.3 * dev, "{knob}: measured {error} is suspiciously far inside the bound");
        let outside = stl_deviation(&dir, dev);
        assert!(
            outside <= error * (1.0 + 1e-9) && outside >= 0.97 * error,
            "{knob}: bench {error}, from the STL {outside}"
        );
    }
    let bound = &json["surrogate_bound"];
    assert!(bound["max_height_error_mm"].as_f64().unwrap() < bound["sphere_max_height_error_mm"].as_f64().unwrap());

    // The chart: XML, one log-log panel per family and unit, decade labels on both axes of each, each
    // at the log of the number it names; every measured rung labelled with its knob in its family's
    // panel, every reference rung (error 0) marked there.
    let svg = run_python_check("svg_texts.py", &[dir.path().join("out/speed-accuracy.svg")]);
    assert_eq!(svg["root"], "{http://www.w3.org/2000/svg}svg");
    let texts = svg["texts"].as_array().unwrap();
    let panels = texts.iter().filter_map(|t| t["panel"].as_u64()).max().map_or(0, |k| k + 1);
    assert!(panels >= FAMILIES.len() as u64, "{panels} panels for {} families", FAMILIES.len());
    for k in 0..panels {
        let in_panel: Vec<&Value> = texts.iter().filter(|t| t["panel"].as_u64() == Some(k)).collect();
        // Tick labels: the x axis's centred under the plot (y 420), the y axis's right-aligned at x 72.
        let axis = |pick: &dyn Fn(&Value) -> bool, coord: &str| -> Vec<(f64, f64)> {
            in_panel
                .iter()
                .filter(|t| pick(t))
                .map(|t| (t["text"].as_str().unwrap().parse::<f64>().unwrap(), t[coord].as_f64().unwrap()))
                .collect()
        };
        let x = axis(&|t| t["anchor"] == "middle" && t["y"].as_f64() == Some(420.0), "x");
        let y = axis(&|t| t["anchor"] == "end" && t["x"].as_f64() == Some(72.0), "y");
        for (name, ticks) in [("x", &x), ("y", &y)] {
            assert!(ticks.len() >= 2, "panel {k}: {name} ticks {ticks:?}");
            for &(v, _) in ticks {
                let m = v / 10f64.powf(v.log10().floor());
                assert!([1.0, 2.0, 5.0].iter().any(|&d| (m - d).abs() < 1e-9), "panel {k}: {name} tick {v}");
            }
            // Log spacing: position is linear in log10(value).
            let (a, b) = (ticks[0], ticks[ticks.len() - 1]);
            for &(v, pos) in ticks.iter() {
                let want = a.1 + (b.1 - a.1) * (v.log10() - a.0.log10()) / (b.0.log10() - a.0.log10());
                assert!(
                    (pos - want).abs() < 0.05,
                    "panel {k}: {name} tick {v} at {pos}, log spacing puts it at {want}"
                );
            }
        }
    }
    let labels = |k: u64| -> Vec<&str> {
        texts.iter().filter(|t| t["panel"].as_u64() == Some(k)).filter_map(|t| t["text"].as_str()).collect()
    };
    let title_of = |k: u64| labels(k).first().copied().unwrap_or("");
    for f in FAMILIES {
        let mine: Vec<u64> = (0..panels).filter(|&k| title_of(k).starts_with(f)).collect();
        assert!(!mine.is_empty(), "no panel titled {f}");
        let shown: Vec<&str> = mine.iter().flat_map(|&k| labels(k)).collect();
        for p in points.iter().filter(|p| p["family"] == f) {
            let knob = p["knob"].as_str().unwrap();
            if p["error"].as_f64().unwrap() > 0.0 {
                assert!(shown.contains(&knob), "{f}: rung {knob} unlabelled in {shown:?}");
            } else {
                assert!(shown.iter().any(|l| l.starts_with("reference: ")), "{f}: reference {p} unmarked");
            }
        }
    }
}

#[test]
fn bench_rejects_bad_flags_and_specs_and_writes_nothing() {
    let dir = Dir::new();
    let out = dir.command().args(["bench", "--quick", "--levels", "3", "-o", "out"]).run().assert_code(2);
    assert!(out.stderr.contains("--levels"), "{}", out.stderr);
    let bad = dir.create("bad.toml", "[array]\nrows = 0\n");
    let out = dir.command().args(["bench", "--quick", "-o", "out"]).arg(&bad).run().assert_code(2);
    assert!(out.stderr.contains("array.rows"), "{}", out.stderr);
    assert!(!dir.exists("out"), "{:?}", dir.files());
}
