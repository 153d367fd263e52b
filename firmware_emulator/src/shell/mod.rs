//! The transports: a pty that behaves like a serial port, and optionally TCP. A thin,
//! single-threaded shell around a [`Session`](crate::session::Session): bytes in, lines to the session, replies out,
//! paced at the baud rate unless told not to.

mod pty;
mod serve;
mod signals;
pub mod tcp;

pub use pty::{Pty, SymLink};
pub use serve::{serve, serve_while, ServeOptions};
pub use signals::{install_stop_handlers, request_stop, stop_requested};
