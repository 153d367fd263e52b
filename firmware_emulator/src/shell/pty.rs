//! [`Pty`]: a raw pseudo-terminal whose slave stays open in the emulator for its whole life
//! (rust-notes.md: otherwise the master reads EIO/POLLHUP between clients). The emulator reads
//! the speed a client set on it, sets it back to the robot's, and discards what is queued for
//! the client to read.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::os::fd::{AsFd, AsRawFd, BorrowedFd, OwnedFd};
use std::path::{Path, PathBuf};

use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::sys::termios::{
    cfgetospeed, cfmakeraw, cfsetspeed, tcflush, tcgetattr, tcsetattr, BaudRate, FlushArg, SetArg,
};

use super::watch::OpenWatch;
use crate::error::{EmuError, Result};

/// The master side (non-blocking), a held slave and the watch on who opens it.
#[derive(Debug)]
pub struct Pty {
    master: File,
    slave: OwnedFd,
    path: PathBuf,
    watch: OpenWatch,
}

impl Pty {
    /// Opens a pty, sets it raw (8 bits, no echo, no translation) at `baud` (the robot's
    /// speed, so that a client that never sets one matches it, as on a real port).
    pub fn open(baud: u32) -> Result<Pty> {
        let pair = nix::pty::openpty(None, None).map_err(|e| EmuError::sys("openpty", e))?;
        let mut t = tcgetattr(&pair.slave).map_err(|e| EmuError::sys("tcgetattr", e))?;
        cfmakeraw(&mut t);
        tcsetattr(&pair.slave, SetArg::TCSANOW, &t).map_err(|e| EmuError::sys("tcsetattr", e))?;
        let path = nix::unistd::ttyname(&pair.slave).map_err(|e| EmuError::sys("ttyname", e))?;
        let flags =
            fcntl(&pair.master, FcntlArg::F_GETFL).map_err(|e| EmuError::sys("fcntl", e))?;
        let flags = OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK;
        fcntl(&pair.master, FcntlArg::F_SETFL(flags)).map_err(|e| EmuError::sys("fcntl", e))?;
        let watch = OpenWatch::new(&path)?;
        let pty = Pty {
            master: File::from(pair.master),
            slave: pair.slave,
            path,
            watch,
        };
        pty.set_speed(baud)?;
        Ok(pty)
    }

    /// Sets the slave's speed to `baud` (a rate termios has no code for is left alone).
    pub fn set_speed(&self, baud: u32) -> Result<()> {
        let Some(code) = baud_code(baud) else {
            log::warn!("pty: {baud} baud has no termios speed; the host's speed is not set");
            return Ok(());
        };
        let mut t = tcgetattr(&self.slave).map_err(|e| EmuError::sys("tcgetattr", e))?;
        cfsetspeed(&mut t, code).map_err(|e| EmuError::sys("cfsetspeed", e))?;
        tcsetattr(&self.slave, SetArg::TCSANOW, &t).map_err(|e| EmuError::sys("tcsetattr", e))
    }

    /// The speed the client set on its end, if it is a standard rate.
    pub fn client_speed(&self) -> Option<u32> {
        let t = tcgetattr(&self.slave).ok()?;
        baud_value(cfgetospeed(&t))
    }

    /// Discards what is queued for the client to read (stale replies).
    pub fn discard_unread(&self) {
        let _ = tcflush(&self.slave, FlushArg::TCIFLUSH);
    }

    /// The slave's path (`/dev/pts/N`).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Who has the slave open (watched from creation on, so no client is missed).
    pub fn watch(&self) -> &OpenWatch {
        &self.watch
    }

    /// The watch, to read its events.
    pub fn watch_mut(&mut self) -> &mut OpenWatch {
        &mut self.watch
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

    /// Writes what fits without waiting; returns how many bytes were dropped because the
    /// client's input buffer is full (a host that does not read loses bytes, as on a UART).
    pub fn write(&self, bytes: &[u8]) -> std::io::Result<usize> {
        let mut rest = bytes;
        while !rest.is_empty() {
            match (&self.master).write(rest) {
                Ok(0) => break,
                Ok(n) => rest = &rest[n..],
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(e) => return Err(e),
            }
        }
        Ok(rest.len())
    }
}

/// The standard rates and their termios codes.
const RATES: [(u32, BaudRate); 15] = [
    (300, BaudRate::B300),
    (600, BaudRate::B600),
    (1200, BaudRate::B1200),
    (2400, BaudRate::B2400),
    (4800, BaudRate::B4800),
    (9600, BaudRate::B9600),
    (19_200, BaudRate::B19200),
    (38_400, BaudRate::B38400),
    (57_600, BaudRate::B57600),
    (115_200, BaudRate::B115200),
    (230_400, BaudRate::B230400),
    (460_800, BaudRate::B460800),
    (921_600, BaudRate::B921600),
    (1_000_000, BaudRate::B1000000),
    (2_000_000, BaudRate::B2000000),
];

fn baud_code(baud: u32) -> Option<BaudRate> {
    RATES.iter().find(|(b, _)| *b == baud).map(|(_, c)| *c)
}

fn baud_value(code: BaudRate) -> Option<u32> {
    RATES.iter().find(|(_, c)| *c == code).map(|(b, _)| *b)
}
