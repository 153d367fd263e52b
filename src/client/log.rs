//! Session logs: every byte both ways, timestamped, in a text file; and a recorded log replayed
//! as a [`Transport`], so a run can be re-analysed offline with the same client code.
//!
//! Format (one event a line, `#` lines are comments):
//!
//! ```text
//! # khepera session log v1
//! # started at 1765756800.000000 s since the Unix epoch
//! 0.000123 tx 480a "H\n"
//! 0.004567 rx 682c31322c2d330d0a "h,12,-3\r\n"
//! ```
//!
//! The seconds are since the log was opened; the hex field is the exact bytes (what replay uses);
//! the quoted field is for people.

use std::collections::VecDeque;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use super::transport::Transport;

/// The first line of every log.
pub const LOG_HEADER: &str = "# khepera session log v1";
/// The longest event line a replay accepts.
const MAX_EVENT_LINE: usize = 64 * 1024;
/// The largest session log a replay reads, bytes.
pub const MAX_LOG_BYTES: u64 = 256 << 20;

/// A direction on the wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Host to robot.
    Tx,
    /// Robot to host.
    Rx,
}

/// One recorded event.
#[derive(Debug, Clone, PartialEq)]
pub struct LogEvent {
    /// Seconds since the log started.
    pub seconds: f64,
    /// Which way the bytes went.
    pub direction: Direction,
    /// The bytes.
    pub bytes: Vec<u8>,
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(text: &str) -> Option<Vec<u8>> {
    if !text.len().is_multiple_of(2) {
        return None;
    }
    (0..text.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(text.get(i..i + 2)?, 16).ok())
        .collect()
}

/// Parses one event line (`None` for comments and blank lines).
pub fn parse_event(line: &str) -> Option<io::Result<LogEvent>> {
    let line = line.trim_end();
    if line.is_empty() || line.starts_with('#') {
        return None;
    }
    let bad = || io::Error::new(io::ErrorKind::InvalidData, format!("bad log line {line:?}"));
    let mut fields = line.splitn(4, ' ');
    let seconds = fields.next().and_then(|s| s.parse::<f64>().ok());
    let direction = match fields.next() {
        Some("tx") => Some(Direction::Tx),
        Some("rx") => Some(Direction::Rx),
        _ => None,
    };
    let bytes = fields.next().and_then(unhex);
    Some(match (seconds, direction, bytes) {
        (Some(seconds), Some(direction), Some(bytes)) => Ok(LogEvent {
            seconds,
            direction,
            bytes,
        }),
        _ => Err(bad()),
    })
}

/// A transport that records every byte through it into a session log.
#[derive(Debug)]
pub struct LoggingTransport<T> {
    inner: T,
    out: BufWriter<File>,
    start: Instant,
}

impl<T: Transport> LoggingTransport<T> {
    /// Wraps `inner`, creating (truncating) the log file at `path`.
    pub fn create(inner: T, path: impl AsRef<Path>) -> io::Result<LoggingTransport<T>> {
        let mut out = BufWriter::new(crate::output::create(path.as_ref())?);
        let since_epoch = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        writeln!(out, "{LOG_HEADER}")?;
        writeln!(
            out,
            "# started at {:.6} s since the Unix epoch",
            since_epoch.as_secs_f64()
        )?;
        out.flush()?;
        Ok(LoggingTransport {
            inner,
            out,
            start: Instant::now(),
        })
    }

    fn record(&mut self, direction: &str, bytes: &[u8]) -> io::Result<()> {
        let t = self.start.elapsed().as_secs_f64();
        writeln!(
            self.out,
            "{t:.6} {direction} {} \"{}\"",
            hex(bytes),
            bytes.escape_ascii()
        )?;
        self.out.flush()
    }

    /// Writes a comment line (an event such as a reconnect).
    pub fn note(&mut self, text: &str) -> io::Result<()> {
        let t = self.start.elapsed().as_secs_f64();
        writeln!(self.out, "# {t:.6} {}", text.escape_debug())?;
        self.out.flush()
    }

    /// The wrapped transport.
    pub fn inner_mut(&mut self) -> &mut T {
        &mut self.inner
    }
}

impl<T: Transport> Transport for LoggingTransport<T> {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.record("tx", bytes)?;
        self.inner.send(bytes)
    }

    fn recv(&mut self, buf: &mut [u8], timeout: Duration) -> io::Result<usize> {
        let n = self.inner.recv(buf, timeout)?;
        if n > 0 {
            self.record("rx", &buf[..n])?;
        }
        Ok(n)
    }

