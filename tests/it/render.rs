//! `lensmold render`: the adaptive against the rigid array on the default spec through the library
//! (the paper's Fig 11 claim as a number), the flags' errors through the real executable (exit 2, the
//! flag named, nothing on disk), and the PNGs read back by Pillow, with a Pillow-made user scene.

use lensmold::imaging::scene::{SceneTexture, Sinusoids};
use lensmold::imaging::{capture, default_frequencies, study, Bend, ImagingConfig};
use lensmold::mechanics::{ModelConfig, ModelKind};
use lensmold::optics::psf::Scene;
use lensmold::optics::FrontModel;
use lensmold::spec::Spec;
use serde_json::Value;

use crate::cli_util::Dir;
use crate::interop::run_python_check;

/// The default spec's imaging at `kappa_t`, as `lensmold render` sets it up by default.
fn prototype(kappa_t: &[f64], scene: Scene) -> (ImagingConfig, ModelKind, ModelConfig) {
    prototype_bent(kappa_t, scene, Bend::Uniform)
}

/// The same with the bend profile `bend`.
fn prototype_bent(kappa_t: &[f64], scene: Scene, bend: Bend) -> (ImagingConfig, ModelKind, ModelConfig) {
    let spec = Spec::default_spec();
    let mut optics = spec.optics().clone();
    optics.kappa_t = kappa_t.to_vec();
    optics.rel_tol = lensmold::cli::render::DEFAULT_REL_TOL;
    optics.front = FrontModel::FittedSphere;
    optics.fov_budget = None; // as the CLI: the render states its own accuracy
    optics.scene_distance = match scene {
        Scene::Infinite => None,
        Scene::Finite(z) => Some(z),
    };
    let (kind, config) = spec.model().unwrap();
    let cfg = ImagingConfig { sweep: spec.sweep_config(&optics), cols: 33, rows: 33, bend };
    (cfg, kind, config)
}

#[test]
fn at_0_085_the_rigid_array_aliases_far_more_than_the_adaptive_and_flat_they_are_equal() {
    // The default spec (scene at infinity), then a scene 1 m away, where the flat sheet samples the
    // scene at a non-zero step too (at infinity it sees one direction and both figures are 0).
    for (scene, min_ratio) in [(Scene::Infinite, 50.0), (Scene::Finite(1000.0), 20.0)] {
        let (cfg, kind, config) = prototype(&[0.0, 0.085], scene);
        let (w, kappa) = (7.0, 0.085 / 23.0);
        let (widest, flat_nyquist) = match scene {
            Scene::Infinite => (0.5 / (w * kappa), f64::INFINITY),
            Scene::Finite(z) => (0.5 / (w * (1.0 + z * kappa)), 0.5 / w),
        };
        let (lo, hi) = default_frequencies(&cfg).unwrap();
        assert!(
            hi > widest && hi < flat_nyquist,
            "the high frequency is above the bent array's Nyquist, below the flat one's"
        );
        let s =
            study(&cfg, kind, &config, &SceneTexture::Sinusoids(Sinusoids::two(lo, hi)), &mut |_, _, _| {}).unwrap();
        let (flat, bent) = (&s.curvatures[0], &s.curvatures[1]);
        assert_eq!(flat.adaptive, flat.rigid, "flat, the adaptive array is the rigid one");
        let ratio = bent.rigid.aliasing / bent.adaptive.aliasing;
        eprintln!(
            "{scene:?} κT 0.085: aliasing rigid {} adaptive {} ratio {ratio}",
            bent.rigid.aliasing, bent.adaptive.aliasing
        );
        assert!(ratio > min_ratio && bent.rigid.aliasing > 0.1, "{scene:?}: ratio {ratio}");
        // The rigid figure against the lens's transfer function: the alias carries |H(f_hi)|² of the
        // energy, the reproduced low frequency |H(f_lo)|² (equal scene amplitudes; over 33 samples the
        // two sums of squares agree to within a few per cent).
        let h = |f: f64| bent.rigid_psfs.along[0].mtf(f).powi(2);
        let expected = h(hi) / (h(hi) + h(lo));
        assert!((bent.rigid.aliasing - expected).abs() < 0.05 * expected, "{} vs {expected}", bent.rigid.aliasing);
        // A constant scene gives a constant image through the traced PSFs (each normalised to unit energy).
        let grey = SceneTexture::Sinusoids(Sinusoids { mean: 0.37, components: vec![] });
        for psfs in [&bent.adaptive_psfs, &bent.rigid_psfs] {
            let c = capture(&grey, &bent.sampling, psfs);
            assert!(c.values.iter().all(|v| (v - 0.37).abs() < 1e-12), "{:?}", &c.values[..4]);
        }
    }
}

