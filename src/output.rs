//! Creating output files (session logs, MCAP recordings) without hanging on a FIFO.
//!
//! Opening a FIFO for writing blocks until a process opens it for reading, so `--log fifo`
//! with no reader would hang before the first command. [`create`] opens without blocking: a
//! FIFO nobody reads is an error at once, one with a reader (`--log >(gzip > log.gz)`) and a
//! device (`/dev/null`) are written as usual.
//!
//! ```
//! let dir = tempfile::tempdir()?;
//! let fifo = dir.path().join("fifo");
//! nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU)?;
//! let err = khepera::output::create(&fifo).unwrap_err();
//! assert!(err.to_string().contains("no process reads this FIFO"));
//! assert!(khepera::output::create(&dir.path().join("log.txt")).is_ok());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fs::{File, OpenOptions};
use std::os::unix::fs::OpenOptionsExt as _;
use std::path::Path;

use nix::fcntl::{fcntl, FcntlArg, OFlag};

/// Creates (truncates) `path` for writing, in blocking mode once open; a FIFO without a reader
/// is an error instead of a wait.
pub fn create(path: &Path) -> std::io::Result<File> {
    let file = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .custom_flags(nix::libc::O_NONBLOCK)
        .open(path)
        .map_err(|e| match e.raw_os_error() {
            Some(nix::libc::ENXIO) => std::io::Error::new(
                e.kind(),
                "no process reads this FIFO (start its reader first)",
            ),
            _ => e,
        })?;
    let flags = fcntl(&file, FcntlArg::F_GETFL).map_err(std::io::Error::from)?;
    let blocking = OFlag::from_bits_truncate(flags) - OFlag::O_NONBLOCK;
    fcntl(&file, FcntlArg::F_SETFL(blocking)).map_err(std::io::Error::from)?;
    Ok(file)
}
