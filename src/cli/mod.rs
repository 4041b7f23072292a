//! Command-line interface: one module per subcommand. Only this module opens files.
//!
//! Exit codes, as `--help` ends ([`EXIT_CODES`]): 0 success; 1 `lensmold check` ran and a verdict failed
//! or was inconclusive; 2 an error (bad spec, bad arguments, IO).

pub mod atomic;
pub mod bench;
pub mod build;
pub mod check;
pub mod folder;
pub mod progress;
pub mod render;
pub mod spec;
pub mod trace;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::spec::Spec;

/// The last paragraph of `lensmold --help`.
pub const EXIT_CODES: &str = "Exit codes: 0 success, 1 `lensmold check` ran and a verdict failed or was inconclusive, \
2 error (invalid spec, bad arguments, IO).";

/// The command line. `--help` opens with the crate description (`about`) and ends with [`EXIT_CODES`].
#[derive(Debug, Parser)]
#[command(name = "lensmold", version, about, long_about = None, after_help = EXIT_CODES)]
pub struct Cli {
    /// Hide progress output on stderr (it is also hidden when stderr is not a terminal).
    #[arg(long, short, global = true)]
    pub quiet: bool,
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build the mold and lens array (STEP, STL, glB) and build.json into an output folder.
    Build(build::BuildArgs),
    /// Print the default spec (the paper's prototype), a starting point: `lensmold spec > mine.toml`.
    Spec(spec::SpecArgs),
    /// Trace the optics of one lens across sheet curvatures: closed forms, FOV_sim, PSFs, focus.
    ///
    /// The optics settings come from the spec's [optics] section; each flag below overrides the key of
    /// the same name (a flag is checked by the same rule as the key).
    Trace(trace::TraceArgs),
    /// Check the design and its tolerances: does the nominal array adapt to bending, and does a mold
    /// made anywhere inside its tolerance, cast and glued up with real-world errors, still adapt?
    ///
    /// The criterion and the Monte Carlo come from the spec's [check] section, the deviations from
    /// [tolerance]. Exit code 0 when both verdicts pass, 1 when one fails or is inconclusive.
    Check(check::CheckArgs),
    /// Render what the adaptive and a rigid array capture of a scene as the sheet bends (the paper's
    /// Fig 11): per κT both captures as PNG, the sheet render.png and render.json with each one's
    /// aliasing figure and the contrast kept at each scene frequency.
    Render(render::RenderArgs),
    /// Run the method ladder on the spec: each family's rungs (tessellation, deformation, front surface,
    /// PSF sampling, closed forms) with their error and time, the speed-accuracy chart and its JSON.
    Bench(bench::BenchArgs),
}

/// The spec argument shared by subcommands: a TOML file, `-` for stdin, or nothing for the
/// embedded default (the paper's 33x33 prototype).
#[derive(Debug, Clone, clap::Args)]
pub struct SpecInput {
    /// Spec file (TOML); `-` reads stdin; omitted: the embedded default spec (`lensmold spec`).
    pub spec: Option<PathBuf>,
}

/// A failure the CLI reports; the variant picks the exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Invalid input: exit code 2.
    #[error("{0:#}")]
    Usage(anyhow::Error),
    /// A check ran and a verdict failed or was inconclusive (its report is written): exit code 1.
    #[error("{0}")]
    CheckFailed(String),
}

impl From<anyhow::Error> for CliError {
    fn from(e: anyhow::Error) -> Self {
        CliError::Usage(e)
    }
}

impl SpecInput {
    /// Read and validate the spec; errors name the file.
    pub fn load(&self) -> anyhow::Result<Spec> {
        use anyhow::Context;
        let (label, text) = match &self.spec {
            None => return Ok(Spec::default_spec()),
            Some(p) if p.as_os_str() == "-" => {
                let mut s = String::new();
                std::io::Read::read_to_string(&mut std::io::stdin(), &mut s).context("reading the spec from stdin")?;
                ("<stdin>".to_string(), s)
            }
            Some(p) => {
                let s = std::fs::read_to_string(p).with_context(|| format!("reading spec {}", p.display()))?;
                (p.display().to_string(), s)
            }
        };
        Spec::from_toml(&text).with_context(|| format!("in {label}"))
    }
}

/// Entry point used by `main`: parse, run, print errors as `error: …`, return the exit code.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Build(args) => build::run(&args, cli.quiet),
        Command::Spec(args) => spec::run(&args),
        Command::Trace(args) => trace::run(&args, cli.quiet),
        Command::Check(args) => check::run(&args, cli.quiet),
        Command::Render(args) => render::run(&args, cli.quiet),
        Command::Bench(args) => bench::run(&args, cli.quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(CliError::Usage(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
        Err(CliError::CheckFailed(verdict)) => {
            eprintln!("check: {verdict}");
            ExitCode::from(1)
        }
    }
}
