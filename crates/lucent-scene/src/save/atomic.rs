//! Writing a set of files so that a failure leaves none of them half-written: each file is
//! written and flushed to a temporary name in its target's folder (the same file system,
//! so the rename is atomic), and the temporaries are renamed into place only after all of
//! them were written.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::SaveError;

/// Distinguishes the temporaries of concurrent saves within one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes every `(path, bytes)`; renames happen in the order given.
pub(super) fn write_all(files: &[(PathBuf, &[u8])]) -> Result<(), SaveError> {
    let mut staged: Vec<(PathBuf, &Path)> = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        match stage(path, bytes) {
            Ok(temp) => staged.push((temp, path)),
            Err(e) => {
                remove_temporaries(&staged);
                return Err(e);
            }
        }
    }
    for (done, (temp, path)) in staged.iter().enumerate() {
        if let Err(error) = fs::rename(temp, path) {
            // Files already renamed stay (they are complete); the rest are removed.
            remove_temporaries(&staged[done..]);
            return Err(SaveError::Io {
                path: path.to_path_buf(),
                error,
            });
        }
    }
    Ok(())
}

/// Writes `bytes` to a new temporary file beside `path` and returns the temporary's path.
fn stage(path: &Path, bytes: &[u8]) -> Result<PathBuf, SaveError> {
    let io = |error| SaveError::Io {
        path: path.to_owned(),
        error,
    };
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        // Image files may live in sub-folders (`textures/a.png`) that do not exist yet.
        fs::create_dir_all(dir).map_err(io)?;
    }
    let temp = temporary_name(path);
    let result = write_new(&temp, bytes);
    if let Err(error) = result {
        let _ = fs::remove_file(&temp);
        return Err(io(error));
    }
    Ok(temp)
}

fn write_new(temp: &Path, bytes: &[u8]) -> std::io::Result<()> {
    // `create_new` never follows or truncates something that already has the name.
    let mut file: File = OpenOptions::new().write(true).create_new(true).open(temp)?;
    file.write_all(bytes)?;
    // Flushed to disk before the rename, so the renamed file is complete after a crash.
    file.sync_all()
}

fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}.{n}.lucent-tmp", std::process::id()))
}

fn remove_temporaries(staged: &[(PathBuf, &Path)]) {
    for (temp, _) in staged {
        // Best effort: the save has already failed, and the caller gets that error.
        let _ = fs::remove_file(temp);
    }
}
