//! The emulator's error type.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong while building or running an emulated robot.
#[derive(Debug, Error)]
pub enum EmuError {
    /// A world file (ARENA text matrix or image) could not be used.
    #[error("world file {path}: {problem}")]
    WorldFile {
        /// The file given with `--world`.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// A world description (built-in name or matrix) is invalid.
    #[error("world: {0}")]
    World(String),
    /// A `--faults` specification could not be parsed.
    #[error("fault spec {spec:?}: {problem}")]
    FaultSpec {
        /// The specification as given.
        spec: String,
        /// What is wrong with it.
        problem: String,
    },
    /// `--link` names a link that another live `khepera-emu` owns (it holds the link's lock).
    #[error(
        "link {link} points to {target}, which is live (another khepera-emu serves it); stop that \
         one, choose another --link, or pass --force to take the link over"
    )]
    LinkInUse {
        /// The link.
        link: PathBuf,
        /// Where it points.
        target: PathBuf,
    },
    /// `--link` names something that is not a symbolic link.
    #[error("link {0} exists and is not a symbolic link; remove it or pass --force")]
    NotALink(PathBuf),
    /// A TCP address beyond loopback without `--allow-remote`.
    #[error(
        "--tcp {0}: not a loopback address; pass --allow-remote to serve the robot to other hosts"
    )]
    RemoteAddress(String),
    /// An I/O operation failed.
    #[error("{context}: {source}")]
    Io {
        /// What the emulator was doing.
        context: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A system call on the pty failed.
    #[error("{context}: {source}")]
    Sys {
        /// What the emulator was doing.
        context: String,
        /// The underlying errno.
        #[source]
        source: nix::Error,
    },
}

impl EmuError {
    /// Wraps an I/O error with what the emulator was doing.
    pub fn io(context: impl Into<String>, source: std::io::Error) -> EmuError {
        EmuError::Io {
            context: context.into(),
            source,
        }
    }

    /// Wraps a system-call error with what the emulator was doing.
    pub fn sys(context: impl Into<String>, source: nix::Error) -> EmuError {
        EmuError::Sys {
            context: context.into(),
            source,
        }
    }

    /// True for errors that concern the world (the binary exits with status 2 for them).
    pub fn is_world_error(&self) -> bool {
        matches!(self, EmuError::WorldFile { .. } | EmuError::World(_))
    }
}

/// The emulator's result type.
pub type Result<T, E = EmuError> = std::result::Result<T, E>;
