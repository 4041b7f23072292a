//! Progress on stderr: the pipeline's stages drawn by indicatif, only on a terminal and without
//! `--quiet` (hidden otherwise, so it costs nothing and never mixes into a log).

use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::pipeline::Progress;

/// The CLI's [`Progress`], one line redrawn in place: the time since the run started, the stage and
/// its latest step's message; a stage with a step count (files to encode, κT values, ray levels)
/// also shows how many of them are done, `[12:34] tracing … 3/12 κT = 0.02: …`. The times themselves
/// are recorded by the pipeline's [`crate::pipeline::Timings`]; this only draws.
pub struct Spinner {
    bar: ProgressBar,
    quiet: bool,
}

impl Spinner {
    pub fn new(quiet: bool) -> Self {
        use std::io::IsTerminal;
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
        } else {
            let b = ProgressBar::new_spinner();
            b.set_style(style(false));
            b.enable_steady_tick(Duration::from_millis(100));
            b
        };
        Self { bar, quiet }
    }

    /// A line on stderr above the progress line, unless `--quiet` (shown whether or not stderr is a
    /// terminal: what a run will cost, said before it starts).
    pub fn note(&self, line: &str) {
        if !self.quiet {
            self.bar.suspend(|| eprintln!("{line}"));
        }
    }

    /// Clear the line (before printing anything else on stderr or stdout).
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The line's template: with `counted`, the steps done out of the stage's count.
fn style(counted: bool) -> ProgressStyle {
    let template = if counted {
        "{spinner} [{elapsed_precise}] {prefix} {pos}/{len} {wide_msg}"
    } else {
        "{spinner} [{elapsed_precise}] {prefix} {wide_msg}"
    };
    ProgressStyle::with_template(template).expect("static template")
}

impl Progress for Spinner {
    fn stage(&mut self, name: &str, steps: Option<u64>) {
        self.bar.set_style(style(steps.is_some()));
        match steps {
            Some(len) => self.bar.set_length(len),
            None => self.bar.unset_length(),
        }
        self.bar.set_position(0);
        self.bar.set_prefix(name.to_string());
        self.bar.set_message("");
    }

    fn step(&mut self, message: &str) {
        self.bar.inc(1);
        self.bar.set_message(message.to_string());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the line shows comes from the bar's state (the templates are static): a counted stage
    /// starts at 0 of its count and each step adds one; the next stage starts over.
    #[test]
    fn a_counted_stage_counts_its_steps_and_the_next_stage_starts_over() {
        let mut s = Spinner::new(true);
        s.stage("encoding and hashing files", Some(11));
        s.step("mold.step done");
        s.step("mold.stl done");
        assert_eq!((s.bar.position(), s.bar.length()), (2, Some(11)));
        assert_eq!((s.bar.prefix(), s.bar.message()), ("encoding and hashing files".into(), "mold.stl done".into()));
        s.stage("writing files", None);
        assert_eq!((s.bar.position(), s.bar.length()), (0, None));
        assert_eq!(s.bar.message(), "");
    }
}
