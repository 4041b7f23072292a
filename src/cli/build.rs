//! `lensmold build [SPEC] [-o DIR]`: the main job. Runs [`crate::pipeline::build`] (spec → exact B-reps →
//! STEP, STL, glB, the aperture sheet's files, the shop drawing, `fabrication.md`) and writes its files
//! and `build.json` as one set into one folder, checked before the work ([`super::folder`]) and locked
//! while written ([`super::atomic`]).

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::atomic::Staged;
use super::folder::OutputDir;
use super::progress::Spinner;
use super::{CliError, SpecInput};
use crate::pipeline;
use crate::pipeline::build::BuildOptions;
use crate::report::build::to_json;
use crate::run::Progress;
use crate::spec::Spec;

#[derive(Debug, clap::Args)]
pub struct BuildArgs {
    #[command(flatten)]
    pub input: SpecInput,
    /// Output folder [default: output/<spec name>]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &BuildArgs, quiet: bool) -> Result<(), CliError> {
    let spec = args.input.load()?;
    // Before the work: a folder that cannot take the outputs fails now, not after the geometry.
    let dir = OutputDir::prepare(&args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name())))
        .map_err(anyhow::Error::from)?;
    let mut spinner = Spinner::new(quiet);
    let result = build_into(&spec, &dir, &mut spinner);
    spinner.finish();
    let summary = result?;
    println!("built {} into {}\n{summary}", spec.name(), dir.path().display());
    Ok(())
}

/// Build `spec` into `dir`; returns the summary lines.
fn build_into(spec: &Spec, dir: &OutputDir, progress: &mut dyn Progress) -> anyhow::Result<String> {
    let options = BuildOptions { timestamp_secs: source_date_epoch() };
    let mut build = pipeline::build::build(spec, &options, progress)?;
    // Under the folder's lock (a wait for another run is not "writing"): stage (write + sync) every
    // file, then the manifest with the staging time, then rename them all.
    let mut staged = Staged::begin(dir, progress)?;
    build.timings.stage(progress, "writing files", || staged.stage_all(&build.files))?;
    let json = to_json(&build.manifest, &build.timings).context("serialising build.json")?;
    staged.stage("build.json", |w| w.write_all(&json))?;
    staged.commit()?;
    Ok(build.manifest.summary())
}

/// `SOURCE_DATE_EPOCH` if set (reproducible-builds convention), else the epoch, so the same spec always
/// gives the same bytes.
fn source_date_epoch() -> i64 {
    std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0)
}
