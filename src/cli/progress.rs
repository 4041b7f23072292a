//! Progress on stderr: the pipeline's stages drawn by indicatif, only on a terminal and without
//! `--quiet` (hidden otherwise, so it costs nothing and never mixes into a log).

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::run::Progress;

/// The CLI's [`Progress`], one line redrawn in place: the time since the run started, the stage and
/// its latest step's message; a stage with a step count (files to encode, κT values, ray levels)
/// also shows how many of them are done, `[00:01:23] tracing … 3/12 κT = 0.02: …`. The times
/// themselves are recorded by the pipeline's [`crate::run::Timings`]; this only draws.
pub struct Spinner {
    /// The current stage's line: each stage gets a fresh bar, set up before it first draws.
    bar: ProgressBar,
    /// Draw on stderr (a terminal, not `--quiet`).
    visible: bool,
    quiet: bool,
    started: Instant,
}

impl Spinner {
    pub fn new(quiet: bool) -> Self {
        use std::io::IsTerminal;
        let visible = !quiet && std::io::stderr().is_terminal();
        let mut s = Self { bar: ProgressBar::hidden(), visible, quiet, started: Instant::now() };
        s.stage("", None);
        s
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

/// Characters of a step's message shown: with the time, a stage name of up to 26 characters and its
/// count, the line fits an 80-column terminal (a longer line would wrap and break the redraw).
const MESSAGE_CHARS: usize = 48;

/// `message` cut to [`MESSAGE_CHARS`] characters, an ellipsis marking the cut.
fn shorten(message: &str) -> String {
    match message.char_indices().nth(MESSAGE_CHARS - 1) {
        Some((end, _)) if message.chars().count() > MESSAGE_CHARS => format!("{}…", &message[..end]),
        _ => message.to_string(),
    }
}

impl Progress for Spinner {
    fn stage(&mut self, name: &str, steps: Option<u64>) {
        self.bar.finish_and_clear();
        // `{msg}`, not `{wide_msg}`: indicatif 0.17 cuts a too-wide message at a byte count, which
        // leaves it whole when that falls inside `κ` or `°`; `step` shortens messages instead.
        let template = match steps {
            Some(_) => "{spinner} [{elapsed_precise}] {prefix} {pos}/{len} {msg}",
            None => "{spinner} [{elapsed_precise}] {prefix} {msg}",
        };
        let target = if self.visible { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() };
        self.bar = ProgressBar::with_draw_target(steps, target)
            .with_style(ProgressStyle::with_template(template).expect("static template"))
            .with_prefix(name.to_string())
            .with_elapsed(self.started.elapsed());
        if self.visible {
            self.bar.enable_steady_tick(Duration::from_millis(100));
        }
    }

    fn step(&mut self, message: &str) {
        self.bar.inc(1);
        self.bar.set_message(shorten(message));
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

    #[test]
    fn long_messages_are_cut_at_a_character_not_a_byte() {
        let long = "tracing the best aperture (hole 0.5 mm, sheet 3 mm) at κT 0.085";
        let cut = shorten(long);
        assert_eq!(cut.chars().count(), MESSAGE_CHARS);
        assert!(cut.ends_with('…') && long.starts_with(cut.trim_end_matches('…')), "{cut}");
        // Cut where a two-byte character sits.
        let greek = "κ".repeat(60);
        assert_eq!(shorten(&greek), format!("{}…", "κ".repeat(MESSAGE_CHARS - 1)));
        let short = "κT 0.085: FOV_sim 3.785°, 24999060 rays";
        assert_eq!(shorten(short), short);
        assert_eq!(shorten(&"x".repeat(MESSAGE_CHARS)), "x".repeat(MESSAGE_CHARS));
    }
}
