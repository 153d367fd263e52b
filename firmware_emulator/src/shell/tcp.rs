//! TCP clients of the same firmware (`--tcp ADDR`), under the policy every TCP server of the
//! project shares: loopback unless `--allow-remote`, at most `--max-clients` at once, closed
//! after `--idle-timeout` seconds without a byte; a refused client reads one line
//! `refused: <reason>\r\n` before the close (`too many clients (N)`, `idle for N s`), as from
//! `khepera bridge`.

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::time::{Duration, Instant};

use super::channel::{Channel, Wire};
use crate::error::{EmuError, Result};

/// Default of `--max-clients`.
pub const DEFAULT_MAX_CLIENTS: usize = 8;
/// Default of `--idle-timeout`, seconds.
pub const DEFAULT_IDLE_TIMEOUT_S: u64 = 300;
/// Reply bytes a slow reader may leave unsent before it is disconnected.
const MAX_BACKLOG: usize = 64 * 1024;

/// Who may connect and for how long.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TcpPolicy {
    /// Most clients served at once; the next is refused.
    pub max_clients: usize,
    /// A client that sends nothing for this long is disconnected (`None`: never).
    pub idle_timeout: Option<Duration>,
}

impl Default for TcpPolicy {
    fn default() -> Self {
        TcpPolicy {
            max_clients: DEFAULT_MAX_CLIENTS,
            idle_timeout: Some(Duration::from_secs(DEFAULT_IDLE_TIMEOUT_S)),
        }
    }
}

/// Parses `--tcp ADDR`: `PORT` alone means `127.0.0.1:PORT` (loopback by default). An address
/// beyond loopback is refused unless `allow_remote`.
pub fn parse_addr(addr: &str, allow_remote: bool) -> Result<SocketAddr> {
    let full = if addr.chars().all(|c| c.is_ascii_digit()) {
        format!("127.0.0.1:{addr}")
    } else {
        addr.to_string()
    };
    let socket = full
        .to_socket_addrs()
        .map_err(|e| EmuError::io(format!("--tcp {addr}"), e))?
        .next()
        .ok_or_else(|| {
            EmuError::io(
                format!("--tcp {addr}"),
                std::io::Error::new(ErrorKind::InvalidInput, "no address"),
            )
        })?;
    if !socket.ip().is_loopback() && !allow_remote {
        return Err(EmuError::RemoteAddress(addr.to_string()));
    }
    Ok(socket)
}

/// Binds a non-blocking listener.
pub fn listen(addr: SocketAddr) -> Result<TcpListener> {
    let l = TcpListener::bind(addr).map_err(|e| EmuError::io(format!("binding {addr}"), e))?;
    l.set_nonblocking(true)
        .map_err(|e| EmuError::io(format!("binding {addr}"), e))?;
    Ok(l)
}

/// Sends `refused: <reason>` and closes.
pub fn refuse(mut stream: TcpStream, reason: &str) {
    let _ = stream.set_nonblocking(false);
    let _ = stream.set_write_timeout(Some(Duration::from_millis(100)));
    let _ = stream.write_all(format!("refused: {reason}\r\n").as_bytes());
    let _ = stream.shutdown(std::net::Shutdown::Both);
}

/// A TCP client's socket as a [`Wire`]: bytes it cannot take yet wait in a bounded backlog.
#[derive(Debug)]
pub struct TcpWire {
    stream: TcpStream,
    backlog: Vec<u8>,
    dead: bool,
}

impl TcpWire {
    /// The socket, for polling.
    pub fn stream(&self) -> &TcpStream {
        &self.stream
    }

    /// True when bytes wait for room in the socket.
    pub fn has_backlog(&self) -> bool {
        !self.backlog.is_empty()
    }

    /// Sends what waits; marks the client dead on an error or an overlong backlog.
    pub fn flush(&mut self) {
        while !self.backlog.is_empty() && !self.dead {
            match self.stream.write(&self.backlog) {
                Ok(0) => self.dead = true,
                Ok(n) => {
                    self.backlog.drain(..n);
                }
                Err(e) if e.kind() == ErrorKind::Interrupted => {}
                Err(e) if e.kind() == ErrorKind::WouldBlock => break,
                Err(_) => self.dead = true,
            }
        }
        if self.backlog.len() > MAX_BACKLOG {
            log::warn!("tcp: a client reads too slowly; disconnecting it");
            self.dead = true;
        }
    }
}

impl Wire for TcpWire {
    fn shape(&mut self, reply: Vec<u8>, _: u32) -> Vec<u8> {
        reply
    }

    fn deliver(&mut self, bytes: &[u8]) {
        self.backlog.extend_from_slice(bytes);
        self.flush();
    }
}

/// One TCP client: its socket and its line to the robot.
#[derive(Debug)]
pub struct Client {
    /// The socket.
    pub wire: TcpWire,
    /// The client's line.
    pub channel: Channel,
    /// The peer, for logs.
    pub peer: SocketAddr,
    /// When it last sent a byte.
    pub last_input: Instant,
}

impl Client {
    /// Wraps an accepted stream for robot `robot`.
    pub fn new(
        stream: TcpStream,
        peer: SocketAddr,
        robot: usize,
        pacing: bool,
    ) -> std::io::Result<Client> {
        stream.set_nonblocking(true)?;
        let _ = stream.set_nodelay(true);
        let now = Instant::now();
        Ok(Client {
            wire: TcpWire {
                stream,
                backlog: Vec::new(),
                dead: false,
            },
            channel: Channel::new(robot, pacing, now),
            peer,
            last_input: now,
        })
    }

    /// Reads what is there into `buf`: `Ok(None)` when the peer closed.
    pub fn read(&mut self, buf: &mut [u8]) -> std::io::Result<Option<usize>> {
        match self.wire.stream.read(buf) {
            Ok(0) => Ok(None),
            Ok(n) => Ok(Some(n)),
            Err(e) if e.kind() == ErrorKind::WouldBlock || e.kind() == ErrorKind::Interrupted => {
                Ok(Some(0))
            }
            Err(e) => Err(e),
        }
    }

    /// True once the socket failed.
    pub fn is_dead(&self) -> bool {
        self.wire.dead
    }

    /// Marks the client for removal.
    pub fn close(&mut self) {
        self.wire.dead = true;
    }

    /// Tells an idle client why it is closed (`refused: idle for N s`), then marks it.
    pub fn refuse_idle(&mut self, seconds: u64) {
        let line = format!("refused: idle for {seconds} s\r\n");
        let _ = self.wire.stream.write(line.as_bytes());
        self.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addresses_are_loopback_unless_remote_is_allowed() {
        let cases: &[(&str, bool, bool)] = &[
            ("4555", false, true),
            ("127.0.0.1:4555", false, true),
            ("[::1]:4555", false, true),
            ("0.0.0.0:4555", false, false),
            ("0.0.0.0:4555", true, true),
        ];
        for &(addr, remote, ok) in cases {
            assert_eq!(
                parse_addr(addr, remote).is_ok(),
                ok,
                "{addr} remote={remote}"
            );
        }
        assert!(matches!(
            parse_addr("0.0.0.0:1", false),
            Err(EmuError::RemoteAddress(_))
        ));
    }
}
