//! [`SymLink`]: a stable name for the pty slave (`--link`), published atomically (temporary
//! link + rename) and removed on drop if it still points to our slave. A link another live
//! emulator serves is refused unless forced; a link whose target is gone is taken over.

use std::path::{Path, PathBuf};

use crate::error::{EmuError, Result};

/// A published link to the pty slave.
#[derive(Debug)]
pub struct SymLink {
    path: PathBuf,
    target: PathBuf,
}

/// What is at a link's path before we publish.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LinkState {
    /// Nothing.
    Free,
    /// A symbolic link whose target exists: someone serves it.
    Live(PathBuf),
    /// A symbolic link whose target is gone (an emulator that did not exit cleanly).
    Dangling(PathBuf),
    /// Something that is not a symbolic link.
    NotALink,
}

impl LinkState {
    /// Looks at `path`.
    pub fn of(path: &Path) -> LinkState {
        let Ok(meta) = std::fs::symlink_metadata(path) else {
            return LinkState::Free;
        };
        if !meta.file_type().is_symlink() {
            return LinkState::NotALink;
        }
        let target = std::fs::read_link(path).unwrap_or_default();
        if std::fs::metadata(path).is_ok() {
            LinkState::Live(target)
        } else {
            LinkState::Dangling(target)
        }
    }
}

impl SymLink {
    /// Publishes `path` → `target`. A live link or a non-link at `path` is an error unless
    /// `force`; a dangling link is replaced with a note on stderr.
    pub fn publish(path: &Path, target: &Path, force: bool) -> Result<SymLink> {
        match LinkState::of(path) {
            LinkState::Free => {}
            LinkState::Dangling(old) => eprintln!(
                "khepera-emu: note: link {} pointed to {}, which is gone; taking it over",
                path.display(),
                old.display()
            ),
            LinkState::Live(old) if force => eprintln!(
                "khepera-emu: note: --force: taking link {} over from {}",
                path.display(),
                old.display()
            ),
            LinkState::Live(old) => {
                return Err(EmuError::LinkInUse {
                    link: path.to_path_buf(),
                    target: old,
                })
            }
            LinkState::NotALink if force => {}
            LinkState::NotALink => return Err(EmuError::NotALink(path.to_path_buf())),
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
        let live = dir.join("live");
        std::fs::write(&live, b"").unwrap();
        assert_eq!(LinkState::of(&link), LinkState::Free);
        std::os::unix::fs::symlink(dir.join("gone"), &link).unwrap();
        assert_eq!(LinkState::of(&link), LinkState::Dangling(dir.join("gone")));
        let first = SymLink::publish(&link, &live, false).unwrap();
        assert_eq!(LinkState::of(&link), LinkState::Live(live.clone()));
        let refused = SymLink::publish(&link, &dir.join("other"), false).unwrap_err();
        assert!(matches!(refused, EmuError::LinkInUse { .. }), "{refused}");
        let forced = SymLink::publish(&link, &dir.join("other"), true).unwrap();
        drop(first); // no longer ours: left alone
        assert_eq!(std::fs::read_link(&link).unwrap(), dir.join("other"));
        drop(forced);
        assert_eq!(LinkState::of(&link), LinkState::Free);
        std::fs::write(&link, b"").unwrap();
        assert!(matches!(
            SymLink::publish(&link, &live, false),
            Err(EmuError::NotALink(_))
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
