//! Writing a file so that no reader ever sees it half written: the bytes go to a temporary file
//! beside the target (same directory, so the same file system), are synced, and the temporary file
//! is renamed over the target, which POSIX makes atomic. On failure the temporary file is removed.
//! Every output of lumiere (images, film sidecars, stats, benchmark files, generated meshes) is
//! written this way.

use std::fs::{self, File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Distinguishes the temporary files of concurrent writes from one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The step of an atomic write that failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    Create,
    Write,
    Rename,
}

impl Step {
    /// What the step was doing, for error messages.
    pub fn action(self) -> &'static str {
        match self {
            Step::Create => "creating temporary file",
            Step::Write => "writing temporary file",
            Step::Rename => "renaming temporary file over the target",
        }
    }
}

/// An atomic write that failed: at which step, and the I/O error.
#[derive(Debug)]
pub struct AtomicWriteError {
    pub step: Step,
    pub source: io::Error,
}

/// The temporary file for `path`: `.NAME.tmp-PID-N` in the same directory.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.tmp-{}-{n}", std::process::id()))
}

/// Writes `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), AtomicWriteError> {
    write_atomic_with(path, |file| io::Write::write_all(file, bytes))
}

/// Writes `path` atomically with `write`, which fills the (new, empty) temporary file; for
/// outputs streamed through a buffer.
pub fn write_atomic_with(
    path: &Path,
    write: impl FnOnce(&mut File) -> io::Result<()>,
) -> Result<(), AtomicWriteError> {
    let temp = temp_path(path);
    let fail = |step| move |source| AtomicWriteError { step, source };
    // create_new: never follow or clobber something already at the temporary name.
    let mut file = OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&temp)
        .map_err(fail(Step::Create))?;
    let result = write(&mut file)
        .and_then(|()| file.sync_all())
        .map_err(fail(Step::Write))
        .and_then(|()| {
            drop(file);
            fs::rename(&temp, path).map_err(fail(Step::Rename))
        });
    if result.is_err() {
        // Best effort: the original error is the one worth reporting.
        let _ = fs::remove_file(&temp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("lumiere-fsutil-{tag}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_replaces_and_leaves_no_temporary_file() {
        let dir = scratch("ok");
        let p = dir.join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.txt")]);
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_removes_the_temporary_one() {
        let dir = scratch("fail");
        let p = dir.join("a.txt");
        write_atomic(&p, b"old").unwrap();
        let e = write_atomic_with(&p, |_| Err(io::Error::other("disk full"))).unwrap_err();
        assert_eq!(e.step, Step::Write);
        assert_eq!(fs::read(&p).unwrap(), b"old");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        let e = write_atomic(&dir.join("missing/b.txt"), b"x").unwrap_err();
        assert_eq!(e.step, Step::Create);
        let _ = fs::remove_dir_all(&dir);
    }
}