#[test]
fn a_sharp_bend_aliases_in_the_bend_only_and_a_constant_profile_is_the_uniform_render() {
    // The paper's Fig 2c on the default spec at κT 0.085, the scene 1 m away (at infinity the flat parts
    // each see one direction and carry no signal to alias).
    let scene_at = Scene::Finite(1000.0);
    let run = |bend: Bend| {
        let (cfg, kind, config) = prototype_bent(&[0.085], scene_at, bend);
        let (lo, hi) = default_frequencies(&cfg).unwrap();
        let s = study(&cfg, kind, &config, &SceneTexture::Sinusoids(Sinusoids::two(lo, hi)), &mut |_, _, _| {});
        (s.unwrap().curvatures.remove(0), hi)
    };
    let (uniform, _) = run(Bend::Uniform);
    // A sharp bend as wide as the sheet is a constant κ: the same sampling, PSFs and captures as the
    // uniform bend, to rounding.
    let (whole, _) = run(Bend::Sharp { width: 1.0 });
    let close = |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    assert!(close(&whole.sampling.u, &uniform.sampling.u));
    assert_eq!((&whole.adaptive_psfs, &whole.rigid_psfs), (&uniform.adaptive_psfs, &uniform.rigid_psfs));
    for (a, b) in [(&whole.adaptive, &uniform.adaptive), (&whole.rigid, &uniform.rigid)] {
        assert!(close(&a.capture.values, &b.capture.values) && (a.aliasing - b.aliasing).abs() < 1e-12);
    }
    // The middle third bent: 11 lenses at κT 0.085 between two flat parts of 11.
    let (sharp, hi) = run(Bend::Sharp { width: Bend::SHARP_WIDTH });
    let (w, kappa) = (7.0, 0.085 / 23.0);
    assert_eq!(sharp.sampling.regions(), vec![(0, 10, 0.0), (11, 21, kappa), (22, 32, 0.0)]);
    // The sampling theorem: the flat parts' Nyquist 1/(2w) is above the scene's high frequency, the
    // bent part's 1/(2w(1 + zκ)) below it.
    assert!(hi < 0.5 / w && hi > 0.5 / (w * (1.0 + 1000.0 * kappa)));
    for (first, last) in [(0, 10), (22, 32)] {
        assert_eq!(sharp.rigid.aliasing_over(first, last), 0.0);
        assert_eq!(sharp.adaptive.aliasing_over(first, last), 0.0);
        // A flat part's lenses are undeformed in either array: the same values.
        for j in 0..33 {
            for i in first..=last {
                assert_eq!(sharp.adaptive.capture.get(i, j, 0), sharp.rigid.capture.get(i, j, 0));
            }
        }
    }
    let (ra, aa) = (sharp.rigid.aliasing_over(11, 21), sharp.adaptive.aliasing_over(11, 21));
    eprintln!("sharp bend κT 0.085, 1 m: bent part aliasing rigid {ra} adaptive {aa} ratio {}", ra / aa);
    assert!(ra > 0.1 && ra > 20.0 * aa, "bent part: rigid {ra}, adaptive {aa}");
    // In the bent part the rigid figure is the lens's transfer function's, as for the uniform bend.
    let h = |f: f64| sharp.rigid_psfs.along[0].mtf(f).powi(2);
    let (lo, _) = default_frequencies(&prototype(&[0.085], scene_at).0).unwrap();
    let expected = h(hi) / (h(hi) + h(lo));
    assert!((ra - expected).abs() < 0.1 * expected, "{ra} vs {expected}");
}

