//! TCP clients of the same firmware (`--tcp ADDR`).

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::time::Duration;

use khepera_protocol::LineDecoder;

use crate::error::{EmuError, Result};

/// Most TCP clients served at once; more are refused (closed on accept).
pub const MAX_CLIENTS: usize = 8;

/// Parses `--tcp ADDR`: `PORT` alone means `127.0.0.1:PORT` (loopback by default).
pub fn parse_addr(addr: &str) -> Result<SocketAddr> {
    let full = if addr.chars().all(|c| c.is_ascii_digit()) {
        format!("127.0.0.1:{addr}")
    } else {
        addr.to_string()
    };
    full.to_socket_addrs()
        .map_err(|e| EmuError::io(format!("--tcp {addr}"), e))?
        .next()
        .ok_or_else(|| {
            EmuError::io(
                format!("--tcp {addr}"),
                std::io::Error::new(ErrorKind::InvalidInput, "no address"),
            )
        })
}

/// Binds a non-blocking listener.
pub fn listen(addr: SocketAddr) -> Result<TcpListener> {
    let l = TcpListener::bind(addr).map_err(|e| EmuError::io(format!("binding {addr}"), e))?;
    l.set_nonblocking(true)
        .map_err(|e| EmuError::io(format!("binding {addr}"), e))?;
    Ok(l)
}

/// One TCP client and its line decoder.
#[derive(Debug)]
pub struct Client {
    /// The connection (non-blocking reads, writes with a timeout).
    pub stream: TcpStream,
    /// Its own line decoder.
    pub decoder: LineDecoder,
}

impl Client {
    /// Wraps an accepted stream.
    pub fn new(stream: TcpStream) -> std::io::Result<Client> {
        stream.set_nonblocking(true)?;
        let _ = stream.set_nodelay(true);
        Ok(Client {
            stream,
            decoder: LineDecoder::default(),
        })
    }

    /// Reads what is there: `Ok(None)` when the peer closed.
    pub fn read(&mut self, buf: &mut [u8]) -> std::io::Result<Option<usize>> {
        match self.stream.read(buf) {
            Ok(0) => Ok(None),
            Ok(n) => Ok(Some(n)),
            Err(e) if e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::Interrupted => {
                Ok(Some(0))
            }
            Err(e) => Err(e),
        }
    }

    /// Writes all of `bytes` within `timeout`.
    pub fn write(&mut self, bytes: &[u8], timeout: Duration) -> std::io::Result<()> {
        self.stream.set_nonblocking(false)?;
        self.stream.set_write_timeout(Some(timeout))?;
        let r = self.stream.write_all(bytes);
        self.stream.set_nonblocking(true)?;
        r
    }
}
