//! [`Client`]: the blocking client over any [`Transport`].

use std::io;
use std::time::{Duration, Instant};

use khepera_protocol::{Command, LedAction, LineError, Profile, Response, Tool};

use super::engine::{ClientConfig, Engine, Exchange, Step};
use super::error::{ClientError, Result};
use super::transport::Transport;
use super::typed::{typed_api, unexpected, MotionStatus, Version, Wheels};

/// Size of one read from the transport.
const CHUNK: usize = 512;
/// Most lines a multi-line reply may hold before the client stops collecting.
pub const MAX_REPLY_LINES: usize = 2000;

/// A line of a multi-line reply (a tool's output, or whatever a raw line got back).
pub type RawLine = std::result::Result<String, LineError>;

/// A blocking Khepera client over a [`Transport`].
///
/// Every call sends one command, waits for its reply within the command's timeout, checks the
/// reply's letter and shape and returns a typed value, or a [`ClientError`]. Idempotent commands
/// are retried after a missing, garbled or mismatched reply (draining the line first); others are
/// sent once (see [`crate::client::idempotency()`]).
#[derive(Debug)]
pub struct Client<T> {
    pub(super) transport: T,
    pub(super) engine: Engine,
    pub(super) buf: Vec<u8>,
}

impl<T: Transport> Client<T> {
    /// A client on `transport`. With [`ClientConfig::flush_on_open`] (the default) it first sends
    /// an empty line and drains stale input such as the reset banner.
    pub fn new(transport: T, config: ClientConfig) -> Result<Client<T>> {
        let flush = config.flush_on_open;
        let mut client = Client {
            transport,
            engine: Engine::new(config),
            buf: vec![0; CHUNK],
        };
        if flush {
            client.flush().map_err(|source| ClientError::Io {
                command: "open".into(),
                source,
            })?;
        }
        Ok(client)
    }

    /// The configuration.
    pub fn config(&self) -> &ClientConfig {
        &self.engine.config
    }

    /// The configuration, to change retries or timeouts between calls.
    pub fn config_mut(&mut self) -> &mut ClientConfig {
        &mut self.engine.config
    }

    /// The transport.
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    /// The transport, giving up the client.
    pub fn into_inner(self) -> T {
        self.transport
    }

    /// How many times the reset banner appeared after open (robot restarts seen).
    pub fn restarts(&self) -> u32 {
        self.engine.restarts
    }

    /// Wakes the robot with an empty line (it ignores empty lines; a partial line left in its
    /// buffer is terminated) and drains whatever comes back until the line is quiet. A banner seen
    /// here is expected (power-on) and not reported as a restart.
    pub fn flush(&mut self) -> io::Result<()> {
        let eol = self.engine.config.eol.as_bytes().to_vec();
        let restarts = self.engine.restarts;
        self.transport.send(&eol)?;
        self.drain()?;
        self.engine.banner = None;
        self.engine.restarts = restarts;
        Ok(())
    }

    pub(super) fn drain(&mut self) -> io::Result<()> {
        let quiet = self.engine.config.quiet_period();
        let end = Instant::now() + self.engine.config.drain_limit;
        loop {
            let now = Instant::now();
            if now >= end {
                break;
            }
            let n = self.transport.recv(&mut self.buf, quiet.min(end - now))?;
            if n == 0 {
                break;
            }
            self.engine.absorb(&self.buf[..n]);
        }
        self.engine.drained();
        Ok(())
    }

    fn try_reconnect(&mut self) -> bool {
        if !self.engine.config.reconnect {
            return false;
        }
        match self.transport.reconnect() {
            Ok(()) => {
                log::warn!("link reopened after an I/O error");
                // Unlike the flush on open, a banner here is news: the robot restarted while the
                // link was down (it stays pending and is reported as `Restarted`).
                let eol = self.engine.config.eol.as_bytes().to_vec();
                let ok = self
                    .transport
                    .send(&eol)
                    .and_then(|()| self.drain())
                    .is_ok();
                self.engine.silent = 0;
                ok
            }
            Err(e) => {
                log::warn!("reconnect failed: {e}");
                false
            }
        }
    }

    /// Sends a protocol command and returns its checked reply (never `Command not found` or a
    /// `z,` error: those are errors). Tools go through [`Client::tool`].
    pub fn execute(&mut self, command: &Command) -> Result<Response> {
        if let Command::Tool(_) = command {
            return Err(ClientError::Usage {
                command: command.to_line().unwrap_or_default(),
                problem: "a tool word has a multi-line reply: use Client::tool".into(),
            });
        }
        let mut exchange = Exchange::new(&self.engine, command)?;
        let mut step = exchange.start(&mut self.engine);
        loop {
            step = match step {
                Step::Send(bytes) => match self.transport.send(&bytes) {
                    Ok(()) => exchange.sent(Instant::now()),
                    Err(e) => {
                        let reconnected = self.try_reconnect();
                        exchange.io_failed(e, reconnected)
                    }
                },
                Step::Recv(deadline) => {
                    let now = Instant::now();
                    if now >= deadline {
                        exchange.timed_out(&mut self.engine)
                    } else {
                        match self.transport.recv(&mut self.buf, deadline - now) {
                            Ok(0) => exchange.timed_out(&mut self.engine),
                            Ok(n) => {
                                let bytes = self.buf[..n].to_vec();
                                exchange.received(&mut self.engine, &bytes)
                            }
                            Err(e) => {
                                let reconnected = self.try_reconnect();
                                exchange.io_failed(e, reconnected)
                            }
                        }
                    }
                }
                Step::Drain => match self.drain() {
                    Ok(()) => exchange.drained(&mut self.engine),
                    Err(e) => {
                        let reconnected = self.try_reconnect();
                        exchange.io_failed(e, reconnected)
                    }
                },
                Step::Done(result) => {
                    if let Err(e) = &result {
                        log::debug!("{}: {e}", exchange.line());
                    }
                    return result;
                }
            };
        }
    }

