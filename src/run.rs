//! Run plumbing every layer shares, importing nothing of the crate: an encoded output file
//! ([`OutputFile`]), what a long run reports as it goes ([`Progress`], [`Silent`]) and its wall clock
//! per stage ([`Timings`]). A pipeline returns its files as bytes and the CLI writes them; progress goes
//! to a [`Progress`] the caller supplies (the CLI's draws on stderr, [`Silent`] draws nothing).

use std::time::{Duration, Instant};

/// One encoded output file: its name inside the output folder and its bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct OutputFile {
    pub name: String,
    pub bytes: Vec<u8>,
}

impl OutputFile {
    pub fn new(name: impl Into<String>, bytes: Vec<u8>) -> Self {
        Self { name: name.into(), bytes }
    }
}

/// What a long run reports as it goes. Implementations decide whether and how to show it.
pub trait Progress {
    /// A named stage starts; `steps` is its number of steps when the work is countable.
    fn stage(&mut self, name: &str, steps: Option<u64>);
    /// One step of the current stage is done; `message` says what was found or what comes next.
    fn step(&mut self, message: &str);
}

/// A [`Progress`] that shows nothing (library callers, tests, benches).
#[derive(Debug, Clone, Copy, Default)]
pub struct Silent;

impl Progress for Silent {
    fn stage(&mut self, _name: &str, _steps: Option<u64>) {}
    fn step(&mut self, _message: &str) {}
}

/// A [`Progress`] that records what it is told: each stage with its step count and its steps'
/// messages (the tests of the pipelines' progress).
#[cfg(test)]
#[derive(Debug, Default)]
pub(crate) struct Recorded {
    pub stages: Vec<(String, Option<u64>, Vec<String>)>,
}

#[cfg(test)]
impl Progress for Recorded {
    fn stage(&mut self, name: &str, steps: Option<u64>) {
        self.stages.push((name.to_string(), steps, Vec::new()));
    }
    fn step(&mut self, message: &str) {
        self.stages.last_mut().expect("a step belongs to a stage").2.push(message.to_string());
    }
}

/// Wall-clock time per named stage, in the order run. Reports carry it as their one run-dependent
/// content (`build.json`'s `timings_ms`).
#[derive(Debug, Clone)]
pub struct Timings {
    started: Instant,
    pub stages: Vec<(String, Duration)>,
}

impl Default for Timings {
    fn default() -> Self {
        Self { started: Instant::now(), stages: Vec::new() }
    }
}

impl Timings {
    /// Run `f` as the stage `name`: announce it to `progress`, time it, record the time.
    pub fn stage<T>(&mut self, progress: &mut dyn Progress, name: &str, f: impl FnOnce() -> T) -> T {
        self.counted(progress, name, None, |_| f())
    }

    /// [`Timings::stage`] for work in `steps` steps, which `f` reports to the `progress` it is given.
    pub fn steps<T>(
        &mut self,
        progress: &mut dyn Progress,
        name: &str,
        steps: u64,
        f: impl FnOnce(&mut dyn Progress) -> T,
    ) -> T {
        self.counted(progress, name, Some(steps), f)
    }

    fn counted<T>(
        &mut self,
        progress: &mut dyn Progress,
        name: &str,
        steps: Option<u64>,
        f: impl FnOnce(&mut dyn Progress) -> T,
    ) -> T {
        progress.stage(name, steps);
        let t0 = Instant::now();
        let out = f(progress);
        self.stages.push((name.to_string(), t0.elapsed()));
        out
    }

    /// Time since this record was started.
    pub fn total(&self) -> Duration {
        self.started.elapsed()
    }
}
