//! Run plumbing every layer shares, importing nothing of the crate: an encoded output file
//! ([`OutputFile`]), what a long run reports as it goes ([`Progress`], [`Silent`]) and its wall-clock
//! and CPU time per stage ([`Timings`]). A pipeline returns its files as bytes and the CLI writes them; progress goes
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

/// One timed stage: its name, wall-clock time and the process's CPU time over it (user + system, every
/// thread; `None` where the platform does not say), so a stage whose CPU is near its wall time shows it
/// keeps one core busy, not two.
#[derive(Debug, Clone, PartialEq)]
pub struct StageTime {
    pub name: String,
    pub wall: Duration,
    pub cpu: Option<Duration>,
}

/// Wall-clock and CPU time per named stage, in the order run. Reports carry them as their one
/// run-dependent content (`timings_ms` and `cpu_ms`). A stage is a closure ([`Timings::stage`]) or
/// a lap ([`Timings::lap`]: from one call to the next), whichever the code's shape suits.
#[derive(Debug, Clone)]
pub struct Timings {
    started: Instant,
    open: Option<(String, Instant, Option<Duration>)>,
    pub stages: Vec<StageTime>,
}

impl Default for Timings {
    fn default() -> Self {
        Self { started: Instant::now(), open: None, stages: Vec::new() }
    }
}

/// The process's CPU time so far (user + system, every thread).
pub fn cpu_time() -> Option<Duration> {
    #[cfg(unix)]
    {
        // SAFETY: getrusage writes only into the struct it is given, which outlives the call.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } != 0 {
            return None;
        }
        let t = |v: libc::timeval| Duration::new(v.tv_sec as u64, v.tv_usec as u32 * 1000);
        Some(t(usage.ru_utime) + t(usage.ru_stime))
    }
    #[cfg(not(unix))]
    {
        None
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
        self.close();
        progress.stage(name, steps);
        let (t0, c0) = (Instant::now(), cpu_time());
        let out = f(progress);
        self.push(name.to_string(), t0, c0);
        out
    }

    /// Ends the open lap (if any) and starts the stage `name`, which runs until the next lap, stage or
    /// [`Timings::close`]. The caller announces it to its progress (a lap has no closure to hand one).
    pub fn lap(&mut self, name: &str) {
        self.close();
        self.open = Some((name.to_string(), Instant::now(), cpu_time()));
    }

    /// Ends the open lap, if any.
    pub fn close(&mut self) {
        if let Some((name, t0, c0)) = self.open.take() {
            self.push(name, t0, c0);
        }
    }

    fn push(&mut self, name: String, t0: Instant, c0: Option<Duration>) {
        let cpu = c0.zip(cpu_time()).map(|(a, b)| b.saturating_sub(a));
        self.stages.push(StageTime { name, wall: t0.elapsed(), cpu });
    }

    /// Time since this record was started.
    pub fn total(&self) -> Duration {
        self.started.elapsed()
    }
}