    /// Reads lines until `first` passes without any, or until the line has been quiet for the
    /// quiet period after the last one; bounded in time and in lines.
    fn collect(&mut self, first: Duration) -> io::Result<Vec<RawLine>> {
        self.collect_at_most(first, MAX_REPLY_LINES)
    }

    /// [`Client::collect`], returning as soon as `limit` lines have come.
    fn collect_at_most(&mut self, first: Duration, limit: usize) -> io::Result<Vec<RawLine>> {
        let quiet = self.engine.config.quiet_period();
        let start = Instant::now();
        let end = start + first + self.engine.config.drain_limit;
        let mut deadline = start + first;
        let mut lines = Vec::new();
        loop {
            let now = Instant::now();
            if now >= deadline || now >= end || lines.len() >= limit {
                break;
            }
            let n = self
                .transport
                .recv(&mut self.buf, deadline.min(end) - now)?;
            if n == 0 {
                break;
            }
            self.engine.silent = 0;
            self.engine.decoder.push(&self.buf[..n]);
            while let Some(line) = self.engine.decoder.next_line() {
                lines.push(line);
            }
            if !lines.is_empty() {
                deadline = Instant::now() + quiet;
            }
        }
        self.engine.drained();
        Ok(lines)
    }

    /// Runs a tool word and returns its output lines (multi-line, ended by a quiet line, as
    /// kMatlab's multi-line mode). Tools are never retried. `restart` returns the banner, which is
    /// then expected and not reported as a restart; `serial` also switches the transport's baud
    /// rate.
    pub fn tool(&mut self, tool: &Tool) -> Result<Vec<String>> {
        let command = Command::Tool(tool.clone());
        let (line, bytes) = self.engine.encode(&command)?;
        let io_err = |source| ClientError::Io {
            command: line.clone(),
            source,
        };
        self.drain().map_err(io_err)?;
        self.engine.banner = None;
        self.transport.send(&bytes).map_err(io_err)?;
        // After `serial` the robot talks at the new rate at once: only a short wait for whatever
        // it prints at the old one.
        let first = match tool {
            Tool::Serial(_) => self.engine.config.quiet_period(),
            _ => self.engine.config.tool_timeout,
        };
        let lines = self.collect(first).map_err(io_err)?;
        if let Tool::Serial(baud) = tool {
            self.transport.set_baud_rate(*baud).map_err(io_err)?;
            self.engine.config.baud = *baud;
        }
        if let Tool::Restart = tool {
            self.engine.banner = None;
        }
        if lines.is_empty() && !matches!(tool, Tool::Serial(_)) {
            self.engine.silent = self.engine.silent.saturating_add(1);
            return Err(ClientError::Timeout {
                command: line,
                timeout: first,
                attempts: 1,
            });
        }
        Ok(lines
            .into_iter()
            .map(|l| l.unwrap_or_else(|e| format!("<{e}>")))
            .collect())
    }

    /// Sends `line` verbatim (plus the terminator) and returns what comes back: for consoles and
    /// for checking how the robot answers malformed input. A line that starts with a lower-case
    /// letter may be a tool word (multi-line output: lines are collected until the link is
    /// quiet); any other line gets one reply line from the firmware, so the first one ends the
    /// wait. No check, no retry; an empty vector means nothing came back in time.
    pub fn raw(&mut self, line: &[u8]) -> Result<Vec<RawLine>> {
        let name = String::from_utf8_lossy(line).into_owned();
        let io_err = |source| ClientError::Io {
            command: name.clone(),
            source,
        };
        if std::mem::take(&mut self.engine.dirty) {
            self.drain().map_err(io_err)?;
        }
        self.engine.drained();
        let mut bytes = line.to_vec();
        bytes.extend_from_slice(self.engine.config.eol.as_bytes());
        self.transport.send(&bytes).map_err(io_err)?;
        let first = self.engine.config.timeout_for(&Command::ReadProximity);
        let limit = if line.first().is_some_and(u8::is_ascii_lowercase) {
            MAX_REPLY_LINES
        } else {
            1
        };
        let lines = self.collect_at_most(first, limit).map_err(io_err)?;
        if lines.is_empty() {
            self.engine.dirty = true;
        }
        Ok(lines)
    }

