//! The real `lensmold` executable in a temporary folder: exit codes, messages, outputs on disk.

use std::path::Path;
use std::process::{Command, Output};

fn lensmold(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lensmold")).args(args).current_dir(dir).output().expect("run lensmold")
}

const SMALL: &str = "name = \"small\"\n[array]\nrows = 2\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

#[test]
fn spec_prints_the_embedded_default_which_builds() {
    let tmp = tempfile::tempdir().unwrap();
    let out = lensmold(tmp.path(), &["spec"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let spec = lensmold::spec::Spec::from_toml(&text).unwrap();
    assert_eq!(spec, lensmold::spec::Spec::default_spec());
}

#[test]
fn invalid_spec_exits_2_names_the_key_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("bad.toml"), SMALL.replace("lens_radius = 7.5", "lens_radius = 3")).unwrap();
    let out = lensmold(tmp.path(), &["build", "bad.toml", "-o", "out"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("array.lens_radius = 3.0") && err.contains("half-diagonal"), "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "one error: {err}");
    assert!(!tmp.path().join("out").exists(), "nothing partial on disk");
    assert!(out.stdout.is_empty());
}

#[test]
fn missing_spec_file_exits_2() {
    let tmp = tempfile::tempdir().unwrap();
    let out = lensmold(tmp.path(), &["build", "nope.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("reading spec nope.toml"));
}

#[test]
fn bad_arguments_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    assert_eq!(lensmold(tmp.path(), &["build", "--frobnicate"]).status.code(), Some(2));
}

#[test]
fn build_writes_every_file_deterministically_and_lists_it() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("small.toml"), SMALL).unwrap();
    let a = lensmold(tmp.path(), &["build", "small.toml", "-o", "a", "--quiet"]);
    assert!(a.status.success(), "{}", String::from_utf8_lossy(&a.stderr));
    assert!(a.stderr.is_empty(), "quiet build prints nothing on stderr");
    // Default output folder is output/<spec name>.
    let b = lensmold(tmp.path(), &["build", "small.toml"]);
    assert!(b.status.success());
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(tmp.path().join("a/build.json")).unwrap()).unwrap();
    let files = manifest["files"].as_array().unwrap();
    assert!(files.len() >= 4);
    for f in files {
        let name = f["name"].as_str().unwrap();
        let bytes_a = std::fs::read(tmp.path().join("a").join(name)).unwrap();
        let bytes_b = std::fs::read(tmp.path().join("output/small").join(name)).unwrap();
        assert_eq!(bytes_a, bytes_b, "{name} differs between identical builds");
        assert_eq!(f["bytes"].as_u64().unwrap(), bytes_a.len() as u64);
        use sha2::Digest;
        let hex: String = sha2::Sha256::digest(&bytes_a).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(f["sha256"].as_str().unwrap(), hex, "{name}");
    }
    // Closed-form volume: 6 cells of the paper's cell, cross-checked against Simpson in the lib tests.
    let v = manifest["lens_array"]["volume_mm3"].as_f64().unwrap();
    assert!((v / 6.0 - 1098.77).abs() < 0.005, "{v}");
    // No temporary files are left behind.
    for e in std::fs::read_dir(tmp.path().join("a")).unwrap() {
        let n = e.unwrap().file_name().into_string().unwrap();
        assert!(!n.starts_with('.'), "temp file {n} left behind");
    }
}

#[test]
fn failed_build_keeps_previous_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), SMALL).unwrap();
    assert!(lensmold(tmp.path(), &["build", "s.toml", "-o", "o", "-q"]).status.success());
    let before = std::fs::read(tmp.path().join("o/mold.step")).unwrap();
    std::fs::write(tmp.path().join("s.toml"), SMALL.replace("pitch = 7", "pitch = -7")).unwrap();
    assert_eq!(lensmold(tmp.path(), &["build", "s.toml", "-o", "o", "-q"]).status.code(), Some(2));
    assert_eq!(std::fs::read(tmp.path().join("o/mold.step")).unwrap(), before);
}
