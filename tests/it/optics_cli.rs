//! `[optics]` and the `lensmold trace` flags that override it: the spec's values are used when no
//! flag is given, a flag wins over the spec, a flag that breaks a spec rule is an error naming the
//! flag, and the built-in defaults are the spec's (one source: `OpticsSpec::default`). Then the trace
//! pipeline itself, through the library.
//!
//! The flag tests parse real command lines with `lensmold::cli::Cli`: what they test is the CLI (clap
//! parsing plus `TraceArgs::resolve`, the flag-over-spec rule), so they go through it. Everything else
//! uses the library: `Spec`, `Spec::sweep_config`, `lensmold::pipeline::trace`.

use clap::Parser;

use lensmold::cli::{Cli, Command};
use lensmold::mechanics::ModelKind;
use lensmold::optics::psf::FovOptions;
use lensmold::optics::sweep::DEFAULT_KAPPA_T;
use lensmold::optics::FrontModel;
use lensmold::pipeline::trace;
use lensmold::spec::{OpticsSpec, Spec};

const ARRAY: &str = "[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

fn spec(optics: &str) -> Spec {
    Spec::from_toml(&format!("{ARRAY}[optics]\n{optics}\n")).unwrap()
}

/// The optics settings in force for `optics` in the spec and `args` on the command line.
fn resolve(optics: &str, args: &[&str]) -> anyhow::Result<OpticsSpec> {
    let mut argv = vec!["lensmold", "trace"];
    argv.extend_from_slice(args);
    match Cli::try_parse_from(argv).expect("arguments parse").command {
        Command::Trace(t) => t.resolve(&spec(optics)),
        other => panic!("{other:?}"),
    }
}

#[test]
fn no_flags_means_the_spec_and_its_defaults_are_the_built_in_ones() {
    let s = spec("");
    assert_eq!(&resolve("", &[]).unwrap(), s.optics());
    let r = s.optics();
    let f = FovOptions::default();
    assert_eq!(r.kappa_t, DEFAULT_KAPPA_T.to_vec());
    assert_eq!(
        (r.scene_distance, r.fov_energy, r.rel_tol, r.seed, r.max_rays),
        (None, f.energy, f.rel_tol, f.seed, f.max_rays)
    );
    assert_eq!(r.front, FrontModel::Exact);
}

#[test]
fn spec_values_are_used_without_flags() {
    let optics = "kappa_t = [0, 0.085]\nscene_distance = 200\nfov_energy = 0.9\nrel_tol = 3e-3\nfront = \"fitted-sphere\"\nseed = 7\nmax_rays = 1000";
    let s = spec(optics);
    assert_eq!(&resolve(optics, &[]).unwrap(), s.optics());
    let r = s.optics();
    assert_eq!(r.kappa_t, vec![0.0, 0.085]);
    assert_eq!((r.scene_distance, r.fov_energy, r.rel_tol, r.seed, r.max_rays), (Some(200.0), 0.9, 3e-3, 7, 1000));
    assert_eq!(r.front, FrontModel::FittedSphere);
}

#[test]
fn flags_override_the_spec() {
    let spec =
        "kappa_t = [0]\nscene_distance = 200\nfov_energy = 0.9\nrel_tol = 3e-3\nfront = \"fitted-sphere\"\nseed = 7";
    let r = resolve(
        spec,
        &[
            "--kappa-t",
            "-0.04,0.05",
            "--scene-distance",
            "infinity",
            "--fov-energy",
            "0.5",
            "--rel-tol",
            "0.01",
            "--front",
            "exact",
            "--seed",
            "9",
            "--max-rays",
            "5",
        ],
    )
    .unwrap();
    assert_eq!(r.kappa_t, vec![-0.04, 0.05]);
    assert_eq!((r.scene_distance, r.fov_energy, r.rel_tol, r.seed, r.max_rays), (None, 0.5, 0.01, 9, 5));
    assert_eq!(r.front, FrontModel::Exact);
    assert_eq!(resolve("", &["--scene-distance", "500"]).unwrap().scene_distance, Some(500.0));
}

#[test]
fn a_flag_breaking_a_rule_names_the_flag() {
    for (args, needle) in [
        (&["--fov-energy", "1.2"][..], "--fov-energy 1.2: must be in (0, 1)"),
        (&["--rel-tol", "0"], "--rel-tol 0: must be in (0, 1)"),
        (&["--kappa-t", "0,-0.6"], "--kappa-t -0.6: every normalized curvature κT"),
        (&["--scene-distance", "30"], "--scene-distance 30: must be a distance in mm from the base greater than 46.0"),
        (&["--max-rays", "0"], "--max-rays 0"),
    ] {
        let e = resolve("", args).unwrap_err().to_string();
        assert!(e.contains(needle), "{args:?}: {e}");
    }
}

