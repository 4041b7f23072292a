//! The mold's G-code judged from outside: LinuxCNC's stand-alone interpreter (`rs274`, Debian's
//! `linuxcnc-uspace`) reads every program without an error, and its canonical machining commands —
//! parsed here — stay inside the stock and the pocket, above the fixture, and with the ball tips never
//! below the cavity floor as the README describes it (sphere caps, computed here); OpenCAMLib's
//! drop-cutter on the exported `mold.stl` agrees with the finishing path's heights within the STL's
//! deviation; Pillow reads the residual map; the simulation's figures meet the limits.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde_json::Value;

use crate::cases::{build, build_text, Built, Case, DEFAULT};
use crate::interop::{num, run_python_check};

/// A small array of the prototype's cells (the programs of the 33x33 default take minutes to interpret).
const SMALL: Case = Case { name: "cam-4x5", rows: 4, cols: 5, ..DEFAULT };

/// A fine pitch (1.2 mm) that no tool of the 7 mm defaults fits, given as `[array]` alone: the tools
/// follow the geometry. `corner_radius` restates the rule's pick (see the test).
const FINE: Case =
    Case { name: "cam-fine", rows: 6, cols: 6, pitch: 1.2, radius: 1.3, thickness: 2.0, corner_radius: 2.0, ..DEFAULT };

/// `rs274`: `$LENSMOLD_RS274`, else on PATH (tests/run installs Debian's linuxcnc-uspace).
fn rs274() -> PathBuf {
    let p = std::env::var_os("LENSMOLD_RS274").map_or_else(|| PathBuf::from("/usr/bin/rs274"), PathBuf::from);
    assert!(
        p.is_file(),
        "{} does not exist: run tests/run (it installs linuxcnc-uspace) or set LENSMOLD_RS274",
        p.display()
    );
    p
}

/// One canonical motion: its end point, and for arcs the midpoint of the arc (from rs274's centre and
/// rotation, so the arc's sense as the interpreter understood it is what gets checked).
#[derive(Debug, Clone, Copy)]
struct Canon {
    start: [f64; 3],
    end: [f64; 3],
    mid: Option<[f64; 3]>,
    feed: bool,
}

/// Runs `rs274 -g` on `program` with a tool table of the build's tools; returns the motions.
fn interpret(built: &Built, program: &Path) -> Vec<Canon> {
    let tools = &built.manifest["machining"]["programs"];
    let mut table = String::new();
    for p in tools.as_array().unwrap() {
        let t = &p["tool"];
        table.push_str(&format!("T{n} P{n} D{} Z0 ;{}\n", num(t, "diameter"), t["kind"], n = t["number"]));
    }
    let tbl = built.dir.create("tools.tbl", table);
    let out = built.dir.path().join("canon.txt");
    // rs274 keeps its tool table in `$HOME/.tool.mmap`, truncated and rewritten by every run: runs that
    // share a HOME (the tests run in parallel) die of SIGBUS when another truncates the mapping under
    // them. Each build gets its own HOME; its runs are sequential.
    let home = built.dir.path().join("rs274-home");
    std::fs::create_dir_all(&home).expect("rs274's HOME");
    let run = Command::new(rs274())
        .env("HOME", &home)
        .arg("-t")
        .arg(&tbl)
        .arg("-g")
        .arg(program)
        .arg(&out)
        .stdin(Stdio::null())
        .output()
        .expect("rs274 runs");
    let text = std::fs::read_to_string(&out).unwrap_or_default();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "rs274 failed ({}) on {}: {stdout}\n{}",
        run.status,
        program.display(),
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(
        !stdout.to_lowercase().contains("error") && !text.to_lowercase().contains("error"),
        "rs274 reported an error: {stdout}"
    );
    assert!(
        text.contains("PROGRAM_END"),
        "the program did not run to M30: {}",
        &text[text.len().saturating_sub(500)..]
    );
    let args = |line: &str| -> Vec<f64> {
        let inner = &line[line.find('(').unwrap() + 1..line.rfind(')').unwrap()];
        inner.split(',').map(|s| s.trim().parse().unwrap()).collect()
    };
    let mut plane = "XY";
    let mut at = [0.0f64; 3];
    let mut moves = Vec::new();
    for line in text.lines() {
        if line.contains("SELECT_PLANE(") {
            plane = if line.contains("XZ") {
                "XZ"
            } else if line.contains("YZ") {
                "YZ"
            } else {
                "XY"
            };
        } else if line.contains("STRAIGHT_FEED(") || line.contains("STRAIGHT_TRAVERSE(") {
            let a = args(line);
            moves.push(Canon { start: at, end: [a[0], a[1], a[2]], mid: None, feed: line.contains("FEED(") });
            at = [a[0], a[1], a[2]];
        } else if line.contains("ARC_FEED(") {
            // ARC_FEED(first_end, second_end, first_axis, second_axis, rotation, axis_end, a, b, c): the
            // first and second axes are (X, Y) in XY, (Z, X) in XZ, (Y, Z) in YZ.
            let a = args(line);
            let (fi, si, ni) = match plane {
                "XY" => (0, 1, 2),
                "XZ" => (2, 0, 1),
                _ => (1, 2, 0),
            };
            let mut end = [0.0; 3];
            end[fi] = a[0];
            end[si] = a[1];
            end[ni] = a[5];
            let (c1, c2) = (a[2], a[3]);
            let t0 = (at[si] - c2).atan2(at[fi] - c1);
            let t1 = (end[si] - c2).atan2(end[fi] - c1);
            let mut sweep = t1 - t0;
            if a[4] > 0.0 {
                while sweep <= 1e-12 {
                    sweep += std::f64::consts::TAU;
                }
            } else {
                while sweep >= -1e-12 {
                    sweep -= std::f64::consts::TAU;
                }
            }
            let rho = (at[fi] - c1).hypot(at[si] - c2);
            let tm = t0 + 0.5 * sweep;
            let mut mid = [0.0; 3];
            mid[fi] = c1 + rho * tm.cos();
            mid[si] = c2 + rho * tm.sin();
            mid[ni] = 0.5 * (at[ni] + end[ni]);
            moves.push(Canon { start: at, end, mid: Some(mid), feed: true });
            at = end;
        }
    }
    assert!(moves.len() > 10, "rs274 produced only {} motions", moves.len());
    moves
}

