//! The command line as a new user meets it (issue 14): the README's usage commands run as written,
//! an error says its cause once, and `lensmold trace` says up front how long it will take.
//!
//! The README's commands: every line of the `sh` blocks of its "Usage" section and of its
//! `lensmold trace` and `lensmold render` sections (subsections included) runs through `sh`, in order, in one fresh folder,
//! with the built `lensmold` first on `PATH` — what a reader has after the README's set-up — and
//! must exit 0; a later line may read what an earlier one wrote (`mine.toml`). The few
//! lines that take minutes are listed in [`TOO_SLOW`] with the reason, and a listed line the README no
//! longer has fails the test, so the list cannot go stale.

use std::path::Path;
use std::process::Command;

use crate::cli_util::{Dir, Outcome};

/// The sections whose `sh` blocks are run, each up to the next `## ` heading.
const SECTIONS: [&str; 3] = ["## Usage", "## Optics: `lensmold trace`", "## What the sheet sees: `lensmold render`"];

/// Lines not run, by their command (the text before the `#` comment), with the reason.
const TOO_SLOW: [(&str, &str); 4] = [
    (
        "lensmold trace mine.toml --json > trace.json",
        "every default κT within the 0.1° budget: a minute or more on a shared machine",
    ),
    (
        "lensmold trace mine.toml --front exact --rel-tol 1e-3",
        "every default κT with the exact front, to 1e-3: many minutes",
    ),
    ("lensmold trace --convergence --kappa-t 0,0.085", "levels 0 to 7 at two κT with the exact front: many minutes"),
    ("lensmold render mine.toml --front exact", "five lenses traced with the exact front: minutes"),
];

/// The `sh` lines of [`SECTIONS`], in README order; panics if a section is missing or has none, so
/// renaming a heading cannot silently empty the test.
fn commands(readme: &str) -> Vec<String> {
    let mut found = Vec::new();
    let (mut section, mut in_sh) = (None, false);
    for line in readme.lines() {
        if in_sh {
            if line.trim_start().starts_with("```") {
                in_sh = false;
            } else if !line.trim().is_empty() {
                found.push((section.expect("inside a section"), line.trim().to_string()));
            }
        } else if line.starts_with("## ") {
            section = SECTIONS.iter().position(|s| line.trim_end() == *s);
        } else if section.is_some() && line.trim() == "```sh" {
            in_sh = true;
        }
    }
    for (i, heading) in SECTIONS.iter().enumerate() {
        assert!(found.iter().any(|(s, _)| *s == i), "README has no `sh` lines under {heading:?}");
    }
    found.into_iter().map(|(_, line)| line).collect()
}

/// The command of a README line: the text before its comment.
fn command_part(line: &str) -> &str {
    line.split(" #").next().unwrap_or(line).trim()
}

#[test]
fn the_readme_usage_commands_run_as_written() {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let lines = commands(&readme);
    for (slow, why) in TOO_SLOW {
        assert!(
            lines.iter().any(|l| command_part(l) == slow),
            "TOO_SLOW lists {slow:?} ({why}), which the README no longer has"
        );
    }
    let bin_dir = Path::new(env!("CARGO_BIN_EXE_lensmold")).parent().unwrap().to_path_buf();
    let path = std::env::join_paths(
        std::iter::once(bin_dir).chain(std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default())),
    )
    .unwrap();
    let dir = Dir::new();
    let mut ran = 0;
    for line in &lines {
        if TOO_SLOW.iter().any(|(slow, _)| command_part(line) == *slow) {
            continue;
        }
        assert!(line.starts_with("lensmold "), "README usage line does not run lensmold: {line:?}");
        let out = Command::new("sh")
            .arg("-c")
            .arg(line)
            .current_dir(dir.path())
            .env("PATH", &path)
            .env("NO_COLOR", "1")
            .env_remove("SOURCE_DATE_EPOCH")
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "README line {line:?} exited with {:?}\n--- stdout\n{}\n--- stderr\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        ran += 1;
    }
    assert!(ran >= 3, "only {ran} README lines ran: {lines:?}");
}

