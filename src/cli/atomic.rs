//! The one writer of output folders: a run's files replace the folder's previous set as one unit.
//!
//! [`Staged::begin`] takes the folder's lock; each file is written to a hidden temporary beside its
//! target (`.NAME.XXXXXX.tmp`: same directory, so the rename cannot cross a filesystem) and synced;
//! [`Staged::commit`] renames them all onto their targets. Hence:
//!
//! - A failure while writing (disk full, a bug) leaves the whole previous set in place.
//! - Two runs into one folder never both write. The lock (flock(2) on `DIR/.lensmold.lock`, through
//!   `File::lock`) is held from the first temporary to the last rename, so the folder always holds one
//!   run's complete set, the one its `build.json` describes. It is taken after the work, not before, so
//!   runs into different folders, or the work of two runs into one, are never serialized. A second run
//!   *waits* for the lock instead of failing: the wait is the other run's write (seconds), while failing
//!   would throw away work already done (minutes for a trace); the folder ends with the set of the run
//!   that wrote last. The wait is announced as a progress stage. The lock file stays: deleting it would
//!   let a third run lock a new file while the second still holds the old one.
//! - SIGINT, SIGTERM and SIGHUP remove this process's temporaries and then kill it by the same signal
//!   (so a shell reports 130/143 and a script's loop stops, as for any interrupted command). A signal
//!   during the renames waits for them to finish: the folder then holds the whole new set, and the
//!   process still dies by the signal (the signal handler records it, `commit` re-raises it after its
//!   last rename), so an interrupted run never exits 0. SIGKILL leaves
//!   the temporaries; the next [`Staged::begin`] into that folder removes every file of their pattern it
//!   finds, under the lock, where no other run's can be live.
//! - Where locking fails as unsupported (ENOLCK: NFS, which turns flock into a byte-range lock, when no
//!   lock manager answers; EOPNOTSUPP; a platform without locks) a warning says so and the set is written
//!   unlocked and without that clean-up: still all or nothing against failures, but not kept apart from
//!   a concurrent run. Any other locking error fails the run. On Linux, local filesystems lock in the
//!   kernel (checked on ext4 and tmpfs); an NFS mount with `nolock` locks per machine only.

use std::fs::{self, File, TryLockError};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, PoisonError};

use rayon::prelude::*;

use tempfile::NamedTempFile;

use super::folder::OutputDir;
use crate::run::{OutputFile, Progress};

/// The file every writer of a folder locks (the folder itself cannot be opened for writing); it stays.
pub const LOCK_FILE: &str = ".lensmold.lock";

/// Random characters in a temporary's name: set here, not left to tempfile's default, because
/// [`is_temporary`] recognises the pattern.
const RANDOM_CHARS: usize = 6;
const TEMP_SUFFIX: &str = ".tmp";

/// A failed write into an output folder, naming the file or folder it was for.
#[derive(Debug, thiserror::Error)]
pub enum AtomicError {
    #[error("locking output folder {dir} (through {LOCK_FILE})")]
    Lock { dir: PathBuf, source: io::Error },
    #[error("creating a temporary file in {dir}")]
    Create { dir: PathBuf, source: io::Error },
    #[error("writing {path}")]
    Write { path: PathBuf, source: io::Error },
    #[error("renaming the temporary file onto {path}")]
    Rename { path: PathBuf, source: io::Error },
}

/// Files written to temporaries in one folder, under its lock, not yet renamed. Dropping it deletes the
/// temporaries, then releases the lock.
pub struct Staged {
    dir: PathBuf,
    files: Vec<(NamedTempFile, PathBuf)>,
    /// Declared after `files`, so released after they are gone; `None` on a filesystem without locks.
    _lock: Option<File>,
}

impl Staged {
    /// Takes `dir`'s lock, waiting (announced as a `progress` stage) while another run writes into it,
    /// then removes the temporaries a killed run left there.
    pub fn begin(dir: &OutputDir, progress: &mut dyn Progress) -> Result<Staged, AtomicError> {
        let dir = dir.path();
        let lock = lock(dir, progress).map_err(|source| AtomicError::Lock { dir: dir.to_path_buf(), source })?;
        if lock.is_some() {
            sweep(dir);
        }
        Ok(Staged { dir: dir.to_path_buf(), files: Vec::new(), _lock: lock })
    }

