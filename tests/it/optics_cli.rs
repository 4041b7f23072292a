//! `[optics]` and the `lensmold trace` flags that override it: the spec's values are used when no
//! flag is given, a flag wins over the spec, a flag that breaks a spec rule is an error naming the
//! flag, and the built-in defaults are the spec's (one source: `OpticsSpec::default`).

use clap::Parser;

use lensmold::cli::trace::Resolved;
use lensmold::cli::{Cli, Command};
use lensmold::optics::psf::FovOptions;
use lensmold::optics::sweep::DEFAULT_KAPPA_T;
use lensmold::optics::FrontModel;
use lensmold::spec::Spec;

const ARRAY: &str = "[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

fn resolve(optics: &str, args: &[&str]) -> anyhow::Result<Resolved> {
    let spec = Spec::from_toml(&format!("{ARRAY}[optics]\n{optics}\n")).unwrap();
    let mut argv = vec!["lensmold", "trace"];
    argv.extend_from_slice(args);
    match Cli::try_parse_from(argv).expect("arguments parse").command {
        Command::Trace(t) => t.resolve(&spec),
        other => panic!("{other:?}"),
    }
}

#[test]
fn no_flags_means_the_built_in_defaults() {
    let r = resolve("", &[]).unwrap();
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
    let r = resolve(
        "kappa_t = [0, 0.085]\nscene_distance = 200\nfov_energy = 0.9\nrel_tol = 3e-3\nfront = \"fitted-sphere\"\nseed = 7\nmax_rays = 1000",
        &[],
    )
    .unwrap();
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