#[test]
fn sections_are_read_up_to_the_next_heading_and_comments_are_not_commands() {
    let readme = "# t\n## Usage\n\n```sh\nlensmold spec > a.toml   # the spec\n```\n```toml\nx = 1\n```\n\
        ## Other\n```sh\nrm -rf /\n```\n## Optics: `lensmold trace`\n### sub\n```sh\nlensmold trace\n```\n\
        ## What the sheet sees: `lensmold render`\n```sh\nlensmold render\n```\n";
    assert_eq!(commands(readme), ["lensmold spec > a.toml   # the spec", "lensmold trace", "lensmold render"]);
    assert_eq!(command_part("lensmold spec > a.toml   # the spec"), "lensmold spec > a.toml");
}

/// How often `needle` occurs in `haystack`.
fn count(haystack: &str, needle: &str) -> usize {
    haystack.matches(needle).count()
}

/// A failed run says `error:` once, on stderr, and nothing on stdout.
fn one_error(out: &Outcome) {
    assert_eq!(count(&out.stderr, "error:"), 1, "{}", out.stderr);
    assert!(out.stdout.is_empty(), "{}", out.stdout);
}

const SMALL: &str = "name = \"small\"\n[array]\nrows = 2\ncols = 2\npitch = 7\nlens_radius = 7.5\nthickness = 23\n";

#[test]
fn a_toml_syntax_error_is_printed_once() {
    let dir = Dir::new();
    dir.create("bad.toml", "[array\nrows = 2\n");
    let out = dir.command().args(["build", "bad.toml", "-o", "out"]).run().assert_code(2);
    one_error(&out);
    assert!(out.stderr.starts_with("error: in bad.toml: spec is not valid TOML: "), "{}", out.stderr);
    // The parse error's own text (position, the line quoted, what was expected), exactly once.
    for part in ["TOML parse error at line 1", "[array", "invalid table header"] {
        assert_eq!(count(&out.stderr, part), 1, "{part:?} in {}", out.stderr);
    }
    assert!(!dir.exists("out"));
}

/// An output that cannot be written: the operating system's reason appears once (it used to follow
/// the message and then again as its cause).
fn io_cause_once(out: &Outcome) {
    one_error(out);
    assert_eq!(count(&out.stderr, "(os error "), 1, "{}", out.stderr);
}

#[test]
fn an_unwritable_output_says_its_cause_once() {
    let dir = Dir::new();
    dir.create("small.toml", SMALL);
    // A directory where a file goes: the rename onto it fails.
    std::fs::create_dir_all(dir.path().join("out/mold.step")).unwrap();
    let out = dir.command().args(["build", "small.toml", "-o", "out"]).run().assert_code(2);
    io_cause_once(&out);
    assert!(out.stderr.contains("out/mold.step"), "names the file: {}", out.stderr);
    std::fs::create_dir_all(dir.path().join("t/trace.json")).unwrap();
    let trace = ["trace", "small.toml", "--kappa-t", "0", "--rel-tol", "3e-2", "--front", "fitted-sphere"];
    let out = dir.command().args(trace).args(["--model", "analytic", "-o", "t", "-q"]).run().assert_code(2);
    io_cause_once(&out);
    assert!(out.stderr.contains("t/trace.json"), "names the file: {}", out.stderr);
    // A folder no one may create files in, whoever runs the test (root included): `/proc`.
    #[cfg(target_os = "linux")]
    {
        let out = dir.command().args(["build", "small.toml", "-o", "/proc", "-q"]).run().assert_code(2);
        io_cause_once(&out);
        assert!(out.stderr.contains("/proc"), "names the folder: {}", out.stderr);
    }
}

