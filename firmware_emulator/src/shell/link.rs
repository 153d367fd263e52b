//! [`SymLink`]: a stable name for the pty slave (`--link`), published atomically (temporary
//! link + rename) and removed on drop if it still points to our slave. The emulator that owns a
//! link holds an exclusive `flock` on a lock file beside it (`.<name>.lock`) for its whole life:
//! a second emulator refuses a link whose lock is held unless forced, and takes over a link whose
//! owner is gone (the kernel released its lock), with a note.

use std::fs::File;
use std::os::fd::AsRawFd;
use std::path::{Path, PathBuf};

use nix::libc;

use crate::error::{EmuError, Result};

/// A published link to the pty slave.
#[derive(Debug)]
pub struct SymLink {
    path: PathBuf,
    target: PathBuf,
    lock: Option<(PathBuf, File)>,
}

/// What is at a link's path before we publish.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkState {
    /// Nothing.
    Free,
    /// A symbolic link to `target`, whose emulator is gone (its lock is free).
    Stale(PathBuf),
    /// Something that is not a symbolic link.
    NotALink,
}

impl LinkState {
    /// Looks at `path` (the caller holds, or could not get, its lock).
    pub fn of(path: &Path) -> LinkState {
        let Ok(meta) = std::fs::symlink_metadata(path) else {
            return LinkState::Free;
        };
        if meta.file_type().is_symlink() {
            LinkState::Stale(std::fs::read_link(path).unwrap_or_default())
        } else {
            LinkState::NotALink
        }
    }
}

/// The lock file of `path`: `.<name>.lock` in the same directory.
fn lock_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "link".into());
    path.with_file_name(format!(".{name}.lock"))
}

/// Opens and locks `path`'s lock file; `Ok(None)` when another process holds it.
fn try_lock(path: &Path) -> Result<Option<(PathBuf, File)>> {
    let lock = lock_path(path);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock)
        .map_err(|e| EmuError::io(format!("opening lock file {}", lock.display()), e))?;
    // SAFETY: flock on a valid open fd; no memory is passed.
    let r = unsafe { libc::flock(file.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
    if r == 0 {
        Ok(Some((lock, file)))
    } else {
        Ok(None)
    }
}

impl SymLink {
    /// Publishes `path` → `target`. A link another live emulator owns, or a non-link at `path`,
    /// is an error unless `force`; a link whose emulator is gone is replaced with a note.
    pub fn publish(path: &Path, target: &Path, force: bool) -> Result<SymLink> {
        let lock = try_lock(path)?;
        let state = LinkState::of(path);
        match (&lock, state) {
            (None, LinkState::Stale(old)) if !force => {
                return Err(EmuError::LinkInUse {
                    link: path.to_path_buf(),
                    target: old,
                })
            }
            (None, LinkState::Stale(old)) => eprintln!(
                "khepera-emu: note: --force: taking link {} over from {} (its emulator keeps running)",
                path.display(),
                old.display()
            ),
            (Some(_), LinkState::Stale(old)) => eprintln!(
                "khepera-emu: note: link {} pointed to {}, whose emulator is gone; taking it over",
                path.display(),
                old.display()
            ),
            (_, LinkState::NotALink) if !force => {
                return Err(EmuError::NotALink(path.to_path_buf()))
            }
            _ => {}
        }
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "link".into());
        let tmp = path.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let _ = std::fs::remove_file(&tmp);
        std::os::unix::fs::symlink(target, &tmp)
            .map_err(|e| EmuError::io(format!("creating link {}", tmp.display()), e))?;
        std::fs::rename(&tmp, path).map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            EmuError::io(format!("publishing link {}", path.display()), e)
        })?;
        Ok(SymLink {
            path: path.to_path_buf(),
            target: target.to_path_buf(),
            lock,
        })
    }

    /// The link's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for SymLink {
    fn drop(&mut self) {
        if std::fs::read_link(&self.path).is_ok_and(|t| t == self.target) {
            let _ = std::fs::remove_file(&self.path);
        }
        if let Some((lock, _file)) = self.lock.take() {
            let _ = std::fs::remove_file(lock);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_states_and_what_publish_does_with_them() {
        let dir = std::env::temp_dir().join(format!("khepera-link-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let link = dir.join("robot");
        assert_eq!(LinkState::of(&link), LinkState::Free);
        // A link left by an emulator that was killed: nobody holds its lock.
        std::os::unix::fs::symlink(dir.join("gone"), &link).unwrap();
        assert_eq!(LinkState::of(&link), LinkState::Stale(dir.join("gone")));
        let first = SymLink::publish(&link, &dir.join("a"), false).unwrap();
        assert_eq!(std::fs::read_link(&link).unwrap(), dir.join("a"));
        // Ours now: the lock is held (flock locks are per open file, so this process's second
        // open conflicts too).
        let refused = SymLink::publish(&link, &dir.join("b"), false).unwrap_err();
        assert!(matches!(refused, EmuError::LinkInUse { .. }), "{refused}");
        let forced = SymLink::publish(&link, &dir.join("b"), true).unwrap();
        drop(first); // no longer ours: the link stays
        assert_eq!(std::fs::read_link(&link).unwrap(), dir.join("b"));
        drop(forced);
        assert_eq!(LinkState::of(&link), LinkState::Free);
        std::fs::write(&link, b"").unwrap();
        assert!(matches!(
            SymLink::publish(&link, &dir.join("a"), false),
            Err(EmuError::NotALink(_))
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