#[test]
fn bad_flags_are_errors_naming_the_flag_and_write_nothing() {
    let dir = Dir::new();
    dir.create("not.png", "hello");
    let cases: &[(&[&str], &str)] = &[
        (&["--size", "10"], "--size"),
        (&["--size", "4x300"], "--size"),
        (&["--kappa-t", "-0.6"], "--kappa-t"),
        (&["--kappa-t", "0"], "--kappa-t"),
        (&["--low-frequency", "-1"], "--low-frequency"),
        (&["--rel-tol", "2"], "--rel-tol"),
        (&["--scene-distance", "10"], "--scene-distance"),
        (&["--scene", "missing.png"], "--scene missing.png"),
        (&["--scene", "not.png"], "--scene not.png"),
        (&["--scene", "not.png", "--high-frequency", "1"], "--high-frequency"),
        (&["--bend", "zigzag"], "--bend"),
        (&["--bend-width", "0.5"], "--bend-width"),
        (&["--bend", "sharp", "--bend-width", "0"], "--bend-width"),
        (&["--bend", "sharp", "--bend-width", "1.5"], "--bend-width"),
        (&["--bend", "sharp", "--scene-distance", "100", "--kappa-t", "-0.4"], "--kappa-t -0.4"),
    ];
    for (args, flag) in cases {
        let out = dir.command().arg("render").args(*args).args(["-o", "out"]).run().assert_code(2);
        assert!(out.stderr.contains(flag), "{args:?}: {}", out.stderr);
        assert_eq!(dir.files(), ["not.png"], "{args:?} left files behind");
    }
}

/// Pillow's report of `files` in `dir/out`.
fn pillow(dir: &Dir, files: &[&str]) -> Value {
    let paths: Vec<_> = files.iter().map(|f| dir.path().join("out").join(f)).collect();
    run_python_check("check_png.py", &paths)["files"].clone()
}

/// Pillow's entry for `out/name`.
fn entry(dir: &Dir, r: &Value, name: &str) -> Value {
    r[dir.path().join("out").join(name).to_str().unwrap()].clone()
}

fn srgb8(v: f64) -> i64 {
    let e = if v <= 0.0031308 { 12.92 * v } else { 1.055 * v.powf(1.0 / 2.4) - 0.055 };
    (e * 255.0).round() as i64
}

