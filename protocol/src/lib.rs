//! # khepera-protocol
//!
//! The Khepera II serial protocol (K-Team, Khepera II User Manual App. A): typed
//! [`Command`]s and [`Response`]s, encoded and parsed in both directions, and a bounded
//! [`LineDecoder`] that splits a byte stream into lines and resynchronises after a bad one.
//! One definition serves both ends of the wire: the `khepera` client and the `khepera-emu`
//! firmware emulator.
//!
//! The [`vectors`] module loads the conformance vectors (`tests/data/*.vectors`, built in as
//! [`vectors::BUILTIN`]): host bytes and the replies the robot must give, shared by this crate's
//! tests, the emulator's tests and the client's `khepera conformance` run.
//!
//! This crate is pure: no I/O, no logging, no allocation beyond the lines themselves.
//!
//! ```
//! use khepera_protocol::{Command, Eol, Response, LineDecoder};
//!
//! // Host side: build, check and encode a command.
//! let command = Command::set_speed(10, -10).unwrap();
//! assert_eq!(command.encode(Eol::Lf).unwrap(), b"D,10,-10\n");
//! assert!(Command::set_speed(200, 0).is_err()); // beyond ±127: nothing is encoded
//!
//! // Robot side: parse the line, answer.
//! assert_eq!(Command::parse("D,10,-10").unwrap(), command);
//! let reply = Response::parse("h,1234,-5678").unwrap();
//! assert_eq!(reply, Response::Position { left: 1234, right: -5678 });
//! assert!(reply.answers(&Command::ReadPosition));
//!
//! // Either side: bytes in, lines out.
//! let mut decoder = LineDecoder::default();
//! decoder.push(b"d\r\nCommand not found\r\n");
//! let lines: Vec<_> = std::iter::from_fn(|| decoder.next_line()).collect();
//! assert_eq!(Response::parse(lines[1].as_ref().unwrap()).unwrap(), Response::CommandNotFound);
//! ```

pub mod command;
pub mod decoder;
pub mod error;
mod fields;
pub mod response;
pub mod units;
pub mod vectors;
pub mod version;

pub use command::{Command, CommandKind, Eol, LedAction, Profile, Tool, WheelProfile};
pub use decoder::{LineDecoder, DEFAULT_MAX_LINE};
pub use error::{CommandParseError, LineError, RangeError, ReplyParseError};
pub use response::{AckKind, ControlMode, Response, WheelStatus};
pub use units::RobotUnits;
pub use version::{FirmwareVersion, VersionError};
