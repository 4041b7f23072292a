//! `lensmold bench [SPEC] [--quick] [-o DIR]`: the method ladder on the spec — every family's rungs with
//! their error against a reference on the same question and their time on this machine — written as
//! `speed-accuracy.json` and `speed-accuracy.svg` (+ `speed-accuracy-plot.json`, the chart's data) into
//! the output folder (default `output/<name>/bench/`); the table goes to stdout.
//!
//! The work is [`crate::pipeline::bench`]'s; this module only prepares the folder, draws its progress,
//! writes its files and prints its text.

use std::io::Write;
use std::path::{Path, PathBuf};

use super::folder::OutputDir;
use super::progress::Spinner;
use super::{CliError, SpecInput};
use crate::pipeline::bench::bench;

/// `lensmold bench`.
#[derive(Debug, clap::Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub input: SpecInput,
    /// The short ladder: fewer knobs, levels and repeats (under a minute on the default spec); without
    /// it the full ladder takes several minutes and shows its progress.
    #[arg(long)]
    pub quick: bool,
    /// Output folder [default: output/<spec name>/bench]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &BenchArgs, quiet: bool) -> Result<(), CliError> {
    let spec = args.input.load()?;
    // Before the work: a folder that cannot take the outputs fails now, not after the timing.
    let dir =
        OutputDir::prepare(&args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()).join("bench")))
            .map_err(anyhow::Error::from)?;
    let mut progress = Spinner::new(quiet);
    progress.note(if args.quick {
        "lensmold bench --quick: five families, short ladder (typically under a minute on 2 cores)"
    } else {
        "lensmold bench: five families, full ladder (typically several minutes on 2 cores)"
    });
    let result = bench(&spec, args.quick, &mut progress);
    progress.finish();
    let run = result.map_err(anyhow::Error::from)?;
    super::atomic::write_files(&dir, &run.files, &mut progress).map_err(anyhow::Error::from)?;
    let names: Vec<&str> = run.files.iter().map(|f| f.name.as_str()).collect();
    let text = format!("{}wrote {}/{{{}}}\n", run.text, dir.path().display(), names.join(", "));
    // A closed pipe (`lensmold bench | head`) is not an error worth a message.
    let _ = std::io::stdout().lock().write_all(text.as_bytes());
    Ok(())
}
