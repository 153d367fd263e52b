//! The bridge: a Khepera II client over any byte pipe.
//!
//! One [`Client`] talks to a real robot on `/dev/ttyUSB0`, to the emulator's pty, to a TCP
//! bridge, to an in-memory script or to a replayed session log, with the same code. Every call
//! checks the reply's letter and shape; a missing, garbled or mismatched reply is drained and the
//! command retried when that is safe (see [`idempotency()`]), else a typed [`ClientError`] says
//! what came back. Out-of-range values are refused before anything is sent.
//!
//! ```
//! use khepera::client::{Client, ClientConfig, ErrorKind, Reaction, ScriptTransport};
//!
//! // A scripted robot: the first H reply is garbled, the retry gets a good one.
//! let robot = ScriptTransport::new()
//!     .reply("G,0,0", "g")
//!     .on("H", Reaction::Reply(b"h,1\xff0,3\r\n".to_vec()))
//!     .reply("H", "h,100,-3")
//!     .reply("C,1000,1000", "c")
//!     .reply("K", "k,1,1,0,1,1,0");
//! let config = ClientConfig { flush_on_open: false, ..ClientConfig::default() };
//! let mut robot = Client::new(robot, config)?;
//! robot.set_position_counters(0, 0)?;
//! let h = robot.read_position()?;
//! assert_eq!((h.left, h.right), (100, -3));
//! robot.move_to(1000, 1000)?;
//! assert!(robot.motion_status()?.on_target());
//! // Beyond ±127: refused, nothing sent.
//! assert_eq!(robot.set_speed(200, 0).unwrap_err().kind(), ErrorKind::Range);
//! # Ok::<(), khepera::client::ClientError>(())
//! ```
//!
//! On a real port: `let mut robot = khepera::client::open_serial("/dev/ttyUSB0", 9600,
//! ClientConfig::default())?;` (see [`open_serial`]).

mod asynch;
pub mod bridge;
pub mod conformance;
mod engine;
mod error;
mod idempotency;
pub mod log;
mod pipeline;
mod script;
mod serial;
mod sync;
mod tcp;
mod transport;
mod typed;

pub use asynch::{open_serial_async, AsyncClient};
pub use engine::{is_banner, ClientConfig, BANNER_MARKERS};
pub use error::{ClientError, ErrorKind, Result};
pub use idempotency::{idempotency, Idempotency};
pub use log::{LoggingTransport, ReplayTransport};
pub use script::{Reaction, ScriptTransport};
pub use serial::{open_port, open_serial, OpenError, SerialTransport};
pub use sync::{Client, RawLine, StopOnDrop, MAX_REPLY_LINES};
pub use tcp::{TcpLink, REFUSED_PREFIX};
pub use transport::Transport;
pub use typed::{MotionStatus, Version, Wheels};
