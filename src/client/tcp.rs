//! [`TcpLink`]: a TCP connection to a bridge or to the emulator's listener, as a [`Transport`].
//!
//! Both servers refuse a client they will not serve (too many clients, idle too long) with one
//! line, `refused: <reason>\r\n`, before they close. A plain TCP stream would report that as
//! "end of file on the link"; [`TcpLink`] reports the reason instead, as an
//! [`io::ErrorKind::ConnectionRefused`] error whose message is the server's line.

use std::io::{self, Read, Write};
use std::net::{TcpStream, ToSocketAddrs};
use std::time::Duration;

use super::transport::{map_read, Transport, MIN_WAIT};

/// The start of a server's refusal line.
pub const REFUSED_PREFIX: &str = "refused: ";

/// Longest refusal line kept, bytes (a longer one is cut there).
const MAX_REFUSAL: usize = 256;

/// A TCP connection that turns a server's `refused: <reason>` line into an error.
#[derive(Debug)]
pub struct TcpLink {
    stream: TcpStream,
    /// Bytes read but not yet handed out.
    pending: Vec<u8>,
    /// True once the first bytes are known not to be a refusal.
    screened: bool,
}

impl TcpLink {
    /// Connects to `addr` (with `TCP_NODELAY`: protocol lines are short).
    pub fn connect(addr: impl ToSocketAddrs) -> io::Result<TcpLink> {
        let stream = TcpStream::connect(addr)?;
        stream.set_nodelay(true)?;
        Ok(TcpLink::new(stream))
    }

    /// Wraps a connected stream.
    pub fn new(stream: TcpStream) -> TcpLink {
        TcpLink {
            stream,
            pending: Vec::new(),
            screened: false,
        }
    }

    fn refusal(&self) -> io::Error {
        let text = String::from_utf8_lossy(&self.pending);
        let line = text.lines().next().unwrap_or("").trim_end();
        let reason = line.strip_prefix(REFUSED_PREFIX).unwrap_or(line);
        io::Error::new(
            io::ErrorKind::ConnectionRefused,
            format!("the server refused the connection: {reason}"),
        )
    }

    fn hand_out(&mut self, buf: &mut [u8]) -> usize {
        let n = buf.len().min(self.pending.len());
        buf[..n].copy_from_slice(&self.pending[..n]);
        self.pending.drain(..n);
        n
    }
}

impl Transport for TcpLink {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.stream.write_all(bytes)?;
        self.stream.flush()
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        if !self.pending.is_empty() && self.screened {
            return Ok(self.hand_out(buf));
        }
        self.stream.set_read_timeout(Some(timeout.max(MIN_WAIT)))?;
        if self.screened {
            return map_read(self.stream.read(buf));
        }
        let mut chunk = [0u8; MAX_REFUSAL];
        let n = match map_read(self.stream.read(&mut chunk)) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::UnexpectedEof && !self.pending.is_empty() => {
                if self.pending.starts_with(REFUSED_PREFIX.as_bytes()) {
                    return Err(self.refusal());
                }
                // A few bytes that only looked like the start of a refusal, then the end.
                self.screened = true;
                return Ok(self.hand_out(buf));
            }
            Err(e) => return Err(e),
        };
        self.pending.extend_from_slice(&chunk[..n]);
        let prefix = REFUSED_PREFIX.as_bytes();
        let k = self.pending.len().min(prefix.len());
        if self.pending[..k] != prefix[..k] {
            self.screened = true;
            return Ok(self.hand_out(buf));
        }
        if self.pending.len() >= prefix.len()
            && (self.pending.contains(&b'\n') || self.pending.len() >= MAX_REFUSAL)
        {
            return Err(self.refusal());
        }
        Ok(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::net::TcpListener;

    /// A server that writes `bytes` to its one client and closes.
    fn server(bytes: &'static [u8]) -> std::net::SocketAddr {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        std::thread::spawn(move || {
            if let Ok((mut s, _)) = listener.accept() {
                let _ = s.write_all(bytes);
            }
        });
        addr
    }

    fn read_all(link: &mut TcpLink) -> io::Result<Vec<u8>> {
        let mut out = Vec::new();
        let mut buf = [0u8; 64];
        for _ in 0..100 {
            match link.recv(&mut buf, Duration::from_millis(50)) {
                Ok(n) => out.extend_from_slice(&buf[..n]),
                Err(e) if e.kind() == io::ErrorKind::UnexpectedEof => return Ok(out),
                Err(e) => return Err(e),
            }
        }
        Ok(out)
    }

    #[test]
    fn a_refusal_line_is_the_error_and_replies_pass_through() {
        // (what the server sends, the bytes read or the refusal's reason)
        type Case = (&'static [u8], Result<&'static [u8], &'static str>);
        let cases: [Case; 4] = [
            (
                b"refused: too many clients (8)\r\n",
                Err("too many clients (8)"),
            ),
            (b"refused: idle for 60 s", Err("idle for 60 s")),
            (b"h,1,2\r\n", Ok(b"h,1,2\r\n")),
            (b"re", Ok(b"re")),
        ];
        for (sent, want) in cases {
            let mut link = TcpLink::connect(server(sent)).unwrap();
            let got = read_all(&mut link);
            match (got, want) {
                (Ok(bytes), Ok(want)) => assert_eq!(bytes, want, "{sent:?}"),
                (Err(e), Err(reason)) => {
                    assert_eq!(e.kind(), io::ErrorKind::ConnectionRefused);
                    assert!(e.to_string().ends_with(reason), "{sent:?}: {e}");
                }
                (got, want) => panic!("{sent:?}: got {got:?}, want {want:?}"),
            }
        }
    }
}
