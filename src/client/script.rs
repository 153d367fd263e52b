//! [`ScriptTransport`]: an in-memory transport that answers each command line from a script,
//! for tests of timeouts, garbage and retries without any device.

use std::collections::VecDeque;
use std::io;
use std::time::Duration;

use super::transport::Transport;

/// What the script does when a command line arrives.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Reaction {
    /// Puts these bytes in the input (a reply, garbage, a banner, several lines…).
    Reply(Vec<u8>),
    /// Says nothing (a lost command or reply).
    Silence,
    /// The link ends: every later read and write fails as an unplugged cable does.
    Unplug,
}

impl Reaction {
    /// A reply line: `text` plus CR LF.
    pub fn line(text: &str) -> Reaction {
        let mut bytes = text.as_bytes().to_vec();
        bytes.extend_from_slice(b"\r\n");
        Reaction::Reply(bytes)
    }
}

/// An in-memory transport driven by a script of `(expected line, reaction)` steps.
///
/// Each non-empty line the client sends (CR, LF or CR LF ended; empty lines are ignored like the
/// firmware does) consumes the next step: when the line is the expected one, its reaction runs;
/// otherwise the send fails with `InvalidInput` naming both lines (a test bug surfaces as an I/O
/// error). A read returns queued bytes at once, or `Ok(0)` (a timeout) without waiting.
#[derive(Debug, Default)]
pub struct ScriptTransport {
    input: VecDeque<u8>,
    steps: VecDeque<(String, Reaction)>,
    partial: Vec<u8>,
    sent: Vec<String>,
    unplugged: bool,
    on_reconnect: Option<Vec<u8>>,
}

impl ScriptTransport {
    /// An empty script.
    pub fn new() -> ScriptTransport {
        ScriptTransport::default()
    }

    /// Bytes waiting in the input before anything is sent (a banner, stale replies).
    pub fn with_input(mut self, bytes: &[u8]) -> ScriptTransport {
        self.input.extend(bytes);
        self
    }

    /// Adds a step: when `line` arrives, do `reaction`.
    pub fn on(mut self, line: &str, reaction: Reaction) -> ScriptTransport {
        self.steps.push_back((line.to_string(), reaction));
        self
    }

    /// Adds a step whose reaction is the reply line `reply` (CR LF appended).
    pub fn reply(self, line: &str, reply: &str) -> ScriptTransport {
        self.on(line, Reaction::line(reply))
    }

    /// Lets [`Transport::reconnect`] plug the link back in after an [`Reaction::Unplug`]; the
    /// robot then greets with `greeting` (empty for a cable glitch, a banner for a reboot).
    pub fn reconnectable(mut self, greeting: &[u8]) -> ScriptTransport {
        self.on_reconnect = Some(greeting.to_vec());
        self
    }

    /// Every non-empty line sent so far.
    pub fn sent(&self) -> &[String] {
        &self.sent
    }

    /// Steps not yet consumed.
    pub fn remaining(&self) -> usize {
        self.steps.len()
    }

    fn unplugged_error() -> io::Error {
        io::Error::new(io::ErrorKind::BrokenPipe, "scripted unplug")
    }
}

impl Transport for ScriptTransport {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        if self.unplugged {
            return Err(ScriptTransport::unplugged_error());
        }
        for &b in bytes {
            if b != b'\r' && b != b'\n' {
                self.partial.push(b);
                continue;
            }
            if self.partial.is_empty() {
                continue;
            }
            let line = String::from_utf8_lossy(&std::mem::take(&mut self.partial)).into_owned();
            self.sent.push(line.clone());
            match self.steps.pop_front() {
                Some((expected, reaction)) if expected == line => match reaction {
                    Reaction::Reply(r) => self.input.extend(r),
                    Reaction::Silence => {}
                    Reaction::Unplug => {
                        self.unplugged = true;
                        return Ok(());
                    }
                },
                Some((expected, _)) => {
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidInput,
                        format!("script expected {expected:?}, got {line:?}"),
                    ))
                }
                None => {
                    return Err(io::Error::new(
                        io::ErrorKind::InvalidInput,
                        format!("script has no step left for {line:?}"),
                    ))
                }
            }
        }
        Ok(())
    }

    fn reconnect(&mut self) -> io::Result<()> {
        match &self.on_reconnect {
            Some(greeting) => {
                self.unplugged = false;
                self.input.extend(greeting.iter().copied());
                Ok(())
            }
            None => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                "this script cannot reconnect",
            )),
        }
    }

    fn recv(&mut self, buf: &mut [u8], _timeout: Duration) -> io::Result<usize> {
        if self.unplugged && self.input.is_empty() {
            return Err(ScriptTransport::unplugged_error());
        }
        let n = buf.len().min(self.input.len());
        for (slot, byte) in buf.iter_mut().zip(self.input.drain(..n)) {
            *slot = byte;
        }
        Ok(n)
    }
}
