//! Atomic file output: a run never leaves a half-written file behind.
//!
//! Output for `path` is written to a temporary file next to it and renamed over it when
//! complete ([`Staging`]). Two kinds of target are treated differently, because renaming over
//! them would be wrong: a path that names a device, a FIFO or a socket (`/dev/null`,
//! `/dev/stdout`, a named pipe) is written in place — a rename would replace the device node
//! with a regular file, and there is nothing to protect there anyway — and a symbolic link is
//! resolved first, so that the file it points to is replaced and the link stays. A directory
//! is an error at once, not after the run.

use crate::error::{EdmdError, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written: same folder (so the rename is
/// atomic), hidden, unique to this process.
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Where output meant for a path is written, and what [`Staging::commit`] then does.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Staging {
    /// The file to write.
    pub write: PathBuf,
    /// The final name to rename `write` to at commit; `None` when `write` is the target
    /// itself (a device or a pipe).
    pub rename_to: Option<PathBuf>,
}

impl Staging {
    /// Decides how to write `path` (see the module docs).
    pub fn for_path(path: &Path) -> Result<Self> {
        // An empty name, a folder's trailing slash or `..`: there is nothing to rename to (the
        // temporary file of "" was "..PID.tmp" here, and stayed when the rename failed).
        if path.file_name().is_none() {
            return Err(EdmdError::Io {
                path: format!("`{}`", path.display()),
                message: "names no file (an empty name, a folder or `..`)".into(),
            });
        }
        match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => Err(EdmdError::Io {
                path: path.display().to_string(),
                message: "is a directory, not a file".into(),
            }),
            Ok(m) if !m.is_file() => Ok(Self {
                write: path.to_path_buf(),
                rename_to: None,
            }),
            _ => {
                let is_link = std::fs::symlink_metadata(path)
                    .map(|m| m.file_type().is_symlink())
                    .unwrap_or(false);
                let real = if is_link {
                    std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
                } else {
                    path.to_path_buf()
                };
                Ok(Self {
                    write: temporary_path(&real),
                    rename_to: Some(real),
                })
            }
        }
    }

    /// Makes the written file durable under its final name: `sync_all` on `file` (skipped
    /// for devices and pipes, which cannot be synced), then the rename.
    pub fn commit(&self, file: &std::fs::File) -> std::io::Result<()> {
        self.commit_with(|| file.sync_all())
    }

    /// [`Staging::commit`] for a writer that syncs itself: `sync` (not called for devices and
    /// pipes), then the rename. A failure removes the temporary file, so that no caller leaves
    /// one behind (a commit that could not rename once did).
    pub fn commit_with(&self, sync: impl FnOnce() -> std::io::Result<()>) -> std::io::Result<()> {
        let Some(to) = &self.rename_to else {
            return Ok(());
        };
        let r = sync().and_then(|()| std::fs::rename(&self.write, to));
        if r.is_err() {
            self.discard();
        }
        r
    }

    /// Removes the temporary file of an abandoned write (nothing for in-place targets).
    pub fn discard(&self) {
        if self.rename_to.is_some() {
            let _ = std::fs::remove_file(&self.write);
        }
    }
}

/// Writes `bytes` to `path` atomically: to a temporary file in the same folder, flushed to
/// disk, then renamed over `path` (in place for devices and pipes, see [`Staging`]).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let staging = Staging::for_path(path)?;
    let result = (|| {
        let mut f = std::fs::File::create(&staging.write)?;
        f.write_all(bytes)?;
        staging.commit(&f)
    })();
    result.map_err(|e| {
        staging.discard();
        EdmdError::io(path, &e)
    })
}

