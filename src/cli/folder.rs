//! The output folder, checked before the work: every command that writes a folder calls
//! [`OutputDir::prepare`] right after reading its arguments, so `-o some-file` or a read-only folder fails
//! at once, with a message that says what is wrong with the path, instead of after minutes of geometry
//! or tracing. The folder is created then; a run that fails later leaves it behind, empty. It is not
//! removed, because a concurrent run into the same folder may have just checked it and be counting on it.

use std::io;
use std::path::{Path, PathBuf};

/// An output folder that exists and in which this process could create a file when the run began; the
/// only way into [`super::atomic::Staged`].
#[derive(Debug)]
pub struct OutputDir {
    path: PathBuf,
}

/// What is wrong with an output folder, found before the work. Each message names the path and the fix.
#[derive(Debug, thiserror::Error)]
pub enum FolderError {
    #[error("the output folder is an empty path; give -o a folder")]
    Empty,
    #[error("output folder {path} is {kind}, not a folder; choose another -o")]
    NotAFolder { path: PathBuf, kind: &'static str },
    #[error("output folder {path} cannot be created: {file} is a file, not a folder; choose another -o")]
    FileInPath { path: PathBuf, file: PathBuf },
    // The IO error is part of the sentence (not a `source`), so the advice can follow it.
    #[error("output folder {path} cannot be created: {}; choose another -o", lower(.cause))]
    Create { path: PathBuf, cause: io::Error },
    #[error("output folder {path} is not writable: {}; choose another -o", lower(.cause))]
    NotWritable { path: PathBuf, cause: io::Error },
}

impl OutputDir {
    /// Checks `path` as an output folder and creates it (with its parents) if missing: it must be a
    /// folder, or creatable, and this process must be able to create a file in it (tried, not read off
    /// the permission bits: root writes into a mode-555 folder, nobody writes on a read-only mount).
    pub fn prepare(path: &Path) -> Result<OutputDir, FolderError> {
        if path.as_os_str().is_empty() {
            return Err(FolderError::Empty);
        }
        let owned = || path.to_path_buf();
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => {}
            Ok(m) => {
                let kind = if m.is_file() { "a file" } else { "a special file" };
                return Err(FolderError::NotAFolder { path: owned(), kind });
            }
            Err(_) => {
                if let Some(file) = file_in_path(path) {
                    return Err(FolderError::FileInPath { path: owned(), file });
                }
                std::fs::create_dir_all(path).map_err(|cause| FolderError::Create { path: owned(), cause })?;
            }
        }
        super::atomic::probe(path).map_err(|cause| FolderError::NotWritable { path: owned(), cause })?;
        Ok(OutputDir { path: owned() })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The nearest existing ancestor of `path`, if it is not a folder (so no folder can be made below it).
fn file_in_path(path: &Path) -> Option<PathBuf> {
    for ancestor in path.ancestors().skip(1).filter(|a| !a.as_os_str().is_empty()) {
        if let Ok(m) = std::fs::metadata(ancestor) {
            return (!m.is_dir()).then(|| ancestor.to_path_buf());
        }
    }
    None
}

/// An IO error as the middle of a sentence: "permission denied (os error 13)".
fn lower(e: &io::Error) -> String {
    let s = e.to_string();
    let mut chars = s.chars();
    chars.next().map(|c| c.to_lowercase().chain(chars).collect()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_folder_is_created_with_its_parents_and_left_empty() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = OutputDir::prepare(&tmp.path().join("a/b")).unwrap();
        assert!(dir.path().is_dir());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "the write probe was left behind");
    }

    #[test]
    fn a_file_in_the_way_is_named() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("spec.toml");
        std::fs::write(&file, "").unwrap();
        let err = OutputDir::prepare(&file).unwrap_err();
        assert!(matches!(err, FolderError::NotAFolder { kind: "a file", .. }), "{err}");
        let err = OutputDir::prepare(&file.join("x/y")).unwrap_err();
        assert!(matches!(&err, FolderError::FileInPath { file: f, .. } if f == &file), "{err}");
        assert!(err.to_string().ends_with("spec.toml is a file, not a folder; choose another -o"), "{err}");
        assert!(matches!(OutputDir::prepare(Path::new("")), Err(FolderError::Empty)));
    }

    #[test]
    fn io_errors_read_as_part_of_the_sentence() {
        let e = io::Error::from(io::ErrorKind::PermissionDenied);
        assert_eq!(lower(&e), "permission denied");
        let err = FolderError::NotWritable { path: "out".into(), cause: e };
        assert_eq!(err.to_string(), "output folder out is not writable: permission denied; choose another -o");
        assert!(std::error::Error::source(&err).is_none(), "the cause would print twice");
    }
}
