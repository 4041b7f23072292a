//! Progress on stderr: a spinner per stage, shown only on a terminal and without `--quiet`.

use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::pipeline::Progress;

/// The CLI's [`Progress`]: a spinner showing the current stage (or its latest step) and the elapsed
/// time. The times themselves are recorded by the pipeline's [`crate::pipeline::Timings`]; this only draws.
pub struct Spinner {
    bar: ProgressBar,
}

impl Spinner {
    pub fn new(quiet: bool) -> Self {
        use std::io::IsTerminal;
        let bar = if quiet || !std::io::stderr().is_terminal() {
            ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden())
        } else {
            let b = ProgressBar::new_spinner();
            b.set_style(ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}").expect("static template"));
            b.enable_steady_tick(Duration::from_millis(100));
            b
        };
        Self { bar }
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Progress for Spinner {
    /// A spinner has no length: a stage's step count is not drawn, its steps' messages are.
    fn stage(&mut self, name: &str, _steps: Option<u64>) {
        self.bar.set_message(name.to_string());
    }

    fn step(&mut self, message: &str) {
        self.bar.set_message(message.to_string());
    }
}

/// A counted bar ("{pos}/{len} {msg}") for work in steps, shown only on a terminal and without
/// `--quiet` (hidden otherwise, so it costs nothing).
pub fn steps(quiet: bool, len: u64) -> ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    }
    let b = ProgressBar::new(len);
    b.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {pos}/{len} {msg}").expect("static template"),
    );
    b.enable_steady_tick(Duration::from_millis(100));
    b
}
