//! The real `lensmold` executable in a temporary folder: exit codes, messages, outputs on disk.

use crate::cli_util::Dir;

const SMALL: &str = "name = \"small\"\n[array]\nrows = 2\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

#[test]
fn spec_prints_the_embedded_default_which_builds() {
    let dir = Dir::new();
    let out = dir.command().arg("spec").run().assert_success();
    let spec = lensmold::spec::Spec::from_toml(&out.stdout).unwrap();
    assert_eq!(spec, lensmold::spec::Spec::default_spec());
}

#[test]
fn invalid_spec_exits_2_names_the_key_and_writes_nothing() {
    let dir = Dir::new();
    dir.create("bad.toml", SMALL.replace("lens_radius = 7.5", "lens_radius = 3"));
    let out = dir.command().args(["build", "bad.toml", "-o", "out"]).run().assert_code(2);
    let err = &out.stderr;
    assert!(err.contains("array.lens_radius = 3.0") && err.contains("half-diagonal"), "{err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "one error: {err}");
    assert_eq!(dir.files(), ["bad.toml"], "nothing partial on disk");
    assert!(out.stdout.is_empty());
}

#[test]
fn spec_from_stdin() {
    let dir = Dir::new();
    dir.command().args(["build", "-", "-o", "o", "-q"]).stdin(SMALL).run().assert_success();
    assert!(dir.exists("o/mold.step"));
}

#[test]
fn missing_spec_file_exits_2() {
    let dir = Dir::new();
    let out = dir.command().args(["build", "nope.toml"]).run().assert_code(2);
    assert!(out.stderr.contains("reading spec nope.toml"), "{}", out.stderr);
}

#[test]
fn bad_arguments_exit_2() {
    Dir::new().command().args(["build", "--frobnicate"]).run().assert_code(2);
}

#[test]
fn build_writes_every_file_deterministically_and_lists_it() {
    let dir = Dir::new();
    dir.create("small.toml", SMALL);
    let a = dir.command().args(["build", "small.toml", "-o", "a", "--quiet"]).run().assert_success();
    assert!(a.stderr.is_empty(), "quiet build prints nothing on stderr: {}", a.stderr);
    assert!(a.stdout.contains("built small"), "{}", a.stdout);
    // Default output folder is output/<spec name>.
    dir.command().args(["build", "small.toml"]).run().assert_success();
    let manifest: serde_json::Value = serde_json::from_slice(&dir.read("a/build.json")).unwrap();
    let files = manifest["files"].as_array().unwrap();
    let mut names: Vec<&str> = files.iter().map(|f| f["name"].as_str().unwrap()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "aperture-sheet.drl",
            "aperture-sheet.dxf",
            "aperture-sheet.step",
            "aperture-sheet.stl",
            "aperture-sheet.svg",
            "fabrication.md",
            "lens-array.step",
            "lens-array.stl",
            "machining-residual.png",
            "mold-1-rough.ngc",
            "mold-2-dimples.ngc",
            "mold-3-walls.ngc",
            "mold-4-finish.ngc",
            "mold-drawing.dxf",
            "mold-drawing.svg",
            "mold.glb",
            "mold.step",
            "mold.stl",
            "setup.md"
        ]
    );
    for f in files {
        let name = f["name"].as_str().unwrap();
        let bytes_a = dir.read(&format!("a/{name}"));
        assert_eq!(bytes_a, dir.read(&format!("output/small/{name}")), "{name} differs between identical builds");
        assert_eq!(f["bytes"].as_u64().unwrap(), bytes_a.len() as u64);
        use sha2::Digest;
        let hex: String = sha2::Sha256::digest(&bytes_a).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(f["sha256"].as_str().unwrap(), hex, "{name}");
    }
    // No temporary files are left behind: exactly the listed files plus the manifest.
    let mut expect: Vec<String> = names.iter().map(|n| format!("a/{n}")).collect();
    expect.push("a/build.json".into());
    expect.sort();
    let got: Vec<String> = dir.files().into_iter().filter(|f| f.starts_with("a/")).collect();
    assert_eq!(got, expect);
}

#[test]
fn source_date_epoch_sets_the_step_time_stamp() {
    let dir = Dir::new();
    dir.create("s.toml", SMALL);
    dir.command()
        .args(["build", "s.toml", "-o", "o", "-q"])
        .env("SOURCE_DATE_EPOCH", "1700000000")
        .run()
        .assert_success();
    let step = String::from_utf8(dir.read("o/lens-array.step")).unwrap();
    // 1700000000 s after the epoch is 2023-11-14 22:13:20 UTC.
    assert!(step.contains("'2023-11-14T22:13:20'"), "{}", &step[..400]);
}

#[test]
fn failed_build_keeps_previous_outputs() {
    let dir = Dir::new();
    dir.create("s.toml", SMALL);
    dir.command().args(["build", "s.toml", "-o", "o", "-q"]).run().assert_success();
    let before = dir.read("o/mold.step");
    dir.create("s.toml", SMALL.replace("pitch = 7", "pitch = -7"));
    dir.command().args(["build", "s.toml", "-o", "o", "-q"]).run().assert_code(2);
    assert_eq!(dir.read("o/mold.step"), before);
}
