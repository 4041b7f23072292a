//! `lensmold spec`: print the embedded default spec, every key documented with its default.

use super::CliError;
use crate::spec::DEFAULT_SPEC_TOML;

#[derive(Debug, clap::Args)]
pub struct SpecArgs {}

pub fn run(_args: &SpecArgs) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    // A closed pipe (`lensmold spec | head`) is not an error worth a message.
    let _ = out.write_all(DEFAULT_SPEC_TOML.as_bytes());
    Ok(())
}
