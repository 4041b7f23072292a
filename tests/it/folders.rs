//! Output folders under real use (issue 14): two runs into one folder, runs interrupted while they
//! write, and folders that cannot take the outputs. The real executable, in temp dirs.

use std::path::Path;
#[cfg(unix)]
use std::process::ExitStatus;

use sha2::Digest;

use crate::cli_util::Dir;

/// A 3x3 spec of thickness `t` (the two concurrent specs of the issue are 23 and 22).
fn small(t: u32) -> String {
    format!("name = \"small\"\n[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = {t}\n")
}

/// The hidden temporaries of a run (`.NAME.XXXXXX.tmp`): anything ending in `.tmp` counts as debris.
fn debris(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    names.sort();
    names
}

/// Asserts that `dir` holds exactly the set its `build.json` describes (every file's size and sha256,
/// no other file but the lock and [`debris`], which the callers check); returns that `build.json`.
fn assert_one_set(dir: &Path) -> serde_json::Value {
    let manifest: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("build.json")).unwrap()).unwrap();
    let mut expect = vec![".lensmold.lock".to_string(), "build.json".to_string()];
    for f in manifest["files"].as_array().unwrap() {
        let name = f["name"].as_str().unwrap();
        let bytes = std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(bytes.len() as u64, f["bytes"].as_u64().unwrap(), "{name}: size differs from build.json");
        let hex: String = sha2::Sha256::digest(&bytes).iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(hex, f["sha256"].as_str().unwrap(), "{name} is not the file build.json describes");
        expect.push(name.to_string());
    }
    expect.sort();
    let mut got: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.ends_with(".tmp"))
        .collect();
    got.sort();
    assert_eq!(got, expect, "files beside the set of build.json");
    manifest
}

/// The race: two builds of different specs into one folder at once, 100 times. The second to
/// reach the write waits for the first (both succeed) and the folder ends with one complete set.
#[test]
fn concurrent_builds_into_one_folder_leave_one_complete_set() {
    let dir = Dir::new();
    dir.create("a.toml", small(23));
    dir.create("b.toml", small(22));
    let out = dir.path().join("out");
    for _ in 0..100 {
        let a = dir.command().args(["build", "a.toml", "-o", "out", "-q"]).spawn();
        let b = dir.command().args(["build", "b.toml", "-o", "out", "-q"]).spawn();
        for (spec, child) in [("a.toml", a), ("b.toml", b)] {
            let done = child.wait_with_output().unwrap();
            assert!(done.status.success(), "{spec}: {:?}\n{}", done.status, String::from_utf8_lossy(&done.stderr));
        }
        assert_one_set(&out);
        assert_eq!(debris(&out), Vec::<String>::new());
    }
}

/// Fills `o` with the set a build of the default spec writes there: the shared build's files, copied.
fn previous_set(dir: &Dir) {
    let o = dir.path().join("o");
    std::fs::create_dir_all(&o).unwrap();
    for entry in std::fs::read_dir(crate::cases::embedded().dir.path().join("out")).unwrap() {
        let entry = entry.unwrap();
        if entry.file_name() != ".lensmold.lock" {
            std::fs::copy(entry.path(), o.join(entry.file_name())).unwrap();
        }
    }
}

/// Puts the default spec's set (33x33: ~130 MB) into `o`, then starts a build of another spec (as big:
/// a write stage long enough to interrupt) into it and sends `signal` while it writes: once its first temporary
/// appears the run is stopped (SIGSTOP), and if a temporary is still there it is inside its write (the
/// staging or the renames), where the signal is sent before it continues (SIGCONT); a run the poll saw
/// too late (past its last rename when stopped) is let finish and the attempt made again. Returns the
/// interrupted run's status, the previous `build.json` and the debris listing right after.
#[cfg(unix)]
fn interrupt_a_write(dir: &Dir, signal: i32, started_ignoring_it: bool) -> (ExitStatus, Vec<u8>, Vec<String>) {
    let spec = dir.command().arg("spec").run().assert_success().stdout;
    assert!(spec.contains("thickness = 23.0"), "the default spec changed: adapt this test");
    dir.create("other.toml", spec.replace("thickness = 23.0", "thickness = 22.0"));
    let args = ["build", "other.toml", "-o", "o", "-q"];
    let temporaries =
        || debris(&dir.path().join("o")).into_iter().filter(|n| !n.starts_with(".lensmold-probe.")).count();
    for _attempt in 0..5 {
        previous_set(dir);
        let previous = dir.read("o/build.json");
        let mut child =
            // The disposition is set either way: a test harness started as a shell's background job
            // (no job control) runs with SIGINT ignored, and the child would inherit that.
            spawn_with(dir, signal, if started_ignoring_it { libc::SIG_IGN } else { libc::SIG_DFL }, &args);
        let pid = child.id() as libc::pid_t;
        // Poll for a temporary of an output (not the folder check's probe); no clock involved.
        while temporaries() == 0 {
            assert!(child.try_wait().unwrap().is_none(), "the build ended before a temporary appeared");
            std::thread::sleep(std::time::Duration::from_millis(1));
        }
        // SAFETY: kill(2) on our own child's pid, which it keeps until we wait for it.
        assert_eq!(unsafe { libc::kill(pid, libc::SIGSTOP) }, 0);
        assert!(stopped(pid), "the build ended instead of stopping");
        if temporaries() == 0 {
            // Past its renames: not a signal during the write. Let it finish and try again.
            assert_eq!(unsafe { libc::kill(pid, libc::SIGCONT) }, 0);
            assert!(child.wait().unwrap().success());
            continue;
        }
        // Pending while stopped, delivered as the run continues: inside its write.
        assert_eq!(unsafe { libc::kill(pid, signal) }, 0);
        assert_eq!(unsafe { libc::kill(pid, libc::SIGCONT) }, 0);
        let status = child.wait().unwrap();
        return (status, previous, debris(&dir.path().join("o")));
    }
    panic!("in 5 attempts the poll never caught the build inside its write");
}

