//! [`OpenWatch`]: who has the pty's slave open, from inotify `IN_OPEN` / `IN_CLOSE` events on its
//! path (rust-notes.md), and when a client wrote (`IN_MODIFY`), in order. The emulator's own
//! slave fd was opened before the watch (and never writes), so only clients are seen.

use std::os::fd::{AsFd, BorrowedFd};
use std::path::Path;

use nix::sys::inotify::{AddWatchFlags, InitFlags, Inotify};

use crate::error::{EmuError, Result};

/// A change in who has the port open.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PortChange {
    /// A client opened the port (`first`: none had it open before).
    Opened {
        /// True when no other client had it open.
        first: bool,
    },
    /// A client wrote to the port.
    Wrote,
    /// A client closed it; others still have it open.
    ClientClosed,
    /// The last client closed it.
    LastClosed,
}

/// Counts the clients that have a pty slave open.
#[derive(Debug)]
pub struct OpenWatch {
    inotify: Inotify,
    open: usize,
}

impl OpenWatch {
    /// Watches `slave` (a `/dev/pts/N` path).
    pub fn new(slave: &Path) -> Result<OpenWatch> {
        let inotify = Inotify::init(InitFlags::IN_NONBLOCK | InitFlags::IN_CLOEXEC)
            .map_err(|e| EmuError::sys("inotify_init", e))?;
        inotify
            .add_watch(
                slave,
                AddWatchFlags::IN_OPEN | AddWatchFlags::IN_CLOSE | AddWatchFlags::IN_MODIFY,
            )
            .map_err(|e| EmuError::sys(format!("watching {}", slave.display()), e))?;
        Ok(OpenWatch { inotify, open: 0 })
    }

    /// The inotify fd, for polling.
    pub fn fd(&self) -> BorrowedFd<'_> {
        self.inotify.as_fd()
    }

    /// True while at least one client has the port open.
    pub fn is_open(&self) -> bool {
        self.open > 0
    }

    /// Reads the pending events, in order.
    pub fn changes(&mut self) -> Vec<PortChange> {
        let mut out = Vec::new();
        while let Ok(events) = self.inotify.read_events() {
            if events.is_empty() {
                break;
            }
            for e in events {
                if e.mask.contains(AddWatchFlags::IN_Q_OVERFLOW) {
                    log::warn!("pty: inotify queue overflow; assuming a client has the port open");
                    self.open = self.open.max(1);
                } else if e.mask.contains(AddWatchFlags::IN_OPEN) {
                    self.open += 1;
                    out.push(PortChange::Opened {
                        first: self.open == 1,
                    });
                } else if e.mask.contains(AddWatchFlags::IN_MODIFY) {
                    out.push(PortChange::Wrote);
                } else if e.mask.intersects(AddWatchFlags::IN_CLOSE) && self.open > 0 {
                    self.open -= 1;
                    out.push(if self.open == 0 {
                        PortChange::LastClosed
                    } else {
                        PortChange::ClientClosed
                    });
                }
            }
        }
        out
    }
}
