//! The transports: ptys that behave like serial ports, and optionally TCP. A thin,
//! single-threaded shell around the firmware ([`Robots`], one per link): bytes in, lines to the
//! firmware, replies streamed out at the baud rate unless told not to (see [`serve`]).

mod channel;
mod link;
mod port;
mod pty;
mod robots;
mod serve;
mod signals;
pub mod tcp;
mod uart;
mod watch;

pub use channel::{Channel, Wire};
pub use link::{LinkState, SymLink};
pub use pty::Pty;
pub use robots::Robots;
pub use serve::{serve, serve_session, serve_while, Link, ServeOptions};
pub use signals::{install_stop_handlers, request_stop, stop_requested};
pub use uart::resample;
pub use watch::{OpenWatch, PortChange};