#[test]
fn trace_says_up_front_how_long_it_takes_unless_quiet() {
    let dir = Dir::new();
    dir.create("small.toml", SMALL);
    let quick = ["trace", "small.toml", "--kappa-t", "0,0.085", "--rel-tol", "3e-2", "--front", "fitted-sphere"];
    let out = dir.command().args(quick).args(["--model", "analytic", "-o", "t"]).run().assert_success();
    let first = out.stderr.lines().next().unwrap_or_default();
    assert!(
        first.starts_with("lensmold trace: 2 κT values to 3e-2 relative, fitted-sphere front: typically "),
        "{}",
        out.stderr
    );
    assert!(first.contains(" s on 2 cores"), "seconds, not minutes: {first}");
    let quiet = dir.command().args(quick).args(["--model", "analytic", "-o", "t", "-q"]).run().assert_success();
    assert!(quiet.stderr.is_empty(), "--quiet: {}", quiet.stderr);
    // The default spec's sweep (every κT within the 0.1° budget) takes under a minute, and says so
    // before it starts: a one-ray budget makes the first FOV_sim fail, after the line; with the exact
    // front at 1e-3 asked for explicitly it takes minutes.
    let out = dir.command().args(["trace", "--max-rays", "1", "-o", "d"]).run().assert_code(2);
    let first = out.stderr.lines().next().unwrap_or_default();
    assert!(first.starts_with("lensmold trace: 12 κT values within 0.1° of FOV_sim"), "{first}");
    assert!(first.contains(" s on 2 cores"), "{first}");
    assert!(out.stderr.contains("exceeds the budget of 1 rays"), "{}", out.stderr);
    let exact = ["trace", "--max-rays", "1", "--front", "exact", "--rel-tol", "1e-3", "-o", "d"];
    let out = dir.command().args(exact).run().assert_code(2);
    let first = out.stderr.lines().next().unwrap_or_default();
    assert!(first.starts_with("lensmold trace: 12 κT values to 1e-3 relative, exact front: typically "), "{first}");
    assert!(first.contains(" min on 2 cores"), "{first}");
    assert!(out.stderr.contains("exceeds the budget of 1 rays"), "{}", out.stderr);
}

/// The cause of the repeats, ruled out in every error type of `src/`: a thiserror variant whose
/// message prints its source (`{0}` of a `#[from]`/`#[source]` field, `{source}`) while also
/// returning it from `source()`, so `{:#}` prints it twice. A variant shows its cause one way.
#[test]
fn no_error_variant_prints_its_source_in_its_message() {
    let mut files = Vec::new();
    let mut dirs = vec![Path::new(env!("CARGO_MANIFEST_DIR")).join("src")];
    while let Some(d) = dirs.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                files.push(p);
            }
        }
    }
    let mut offenders = Vec::new();
    let mut variants = 0;
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        for (at, _) in text.match_indices("#[error(") {
            let rest = &text[at..];
            let attr_end = rest.find(")]\n").expect("an #[error(...)] attribute ends its line");
            let message = &rest[..attr_end];
            // The variant: up to the next attribute or the end of the enum.
            let body = &rest[attr_end..];
            let body = &body[..[body.find("#[error("), body.find("\n}")].into_iter().flatten().min().unwrap()];
            variants += 1;
            if message.contains("transparent") {
                continue;
            }
            let mut sources: Vec<String> = Vec::new();
            if body.contains("(#[from]") || body.contains("(#[source]") {
                sources.push("0".into());
            }
            for field in body.split([',', '{', '(']) {
                let field = field.trim();
                let name = field.trim_start_matches("#[from]").trim_start_matches("#[source]").trim();
                if let Some((name, _)) = name.split_once(':') {
                    let name = name.trim().trim_start_matches("pub ").trim();
                    if name == "source" || field.starts_with("#[from]") || field.starts_with("#[source]") {
                        sources.push(name.to_string());
                    }
                }
            }
            for s in sources {
                if message.contains(&format!("{{{s}}}")) || message.contains(&format!("{{{s}:")) {
                    offenders.push(format!("{}: {} (source field {s})", file.display(), message.trim()));
                }
            }
        }
    }
    assert!(variants > 30, "found only {variants} error variants: is the scan still reading src/?");
    assert!(offenders.is_empty(), "messages that repeat their source:\n{}", offenders.join("\n"));
}
