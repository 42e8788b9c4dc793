//! Writing a target file without ever leaving half of it, and without
//! replacing a file nobody asked to replace: data goes into a hidden
//! temporary file beside the target, which is moved into place at the end
//! (or removed when it is dropped first).

use std::fs::{File, OpenOptions};
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use super::ExportError;

/// Distinguishes temporary files of several exports of one process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// A temporary file beside its target; removed on drop unless committed.
#[derive(Debug)]
pub(crate) struct TempFile {
    temp: PathBuf,
    target: PathBuf,
    committed: bool,
}

impl TempFile {
    /// Creates `.<name>.<pid>-<n>.tmp` in the target's folder.
    pub fn create(target: &Path) -> Result<(Self, File), ExportError> {
        let dir = parent(target);
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "export".into());
        loop {
            let n = COUNTER.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{name}.{}-{n}.tmp", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(file) => {
                    return Ok((
                        Self {
                            temp,
                            target: target.to_path_buf(),
                            committed: false,
                        },
                        file,
                    ));
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
                Err(e) => return Err(ExportError::io(&temp, e)),
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.temp
    }

    /// Moves the temporary file to the target. Without `overwrite` an
    /// existing target (even one created while the export ran) is never
    /// replaced.
    pub fn commit(mut self, overwrite: bool) -> Result<(), ExportError> {
        move_into_place(&self.temp, &self.target, overwrite)?;
        self.committed = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// The folder of a path ("." for a bare name).
pub(crate) fn parent(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Renames `temp` to `target`; without `overwrite` it links instead, which
/// fails when the target exists, so that the check and the move are one
/// step. File systems without hard links fall back to check-then-rename.
fn move_into_place(temp: &Path, target: &Path, overwrite: bool) -> Result<(), ExportError> {
    if !overwrite {
        match std::fs::hard_link(temp, target) {
            Ok(()) => {
                let _ = std::fs::remove_file(temp);
                return Ok(());
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => {
                return Err(ExportError::Exists {
                    path: target.to_path_buf(),
                    count: 1,
                });
            }
            Err(_) if target.symlink_metadata().is_ok() => {
                return Err(ExportError::Exists {
                    path: target.to_path_buf(),
                    count: 1,
                });
            }
            Err(_) => {}
        }
    }
    std::fs::rename(temp, target).map_err(|e| ExportError::io(target, e))
}
