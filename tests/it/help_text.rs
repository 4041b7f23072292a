//! What the help, the README and the spec template say, against what the commands do (issue 14,
//! item 8): the `--convergence` and `--study` help name exactly the files each run writes, the
//! fov-gap study's run time is stated once (the same figure in the help and the README), and the
//! template's header names the units its keys have.

use std::collections::BTreeSet;

use lensmold::mechanics::ModelKind;
use lensmold::optics::gap::GapConfig;
use lensmold::optics::psf::FovOptions;
use lensmold::optics::FrontModel;
use lensmold::pipeline::trace;
use lensmold::run::Silent;
use lensmold::spec::Spec;

use crate::cli_util::Dir;
use crate::interop::manifest_dir;

/// The long help of `lensmold trace`'s flag `flag`, as one line: the lines below the flag's, up to
/// the next flag (flag lines are indented at most 6 columns, their text 10).
fn flag_help(flag: &str) -> String {
    let help = Dir::new().command().args(["trace", "--help"]).run().assert_success().stdout;
    let is_flag = |l: &str| l.trim_start().starts_with('-') && l.len() - l.trim_start().len() <= 6;
    let mut lines = help.lines().skip_while(|l| !(is_flag(l) && l.trim_start().starts_with(flag)));
    assert!(lines.next().is_some(), "no {flag} in:\n{help}");
    lines.take_while(|l| !is_flag(l)).flat_map(|l| l.split_whitespace()).collect::<Vec<_>>().join(" ")
}

/// The file names a help text gives: words ending in `.json` or `.svg`, `a-{b,c}.svg` expanded, and
/// with "(+ .json)" the data file beside each plot.
fn named_files(text: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    for word in text.split_whitespace() {
        let word = word.trim_start_matches('(').trim_end_matches([',', ';', ':', '.', ')']);
        if !(word.ends_with(".json") || word.ends_with(".svg")) || word.starts_with('.') {
            continue;
        }
        match (word.find('{'), word.find('}')) {
            (Some(a), Some(b)) => {
                for part in word[a + 1..b].split(',') {
                    names.insert(format!("{}{part}{}", &word[..a], &word[b + 1..]));
                }
            }
            _ => {
                names.insert(word.to_string());
            }
        }
    }
    if text.contains("(+ .json)") {
        let plots: Vec<String> =
            names.iter().filter_map(|n| n.strip_suffix(".svg")).map(|s| format!("{s}.json")).collect();
        names.extend(plots);
    }
    names
}

fn spec() -> Spec {
    Spec::from_toml("[array]\nrows = 3\ncols = 3\npitch = 7\nlens_radius = 7.5\nthickness = 23\n").unwrap()
}

/// FOV sampling far coarser than any real run: the file names do not depend on it.
fn coarse() -> FovOptions {
    FovOptions { rel_tol: 3e-2, coords0: 2, rays0: 8, ..FovOptions::default() }
}

#[test]
fn convergence_help_names_every_file_it_writes() {
    let s = spec();
    let (_, config) = s.model().unwrap();
    let cfg = lensmold::optics::sweep::SweepConfig { kappa_t: vec![0.0], fov: coarse(), ..s.sweep_config(s.optics()) };
    let run = trace::convergence(&cfg, ModelKind::Analytic, &config, &mut Silent).unwrap();
    let written: BTreeSet<String> = run.files.iter().map(|f| f.name.clone()).collect();
    assert_eq!(named_files(&flag_help("--convergence")), written);
}

#[test]
fn fov_gap_help_names_every_file_it_writes() {
    let s = spec();
    let (_, config) = s.model().unwrap();
    let c = s.sweep_config(s.optics());
    let mut gap = GapConfig::new(c.cell, c.eta, c.aperture, FrontModel::FittedSphere, coarse());
    gap.traced_kappa_t = vec![0.085];
    gap.traced_distances = vec![];
    gap.model_kappa_t = vec![0.0, 0.085];
    gap.model_distances = vec![];
    gap.holes = vec![0.5];
    gap.sheets = vec![2.0];
    gap.trace_best = false;
    gap.model_samples = 51;
    gap.model_tol = 1e-3;
    let run = trace::fov_gap(s.name(), &gap, ModelKind::Analytic, &config, &mut Silent).unwrap();
    let written: BTreeSet<String> = run.files.iter().map(|f| f.name.clone()).collect();
    assert_eq!(named_files(&flag_help("--study")), written);
}

/// The first "about N unit" after `marker` in `text` (case-insensitive "about"), e.g. "25 s".
fn stated_time(text: &str, marker: &str) -> String {
    let start = text.find(marker).unwrap_or_else(|| panic!("no {marker:?}"));
    let lower = text[start..].to_lowercase();
    let at = lower.find("about ").unwrap_or_else(|| panic!("no \"about\" after {marker:?}")) + "about ".len();
    lower[at..]
        .split_whitespace()
        .take(2)
        .collect::<Vec<_>>()
        .join(" ")
        .trim_end_matches([',', ';', '.', ')'])
        .to_string()
}

#[test]
fn fov_gap_run_time_is_the_same_figure_in_the_help_and_the_readme() {
    let readme = std::fs::read_to_string(manifest_dir().join("README.md")).unwrap();
    let in_readme = stated_time(&readme, "### Why `FOV_sim` is not `FOV_des` at infinity");
    let in_help = stated_time(&flag_help("--study"), "to run in");
    assert_eq!(in_readme, in_help, "README says about {in_readme}, --help about {in_help}");
}

#[test]
fn spec_template_header_names_the_units_its_keys_have() {
    let text = Dir::new().command().arg("spec").run().assert_success().stdout;
    // The angles are optics.fov_budget, tolerance.registration_rotation and machining.ramp_angle, and
    // the header says they are in degrees; the other units are mm, Shore A and the machining rates.
    let header: String = text.lines().take_while(|l| l.starts_with('#')).collect::<Vec<_>>().join(
        "
",
    );
    let flat = header.replace(
        "
# ", " ",
    );
    assert!(flat.contains("Lengths in mm") && flat.contains("shore_a in Shore A"), "{header}");
    assert!(flat.contains("optics.fov_budget (of FOV_sim) and tolerance.registration_rotation in degrees"), "{header}");
    assert!(flat.contains("ramp_angle in degrees") && flat.contains("spindle_speed in rpm"), "{header}");
    let is_angle = |l: &&str| {
        l.split(|c: char| !c.is_alphabetic())
            .map(str::to_lowercase)
            .any(|w| w.starts_with("angle") || w.starts_with("degree"))
    };
    let mut angle_keys: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .filter(is_angle)
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    angle_keys.sort();
    assert_eq!(angle_keys, ["fov_budget", "ramp_angle", "registration_rotation"], "{angle_keys:?}");
}
