//! Error types of the codec.

use thiserror::Error;

/// A value outside the range the protocol allows, found while building or encoding a command.
/// Nothing is encoded when this error is returned.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("{command}: {field} = {value} is out of range {min}..={max}")]
pub struct RangeError {
    /// The command letter (or tool word) the value belongs to.
    pub command: &'static str,
    /// The name of the offending field.
    pub field: &'static str,
    /// The value that was given.
    pub value: i64,
    /// The smallest allowed value.
    pub min: i64,
    /// The largest allowed value.
    pub max: i64,
}

/// Why a command line could not be understood, split the way the firmware answers it.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum CommandParseError {
    /// The first letter or the word is not a command: the firmware answers `Command not found`.
    #[error("unknown command {0:?}")]
    Unknown(String),
    /// A known command with the wrong number of arguments or a field that is not a valid value:
    /// the firmware answers `z,Protocol error`.
    #[error("{command}: {reason}")]
    Malformed {
        /// The command letter or tool word.
        command: &'static str,
        /// What is wrong with the line.
        reason: String,
    },
}

impl CommandParseError {
    /// True when the firmware would answer `Command not found` (rather than `z,Protocol error`).
    pub fn is_unknown(&self) -> bool {
        matches!(self, CommandParseError::Unknown(_))
    }
}

/// Why a reply line could not be understood.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum ReplyParseError {
    /// The line is empty.
    #[error("empty reply")]
    Empty,
    /// The first character is not the lower-case letter of any command.
    #[error("reply {0:?} does not start with a known reply letter")]
    UnknownLetter(String),
    /// The right letter with the wrong number of fields.
    #[error("reply '{letter}' has {got} fields, expected {expected}")]
    FieldCount {
        /// The reply letter.
        letter: char,
        /// The number of fields the reply must have (after the letter).
        expected: usize,
        /// The number of fields the line had.
        got: usize,
    },
    /// A field is not a number, or not in the range the protocol allows.
    #[error("reply '{letter}': field {field} = {text:?} is {problem}")]
    BadField {
        /// The reply letter.
        letter: char,
        /// The field's name.
        field: &'static str,
        /// The text of the field as received.
        text: String,
        /// What is wrong with it.
        problem: &'static str,
    },
}

/// A line the decoder could not deliver.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum LineError {
    /// The line was longer than the decoder's limit; the rest of it up to the next terminator was
    /// discarded.
    #[error("line longer than {limit} bytes discarded ({length} bytes)")]
    TooLong {
        /// The decoder's maximum line length.
        limit: usize,
        /// How many bytes the line had in all.
        length: usize,
    },
    /// The line held a byte outside printable ASCII 0x20..=0x7e (a tab or any other control
    /// byte, or a byte of 0x7f and above).
    #[error("line has a non-ASCII or control byte 0x{byte:02x} at offset {offset}")]
    NotAscii {
        /// The first offending byte.
        byte: u8,
        /// Its offset in the line.
        offset: usize,
    },
}