#[test]
fn the_pngs_read_back_in_pillow_with_their_sizes_modes_and_values() {
    let dir = Dir::new();
    let spec = "name = \"small\"\n[array]\nrows = 5\ncols = 9\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";
    dir.create("small.toml", spec);
    dir.command()
        .args(["render", "small.toml", "--kappa-t", "0.085", "--size", "64x48", "-o", "out", "--quiet"])
        .run()
        .assert_success();
    // Same spec, same bytes: a second run into another folder writes identical files.
    dir.command()
        .args(["render", "small.toml", "--kappa-t", "0.085", "--size", "64x48", "-o", "again", "--quiet"])
        .run()
        .assert_success();
    let names: Vec<String> =
        dir.files().into_iter().filter_map(|f| f.strip_prefix("out/").map(str::to_string)).collect();
    assert_eq!(names.len(), 7, "{names:?}");
    for n in &names {
        assert!(dir.read(&format!("out/{n}")) == dir.read(&format!("again/{n}")), "{n} differs between runs");
    }
    let report: Value = serde_json::from_slice(&dir.read("out/render.json")).unwrap();
    let r = pillow(&dir, &["render.png", "scene.png", "adaptive-kt0.085.png", "rigid-kt0.085-lenses.png"]);
    let file = |n: &str| entry(&dir, &r, n);
    assert_eq!(file("scene.png")["size"], serde_json::json!([64, 48]));
    assert_eq!(file("adaptive-kt0.085.png")["size"], serde_json::json!([64, 48]));
    assert_eq!(file("rigid-kt0.085-lenses.png")["size"], serde_json::json!([9, 5]));
    // The sheet as a reader sees it: panels of 64x48 drawn at least 320 px high (whole multiples: 7x),
    // two side by side, the scene above; the caption in real type, a line of it at least 16 pixel rows tall (22 px
    // DejaVu Sans with its descenders; the old 5x7 bitmap font at 2x drew 14) and ending inside the
    // picture, not at its edge.
    let text = crate::interop::run_python_check(
        "check_text_band.py",
        &[dir.path().join("out/render.png").as_os_str(), "0".as_ref(), "50".as_ref()],
    );
    let (w, dark_rows) = (text["width"].as_f64().unwrap(), text["dark_rows"].as_f64().unwrap());
    assert!(w >= 2.0 * 7.0 * 64.0 && text["height"].as_f64().unwrap() >= 2.0 * 336.0, "{text}");
    assert!(dark_rows >= 16.0, "the caption is {dark_rows} rows tall: {text}");
    assert!(text["dark_x"][1].as_f64().unwrap() < w - 12.0, "the caption runs to the edge: {text}");
    for n in ["render.png", "scene.png", "adaptive-kt0.085.png", "rigid-kt0.085-lenses.png"] {
        assert_eq!(file(n)["mode"], "L", "{n}");
        assert_eq!(file(n)["srgb"], true, "{n}");
    }
    // scene.png against the two sinusoids evaluated here from render.json's field and frequencies.
    let f = |k: usize| report["frequencies"][k].as_f64().unwrap();
    let (a, b) = (report["scene"]["field"][0].as_f64().unwrap(), report["scene"]["field"][1].as_f64().unwrap());
    let scene = file("scene.png");
    let row = scene["row"].as_array().unwrap();
    for (x, v) in row.iter().enumerate() {
        let u = a + (x as f64 + 0.5) / 64.0 * (b - a);
        let tau = std::f64::consts::TAU;
        let s = 0.5 + 0.25 * (tau * f(0) * u).cos() + 0.25 * (tau * f(1) * u).cos();
        assert!((v.as_i64().unwrap() - srgb8(s)).abs() <= 1, "scene.png x {x}: {v} vs {}", srgb8(s));
    }
    // A lens image has one value per lens, varying along the bend only (a sinusoid scene).
    let lenses = file("rigid-kt0.085-lenses.png");
    assert!(lenses["distinct"].as_u64().unwrap() > 1 && lenses["distinct"].as_u64().unwrap() <= 9);

    // A user scene Pillow writes, one colour: every lens sees that colour (constant scene, constant
    // image) and the sRGB round trip gives its 8-bit values back.
    run_python_check(
        "check_png.py",
        &["--make", dir.path().join("grey.png").to_str().unwrap(), "40", "30", "200,90,30"],
    );
    dir.command()
        .args(["render", "small.toml", "--scene", "grey.png", "--kappa-t", "0.04,0.085", "--size", "32x32"])
        .args(["-o", "out", "--quiet"])
        .run()
        .assert_success();
    let r = pillow(&dir, &["adaptive-kt0.04-lenses.png", "rigid-kt0.085-lenses.png", "render.png"]);
    let file = |n: &str| entry(&dir, &r, n);
    for n in ["adaptive-kt0.04-lenses.png", "rigid-kt0.085-lenses.png"] {
        let p = file(n);
        assert_eq!((p["mode"].as_str(), p["size"].clone()), (Some("RGB"), serde_json::json!([9, 5])), "{n}");
        assert_eq!(p["distinct"], 1, "{n}");
        assert_eq!(p["row"][0], serde_json::json!([200, 90, 30]), "{n}");
    }
    assert_eq!(file("render.png")["mode"], "RGB");
}