/// Checks at the start of a run that `path` can be written at its end: its temporary file is
/// created and removed again (nothing for devices and pipes), so that a missing folder or a
/// read-only one is an error before the run, not after it has computed everything.
///
/// ```
/// let dir = std::env::temp_dir();
/// assert!(edmd_core::io::check_writable(&dir.join("summary.json")).is_ok());
/// let e = edmd_core::io::check_writable(&dir.join("no-such-folder/summary.json")).unwrap_err();
/// assert!(e.to_string().contains("no-such-folder"), "{e}");
/// ```
pub fn check_writable(path: &Path) -> Result<()> {
    let staging = Staging::for_path(path)?;
    if staging.rename_to.is_none() {
        return Ok(());
    }
    std::fs::File::create(&staging.write).map_err(|e| EdmdError::io(path, &e))?;
    staging.discard();
    Ok(())
}

/// A file written in pieces that appears under its name only when [`AtomicFile::commit`] is
/// called; dropped uncommitted, it removes its temporary file.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    staging: Staging,
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<Self> {
        let staging = Staging::for_path(path)?;
        let f = std::fs::File::create(&staging.write).map_err(|e| EdmdError::io(path, &e))?;
        Ok(Self {
            path: path.to_path_buf(),
            staging,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, f)),
        })
    }

    /// The writer.
    pub fn writer(&mut self) -> &mut impl Write {
        self.out.as_mut().expect("AtomicFile used after commit")
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<()> {
        let path = self.path.clone();
        let out = self.out.take().expect("AtomicFile committed twice");
        let r = (|| {
            let f = out.into_inner().map_err(|e| e.into_error())?;
            self.staging.commit(&f)
        })();
        // A failed flush leaves no temporary file either (`Drop` no longer sees one; a failed
        // rename has removed it already).
        r.map_err(|e| {
            self.staging.discard();
            EdmdError::io(&path, &e)
        })
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.is_some() {
            self.staging.discard();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_uncommitted_file_leaves_nothing_behind() {
        let dir = std::env::temp_dir().join(format!("edmd-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        {
            let mut f = AtomicFile::create(&p).unwrap();
            writeln!(f.writer(), "x").unwrap();
        }
        assert!(!p.exists());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        let mut f = AtomicFile::create(&p).unwrap();
        writeln!(f.writer(), "y").unwrap();
        f.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "y\n");
        write_atomic(&p, b"z").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "z");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_commit_that_cannot_rename_and_a_path_without_a_file_name_leave_nothing_behind() {
        let dir = std::env::temp_dir().join(format!("edmd-io-fail-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.csv");
        let mut f = AtomicFile::create(&p).unwrap();
        writeln!(f.writer(), "x").unwrap();
        // A folder took the name meanwhile: the rename fails, and its temporary file goes.
        std::fs::create_dir(&p).unwrap();
        assert!(f.commit().is_err());
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["a.csv"]);
        for bad in ["", "..", "/"] {
            let e = Staging::for_path(Path::new(bad)).unwrap_err().to_string();
            assert!(e.contains("names no file"), "{bad}: {e}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_device_is_written_in_place_a_link_keeps_pointing_at_its_file_and_a_directory_is_refused() {
        // Renaming over /dev/null would replace the device with a regular file (as root).
        let null = Path::new("/dev/null");
        if null.exists() {
            let s = Staging::for_path(null).unwrap();
            assert_eq!(s.rename_to, None);
            assert_eq!(s.write, null);
            // Only because the decision above is "in place" is it safe to write here.
            write_atomic(null, b"discarded").unwrap();
            let mut f = AtomicFile::create(null).unwrap();
            writeln!(f.writer(), "discarded").unwrap();
            f.commit().unwrap();
            assert!(!std::fs::metadata(null).unwrap().is_file());
        }
        let dir = std::env::temp_dir().join(format!("edmd-io-link-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let real = dir.join("real.csv");
        let link = dir.join("link.csv");
        std::fs::write(&real, "old").unwrap();
        #[cfg(unix)]
        {
            std::os::unix::fs::symlink(&real, &link).unwrap();
            write_atomic(&link, b"new").unwrap();
            assert!(std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink());
            assert_eq!(std::fs::read_to_string(&real).unwrap(), "new");
        }
        let e = AtomicFile::create(&dir).unwrap_err().to_string();
        assert!(e.contains("is a directory"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