/// The cavity floor of `c` at `(x, y)` in the pocket: the README's mold frame (dimple bottoms at
/// `floor`, cell `(i, j)` of the lenses' and the trim rings' cells the lower cap of a sphere of radius
/// `s·R` about its cell centre).
fn floor_z(c: &Case, x: f64, y: f64) -> f64 {
    let (s, w) = (c.scale(), c.scale() * c.pitch);
    let i = (x / w).floor().clamp(0.0, c.mold_cols() as f64 - 1.0);
    let j = (y / w).floor().clamp(0.0, c.mold_rows() as f64 - 1.0);
    let (cx, cy) = ((i + 0.5) * w, (j + 0.5) * w);
    let big_r = s * c.radius;
    c.floor + big_r - (big_r * big_r - (x - cx).powi(2) - (y - cy).powi(2)).max(0.0).sqrt()
}

/// The highest floor point under a flat tip of radius `r` at `(x, y)` and the bound on how much the
/// sampling can miss: the floor rises away from the dimple axes, so the maximum over the disc is on its
/// rim or at a grid corner inside it; the rim is sampled every 0.1°, where the floor changes by at most
/// `slope·r·π/1800` between samples (`slope` the steepest, at a cell corner: `(w/√2)/√(R² − w²/2)`),
/// plus the programs' 4-decimal rounding.
fn disc_floor_max(c: &Case, x: f64, y: f64, r: f64) -> (f64, f64) {
    let mut high = f64::NEG_INFINITY;
    for k in 0..3600 {
        let t = std::f64::consts::TAU * k as f64 / 3600.0;
        high = high.max(floor_z(c, x + r * t.cos(), y + r * t.sin()));
    }
    let w = c.scale() * c.pitch;
    for (i, j) in [(x - r, y - r), (x + r, y - r), (x - r, y + r), (x + r, y + r)] {
        let (gx, gy) = ((i / w).round() * w, (j / w).round() * w);
        if (gx - x).hypot(gy - y) <= r {
            high = high.max(floor_z(c, gx, gy));
        }
    }
    let (big_r, hd) = (c.scale() * c.radius, w / 2f64.sqrt());
    let slope = hd / (big_r * big_r - hd * hd).sqrt();
    (high, slope * r * std::f64::consts::PI / 1800.0 + 1e-4)
}

#[test]
fn programs_run_in_linuxcncs_interpreter_and_stay_in_the_stock_and_above_the_floor() {
    let arcs = programs_stay_in_the_stock_and_above_the_floor(&SMALL, &build(&SMALL));
    assert!(arcs > 100, "the finishing path states the dimple stretches as arcs: {arcs}");
}