#[test]
fn trace_reads_optics_from_the_spec_and_flags_win() {
    use crate::cli_util::Dir;
    let dir = Dir::new();
    dir.create("s.toml", format!("{ARRAY}[optics]\nkappa_t = [0.085]\nrel_tol = 3e-2\nfront = \"fitted-sphere\"\n"));
    let base = ["trace", "s.toml", "--model", "analytic", "--json", "-q"];
    let out = dir.command().args(base).args(["-o", "a"]).run().assert_success();
    let v: serde_json::Value = serde_json::from_str(&out.stdout).unwrap();
    assert_eq!(v["rel_tol"], 3e-2);
    assert_eq!(v["front"], "fitted-sphere");
    assert_eq!(v["curves"].as_array().unwrap().len(), 1);
    assert_eq!(v["curves"][0]["kappa_t"], 0.085);
    // A bad value in the spec is exit code 2 with the key named; the flag then cannot rescue it
    // (the spec is validated as a whole before any flag is applied).
    dir.create("bad.toml", format!("{ARRAY}[optics]\nfov_energy = 1.2\n"));
    let bad = dir.command().args(["trace", "bad.toml", "-o", "b"]).run().assert_code(2);
    assert!(bad.stderr.contains("optics.fov_energy = 1.2: must be in (0, 1)"), "{}", bad.stderr);
    let flag = dir.command().args(["trace", "s.toml", "--fov-energy", "1.5", "-o", "c"]).run().assert_code(2);
    assert!(flag.stderr.contains("--fov-energy 1.5: must be in (0, 1)"), "{}", flag.stderr);
}

#[test]
fn front_names_are_the_flag_words() {
    use clap::ValueEnum;
    for &front in FrontModel::value_variants() {
        assert_eq!(front.to_possible_value().unwrap().get_name(), front.name());
        let s = spec(&format!("front = \"{}\"", front.name()));
        assert_eq!(s.optics().front, front);
        assert_eq!(resolve("", &["--front", front.name()]).unwrap().front, front);
    }
}

/// What a run reported, in order.
#[derive(Default)]
struct Recorder {
    stages: Vec<(String, Option<u64>)>,
    steps: Vec<String>,
}

impl lensmold::run::Progress for Recorder {
    fn stage(&mut self, name: &str, steps: Option<u64>) {
        self.stages.push((name.to_string(), steps));
    }
    fn step(&mut self, message: &str) {
        self.steps.push(message.to_string());
    }
}

#[test]
fn the_trace_pipeline_returns_what_the_cli_writes() {
    use crate::cli_util::Dir;
    let optics = "kappa_t = [0, 0.085]\nrel_tol = 3e-2\nfront = \"fitted-sphere\"\n";
    let s = spec(optics);
    let (_, config) = s.model().unwrap();
    let mut progress = Recorder::default();
    let run = trace::sweep(s.name(), &s.sweep_config(s.optics()), ModelKind::Analytic, &config, &mut progress).unwrap();
    let names: Vec<&str> = run.files.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "trace.json",
            "fov.svg",
            "fov.json",
            "psf.svg",
            "psf.json",
            "psf-cross.svg",
            "psf-cross.json",
            "mechanics.json",
            "section.svg",
            "section.json",
            "profiles.svg",
            "profiles.json",
            "r_prime.svg",
            "r_prime.json"
        ]
    );
    assert_eq!(run.json(), serde_json::to_vec_pretty(&run.report).unwrap());
    assert_eq!(run.report.curves.len(), 2);
    assert_eq!((run.report.model.as_str(), run.mechanics.rows.len()), ("analytic", 2));
    assert!(run.text.starts_with("lensmold trace: lens-array (model analytic, fitted-sphere front"), "{}", run.text);
    assert_eq!(progress.stages, [("tracing κT".to_string(), Some(2))]);
    assert_eq!(progress.steps.len(), 2);
    assert!(
        progress.steps[0].starts_with("κT 0: FOV_sim ") && progress.steps[0].ends_with(" rays"),
        "{:?}",
        progress.steps
    );
    assert!(progress.steps[1].starts_with("κT 0.085: FOV_sim "), "{:?}", progress.steps);

    // The CLI only writes and prints: the same bytes on disk, the table, then what it wrote.
    let dir = Dir::new();
    dir.create("s.toml", format!("{ARRAY}[optics]\n{optics}"));
    let out = dir.command().args(["trace", "s.toml", "--model", "analytic", "-q", "-o", "t"]).run().assert_success();
    for f in &run.files {
        assert!(dir.read(&format!("t/{}", f.name)) == f.bytes, "{} differs", f.name);
    }
    assert_eq!(dir.files().len(), 1 + run.files.len());
    let wrote = "wrote t/{trace.json, fov.svg, psf.svg, psf-cross.svg, mechanics.json, section.svg, profiles.svg, \
                 r_prime.svg} (+ .json data of each plot)\n";
    assert_eq!(out.stdout, run.text + wrote);
}
