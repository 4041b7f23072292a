//! Atomic file replacement: a reader of an output path sees the old file or the new one, never a part.
//!
//! Each file is written to a temporary sibling (same directory, so the final rename cannot cross a
//! filesystem), synced, then renamed onto its target. [`write_files`] writes *every* temporary first and
//! renames only when all of them succeeded, so a failure while encoding or writing (disk full, a bug,
//! Ctrl-C) leaves the whole previous set in place. Only the rename phase can leave a mix, and renames
//! within one directory do not fail short of the directory itself going away.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use tempfile::NamedTempFile;

/// A failed atomic write, naming the file it was for.
#[derive(Debug, thiserror::Error)]
pub enum AtomicError {
    #[error("creating a temporary file in {dir}")]
    Create { dir: PathBuf, source: io::Error },
    #[error("writing {path}")]
    Write { path: PathBuf, source: io::Error },
    #[error("renaming the temporary file onto {path}")]
    Rename { path: PathBuf, source: io::Error },
}

/// Files written to temporaries but not yet renamed; dropping it deletes the temporaries.
#[derive(Default)]
pub struct Staged {
    files: Vec<(NamedTempFile, PathBuf)>,
}

impl Staged {
    /// Writes `target`'s future content, by `write`, into a synced temporary next to it.
    pub fn stage(
        &mut self,
        target: &Path,
        write: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<(), AtomicError> {
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        let name = target.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        // Hidden and recognisable, should a crash ever leave one behind.
        let mut tmp = tempfile::Builder::new()
            .prefix(&format!(".{name}."))
            .suffix(".tmp")
            .tempfile_in(dir)
            .map_err(|source| AtomicError::Create { dir: dir.to_path_buf(), source })?;
        let wrap = |source| AtomicError::Write { path: target.to_path_buf(), source };
        {
            let mut w = io::BufWriter::new(tmp.as_file_mut());
            write(&mut w).map_err(wrap)?;
            w.flush().map_err(wrap)?;
        }
        #[cfg(unix)]
        {
            // tempfile creates 0600; outputs are ordinary shared files.
            use std::os::unix::fs::PermissionsExt;
            tmp.as_file().set_permissions(std::fs::Permissions::from_mode(0o644)).map_err(wrap)?;
        }
        // Data on disk before the rename makes it visible: otherwise a power cut can leave an empty file.
        tmp.as_file().sync_all().map_err(wrap)?;
        self.files.push((tmp, target.to_path_buf()));
        Ok(())
    }

    /// Renames every staged temporary onto its target, in staging order, then syncs the directories.
    pub fn commit(self) -> Result<(), AtomicError> {
        let mut dirs = Vec::new();
        for (tmp, path) in self.files {
            tmp.persist(&path).map_err(|e| AtomicError::Rename { path: path.clone(), source: e.error })?;
            if let Some(d) = path.parent() {
                if !dirs.contains(&d.to_path_buf()) {
                    dirs.push(d.to_path_buf());
                }
            }
        }
        // Makes the renames themselves durable; best effort (not every platform can open a directory).
        #[cfg(unix)]
        for d in dirs {
            let d = if d.as_os_str().is_empty() { PathBuf::from(".") } else { d };
            if let Ok(f) = std::fs::File::open(&d) {
                let _ = f.sync_all();
            }
        }
        Ok(())
    }
}

/// Replaces one file atomically with what `write` produces.
pub fn write_file(path: &Path, write: impl FnOnce(&mut dyn Write) -> io::Result<()>) -> Result<(), AtomicError> {
    let mut staged = Staged::default();
    staged.stage(path, write)?;
    staged.commit()
}

/// Replaces `dir/name` for every `(name, bytes)`, all or nothing as far as the filesystem allows: every
/// file is staged before any is renamed.
pub fn write_files<N: AsRef<Path>, B: AsRef<[u8]>>(dir: &Path, files: &[(N, B)]) -> Result<(), AtomicError> {
    let mut staged = Staged::default();
    for (name, bytes) in files {
        staged.stage(&dir.join(name), |w| w.write_all(bytes.as_ref()))?;
    }
    staged.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn listing(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_a_file_and_leaves_no_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a.txt");
        std::fs::write(&path, "old").unwrap();
        write_file(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(listing(tmp.path()), ["a.txt"]);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            assert_eq!(std::fs::metadata(&path).unwrap().permissions().mode() & 0o777, 0o644);
        }
    }

    #[test]
    fn a_failing_writer_leaves_the_previous_file_intact() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a.txt");
        std::fs::write(&path, "old").unwrap();
        let err = write_file(&path, |w| {
            w.write_all(b"half")?;
            Err(io::Error::other("encoder failed"))
        })
        .unwrap_err();
        assert!(matches!(&err, AtomicError::Write { path: p, .. } if p == &path), "{err}");
        assert_eq!(std::error::Error::source(&err).map(|s| s.to_string()).as_deref(), Some("encoder failed"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(listing(tmp.path()), ["a.txt"], "temporary left behind");
    }

    #[test]
    fn a_set_is_replaced_all_or_nothing() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::write(tmp.path().join("a"), "old a").unwrap();
        std::fs::write(tmp.path().join("b"), "old b").unwrap();

        // The second file fails after the first was staged: neither may change.
        let mut staged = Staged::default();
        staged.stage(&tmp.path().join("a"), |w| w.write_all(b"new a")).unwrap();
        assert!(staged.stage(&tmp.path().join("b"), |_| Err(io::Error::other("boom"))).is_err());
        drop(staged);
        assert_eq!(std::fs::read_to_string(tmp.path().join("a")).unwrap(), "old a");
        assert_eq!(std::fs::read_to_string(tmp.path().join("b")).unwrap(), "old b");
        assert_eq!(listing(tmp.path()), ["a", "b"]);

        write_files(tmp.path(), &[("a", b"new a".as_slice()), ("b", b"new b"), ("c", b"")]).unwrap();
        assert_eq!(std::fs::read_to_string(tmp.path().join("a")).unwrap(), "new a");
        assert_eq!(std::fs::read_to_string(tmp.path().join("b")).unwrap(), "new b");
        assert_eq!(listing(tmp.path()), ["a", "b", "c"]);
    }

    #[test]
    fn a_missing_directory_is_a_create_error_naming_it() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path().join("nope");
        let err = write_files(&dir, &[("a", b"x")]).unwrap_err();
        assert!(matches!(&err, AtomicError::Create { dir: d, .. } if d == &dir), "{err}");
    }
}
