//! [`Pty`]: a raw pseudo-terminal whose slave stays open in the emulator for its whole life
//! (rust-notes.md: otherwise the master reads EIO/POLLHUP between clients). The emulator reads
//! the speed a client set on it, sets it back to the robot's, and discards what is queued for
//! the client to read.

use std::fs::File;
use std::io::{ErrorKind, Read, Write};
use std::os::fd::{AsFd, AsRawFd, BorrowedFd, OwnedFd};
use std::path::{Path, PathBuf};

use nix::fcntl::{fcntl, FcntlArg, OFlag};
use nix::libc;
use nix::sys::termios::{
    cfmakeraw, cfsetspeed, tcflush, tcgetattr, tcsetattr, BaudRate, FlushArg, SetArg,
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
        let flags = fcntl(&pair.slave, FcntlArg::F_GETFL).map_err(|e| EmuError::sys("fcntl", e))?;
        let flags = OFlag::from_bits_truncate(flags) | OFlag::O_NONBLOCK;
        fcntl(&pair.slave, FcntlArg::F_SETFL(flags)).map_err(|e| EmuError::sys("fcntl", e))?;
        let pty = Pty {
            master: File::from(pair.master),
            slave: pair.slave,
            path,
            watch,
        };
        pty.set_speed(baud)?;
        Ok(pty)
    }

    /// Sets the slave's speed to `baud`: a standard rate by its termios code, any other as a
    /// custom speed (`BOTHER`), as serial drivers take it.
    pub fn set_speed(&self, baud: u32) -> Result<()> {
        if let Some(code) = baud_code(baud) {
            let mut t = tcgetattr(&self.slave).map_err(|e| EmuError::sys("tcgetattr", e))?;
            cfsetspeed(&mut t, code).map_err(|e| EmuError::sys("cfsetspeed", e))?;
            return tcsetattr(&self.slave, SetArg::TCSANOW, &t)
                .map_err(|e| EmuError::sys("tcsetattr", e));
        }
        let mut t = self.termios2()?;
        let speed_bits = libc::CBAUD | (libc::CBAUD << libc::IBSHIFT);
        t.c_cflag = (t.c_cflag & !speed_bits) | libc::BOTHER | (libc::BOTHER << libc::IBSHIFT);
        t.c_ispeed = baud;
        t.c_ospeed = baud;
        // SAFETY: TCSETS2 reads a termios2 from a valid pointer; the fd is our open slave.
        let r = unsafe { libc::ioctl(self.slave.as_raw_fd(), libc::TCSETS2, &t) };
        if r != 0 {
            return Err(EmuError::sys("TCSETS2", nix::errno::Errno::last()));
        }
        Ok(())
    }

    fn termios2(&self) -> Result<libc::termios2> {
        // SAFETY: termios2 is plain data; TCGETS2 fills it from our open slave fd.
        let mut t: libc::termios2 = unsafe { std::mem::zeroed() };
        let r = unsafe { libc::ioctl(self.slave.as_raw_fd(), libc::TCGETS2, &mut t) };
        if r != 0 {
            return Err(EmuError::sys("TCGETS2", nix::errno::Errno::last()));
        }
        Ok(t)
    }

    /// The output speed the client set on its end, in baud (standard or custom), if any.
    pub fn client_speed(&self) -> Option<u32> {
        self.termios2().ok().map(|t| t.c_ospeed).filter(|&s| s > 0)
    }

    /// Discards what is queued for the client to read (stale replies).
    pub fn discard_unread(&self) {
        let _ = tcflush(&self.slave, FlushArg::TCIFLUSH);
        // What the line discipline had not taken in yet at the flush has arrived since: read it
        // away on our own (non-blocking) slave fd.
        let mut buf = [0u8; 1024];
        while matches!(nix::unistd::read(&self.slave, &mut buf), Ok(n) if n > 0) {}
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
