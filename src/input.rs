//! Bounded reads of file inputs: worlds, plans, sensor tables, truth files, data sets, session
//! logs, configuration.
//!
//! The limit applies to the bytes actually read, not to the size the file system records, so a
//! device (`/dev/zero`), a FIFO or process substitution (`<(cat big.txt)`) or a `/proc` file is
//! refused after `limit + 1` bytes: memory and time stay bounded by the limit whatever the file
//! is. A reader blocks on a FIFO until its writer writes or closes, as any tool reading a pipe
//! does.
//!
//! ```
//! use khepera::input::{read_text, InputError};
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("plan.txt");
//! std::fs::write(&path, "F 100\n")?;
//! assert_eq!(read_text(&path, 1024, "plan files")?, "F 100\n");
//! let err = read_text(&path, 3, "plan files").unwrap_err();
//! assert!(matches!(err, InputError::TooLarge { limit: 3, .. }));
//! assert!(err.to_string().contains("3-byte limit for plan files"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Why a file input could not be read.
#[derive(Debug, thiserror::Error)]
pub enum InputError {
    /// The file could not be opened or read (the message includes the I/O error, so it is not
    /// also a `source`: error chains print it once).
    #[error("cannot read {path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// More than `limit` bytes were read (whatever size the file system records).
    #[error("{path} is larger than the {limit}-byte limit for {what}")]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The limit, bytes.
        limit: u64,
        /// Which kind of input the limit is for ("plan files", "world files").
        what: &'static str,
    },
    /// The bytes are not UTF-8 text.
    #[error("{path} is not UTF-8 text ({what} are text files)")]
    NotText {
        /// The file.
        path: PathBuf,
        /// Which kind of input this is.
        what: &'static str,
    },
}

impl InputError {
    /// The file the error is about.
    pub fn path(&self) -> &Path {
        match self {
            InputError::Io { path, .. }
            | InputError::TooLarge { path, .. }
            | InputError::NotText { path, .. } => path,
        }
    }
}

/// Reads at most `limit` bytes of `path`; more is [`InputError::TooLarge`], found after reading
/// `limit + 1` bytes at most. `what` names the kind of input in the error ("world files").
pub fn read_bytes(path: &Path, limit: u64, what: &'static str) -> Result<Vec<u8>, InputError> {
    let io = |error| InputError::Io {
        path: path.to_path_buf(),
        error,
    };
    let file = File::open(path).map_err(io)?;
    // The recorded size is only a hint for the first allocation (0 for devices and pipes).
    let hint = file.metadata().map_or(0, |m| m.len()).min(limit);
    let mut bytes = Vec::with_capacity(usize::try_from(hint).unwrap_or(0));
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > limit {
        return Err(InputError::TooLarge {
            path: path.to_path_buf(),
            limit,
            what,
        });
    }
    Ok(bytes)
}

/// [`read_bytes`] as UTF-8 text.
pub fn read_text(path: &Path, limit: u64, what: &'static str) -> Result<String, InputError> {
    String::from_utf8(read_bytes(path, limit, what)?).map_err(|_| InputError::NotText {
        path: path.to_path_buf(),
        what,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_limit_is_on_the_bytes_read_whatever_the_file_is() {
        let dir = tempfile::tempdir().unwrap();
        let small = dir.path().join("small.txt");
        std::fs::write(&small, "abc").unwrap();
        let cases: [(&Path, u64, bool); 4] = [
            (&small, 3, true),
            (&small, 2, false),
            (Path::new("/dev/zero"), 4096, false),
            (Path::new("/dev/null"), 0, true),
        ];
        for (path, limit, ok) in cases {
            let got = read_bytes(path, limit, "test files");
            assert_eq!(
                got.is_ok(),
                ok,
                "{} with limit {limit}: {got:?}",
                path.display()
            );
            if let Err(e) = got {
                assert!(matches!(e, InputError::TooLarge { .. }), "{e}");
                assert!(e.to_string().contains(&path.display().to_string()));
            }
        }
    }

    #[test]
    fn missing_directory_and_binary_files_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let binary = dir.path().join("binary");
        std::fs::write(&binary, [0xff, 0xfe, 0x00]).unwrap();
        for path in [dir.path().join("missing"), dir.path().to_path_buf(), binary] {
            let e = read_text(&path, 1 << 20, "test files").unwrap_err();
            assert_eq!(e.path(), path.as_path());
            assert!(e.to_string().contains(&path.display().to_string()), "{e}");
        }
    }
}