    /// Writes the future content of `name` in the folder, by `write`, into a synced temporary.
    pub fn stage(
        &mut self,
        name: &str,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<(), AtomicError> {
        let target = self.dir.join(name);
        let mut tmp =
            temporary(&self.dir, name).map_err(|source| AtomicError::Create { dir: self.dir.clone(), source })?;
        match fill(&mut tmp, write) {
            Ok(()) => {
                self.files.push((tmp, target));
                Ok(())
            }
            Err(source) => {
                discard(&mut live(), tmp);
                Err(AtomicError::Write { path: target, source })
            }
        }
    }

    /// [`Staged::stage`] for a set of files: the temporaries are created in order, then written and
    /// synced in parallel, so that the syncs of a build's 150 MB overlap instead of queueing. On a
    /// failure the first error is returned; what was staged is discarded with `self`.
    pub fn stage_all(&mut self, files: &[OutputFile]) -> Result<(), AtomicError> {
        let mut tmps = Vec::with_capacity(files.len());
        for f in files {
            let tmp = temporary(&self.dir, &f.name)
                .map_err(|source| AtomicError::Create { dir: self.dir.clone(), source })?;
            tmps.push(tmp);
        }
        let written: Vec<io::Result<()>> =
            tmps.par_iter_mut().zip(files).map(|(tmp, f)| fill(tmp, |w| w.write_all(&f.bytes))).collect();
        let mut failed = None;
        for ((tmp, f), result) in tmps.into_iter().zip(files).zip(written) {
            let target = self.dir.join(&f.name);
            match result {
                Ok(()) => self.files.push((tmp, target)),
                Err(source) => {
                    discard(&mut live(), tmp);
                    failed.get_or_insert(AtomicError::Write { path: target, source });
                }
            }
        }
        failed.map_or(Ok(()), Err)
    }

    /// Renames every staged temporary onto its target, in staging order, then syncs the folder. A
    /// signal waits until the renames are done, then kills the process by that signal.
    pub fn commit(mut self) -> Result<(), AtomicError> {
        let mut files = std::mem::take(&mut self.files).into_iter();
        {
            let mut live = live();
            for (tmp, target) in files.by_ref() {
                let path = tmp.path().to_path_buf();
                // On failure the temporary comes back inside the error and is deleted with it.
                let renamed = tmp.persist(&target);
                live.retain(|p| p != &path);
                if let Err(e) = renamed {
                    for (tmp, _) in files {
                        discard(&mut live, tmp);
                    }
                    return Err(AtomicError::Rename { path: target, source: e.error });
                }
            }
        }
        // Makes the renames themselves durable; best effort (not every platform can open a directory).
        #[cfg(unix)]
        if let Ok(f) = File::open(&self.dir) {
            let _ = f.sync_all();
        }
        // The clean-up thread, woken by a signal during the renames, races this thread to the exit once
        // the lock is free; the flag the handler itself set decides it: the set is whole, the run died.
        #[cfg(unix)]
        if let Some(signal) = caught() {
            // Does not return for these signals (it aborts if the default action fails).
            let _ = signal_hook::low_level::emulate_default_handler(signal);
        }
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.files.is_empty() {
            let mut live = live();
            for (tmp, _) in self.files.drain(..) {
                discard(&mut live, tmp);
            }
        }
    }
}

/// Writes a temporary's content by `write`, with the permissions of an ordinary file, and syncs it.
fn fill(tmp: &mut NamedTempFile, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> io::Result<()> {
    {
        let mut w = io::BufWriter::new(tmp.as_file_mut());
        write(&mut w)?;
        w.flush()?;
    }
    #[cfg(unix)]
    {
        // tempfile creates 0600; outputs are ordinary shared files.
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file().set_permissions(fs::Permissions::from_mode(0o644))?;
    }
    // Data on disk before the rename makes it visible: otherwise a power cut can leave an empty file.
    tmp.as_file().sync_all()
}

/// Writes `files` into `dir` as one set ([`Staged`]).
pub fn write_files(dir: &OutputDir, files: &[OutputFile], progress: &mut dyn Progress) -> Result<(), AtomicError> {
    let mut staged = Staged::begin(dir, progress)?;
    staged.stage_all(files)?;
    staged.commit()
}

/// Whether this process can create a file in `dir`: creates and deletes `.lensmold-probe.XXXXXX.tmp`
/// (the temporaries' pattern, so one a SIGKILL catches is swept like theirs). Not through tempfile,
/// whose errors append the probe's path to the OS error, which the caller puts in a sentence.
pub(super) fn probe(dir: &Path) -> io::Result<()> {
    use std::hash::{BuildHasher, RandomState};
    const ALPHANUMERIC: &[u8] = b"0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
    clean_up_on_signals();
    // Held from creation to deletion, so the signal clean-up never runs in between.
    let _live = live();
    loop {
        // RandomState is randomly keyed: a fresh random number without a random-number crate.
        let mut x = RandomState::new().hash_one(std::process::id());
        let random: String = (0..RANDOM_CHARS)
            .map(|_| {
                let c = ALPHANUMERIC[(x % 62) as usize] as char;
                x /= 62;
                c
            })
            .collect();
        let path = dir.join(format!(".lensmold-probe.{random}{TEMP_SUFFIX}"));
        match File::options().write(true).create_new(true).open(&path) {
            Ok(_) => return fs::remove_file(&path),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
}

/// Whether `name` is one of the temporaries this module creates: `.NAME.XXXXXX.tmp`, `XXXXXX` letters
/// and digits.
fn is_temporary(name: &str) -> bool {
    let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(TEMP_SUFFIX)) else {
        return false;
    };
    inner.rsplit_once('.').is_some_and(|(target, random)| {
        !target.is_empty() && random.len() == RANDOM_CHARS && random.bytes().all(|b| b.is_ascii_alphanumeric())
    })
}

/// Opens and locks `dir`'s lock file: `Some(file)` holds the lock, `None` means the filesystem has none.
fn lock(dir: &Path, progress: &mut dyn Progress) -> io::Result<Option<File>> {
    let path = dir.join(LOCK_FILE);
    // Read-write where allowed (NFS turns flock into a byte-range lock, which needs a writable descriptor
    // for an exclusive lock), read-only on a lock file another user created.
    let file = match File::options().read(true).write(true).create(true).truncate(false).open(&path) {
        Err(e) if e.kind() == io::ErrorKind::PermissionDenied => File::open(&path),
        opened => opened,
    }?;
    match file.try_lock() {
        Ok(()) => return Ok(Some(file)),
        Err(TryLockError::WouldBlock) => {}
        Err(TryLockError::Error(e)) => return unlocked(dir, e),
    }
    progress.stage(&format!("waiting for another lensmold run to finish writing into {}", dir.display()), None);
    loop {
        match file.lock() {
            Ok(()) => return Ok(Some(file)),
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return unlocked(dir, e),
        }
    }
}

/// A lock that failed: on a filesystem without locks a warning and no lock, otherwise the error.
fn unlocked(dir: &Path, e: io::Error) -> io::Result<Option<File>> {
    if !locks_unsupported(&e) {
        return Err(e);
    }
    eprintln!(
        "warning: the filesystem of {} has no file locks ({e}); writing without one, so a concurrent run into \
         the same folder is not kept out",
        dir.display()
    );
    Ok(None)
}

fn locks_unsupported(e: &io::Error) -> bool {
    #[cfg(unix)]
    if matches!(e.raw_os_error(), Some(libc::ENOLCK | libc::EOPNOTSUPP)) {
        return true;
    }
    e.kind() == io::ErrorKind::Unsupported
}

/// Removes the temporaries of killed runs from `dir`: regular files of [`is_temporary`]'s pattern only.
/// Best effort: one that cannot be removed harms nothing but space.
fn sweep(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let stale =
            entry.file_name().to_str().is_some_and(is_temporary) && entry.file_type().is_ok_and(|t| t.is_file());
        if stale {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// The paths of this process's temporaries, for the signal clean-up. Held while a temporary is created,
/// deleted or renamed, so the clean-up sees every one that exists and none appears after it.
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic elsewhere leaves the list as valid as before.
    LIVE.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Creates the temporary for `name` in `dir`, recorded for the signal clean-up.
fn temporary(dir: &Path, name: &str) -> io::Result<NamedTempFile> {
    clean_up_on_signals();
    let mut live = live();
    let tmp = tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .rand_bytes(RANDOM_CHARS)
        .suffix(TEMP_SUFFIX)
        .tempfile_in(dir)?;
    live.push(tmp.path().to_path_buf());
    Ok(tmp)
}

/// Deletes a temporary and forgets it.
fn discard(live: &mut Vec<PathBuf>, tmp: NamedTempFile) {
    let path = tmp.path().to_path_buf();
    drop(tmp);
    live.retain(|p| p != &path);
}

/// The SIGINT/SIGTERM/SIGHUP that arrived, 0 for none: stored by the signal handler itself
/// (async-signal-safe), so it is set the moment the signal lands, before the clean-up thread runs.
#[cfg(unix)]
static CAUGHT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// The signal [`CAUGHT`] holds, if one arrived.
#[cfg(unix)]
fn caught() -> Option<libc::c_int> {
    match CAUGHT.load(std::sync::atomic::Ordering::SeqCst) {
        0 => None,
        signal => Some(signal as libc::c_int),
    }
}

/// From the first temporary on, SIGINT, SIGTERM and SIGHUP delete every live temporary, then kill the
/// process by the same signal (its default action). A thread does it, woken by signal-hook's self-pipe,
/// so the clean-up may lock and call into std. A signal the process was started with ignored stays
/// ignored (`nohup` ignores SIGHUP, a script's background job SIGINT). Before this runs, and wherever it
/// cannot be set up, the signals keep their default action and the next run's sweep removes what they
/// leave.
fn clean_up_on_signals() {
    #[cfg(unix)]
    {
        static INSTALLED: std::sync::Once = std::sync::Once::new();
        INSTALLED.call_once(|| {
            use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
            let handled: Vec<libc::c_int> = [SIGINT, SIGTERM, SIGHUP].into_iter().filter(|&s| !ignored(s)).collect();
            if handled.is_empty() {
                return;
            }
            let (ready, registered) = std::sync::mpsc::channel();
            // The handlers are registered inside the thread: were it not spawned, none would catch a
            // signal that nothing then acts on.
            let spawned = std::thread::Builder::new().name("lensmold-signals".into()).spawn(move || {
                let signals = signal_hook::iterator::Signals::new(&handled);
                if signals.is_ok() {
                    for &signal in &handled {
                        // Read by `commit` after its renames; without it the run may exit 0 (see there).
                        let _ = signal_hook::flag::register_usize(signal, &CAUGHT, signal as usize);
                    }
                }
                let _ = ready.send(());
                let Ok(mut signals) = signals else { return };
                if let Some(signal) = signals.forever().next() {
                    // Waits while a commit renames; kept locked to the end, so no new temporary appears.
                    let live = live();
                    for path in live.iter() {
                        let _ = fs::remove_file(path);
                    }
                    // Does not return for these signals (it aborts if the default action fails).
                    let _ = signal_hook::low_level::emulate_default_handler(signal);
                }
            });
            if spawned.is_ok() {
                let _ = registered.recv();
            }
        });
    }
}

/// Whether `signal`'s disposition is "ignore".
#[cfg(unix)]
fn ignored(signal: libc::c_int) -> bool {
    // SAFETY: a query (no new action is given); `old` is a plain C struct that sigaction(2) fills.
    unsafe {
        let mut old: libc::sigaction = std::mem::zeroed();
        libc::sigaction(signal, std::ptr::null(), &mut old) == 0 && old.sa_sigaction == libc::SIG_IGN
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Silent;

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    fn folder() -> (tempfile::TempDir, OutputDir) {
        let tmp = tempfile::tempdir().unwrap();
        let dir = OutputDir::prepare(tmp.path()).unwrap();
        (tmp, dir)
    }

    fn file(name: &str, bytes: &str) -> OutputFile {
        OutputFile::new(name, bytes.as_bytes().to_vec())
    }

    #[test]
    fn replaces_files_and_leaves_only_the_lock_file() {
        let (tmp, dir) = folder();
        let path = tmp.path().join("a.txt");
        fs::write(&path, "old").unwrap();
        write_files(&dir, &[file("a.txt", "new")], &mut Silent).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(listing(tmp.path()), [LOCK_FILE, "a.txt"]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }

    #[test]
    fn a_set_is_replaced_all_or_nothing() {
        let (tmp, dir) = folder();
        fs::write(tmp.path().join("a"), "old a").unwrap();
        fs::write(tmp.path().join("b"), "old b").unwrap();

        // The second file fails after the first was staged: neither may change.
        let mut staged = Staged::begin(&dir, &mut Silent).unwrap();
        staged.stage("a", |w| w.write_all(b"new a")).unwrap();
        let err = staged
            .stage("b", |w| {
                w.write_all(b"half")?;
                Err(io::Error::other("encoder failed"))
            })
            .unwrap_err();
        assert!(matches!(&err, AtomicError::Write { path, .. } if path == &tmp.path().join("b")), "{err}");
        drop(staged);
        assert_eq!(fs::read_to_string(tmp.path().join("a")).unwrap(), "old a");
        assert_eq!(fs::read_to_string(tmp.path().join("b")).unwrap(), "old b");
        assert_eq!(listing(tmp.path()), [LOCK_FILE, "a", "b"], "temporary left behind");
        assert!(live().iter().all(|p| !p.starts_with(tmp.path())), "a deleted temporary is still recorded");

        write_files(&dir, &[file("a", "new a"), file("b", "new b"), file("c", "")], &mut Silent).unwrap();
        assert_eq!(fs::read_to_string(tmp.path().join("a")).unwrap(), "new a");
        assert_eq!(fs::read_to_string(tmp.path().join("b")).unwrap(), "new b");
        assert_eq!(listing(tmp.path()), [LOCK_FILE, "a", "b", "c"]);
    }

    /// A second writer waits for the first to commit, and says so; the folder ends with its set.
    #[test]
    fn a_second_writer_waits_for_the_lock() {
        use std::sync::atomic::{AtomicBool, Ordering};
        struct Waits<'a>(&'a AtomicBool);
        impl Progress for Waits<'_> {
            fn stage(&mut self, name: &str, _steps: Option<u64>) {
                if name.starts_with("waiting for another lensmold run to finish writing into") {
                    self.0.store(true, Ordering::SeqCst);
                }
            }
            fn step(&mut self, _message: &str) {}
        }
        let (tmp, dir) = folder();
        let waiting = AtomicBool::new(false);
        let mut first = Staged::begin(&dir, &mut Silent).unwrap();
        first.stage("a", |w| w.write_all(b"first")).unwrap();
        std::thread::scope(|s| {
            let second = s.spawn(|| write_files(&dir, &[file("a", "second")], &mut Waits(&waiting)));
            // Without the lock the second writer would finish here, unannounced, before the first commits.
            while !waiting.load(Ordering::SeqCst) && !second.is_finished() {
                std::thread::yield_now();
            }
            assert!(waiting.load(Ordering::SeqCst), "the second writer did not wait for the lock");
            first.commit().unwrap();
            second.join().unwrap().unwrap();
        });
        assert_eq!(fs::read_to_string(tmp.path().join("a")).unwrap(), "second");
        assert_eq!(listing(tmp.path()), [LOCK_FILE, "a"]);
    }

    #[test]
    fn begin_sweeps_stale_temporaries_only() {
        let (tmp, dir) = folder();
        let stale = [".mold.step.Ab3dE9.tmp", ".build.json.000000.tmp"];
        let kept = [".mold.step.tmp", ".x.ABCDEFG.tmp", "..abcdef.tmp", "mold.step.Ab3dE9.tmp", ".a.ab-def.tmp"];
        for name in stale.iter().chain(&kept) {
            fs::write(tmp.path().join(name), "").unwrap();
        }
        fs::create_dir(tmp.path().join(".folder.abcdef.tmp")).unwrap();
        drop(Staged::begin(&dir, &mut Silent).unwrap());
        let mut expect: Vec<&str> = kept.iter().copied().chain([".folder.abcdef.tmp", LOCK_FILE]).collect();
        expect.sort();
        assert_eq!(listing(tmp.path()), expect);
    }

    #[test]
    fn temporaries_match_the_swept_pattern() {
        let (tmp, _dir) = folder();
        let t = temporary(tmp.path(), "mold.step").unwrap();
        let name = t.path().file_name().unwrap().to_str().unwrap().to_string();
        assert!(is_temporary(&name), "{name}");
        discard(&mut live(), t);
    }

    #[test]
    fn locks_missing_from_the_filesystem_are_told_apart_from_failures() {
        #[cfg(unix)]
        {
            assert!(locks_unsupported(&io::Error::from_raw_os_error(libc::ENOLCK)));
            assert!(locks_unsupported(&io::Error::from_raw_os_error(libc::EOPNOTSUPP)));
            assert!(!locks_unsupported(&io::Error::from_raw_os_error(libc::EBADF)));
        }
        assert!(locks_unsupported(&io::Error::from(io::ErrorKind::Unsupported)));
        assert!(!locks_unsupported(&io::Error::from(io::ErrorKind::PermissionDenied)));
    }
}
