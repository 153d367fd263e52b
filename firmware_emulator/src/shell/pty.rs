//! [`Pty`]: a raw pseudo-terminal whose slave stays open in the emulator for its whole life
//! (rust-notes.md: otherwise the master reads EIO/POLLHUP between clients), and [`SymLink`]:
//! a stable name for it, replaced atomically and removed on drop.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::os::fd::{AsFd, AsRawFd, BorrowedFd, OwnedFd};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::termios::{cfmakeraw, cfsetspeed, tcgetattr, tcsetattr, BaudRate, SetArg};

use crate::error::{EmuError, Result};

/// The master side (non-blocking) and a held slave.
#[derive(Debug)]
pub struct Pty {
    master: File,
    slave: OwnedFd,
    path: PathBuf,
}

impl Pty {
    /// Opens a pty, sets it raw (8 bits, no echo, no translation) at 9600 baud nominal.
    pub fn open() -> Result<Pty> {
        let pair = nix::pty::openpty(None, None).map_err(|e| EmuError::sys("openpty", e))?;
        let mut t = tcgetattr(&pair.slave).map_err(|e| EmuError::sys("tcgetattr", e))?;
        cfmakeraw(&mut t);
        cfsetspeed(&mut t, BaudRate::B9600).map_err(|e| EmuError::sys("cfsetspeed", e))?;
        tcsetattr(&pair.slave, SetArg::TCSANOW, &t).map_err(|e| EmuError::sys("tcsetattr", e))?;
        let path = nix::unistd::ttyname(&pair.slave).map_err(|e| EmuError::sys("ttyname", e))?;
        let flags =
            fcntl(&pair.master, FcntlArg::F_GETFL).map_err(|e| EmuError::sys("fcntl", e))?;
        let flags = OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK;
        fcntl(&pair.master, FcntlArg::F_SETFL(flags)).map_err(|e| EmuError::sys("fcntl", e))?;
        Ok(Pty {
            master: File::from(pair.master),
            slave: pair.slave,
            path,
        })
    }

    /// The slave's path (`/dev/pts/N`).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The master, for polling.
    pub fn master_fd(&self) -> BorrowedFd<'_> {
        self.master.as_fd()
    }

    /// Clears an exclusive-open lock (TIOCEXCL) a killed client may have left on the slave.
    pub fn clear_exclusive(&self) {
        // SAFETY: TIOCNXCL takes no argument; the fd is a valid open tty for our lifetime.
        let _ = unsafe { nix::libc::ioctl(self.slave.as_raw_fd(), nix::libc::TIOCNXCL) };
    }

    /// Reads what a client sent; `Ok(0)` when nothing is there (never EIO: the slave is held).
    pub fn read(&self, buf: &mut [u8]) -> std::io::Result<usize> {
        match (&self.master).read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::Interrupted => {
                Ok(0)
            }
            Err(e) if e.raw_os_error() == Some(nix::libc::EIO) => Ok(0),
            Err(e) => Err(e),
        }
    }

    /// Writes `bytes`, waiting at most `timeout` for room; returns how many were dropped
    /// (when no client drains the line and the pty buffer is full).
    pub fn write(&self, bytes: &[u8], timeout: Duration) -> std::io::Result<usize> {
        let deadline = Instant::now() + timeout;
        let mut rest = bytes;
        while !rest.is_empty() {
            match (&self.master).write(rest) {
                Ok(n) => rest = &rest[n..],
                Err(e)
                    if e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::Interrupted =>
                {
                    let left = deadline.saturating_duration_since(Instant::now());
                    if left.is_zero() {
                        return Ok(rest.len());
                    }
                    let ms = left.as_millis().min(100) as u16;
                    let mut fds = [PollFd::new(self.master.as_fd(), PollFlags::POLLOUT)];
                    let _ = poll(&mut fds, PollTimeout::from(ms));
                }
                Err(e) => return Err(e),
            }
        }
        Ok(0)
    }
}

/// A symbolic link to the pty slave, published atomically (temporary link + rename) and
/// removed on drop if it still points to our slave.
#[derive(Debug)]
pub struct SymLink {
    path: PathBuf,
    target: PathBuf,
}

impl SymLink {
    /// Publishes `path` → `target`, replacing whatever `path` was.
    pub fn publish(path: &Path, target: &Path) -> Result<SymLink> {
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