    /// Sends bytes verbatim (no terminator added) and collects the lines that come back, like
    /// [`Client::raw`]. For framing checks (CR, LF, CR LF) and resynchronisation after garbage.
    pub fn raw_bytes(&mut self, bytes: &[u8]) -> Result<Vec<RawLine>> {
        let name = String::from_utf8_lossy(bytes).into_owned();
        let io_err = |source| ClientError::Io {
            command: name.clone(),
            source,
        };
        self.drain().map_err(io_err)?;
        self.transport.send(bytes).map_err(io_err)?;
        let first = self.engine.config.timeout_for(&Command::ReadProximity);
        self.collect(first).map_err(io_err)
    }

    /// Runs one text line, as a console or the bridge gets it. A command the codec knows goes
    /// through the checked path ([`Client::execute`], or [`Client::tool`] for a tool word);
    /// anything else (unknown letters, wrong argument counts, values beyond the protocol's range)
    /// is sent verbatim through [`Client::raw`], so malformed input can be tried too. Returns the
    /// reply lines.
    pub fn request_line(&mut self, line: &str) -> Result<Vec<String>> {
        match Command::parse(line) {
            Ok(Command::Tool(tool)) => self.tool(&tool),
            Ok(command) if command.validate().is_ok() => self
                .execute(&command)
                .map(|r| vec![r.to_line().unwrap_or_else(|e| format!("<{e}>"))]),
            _ => self.raw(line.as_bytes()).map(|lines| {
                lines
                    .into_iter()
                    .map(|l| l.unwrap_or_else(|e| format!("<{e}>")))
                    .collect()
            }),
        }
    }

    /// Low level: drains the input until the line is quiet (stale replies, a banner's tail).
    pub fn discard_input(&mut self) -> Result<()> {
        self.drain().map_err(|source| ClientError::Io {
            command: "drain".into(),
            source,
        })
    }

    /// Low level: writes bytes verbatim, without reading anything.
    pub fn send_bytes(&mut self, bytes: &[u8]) -> Result<()> {
        self.transport
            .send(bytes)
            .map_err(|source| ClientError::Io {
                command: String::from_utf8_lossy(bytes).into_owned(),
                source,
            })
    }

    /// Low level: the next line within `timeout` (`None` if none came), unchecked.
    pub fn read_line(&mut self, timeout: Duration) -> Result<Option<RawLine>> {
        let deadline = Instant::now() + timeout;
        loop {
            if let Some(line) = self.engine.decoder.next_line() {
                return Ok(Some(line));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            match self.transport.recv(&mut self.buf, deadline - now) {
                Ok(0) => return Ok(None),
                Ok(n) => {
                    self.engine.silent = 0;
                    self.engine.decoder.push(&self.buf[..n]);
                }
                Err(source) => {
                    return Err(ClientError::Io {
                        command: "read".into(),
                        source,
                    })
                }
            }
        }
    }
}

impl<T: Transport> Client<T> {
    typed_api!([] []);

    /// `serial <baud>`: switches the robot's line to another rate, then the transport follows.
    /// Returns whatever the robot printed at the old rate.
    pub fn set_serial_baud(&mut self, baud: u32) -> Result<Vec<String>> {
        self.tool(&Tool::Serial(baud))
    }

    /// Polls `K` every `poll` until both wheels are on target, for at most `limit`; returns the
    /// last status, or a timeout error naming `K` when the move did not finish in time.
    pub fn wait_on_target(&mut self, limit: Duration, poll: Duration) -> Result<MotionStatus> {
        let end = Instant::now() + limit;
        loop {
            let status = self.motion_status()?;
            if status.on_target() {
                return Ok(status);
            }
            if Instant::now() >= end {
                return Err(ClientError::Timeout {
                    command: "K (waiting for on target)".into(),
                    timeout: limit,
                    attempts: 1,
                });
            }
            std::thread::sleep(poll);
        }
    }
}

/// A client borrowed for a motion: when it goes out of scope, on success, on `?` or on a panic
/// unwinding, it sends the stop `D,0,0` (see [`Client::stop`]). Derefs to the client.
#[derive(Debug)]
pub struct StopOnDrop<'a, T: Transport> {
    client: &'a mut Client<T>,
}

impl<T: Transport> Client<T> {
    /// Borrows the client so that the robot is stopped when the borrow ends, whatever happens.
    pub fn stop_on_drop(&mut self) -> StopOnDrop<'_, T> {
        StopOnDrop { client: self }
    }
}

impl<T: Transport> std::ops::Deref for StopOnDrop<'_, T> {
    type Target = Client<T>;
    fn deref(&self) -> &Client<T> {
        self.client
    }
}

impl<T: Transport> std::ops::DerefMut for StopOnDrop<'_, T> {
    fn deref_mut(&mut self) -> &mut Client<T> {
        self.client
    }
}

impl<T: Transport> Drop for StopOnDrop<'_, T> {
    fn drop(&mut self) {
        if let Err(e) = self.client.stop() {
            log::error!("could not stop the robot: {e}");
        }
    }
}