/// Every program of `b` (a build of `case`) runs in `rs274` to M30 without an error, its motions stay in
/// the stock and the pocket, the balls' tips on or above the floor, the flat tips above the floor by
/// the allowance (dimples) or above the field's top (the others), the ball arcs in the bowls. Returns
/// the number of arcs in the finishing program.
fn programs_stay_in_the_stock_and_above_the_floor(case: &Case, b: &Built) -> usize {
    let m = &b.manifest["machining"];
    let programs = m["programs"].as_array().unwrap();
    let ops: Vec<&str> = programs.iter().map(|p| p["operation"].as_str().unwrap()).collect();
    // The trim ring holds the finishing ball's wall band (README): no rim pass.
    let want: &[&str] = if case.trim_rings == 0 {
        &["rough", "dimples", "walls", "finish", "rim"]
    } else {
        &["rough", "dimples", "walls", "finish"]
    };
    assert_eq!(ops, want);
    let allowance = num(&b.manifest["spec"]["machining"], "stock_allowance");
    let [px, py] = case.pocket();
    let top = case.top();
    let relief = case.relief_centres();
    let mut finish_arcs = 0;
    for p in programs {
        let file = p["file"].as_str().unwrap();
        let text = std::fs::read_to_string(b.out(file)).unwrap();
        assert_eq!(text.lines().count() as f64, num(p, "lines"), "{file}: build.json's line count");
        for word in ["G21 G90 G17", "G54", "M6", "M3", "M8", "M30"] {
            assert!(text.contains(word), "{file} lacks {word}");
        }
        let r = 0.5 * num(&p["tool"], "diameter");
        let ball = p["tool"]["kind"] == "ball";
        let moves = interpret(b, &b.out(file));
        let mut arcs = 0;
        for mv in &moves {
            for q in std::iter::once(mv.end).chain(mv.mid) {
                let [x, y, z] = q;
                assert!(z > 0.0 && z <= top + 5.0 + 1e-9, "{file}: z {z} outside the stock's height (fixture at 0)");
                if z < top {
                    // Below the rim the tool is inside the pocket (or boring a relief at its centre).
                    let in_relief = relief.iter().any(|c| (c[0] - x).hypot(c[1] - y) < 1e-3);
                    let inside = x >= r - 1e-4 && y >= r - 1e-4 && x <= px - r + 1e-4 && y <= py - r + 1e-4;
                    assert!(in_relief || inside, "{file}: tool at ({x}, {y}, {z}) cuts a wall");
                    if ball {
                        // The tip is a point of the ball: it is never below the floor under it.
                        let f = floor_z(case, x, y);
                        assert!(z >= f - 1e-4, "{file}: ball tip at ({x}, {y}, {z}) is {} below the floor", f - z);
                    } else if p["operation"] == "dimples" {
                        // Below the pocket level the flat tip keeps the allowance over every floor point
                        // under it: the highest is on the tip's rim (or a grid corner inside it).
                        let high = disc_floor_max(case, x, y, r);
                        assert!(
                            z >= high.0 + allowance - high.1,
                            "{file}: flat tip at ({x}, {y}, {z}) is {} above the floor under it, less than the allowance {allowance}",
                            z - high.0
                        );
                    } else {
                        assert!(
                            z >= case.field_corner_z() - 1e-4,
                            "{file}: flat tip at ({x}, {y}, {z}) below the floor top"
                        );
                    }
                }
            }
            if let (Some(mid), true) = (mv.mid, ball) {
                arcs += 1;
                // The finishing arcs run in the dimples' bowls: the arc sags below its chord (the
                // long way round would rise through the sphere centre).
                let chord = 0.5 * (mv.start[2] + mv.end[2]);
                assert!(
                    mid[2] < chord,
                    "{file}: arc from {:?} to {:?} bulges up to {mid:?}: the wrong way round",
                    mv.start,
                    mv.end
                );
            }
        }
        if p["operation"] == "finish" {
            finish_arcs = arcs;
        }
    }
    finish_arcs
}

