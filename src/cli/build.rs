//! `lensmold build [SPEC] [-o DIR]`: the main job. Runs [`crate::pipeline::build`] (spec → exact B-reps →
//! STEP, STL, glB, the aperture sheet's files, the shop drawing, `fabrication.md`) and writes its files
//! and `build.json` atomically into one folder ([`super::atomic`]).

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::atomic::Staged;
use super::progress::Spinner;
use super::{CliError, SpecInput};
use crate::pipeline::build::BuildOptions;
use crate::pipeline::{self, Progress};
use crate::report::build::to_json;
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
    let dir = args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()));
    let mut spinner = Spinner::new(quiet);
    let result = build_into(&spec, &dir, &mut spinner);
    spinner.finish();
    let summary = result?;
    println!("built {} into {}\n{summary}", spec.name(), dir.display());
    Ok(())
}

/// Build `spec` into `dir`; returns the summary lines.
fn build_into(spec: &Spec, dir: &Path, progress: &mut dyn Progress) -> anyhow::Result<String> {
    let options = BuildOptions { timestamp_secs: source_date_epoch() };
    let mut build = pipeline::build::build(spec, &options, progress)?;
    // Stage (write + sync) every file, then the manifest with the staging time, then rename them all.
    let mut staged = build.timings.stage(progress, "writing files", || -> anyhow::Result<Staged> {
        std::fs::create_dir_all(dir).with_context(|| format!("creating output folder {}", dir.display()))?;
        let mut staged = Staged::default();
        for f in &build.files {
            staged.stage(&dir.join(&f.name), |w| w.write_all(&f.bytes))?;
        }
        Ok(staged)
    })?;
    let json = to_json(&build.manifest, &build.timings).context("serialising build.json")?;
    staged.stage(&dir.join("build.json"), |w| w.write_all(&json))?;
    staged.commit()?;
    Ok(build.manifest.summary())
}

/// `SOURCE_DATE_EPOCH` if set (reproducible-builds convention), else the epoch, so the same spec always
/// gives the same bytes.
fn source_date_epoch() -> i64 {
    std::env::var("SOURCE_DATE_EPOCH").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(0)
}
