//! [`ClientError`]: everything an exchange with the robot can end in, other than a good reply.

use std::io;
use std::time::Duration;

use khepera_protocol::RangeError;
use thiserror::Error;

/// Why an exchange with the robot failed. Every detectable fault ends here, never in a value.
///
/// `command` is the command line as sent (without its terminator), e.g. `D,10,10` or `restart`.
#[derive(Debug, Error)]
pub enum ClientError {
    /// A value outside the protocol's range: the command was refused and nothing was sent.
    #[error("{0} (nothing sent)")]
    Range(#[from] RangeError),
    /// No complete reply arrived in time, on every attempt that was allowed.
    #[error("{command}: no reply within {timeout:?} ({attempts} attempt(s))")]
    Timeout {
        /// The command line.
        command: String,
        /// The per-attempt timeout.
        timeout: Duration,
        /// How many times the command was sent.
        attempts: u32,
    },
    /// Several requests in a row got no byte back at all: the robot is stalled (switched off,
    /// wrong baud rate or mode wheel, or a cable that carries nothing).
    #[error(
        "{command}: the robot is stalled: {silent_attempts} request(s) in a row got no byte back \
         (is it switched on, in a serial-protocol mode, at this baud rate?)"
    )]
    Stalled {
        /// The command line.
        command: String,
        /// Consecutive requests (across commands) that got nothing back.
        silent_attempts: u32,
    },
    /// The robot's reset banner appeared: it restarted (reset button, brown-out, `restart`), so
    /// its counters, speeds, profile and PID gains are back at their reset values.
    #[error("{command}: the robot restarted (its reset banner appeared: {banner:?}); its state is reset")]
    Restarted {
        /// The command line.
        command: String,
        /// The banner line that gave it away.
        banner: String,
    },
    /// The robot answered `Command not found`.
    #[error("{command}: the robot answered \"Command not found\"")]
    CommandNotFound {
        /// The command line.
        command: String,
    },
    /// The robot answered a `z,` protocol error, e.g. `z,Protocol error`.
    #[error("{command}: the robot answered a protocol error: z,{message}")]
    Protocol {
        /// The command line.
        command: String,
        /// The message after `z,`.
        message: String,
    },
    /// Lines came back but none was a well-formed answer to the command (wrong letter, wrong
    /// field count, a field out of range, a non-ASCII byte, an overlong line).
    #[error("{command}: bad reply after {attempts} attempt(s): {reply}: {problem}")]
    BadReply {
        /// The command line.
        command: String,
        /// What came back (the last offending line, or a description of it).
        reply: String,
        /// What is wrong with it.
        problem: String,
        /// How many times the command was sent.
        attempts: u32,
    },
    /// The call does not fit the command, e.g. a tool word passed to `execute` (use `tool`).
    #[error("{command}: {problem}")]
    Usage {
        /// The command line.
        command: String,
        /// What to do instead.
        problem: String,
    },
    /// The link failed: end of file, EIO or a hang-up (the robot or its cable is unplugged, the
    /// emulator died).
    #[error("{command}: I/O error on the link (unplugged?): {source}")]
    Io {
        /// The command line (or `open` for the initial flush).
        command: String,
        /// The underlying error.
        #[source]
        source: io::Error,
    },
}

/// The kind of a [`ClientError`], for matching without the details.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// [`ClientError::Range`].
    Range,
    /// [`ClientError::Timeout`].
    Timeout,
    /// [`ClientError::Stalled`].
    Stalled,
    /// [`ClientError::Restarted`].
    Restarted,
    /// [`ClientError::CommandNotFound`].
    CommandNotFound,
    /// [`ClientError::Protocol`].
    Protocol,
    /// [`ClientError::BadReply`].
    BadReply,
    /// [`ClientError::Usage`].
    Usage,
    /// [`ClientError::Io`].
    Io,
}

impl ClientError {
    /// The error's kind.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ClientError::Range(_) => ErrorKind::Range,
            ClientError::Timeout { .. } => ErrorKind::Timeout,
            ClientError::Stalled { .. } => ErrorKind::Stalled,
            ClientError::Restarted { .. } => ErrorKind::Restarted,
            ClientError::CommandNotFound { .. } => ErrorKind::CommandNotFound,
            ClientError::Protocol { .. } => ErrorKind::Protocol,
            ClientError::BadReply { .. } => ErrorKind::BadReply,
            ClientError::Usage { .. } => ErrorKind::Usage,
            ClientError::Io { .. } => ErrorKind::Io,
        }
    }
}

/// The result of a client call.
pub type Result<T, E = ClientError> = std::result::Result<T, E>;
