//! `lensmold check [SPEC] [-o DIR]`: runs [`crate::pipeline::check`], writes its report files
//! atomically into the folder (default `output/<name>/check/`), prints the verdicts and the three most
//! damaging deviations, and exits 0 (both verdicts pass), 1 (one fails or is inconclusive) or 2.

use std::path::{Path, PathBuf};

use super::atomic::write_files;
use super::folder::OutputDir;
use super::progress::Spinner;
use super::{CliError, SpecInput};
use crate::pipeline;
use crate::report::check::{CheckReport, Verdict};

#[derive(Debug, clap::Args)]
pub struct CheckArgs {
    #[command(flatten)]
    pub input: SpecInput,
    /// Output folder [default: output/<spec name>/check]
    #[arg(long, short)]
    pub out: Option<PathBuf>,
}

pub fn run(args: &CheckArgs, quiet: bool) -> Result<(), CliError> {
    let spec = args.input.load()?;
    let dir =
        OutputDir::prepare(&args.out.clone().unwrap_or_else(|| Path::new("output").join(spec.name()).join("check")))
            .map_err(anyhow::Error::from)?;
    let mut spinner = Spinner::new(quiet);
    let result = pipeline::check::check(&spec, &mut spinner);
    let result = result.map_err(anyhow::Error::from).and_then(|run| {
        write_files(&dir, &run.files, &mut spinner)?;
        Ok(run)
    });
    spinner.finish();
    let run = result?;
    println!("checked {} into {}\n{}", spec.name(), dir.path().display(), summary(&run.report));
    match run.report.verdict {
        Verdict::Pass => Ok(()),
        v => Err(CliError::CheckFailed(format!("verdict {v} (see {})", dir.path().join("check.md").display()))),
    }
}

/// The stdout lines: the verdicts with their numbers, then the three most damaging deviations.
pub fn summary(r: &CheckReport) -> String {
    let d = &r.design;
    let t = &r.tolerance;
    let mut s = format!("verdict: {}\n", r.verdict);
    let lens = d.lenses.iter().find(|l| l.lens == d.limiting_lens);
    s += &format!(
        "design: {} (limiting: {} lens, worst margin {:+.3} at κT {})\n",
        Verdict::of(d.pass),
        d.limiting_lens,
        lens.map_or(f64::NAN, |l| l.worst_margin),
        lens.map_or(f64::NAN, |l| l.limiting_kappa_t),
    );
    s += &format!(
        "tolerance: {} (yield {:.3}, 95 % CI [{:.3}, {:.3}] over {} samples, min_yield {}; compensated {:.3})\n",
        t.status, t.yield_, t.yield_ci95[0], t.yield_ci95[1], t.samples, t.min_yield, t.compensated.yield_
    );
    s += "most damaging deviations:";
    for row in r.sensitivity.iter().take(3) {
        s += &format!(
            "\n  {:<22} ±{} {}: Δmargin {:+.3} / {:+.3}",
            row.parameter, row.bound, row.unit, row.delta_margin_low, row.delta_margin_high
        );
    }
    s
}
