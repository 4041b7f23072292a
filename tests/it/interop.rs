//! Drives the outside validators in `tests/interop/` and hands their one-object JSON reports to tests.
//!
//! The scripts only measure; tests assert against closed forms they compute themselves. A missing
//! validator is a failure, never a skip: a test suite that silently skips its interop checks proves
//! nothing, so every helper panics with the fix ("run tests/run ...") instead.

// Helpers for every topic module; not each one is used by every topic.
#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

const HINT: &str = "run tests/run to install the interop validators";

/// The crate root (where Cargo.toml is).
pub fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `tests/interop/`, where the check scripts live.
pub fn interop_dir() -> PathBuf {
    manifest_dir().join("tests").join("interop")
}

/// A file in `tests/fixtures/`.
pub fn fixture(name: &str) -> PathBuf {
    manifest_dir().join("tests").join("fixtures").join(name)
}

/// The venv Python with the validators: `$LENSMOLD_PYTHON`, else `.venv/bin/python` in the crate root.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("LENSMOLD_PYTHON") {
        let p = PathBuf::from(p);
        assert!(p.is_file(), "LENSMOLD_PYTHON={} does not exist; {HINT}", p.display());
        return p;
    }
    let p = manifest_dir().join(".venv").join("bin").join("python");
    assert!(p.is_file(), "no interop Python: LENSMOLD_PYTHON is unset and {} does not exist; {HINT}", p.display());
    p
}

/// The `node` executable: `$LENSMOLD_NODE`, else `node` on PATH.
pub fn node() -> PathBuf {
    std::env::var_os("LENSMOLD_NODE").map_or_else(|| PathBuf::from("node"), PathBuf::from)
}

/// The `node_modules` folder with `gltf-validator`: `$LENSMOLD_NODE_DIR`, else `tests/interop/node_modules`.
pub fn node_dir() -> PathBuf {
    let dir = std::env::var_os("LENSMOLD_NODE_DIR").map_or_else(|| interop_dir().join("node_modules"), PathBuf::from);
    assert!(
        dir.join("gltf-validator").join("package.json").is_file(),
        "gltf-validator is not installed in {}; {HINT}",
        dir.display()
    );
    dir
}

/// A check script that exited non-zero or printed something other than one JSON object.
#[derive(Debug)]
pub struct CheckFailure {
    pub command: String,
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
    /// The script's `{"error": ...}` object when it printed one.
    pub report: Option<Value>,
}

impl std::fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` exited with {:?} ({HINT} if a module is missing)\n--- stdout\n{}\n--- stderr\n{}",
            self.command, self.code, self.stdout, self.stderr
        )
    }
}

/// Runs `program args...` and parses its stdout as one JSON object; `Err` on a non-zero exit.
pub fn try_run_json(mut cmd: Command) -> Result<Value, CheckFailure> {
    let command = format!("{cmd:?}");
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot start {command}: {e}; {HINT}"));
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let report = serde_json::from_str::<Value>(stdout.trim()).ok();
    match (out.status.success(), report) {
        (true, Some(v)) if v.is_object() && v.get("error").is_none() => Ok(v),
        (_, report) => Err(CheckFailure { command, code: out.status.code(), stdout, stderr, report }),
    }
}

/// `python tests/interop/<script> args...`, `Err` when the script reports an error.
pub fn try_run_python_check<S: AsRef<OsStr>>(script: &str, args: &[S]) -> Result<Value, CheckFailure> {
    let mut cmd = Command::new(python());
    cmd.arg(interop_dir().join(script)).args(args);
    try_run_json(cmd)
}

/// `python tests/interop/<script> args...`; panics (with the script's output) unless it reports.
pub fn run_python_check<S: AsRef<OsStr>>(script: &str, args: &[S]) -> Value {
    try_run_python_check(script, args).unwrap_or_else(|e| panic!("{e}"))
}

/// OpenCASCADE's view of a STEP file (see `tests/interop/check_step.py` for the keys).
pub fn run_check_step(path: &Path) -> Value {
    run_python_check("check_step.py", &[path])
}

/// `run_check_step` with extra options, e.g. `["--volume-eps", "1e-9"]` or `["--pcurve-samples", "0"]`.
pub fn run_check_step_with(path: &Path, options: &[&str]) -> Value {
    let mut args: Vec<&OsStr> = vec![path.as_os_str()];
    args.extend(options.iter().map(OsStr::new));
    run_python_check("check_step.py", &args)
}

/// trimesh's view of an STL file (see `tests/interop/check_stl.py`).
pub fn run_check_stl(path: &Path) -> Value {
    run_python_check("check_stl.py", &[path])
}

/// The Khronos glTF validator's report on a .glb (see `tests/interop/check_glb.mjs`).
pub fn run_check_glb(path: &Path) -> Value {
    let mut cmd = Command::new(node());
    cmd.arg(interop_dir().join("check_glb.mjs")).arg(path).env("LENSMOLD_NODE_DIR", node_dir());
    try_run_json(cmd).unwrap_or_else(|e| panic!("{e}"))
}

/// A number from a report, with the key named when it is missing.
pub fn num(report: &Value, key: &str) -> f64 {
    report[key].as_f64().unwrap_or_else(|| panic!("report has no number `{key}`: {report:#}"))
}

/// The bar for every STEP file we write: OpenCASCADE reads it with no message and no console output,
/// the header names AP214 (AUTOMOTIVE_DESIGN), faces are ADVANCED_FACE (OpenCASCADE is silent about
/// FACE_SURFACE, CAM readers are not), and it holds exactly one closed solid that BRepCheck calls valid.
pub fn assert_step_clean(report: &Value) {
    let ctx = || format!("{report:#}");
    assert_eq!(report["read_ok"], true, "STEP read failed: {}", ctx());
    assert_eq!(report["messages"], serde_json::json!([]), "OpenCASCADE reported messages: {}", ctx());
    assert_eq!(report["console"], serde_json::json!([]), "OpenCASCADE printed on the console: {}", ctx());
    let schema = report["schema"].as_str().unwrap_or("");
    assert!(schema.starts_with("AUTOMOTIVE_DESIGN"), "FILE_SCHEMA is {schema:?}, not AP214: {}", ctx());
    assert!(report["entity_types"].get("FACE_SURFACE").is_none(), "FACE_SURFACE where AP214 wants ADVANCED_FACE");
    assert_eq!(report["n_solids"], 1, "expected one solid: {}", ctx());
    assert_eq!(report["n_shells_closed"], report["n_shells"], "an open shell: {}", ctx());
    assert_eq!(report["valid"], true, "BRepCheck_Analyzer says invalid: {}", ctx());
    assert_eq!(report["clean"], true, "{}", ctx());
}