    fn reconnect(&mut self) -> io::Result<()> {
        let result = self.inner.reconnect();
        self.note(&format!("reconnect: {result:?}"))?;
        result
    }

    fn set_baud_rate(&mut self, baud: u32) -> io::Result<()> {
        self.note(&format!("baud {baud}"))?;
        self.inner.set_baud_rate(baud)
    }
}

/// A recorded log played back as a transport.
///
/// Received bytes recorded before the first send are available at once; each send must match the
/// next recorded `tx` event (else `InvalidData`: the run diverged from the recording) and makes the
/// `rx` bytes recorded after it available. A read with nothing available is a timeout (`Ok(0)`, at
/// once); once the log is exhausted, sends fail with `UnexpectedEof`.
#[derive(Debug)]
pub struct ReplayTransport {
    events: VecDeque<LogEvent>,
    input: VecDeque<u8>,
}

impl ReplayTransport {
    /// Loads a log file of at most [`MAX_LOG_BYTES`].
    pub fn open(path: impl AsRef<Path>) -> io::Result<ReplayTransport> {
        let text = crate::input::read_text(path.as_ref(), MAX_LOG_BYTES, "session logs")
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, e))?;
        let mut events = Vec::new();
        for line in text.lines() {
            if line.len() > MAX_EVENT_LINE {
                return Err(io::Error::new(
                    io::ErrorKind::InvalidData,
                    "log line too long",
                ));
            }
            if let Some(event) = parse_event(line) {
                events.push(event?);
            }
        }
        Ok(ReplayTransport::from_events(events))
    }

    /// A replay of these events.
    pub fn from_events(events: impl IntoIterator<Item = LogEvent>) -> ReplayTransport {
        let mut replay = ReplayTransport {
            events: events.into_iter().collect(),
            input: VecDeque::new(),
        };
        replay.release_rx();
        replay
    }

    fn release_rx(&mut self) {
        while let Some(e) = self.events.front() {
            if e.direction != Direction::Rx {
                break;
            }
            if let Some(e) = self.events.pop_front() {
                self.input.extend(e.bytes);
            }
        }
    }

    /// Events not yet replayed.
    pub fn remaining(&self) -> usize {
        self.events.len()
    }
}

impl Transport for ReplayTransport {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        match self.events.pop_front() {
            Some(e) if e.bytes == bytes => {
                self.release_rx();
                Ok(())
            }
            Some(e) => Err(io::Error::new(
                io::ErrorKind::InvalidData,
                format!(
                    "replay diverged at {:.6} s: sent \"{}\", the log has \"{}\"",
                    e.seconds,
                    bytes.escape_ascii(),
                    e.bytes.escape_ascii()
                ),
            )),
            None => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "the session log is exhausted",
            )),
        }
    }

    fn recv(&mut self, buf: &mut [u8], _timeout: Duration) -> io::Result<usize> {
        let n = buf.len().min(self.input.len());
        for (slot, byte) in buf.iter_mut().zip(self.input.drain(..n)) {
            *slot = byte;
        }
        Ok(n)
    }

    fn set_baud_rate(&mut self, _baud: u32) -> io::Result<()> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `None`: not an event; `Some(None)`: a bad event line; `Some(Some(..))`: the event.
    type Want = Option<Option<(Direction, &'static [u8])>>;

    #[test]
    fn event_lines_parse_or_are_rejected() {
        let cases: &[(&str, Want)] = &[
            ("0.5 tx 480a \"H\\n\"", Some(Some((Direction::Tx, b"H\n")))),
            ("1.25 rx 640d0a", Some(Some((Direction::Rx, b"d\r\n")))),
            ("# a comment", None),
            ("", None),
            ("x tx 48", Some(None)),
            ("0.1 up 48", Some(None)),
            ("0.1 tx 4", Some(None)),
            ("0.1 tx zz", Some(None)),
        ];
        for (line, want) in cases {
            let got = parse_event(line).map(|r| r.ok().map(|e| (e.direction, e.bytes)));
            let want = want.map(|w| w.map(|(d, b)| (d, b.to_vec())));
            assert_eq!(got, want, "{line:?}");
        }
    }

    #[test]
    fn hex_round_trips() {
        let bytes: Vec<u8> = (0..=255).collect();
        assert_eq!(unhex(&hex(&bytes)), Some(bytes));
    }
}
