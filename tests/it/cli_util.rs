//! Runs the real `lensmold` executable in a fresh temporary directory and captures what it did, in the
//! spirit of ripgrep's `tests/util.rs`: a CLI test states the files it starts with, the command line,
//! and the exit code, output and files it expects.

// Helpers for the CLI topic modules; not each one is used by every topic.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

/// A fresh, empty working directory, deleted when dropped (unless [`Dir::kept`]).
pub struct Dir {
    path: PathBuf,
    /// Deletes the folder when dropped; `None` for a kept one.
    _tmp: Option<tempfile::TempDir>,
}

impl Dir {
    pub fn new() -> Dir {
        let tmp = tempfile::Builder::new().prefix("lensmold-it-").tempdir().expect("create temp dir");
        Dir { path: tmp.path().to_path_buf(), _tmp: Some(tmp) }
    }

    /// The folder `name` in cargo's scratch folder for integration tests (`target/tmp`), emptied, and
    /// not deleted afterwards: for a fixture in a `static`, which is never dropped, so a temporary
    /// folder in `/tmp` would outlive every run.
    pub fn kept(name: &str) -> Dir {
        let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
        if path.exists() {
            std::fs::remove_dir_all(&path).unwrap_or_else(|e| panic!("empty {}: {e}", path.display()));
        }
        std::fs::create_dir_all(&path).unwrap_or_else(|e| panic!("create {}: {e}", path.display()));
        Dir { path, _tmp: None }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes `contents` to `name` (relative to the dir), creating parent folders.
    pub fn create(&self, name: &str, contents: impl AsRef<[u8]>) -> PathBuf {
        let path = self.path().join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).expect("create parent dirs");
        }
        std::fs::write(&path, contents).unwrap_or_else(|e| panic!("write {}: {e}", path.display()));
        path
    }

    pub fn read(&self, name: &str) -> Vec<u8> {
        let path = self.path().join(name);
        std::fs::read(&path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()))
    }

    pub fn exists(&self, name: &str) -> bool {
        self.path().join(name).exists()
    }

    /// Every file below the dir, relative and sorted (to assert "wrote exactly these"), less the output
    /// folders' lock files (`.lensmold.lock`, not an output: `tests/it/folders.rs` tests it).
    pub fn files(&self) -> Vec<String> {
        fn walk(base: &Path, dir: &Path, out: &mut Vec<String>) {
            for entry in std::fs::read_dir(dir).expect("read dir") {
                let path = entry.expect("dir entry").path();
                if path.is_dir() {
                    walk(base, &path, out);
                } else if path.file_name() != Some(std::ffi::OsStr::new(".lensmold.lock")) {
                    out.push(path.strip_prefix(base).unwrap().to_string_lossy().replace('\\', "/"));
                }
            }
        }
        let mut out = Vec::new();
        walk(self.path(), self.path(), &mut out);
        out.sort();
        out
    }

    /// `lensmold` with this dir as its working directory.
    pub fn command(&self) -> Lensmold {
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_lensmold"));
        cmd.current_dir(self.path())
            // Outputs must not depend on the caller's terminal or environment.
            .env("NO_COLOR", "1")
            .env_remove("SOURCE_DATE_EPOCH")
            .env_remove("RUST_LOG")
            .stdin(Stdio::null());
        Lensmold { cmd, stdin: None }
    }
}

/// A `lensmold` command line under construction.
pub struct Lensmold {
    cmd: Command,
    stdin: Option<Vec<u8>>,
}

impl Lensmold {
    pub fn arg(mut self, arg: impl AsRef<std::ffi::OsStr>) -> Self {
        self.cmd.arg(arg);
        self
    }

    pub fn args<S: AsRef<std::ffi::OsStr>>(mut self, args: impl IntoIterator<Item = S>) -> Self {
        self.cmd.args(args);
        self
    }

    pub fn env(mut self, key: &str, value: impl AsRef<std::ffi::OsStr>) -> Self {
        self.cmd.env(key, value);
        self
    }

    pub fn stdin(mut self, bytes: impl Into<Vec<u8>>) -> Self {
        self.stdin = Some(bytes.into());
        self
    }

    /// Starts it without waiting, stdout and stderr piped (`wait_with_output` reads them).
    pub fn spawn(mut self) -> std::process::Child {
        assert!(self.stdin.is_none(), "spawn does not feed stdin");
        self.cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
        self.cmd.spawn().unwrap_or_else(|e| panic!("spawn {:?}: {e}", self.cmd))
    }

    /// Runs to completion and captures exit code, stdout and stderr.
    pub fn run(mut self) -> Outcome {
        let desc = format!("{:?}", self.cmd);
        self.cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
        if self.stdin.is_some() {
            self.cmd.stdin(Stdio::piped());
        }
        let mut child = self.cmd.spawn().unwrap_or_else(|e| panic!("spawn {desc}: {e}"));
        if let Some(bytes) = self.stdin.take() {
            // Dropped at the end of the statement, closing the pipe so the child sees EOF.
            child.stdin.take().unwrap().write_all(&bytes).expect("write stdin");
        }
        let out = child.wait_with_output().expect("wait for lensmold");
        Outcome {
            command: desc,
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        }
    }
}

/// What a finished `lensmold` run did.
#[derive(Debug)]
pub struct Outcome {
    pub command: String,
    /// `None` when killed by a signal.
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

impl Outcome {
    /// Panics, showing both streams, unless the exit code is `code`.
    pub fn assert_code(self, code: i32) -> Outcome {
        assert_eq!(
            self.code,
            Some(code),
            "{} exited with {:?}, expected {code}\n--- stdout\n{}\n--- stderr\n{}",
            self.command,
            self.code,
            self.stdout,
            self.stderr
        );
        self
    }

    pub fn assert_success(self) -> Outcome {
        self.assert_code(0)
    }
}

#[test]
fn dirs_are_fresh_and_removed_on_drop() {
    let dir = Dir::new();
    let root = dir.path().to_path_buf();
    assert!(dir.files().is_empty());
    dir.create("a/b.txt", "x");
    assert_eq!(dir.read("a/b.txt"), b"x");
    assert_eq!(dir.files(), ["a/b.txt"]);
    drop(dir);
    assert!(!root.exists(), "temp dir {} outlived its Dir", root.display());
}

#[test]
fn help_runs_the_real_binary_and_writes_nothing() {
    let dir = Dir::new();
    let out = dir.command().arg("--help").run().assert_success();
    assert!(out.command.contains("lensmold"), "{}", out.command);
    assert!(dir.files().is_empty(), "--help wrote {:?}", dir.files());
}