#[test]
fn finishing_heights_agree_with_opencamlibs_drop_cutter_on_the_stl() {
    let b = build(&SMALL);
    let finish = b.manifest["machining"]["programs"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| p["operation"] == "finish")
        .unwrap()
        .clone();
    let d = num(&finish["tool"], "diameter");
    let moves = interpret(&b, &b.out(finish["file"].as_str().unwrap()));
    // The points on the floor (below the field's top), every third one, leaving out the lines' ends
    // where the ball is tangent to a wall (OpenCAMLib then rests it on the wall's facets).
    let [px, py] = SMALL.pocket();
    let clear = |q: &[f64; 3]| q[0].min(q[1]).min(px - q[0]).min(py - q[1]) > 0.5 * d + 0.01;
    let on_floor: Vec<[f64; 3]> = moves
        .iter()
        .filter(|m| m.feed && m.end[2] < SMALL.field_corner_z() && clear(&m.end))
        .map(|m| m.end)
        .step_by(3)
        .collect();
    assert!(on_floor.len() > 500, "{} points", on_floor.len());
    let pts = b.dir.create("points.json", serde_json::to_vec(&on_floor).unwrap());
    let stl = b.out("mold.stl");
    let r: Value = run_python_check("check_ocl.py", &[stl.as_os_str(), d.to_string().as_ref(), pts.as_os_str()]);
    // The STL's facets are chords of the concave dimples, so they lie above the exact spheres by at
    // most mesh.max_deviation along the normal: OpenCAMLib's ball rests at most that over the cosine
    // of the steepest slope higher (the slope at a cell corner, sin θ = (w/√2)/R), never lower.
    // Margin: the programs' 4-decimal rounding and the STL's f32 coordinates (1e-4 mm together).
    let margin = 1e-4;
    let sin = SMALL.pitch / 2f64.sqrt() / SMALL.radius;
    let allowed = SMALL.max_dev / (1.0 - sin * sin).sqrt() + margin;
    let (lo, hi) = (num(&r, "min_diff"), num(&r, "max_diff"));
    eprintln!("OpenCAMLib vs the finishing path over {} points: diff in [{lo:.6}, {hi:.6}] mm", num(&r, "n"));
    assert!(lo >= -margin, "OpenCAMLib's ball sits {} below the programmed tip: a gouge", -lo);
    assert!(
        hi <= allowed,
        "OpenCAMLib's ball sits {hi} above the programmed tip, more than the STL deviation allows ({allowed})"
    );
}

#[test]
fn simulation_meets_the_scallop_budget_without_a_gouge_and_the_map_reads_back() {
    let b = build(&SMALL);
    let s = &b.manifest["machining"]["simulation"];
    let budget = 0.2 * SMALL.tolerance;
    assert!((num(s, "scallop_budget_mm") - budget).abs() < 1e-15);
    assert!(num(s, "max_gouge_mm") <= num(s, "error_mm"), "{s:#}");
    assert!(num(s, "max_residual_mm") <= budget, "{s:#}");
    assert!(
        num(s, "max_residual_mm") > 0.2 * budget,
        "a scallop budget met with nothing to spare is a sign the raster is too dense or the field is wrong: {s:#}"
    );
    // Under the lenses (inside the trim ring) the finish is the raster's alone: the scallop budget,
    // tighter than the mold.tolerance.
    assert!(num(s, "max_residual_optical_mm") <= budget, "{s:#}");
    assert!(num(s, "error_mm") <= 0.5 * budget + 1e-12, "{s:#}");
    assert_eq!(num(s, "max_wall_gouge_mm"), 0.0);
    // The roughing programs alone keep the allowance over the exact floor everywhere (within the
    // simulation's error) and the dimple roughing takes at least one of its levels off the depth the
    // ball would otherwise remove, the dimple depth at the grid corners R − √(R² − w²/2) plus the
    // allowance (closed form of the cells).
    let m = &b.manifest["spec"]["machining"];
    let allowance = num(m, "stock_allowance");
    assert!(num(s, "rough_min_left_mm") >= allowance - num(s, "error_mm"), "{s:#}");
    let (big_r, w) = (SMALL.scale() * SMALL.radius, SMALL.scale() * SMALL.pitch);
    let corner_depth = big_r - (big_r * big_r - 0.5 * w * w).sqrt();
    assert!(num(s, "rough_max_left_mm") <= corner_depth + allowance - num(m, "dimple_stepdown"), "{s:#}");
    // The map as a person reads it (Pillow): a picture wide enough for its 16 px type, and over the map
    // (a 200 px square inside it, from its top-left corner at (90, 70)) a full colour range — the
    // scallops' 0 … 10 µm spread over the scale's lower two thirds, not the near-white of a scale that
    // ran to the tolerance (74 colours there) — and no pixel of the gouge colour.
    let r = run_python_check(
        "check_residual_png.py",
        &[b.out("machining-residual.png").as_os_str(), "95".as_ref(), "75".as_ref(), "295".as_ref(), "275".as_ref()],
    );
    assert_eq!((r["format"].as_str(), r["mode"].as_str()), (Some("PNG"), Some("RGB")), "{r}");
    assert!(num(&r, "width") >= 800.0 && num(&r, "height") >= 700.0, "{r}");
    assert!(num(&r, "distinct") >= 200.0 && num(&r, "luminance_stddev") >= 20.0, "an empty colour range: {r}");
    assert!(num(&r, "white_share") < 0.05, "the map is blank: {r}");
    assert_eq!(num(&r, "gouge"), 0.0, "the map shows a gouge: {r}");
    let setup = std::fs::read_to_string(b.out("setup.md")).unwrap();
    for p in b.manifest["machining"]["programs"].as_array().unwrap() {
        assert!(setup.contains(p["file"].as_str().unwrap()), "setup.md lists {}", p["file"]);
    }
    assert!(!setup.contains("FAIL"), "{setup}");
}

