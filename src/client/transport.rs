//! [`Transport`]: the byte pipe under a client. A serial port, a pty, a TCP stream, an in-memory
//! script and a replayed session log all fit.

use std::io::{self, Read, Write};
use std::net::TcpStream;
use std::time::Duration;

use serialport::SerialPort;

/// A byte pipe with a deadline on every read.
///
/// The contract the client relies on:
/// - [`Transport::recv`] waits at most `timeout` and returns `Ok(0)` when nothing arrived in
///   that time; it never blocks longer. The client takes `Ok(0)` to mean "the timeout is over"
///   (an in-memory transport may return it at once, which makes its timeouts instant).
/// - The end of the link (EOF, EIO, a hang-up) is an `Err`, never `Ok(0)`.
pub trait Transport {
    /// Writes all of `bytes` (and flushes them).
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;

    /// Reads what is available into `buf`, waiting at most `timeout`. `Ok(0)` = nothing came.
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize>;

    /// Re-establishes a failed link (e.g. reopens a serial port after the cable came back).
    /// The default cannot: it returns an `Unsupported` error.
    fn reconnect(&mut self) -> io::Result<()> {
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            "this transport cannot reconnect",
        ))
    }

    /// Changes the line's baud rate (after a `serial <baud>` tool). The default cannot.
    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        Err(io::Error::new(
            io::ErrorKind::Unsupported,
            format!("this transport has no baud rate to set to {baud}"),
        ))
    }
}

impl<T: Transport + ?Sized> Transport for &mut T {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        (**self).send(bytes)
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        (**self).recv(buf, timeout)
    }
    fn reconnect(&mut self) -> io::Result<()> {
        (**self).reconnect()
    }
    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        (**self).set_baud_rate(baud)
    }
}

impl<T: Transport + ?Sized> Transport for Box<T> {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        (**self).send(bytes)
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        (**self).recv(buf, timeout)
    }
    fn reconnect(&mut self) -> io::Result<()> {
        (**self).reconnect()
    }
    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        (**self).set_baud_rate(baud)
    }
}

/// Smallest timeout handed to an OS read: a zero timeout would mean "block" or "return at once"
/// depending on the backend.
pub(crate) const MIN_WAIT: Duration = Duration::from_millis(1);

/// Maps the outcome of one read: `TimedOut`/`WouldBlock` become `Ok(0)`, a zero-byte read (EOF)
/// becomes `UnexpectedEof`, an interrupted read is "nothing yet".
pub(crate) fn map_read(result: io::Result<usize>) -> io::Result<usize> {
    match result {
        Ok(0) => Err(io::Error::new(
            io::ErrorKind::UnexpectedEof,
            "end of file on the link",
        )),
        Ok(n) => Ok(n),
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
            ) =>
        {
            Ok(0)
        }
        Err(e) => Err(e),
    }
}

fn serial_recv<P: SerialPort + ?Sized>(
    port: &mut P,
    buf: &mut [u8],
    timeout: Duration,
) -> io::Result<usize> {
    port.set_timeout(timeout.max(MIN_WAIT))?;
    map_read(port.read(buf))
}

fn serial_send<P: SerialPort + ?Sized>(port: &mut P, bytes: &[u8]) -> io::Result<()> {
    port.write_all(bytes)?;
    port.flush()
}

fn serial_baud<P: SerialPort + ?Sized>(port: &mut P, baud: u32) -> io::Result<()> {
    port.set_baud_rate(baud).map_err(io::Error::from)
}

impl Transport for serialport::TTYPort {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        serial_send(self, bytes)
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        serial_recv(self, buf, timeout)
    }
    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        serial_baud(self, baud)
    }
}

impl Transport for dyn SerialPort {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        serial_send(self, bytes)
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        serial_recv(self, buf, timeout)
    }
    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        serial_baud(self, baud)
    }
}

impl Transport for TcpStream {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.write_all(bytes)?;
        self.flush()
    }
    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        self.set_read_timeout(Some(timeout.max(MIN_WAIT)))?;
        map_read(self.read(buf))
    }
}