/// Waits until the child `pid` has stopped (true) or ended (false), leaving it to be waited for.
#[cfg(unix)]
fn stopped(pid: libc::pid_t) -> bool {
    // SAFETY: waitid(2) on our own child into a zeroed plain C struct; WNOWAIT leaves its state waitable.
    unsafe {
        let mut info: libc::siginfo_t = std::mem::zeroed();
        let flags = libc::WSTOPPED | libc::WEXITED | libc::WNOWAIT;
        assert_eq!(libc::waitid(libc::P_PID, pid as libc::id_t, &mut info, flags), 0);
        info.si_code == libc::CLD_STOPPED
    }
}

/// `lensmold ARGS` started with `signal` at `disposition`: ignored, as `nohup` starts a command with
/// SIGHUP, or default.
#[cfg(unix)]
fn spawn_with(dir: &Dir, signal: i32, disposition: libc::sighandler_t, args: &[&str]) -> std::process::Child {
    use std::os::unix::process::CommandExt;
    use std::process::Stdio;
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_lensmold"));
    cmd.current_dir(dir.path()).args(args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
    // SAFETY: signal(2) is async-signal-safe, as a hook between fork and exec must be.
    unsafe {
        cmd.pre_exec(move || {
            libc::signal(signal, disposition);
            Ok(())
        })
    };
    cmd.spawn().unwrap()
}

/// SIGINT and SIGTERM during the write: the run dies by the signal (a shell shows 130 / 143). During
/// the staging it removes its temporaries and the previous set is intact; during the renames it
/// finishes them first and the folder holds the whole new set. Either way one whole set and no
/// temporaries, and never exit 0: the run was interrupted.
#[cfg(unix)]
#[test]
fn sigint_and_sigterm_during_the_write_leave_the_previous_set_and_no_debris() {
    use std::os::unix::process::ExitStatusExt;
    for signal in [libc::SIGINT, libc::SIGTERM] {
        let dir = Dir::new();
        let (status, previous, debris) = interrupt_a_write(&dir, signal, false);
        assert_eq!(status.signal(), Some(signal), "signal {signal}: {status:?}");
        assert_eq!(debris, Vec::<String>::new(), "signal {signal} left temporaries");
        let manifest = assert_one_set(&dir.path().join("o"));
        if dir.read("o/build.json") != previous {
            assert_eq!(manifest["spec"]["array"]["thickness"].as_f64(), Some(22.0), "signal {signal}: a mixed set");
        }
    }
}

/// A signal the run was started with ignored (SIGHUP under `nohup`) stays ignored: the run completes.
#[cfg(unix)]
#[test]
fn a_sighup_ignored_by_nohup_stays_ignored() {
    let dir = Dir::new();
    let (status, previous, debris) = interrupt_a_write(&dir, libc::SIGHUP, true);
    assert!(status.success(), "{status:?}");
    assert_eq!(debris, Vec::<String>::new());
    let manifest = assert_one_set(&dir.path().join("o"));
    assert_eq!(manifest["spec"]["array"]["thickness"].as_f64(), Some(22.0), "the run's set is not in place");
    assert_ne!(dir.read("o/build.json"), previous);
}

/// SIGKILL during the write: nothing can run, so temporaries stay beside the intact previous set; the
/// next run into the folder removes them, and only them.
#[cfg(unix)]
#[test]
fn sigkill_debris_is_removed_by_the_next_run() {
    let dir = Dir::new();
    let (status, previous, debris_left) = interrupt_a_write(&dir, libc::SIGKILL, false);
    assert!(!status.success());
    assert!(!debris_left.is_empty(), "SIGKILL left no temporary: the sweep below proves nothing");
    assert_one_set(&dir.path().join("o"));
    assert_eq!(dir.read("o/build.json"), previous);
    // A user's file that merely looks alike stays.
    dir.create("o/.notes.tmp", "mine");
    dir.command().args(["build", "other.toml", "-o", "o", "-q"]).run().assert_success();
    assert_eq!(debris(&dir.path().join("o")), [".notes.tmp"]);
    assert_one_set(&dir.path().join("o"));
}

/// `trace` writes through the same writer: it takes the lock and sweeps its folder too.
#[test]
fn trace_sweeps_stale_temporaries_too() {
    let dir = Dir::new();
    dir.create("s.toml", small(23));
    dir.create("t/.fov.svg.Ab3dE9.tmp", "left by a killed run");
    dir.command()
        .args(["trace", "s.toml", "--model", "analytic", "--kappa-t", "0", "--front", "fitted-sphere"])
        .args(["--rel-tol", "3e-2", "-q", "-o", "t"])
        .run()
        .assert_success();
    assert_eq!(debris(&dir.path().join("t")), Vec::<String>::new());
    assert!(dir.exists("t/trace.json") && dir.exists("t/.lensmold.lock"));
}

/// A trace that fails after its work (a ray budget of 1): the folder check runs before that work.
fn failing_trace(dir: &Dir, out: &str) -> crate::cli_util::Outcome {
    dir.command()
        .args(["trace", "s.toml", "--model", "analytic", "--kappa-t", "0", "--front", "fitted-sphere"])
        .args(["--rel-tol", "3e-2", "--max-rays", "1", "-o", out])
        .run()
        .assert_code(2)
}

fn only_error(stderr: &str) -> &str {
    let errors: Vec<&str> = stderr.lines().filter(|l| l.starts_with("error:")).collect();
    assert_eq!(errors.len(), 1, "one error line: {stderr}");
    errors[0]
}

#[test]
fn a_file_as_the_output_folder_fails_before_the_work() {
    let dir = Dir::new();
    dir.create("s.toml", small(23));
    let out = failing_trace(&dir, "s.toml");
    assert_eq!(only_error(&out.stderr), "error: output folder s.toml is a file, not a folder; choose another -o");
    let out = dir.command().args(["build", "s.toml", "-o", "s.toml"]).run().assert_code(2);
    assert_eq!(only_error(&out.stderr), "error: output folder s.toml is a file, not a folder; choose another -o");
    assert_eq!(dir.read("s.toml"), small(23).as_bytes());
    assert_eq!(dir.files(), ["s.toml"]);
}

#[test]
fn a_file_in_the_output_path_is_named() {
    let dir = Dir::new();
    dir.create("s.toml", small(23));
    let out = dir.command().args(["build", "s.toml", "-o", "s.toml/out/x"]).run().assert_code(2);
    assert_eq!(
        only_error(&out.stderr),
        "error: output folder s.toml/out/x cannot be created: s.toml is a file, not a folder; choose another -o"
    );
}

/// The folder is created by the check, before the work; a run that fails afterwards leaves it empty
/// (it is not removed: a concurrent run into it may have just checked it).
#[test]
fn the_output_folder_is_created_before_the_work() {
    let dir = Dir::new();
    dir.create("s.toml", small(23));
    let out = failing_trace(&dir, "fresh/t");
    assert!(only_error(&out.stderr).contains("exceeds the budget of 1 rays"), "{}", out.stderr);
    assert!(dir.path().join("fresh/t").is_dir());
    assert_eq!(std::fs::read_dir(dir.path().join("fresh/t")).unwrap().count(), 0);
}

/// A read-only folder, and one that cannot be created in it. Root writes there anyway (permissions do
/// not apply to it), so as root the check must let the build through: it tries to create a file, it
/// does not guess from the mode bits. Otherwise it fails before the work, saying what is wrong.
#[cfg(unix)]
#[test]
fn a_read_only_folder_fails_before_the_work_unless_writable_anyway() {
    use std::os::unix::fs::PermissionsExt;
    let dir = Dir::new();
    dir.create("s.toml", small(23));
    std::fs::create_dir(dir.path().join("ro")).unwrap();
    std::fs::set_permissions(dir.path().join("ro"), std::fs::Permissions::from_mode(0o555)).unwrap();
    let writable = std::fs::write(dir.path().join("ro/try"), "").is_ok();
    let _ = std::fs::remove_file(dir.path().join("ro/try"));
    for (out, message) in [
        ("ro", "error: output folder ro is not writable: permission denied (os error 13); choose another -o"),
        ("ro/sub", "error: output folder ro/sub cannot be created: permission denied (os error 13); choose another -o"),
    ] {
        let error = failing_trace(&dir, out).stderr;
        if writable {
            assert!(only_error(&error).contains("exceeds the budget of 1 rays"), "{error}");
            dir.command().args(["build", "s.toml", "-q", "-o", out]).run().assert_success();
        } else {
            assert_eq!(only_error(&error), message);
        }
    }
    // So that the temp dir can be removed.
    std::fs::set_permissions(dir.path().join("ro"), std::fs::Permissions::from_mode(0o755)).unwrap();
}
