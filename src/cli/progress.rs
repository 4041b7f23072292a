//! Progress on stderr: a spinner per stage, shown only on a terminal and without `--quiet`.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Stage-by-stage progress with timings; the timings are kept whether or not anything is drawn.
pub struct Stages {
    bar: ProgressBar,
    started: Instant,
    pub timings: Vec<(String, Duration)>,
}

impl Stages {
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
        Self { bar, started: Instant::now(), timings: Vec::new() }
    }

    /// Run one named stage, timing it.
    pub fn stage<T>(&mut self, name: &str, f: impl FnOnce() -> T) -> T {
        self.bar.set_message(name.to_string());
        let t0 = Instant::now();
        let out = f();
        self.timings.push((name.to_string(), t0.elapsed()));
        out
    }

    pub fn total(&self) -> Duration {
        self.started.elapsed()
    }

    pub fn finish(&self) {
        self.bar.finish_and_clear();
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