#[test]
fn a_fine_pitch_spec_without_machining_keys_builds_with_tools_that_fit() {
    let toml = "name = \"cam-fine\"\n[array]\nrows = 6\ncols = 6\npitch = 1.2\nlens_radius = 1.3\nthickness = 2\n";
    let b = build_text(&FINE, toml);
    // The README's rule by hand: the largest of 10, 8, 6, 5, 4, 3, 2, 1, 0.5, 0.4, 0.3, 0.2 (at most the
    // fixed default) that fits. Rough: D + 2 x 0.3 < 9.6 (the pocket: 6 lenses and the trim ring's 2
    // cells) gives 8. Dimples: 0.75 D + 0.3 <= 0.6 (half the pitch) gives 0.4. Reliefs (at most Ø6):
    // D/2 < 2 x 1.2 and D < 9.6 give 4, radius 2.
    let spec = &b.manifest["spec"];
    assert_eq!(num(&spec["machining"], "rough_diameter"), 8.0);
    assert_eq!(num(&spec["machining"], "dimple_diameter"), 0.4);
    assert_eq!(num(&spec["mold"], "corner_radius"), 2.0);
    let arcs = programs_stay_in_the_stock_and_above_the_floor(&FINE, &b);
    assert!(arcs >= FINE.cells(), "the finishing path states the dimple stretches as arcs: {arcs}");
    let s = &b.manifest["machining"]["simulation"];
    assert!(num(s, "max_gouge_mm") <= num(s, "error_mm"), "{s:#}");
    assert_eq!(num(s, "max_wall_gouge_mm"), 0.0, "{s:#}");
    assert!(num(s, "max_residual_mm") <= 0.2 * FINE.tolerance, "{s:#}");
    assert!(num(s, "rough_min_left_mm") >= num(&spec["machining"], "stock_allowance") - num(s, "error_mm"), "{s:#}");
}

/// Without trim rings the outer lenses' cells meet the pocket walls, where no ball finishes the floor:
/// the smallest ball (the rim pass) leaves a fillet along each wall. The optics sees it, so the
/// simulation's figure under the lenses exceeds mold.tolerance, setup.md says FAIL, and the build warns,
/// naming the key that fixes it; the worst residual lies within the rim ball's wall band (closed form
/// `a + R(r − a)/(R − r)` from a wall, `a` = half the mold pitch) of a pocket wall.
#[test]
fn without_trim_rings_the_wall_fillet_reaches_the_lenses_and_fails_the_tolerance() {
    let case = Case { name: "cam-no-ring", trim_rings: 0, ..SMALL };
    let b = build(&case);
    let m = &b.manifest["machining"];
    let rim = m["programs"].as_array().unwrap().iter().find(|p| p["operation"] == "rim").expect("a rim pass");
    let r = 0.5 * num(&rim["tool"], "diameter");
    let s = &m["simulation"];
    let worst = num(s, "max_residual_optical_mm");
    assert!(worst > case.tolerance, "the wall fillet stays within the tolerance: {s:#}");
    let (big_r, a) = (case.scale() * case.radius, 0.5 * case.scale() * case.pitch);
    let band = a + big_r * (r - a) / (big_r - r);
    let at = s["max_residual_optical_at"].as_array().unwrap();
    let (x, y) = (at[0].as_f64().unwrap(), at[1].as_f64().unwrap());
    let [px, py] = case.pocket();
    let to_wall = x.min(px - x).min(y).min(py - y);
    assert!(
        to_wall <= band + num(s, "resolution_mm"),
        "worst residual {worst} at ({x}, {y}), {to_wall} from a wall; band {band}"
    );
    let setup = std::fs::read_to_string(b.out("setup.md")).unwrap();
    assert!(setup.contains("FAIL"), "{setup}");
    assert!(b.stdout.contains("mold.trim_rings"), "the build's warnings name the fix: {}", b.stdout);
}
