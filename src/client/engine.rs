//! The sans-IO heart of the client: configuration, per-command timeouts, the classification of
//! reply lines and the retry state machine of one exchange. The blocking [`crate::client::Client`]
//! and the async [`crate::client::AsyncClient`] are thin drivers around it, so both behave alike.

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use khepera_protocol::{Command, CommandKind, Eol, LineDecoder, LineError, Response};

use super::error::ClientError;
use super::idempotency::{idempotency, Idempotency};

/// Bits per character on the wire: 1 start, 8 data, 2 stop (spec 1.1).
const BITS_PER_CHAR: u64 = 11;
/// The longest reply of each command, CR LF included, that its timeout budgets wire time for.
fn reply_chars(kind: CommandKind) -> u64 {
    match kind {
        // `b,<bios>,<protocol>`: two version texts of up to 32 characters.
        CommandKind::ReadVersion => 70,
        // Two signed 32-bit values.
        CommandKind::ReadSpeed | CommandKind::ReadPosition => 26,
        CommandKind::ReadAnalog => 8,
        // Six fields, the two errors signed 32-bit.
        CommandKind::ReadMotionStatus => 38,
        // Eight 10-bit readings.
        CommandKind::ReadProximity | CommandKind::ReadAmbient => 44,
        CommandKind::ReadBus => 7,
        CommandKind::Turret => 160,
        // The acknowledgements, or `z,Protocol error` (18).
        _ => 18,
    }
}

/// Substrings that mark a line of the reset banner (spec 1.4), matched case-insensitively.
pub const BANNER_MARKERS: [&str; 6] = [
    "minirobot",
    "ukos",
    "serial communication protocol",
    "ukernel",
    "edoardo franzi",
    "k-team",
];

/// True when `line` is a line of the robot's reset banner.
pub fn is_banner(line: &str) -> bool {
    let lower = line.to_ascii_lowercase();
    BANNER_MARKERS.iter().any(|m| lower.contains(m))
}

/// How a client talks: retries, terminators, timeouts.
#[derive(Debug, Clone, PartialEq)]
pub struct ClientConfig {
    /// Extra attempts after the first for an idempotent command (default 3). Non-idempotent
    /// commands are never retried.
    pub retries: u32,
    /// The command terminator (default LF, spec 7).
    pub eol: Eol,
    /// The line's baud rate, used to budget the wire time into each timeout (default 9600).
    pub baud: u32,
    /// The fixed part of each command's timeout, on top of the wire time (default 150 ms).
    pub base_timeout: Duration,
    /// Per-command timeouts that replace the computed ones.
    pub timeouts: BTreeMap<CommandKind, Duration>,
    /// How long to wait for the first line of a tool's multi-line output (default 2 s).
    pub tool_timeout: Duration,
    /// The silence that ends a drain or a multi-line reply (default 60 ms plus 8 characters).
    pub quiet: Duration,
    /// The longest a drain may take even if bytes keep coming (default 3 s).
    pub drain_limit: Duration,
    /// Consecutive silent requests after which a timeout is reported as a stall (default 3).
    pub stall_after: u32,
    /// Reopen the link after an I/O error and carry on (default off).
    pub reconnect: bool,
    /// On open, wake the robot with an empty line and drain stale input (default on).
    pub flush_on_open: bool,
}

impl Default for ClientConfig {
    fn default() -> Self {
        ClientConfig {
            retries: 3,
            eol: Eol::Lf,
            baud: 9600,
            base_timeout: Duration::from_millis(150),
            timeouts: BTreeMap::new(),
            tool_timeout: Duration::from_secs(2),
            quiet: Duration::from_millis(60),
            drain_limit: Duration::from_secs(3),
            stall_after: 3,
            reconnect: false,
            flush_on_open: true,
        }
    }
}

impl ClientConfig {
    /// The wire time of `chars` characters at the configured baud rate.
    pub fn wire_time(&self, chars: u64) -> Duration {
        let baud = u64::from(self.baud.max(300));
        Duration::from_micros(chars * BITS_PER_CHAR * 1_000_000 / baud)
    }

    /// The timeout of one attempt of `command`: the override for its kind if set, else the base
    /// timeout plus twice the wire time of the command (at most 24 characters; 140 for `T`) and
    /// of its longest reply. So each command has its own timeout: `d` is short, `n,…` longer.
    pub fn timeout_for(&self, command: &Command) -> Duration {
        match command.kind() {
            None => self.tool_timeout,
            Some(kind) => self.timeouts.get(&kind).copied().unwrap_or_else(|| {
                let sent = if kind == CommandKind::Turret { 140 } else { 24 };
                self.base_timeout + self.wire_time(2 * (reply_chars(kind) + sent))
            }),
        }
    }

    /// The quiet period actually used: [`ClientConfig::quiet`] plus 8 characters of wire time.
    pub fn quiet_period(&self) -> Duration {
        self.quiet + self.wire_time(8)
    }
}

/// What a reply line turned out to be, for a given command.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Line {
    /// A well-formed answer to the command.
    Answer(Response),
    /// `Command not found`.
    NotFound,
    /// `z,<message>`.
    Error(String),
    /// A well-formed reply to another command (late or stale).
    Stale(String),
    /// Not a valid reply.
    Garbled { text: String, problem: String },
    /// A line of the reset banner.
    Banner(String),
}

/// Classifies one decoded line against the command it should answer.
pub(crate) fn classify(line: Result<String, LineError>, command: &Command) -> Line {
    let text = match line {
        Ok(text) => text,
        Err(e) => {
            return Line::Garbled {
                text: "<undecodable line>".into(),
                problem: e.to_string(),
            }
        }
    };
    let parsed = Response::parse(&text);
    if is_banner(&text) && !parsed.as_ref().is_ok_and(|r| r.answers(command)) {
        return Line::Banner(text);
    }
    match parsed {
        Ok(r) if r.answers(command) => match r.validate() {
            Ok(()) => Line::Answer(r),
            Err(e) => Line::Garbled {
                text,
                problem: e.to_string(),
            },
        },
        Ok(Response::CommandNotFound) => Line::NotFound,
        Ok(Response::Error(message)) => Line::Error(message),
        Ok(_) => Line::Stale(text),
        Err(e) => Line::Garbled {
            text,
            problem: e.to_string(),
        },
    }
}

/// Link state shared by all exchanges of one client.
#[derive(Debug)]
pub(crate) struct Engine {
    pub(crate) config: ClientConfig,
    pub(crate) decoder: LineDecoder,
    /// Consecutive attempts that got no byte at all.
    pub(crate) silent: u32,
    /// Banners seen after open.
    pub(crate) restarts: u32,
    /// A banner line seen while draining, not yet reported.
    pub(crate) banner: Option<String>,
    /// An attempt timed out: a late reply may still arrive, so the next exchange drains first.
    pub(crate) dirty: bool,
}

impl Engine {
    pub(crate) fn new(config: ClientConfig) -> Engine {
        Engine {
            config,
            decoder: LineDecoder::default(),
            silent: 0,
            restarts: 0,
            banner: None,
            dirty: false,
        }
    }

    /// Bytes read while draining: only a banner matters (it means the robot restarted).
    pub(crate) fn absorb(&mut self, bytes: &[u8]) {
        if !bytes.is_empty() {
            self.silent = 0;
        }
        self.decoder.push(bytes);
        while let Some(line) = self.decoder.next_line() {
            if let Ok(text) = line {
                if is_banner(&text) && self.banner.is_none() {
                    self.restarts += 1;
                    self.banner = Some(text);
                }
            }
        }
    }

    /// Ends a drain: looks for a banner in the lines still buffered, then forgets them and any
    /// partial input.
    pub(crate) fn drained(&mut self) {
        self.absorb(&[]);
        self.decoder.clear();
    }

    /// The encoded command line (with terminator), or the range error.
    pub(crate) fn encode(&self, command: &Command) -> Result<(String, Vec<u8>), ClientError> {
        let line = command.to_line()?;
        let mut bytes = line.clone().into_bytes();
        bytes.extend_from_slice(self.config.eol.as_bytes());
        Ok((line, bytes))
    }
}

/// What the driver must do next.
#[derive(Debug)]
pub(crate) enum Step {
    /// Write these bytes, then call [`Exchange::sent`].
    Send(Vec<u8>),
    /// Read until this deadline: [`Exchange::received`] with bytes, [`Exchange::timed_out`] at
    /// the deadline.
    Recv(Instant),
    /// Drain the input until quiet ([`Engine::absorb`] each chunk), then [`Exchange::drained`].
    Drain,
    /// The exchange is over.
    Done(Result<Response, ClientError>),
}

#[derive(Debug)]
enum AfterDrain {
    Resend,
    Fail(ClientError),
}

/// One command's exchange: send, read, judge, drain and retry.
#[derive(Debug)]
pub(crate) struct Exchange {
    command: Command,
    line: String,
    bytes: Vec<u8>,
    timeout: Duration,
    max_attempts: u32,
    attempt: u32,
    deadline: Option<Instant>,
    got_bytes: bool,
    unexpected: Option<(String, String)>,
    after_drain: AfterDrain,
}

impl Exchange {
    /// Validates and encodes `command`: a range error means nothing will be sent.
    pub(crate) fn new(engine: &Engine, command: &Command) -> Result<Exchange, ClientError> {
        let (line, bytes) = engine.encode(command)?;
        let max_attempts = match idempotency(command) {
            Idempotency::Idempotent => engine.config.retries.saturating_add(1),
            Idempotency::NotIdempotent => 1,
        };
        Ok(Exchange {
            command: command.clone(),
            line,
            bytes,
            timeout: engine.config.timeout_for(command),
            max_attempts,
            attempt: 1,
            deadline: None,
            got_bytes: false,
            unexpected: None,
            after_drain: AfterDrain::Resend,
        })
    }

    /// The command line, for error messages.
    pub(crate) fn line(&self) -> &str {
        &self.line
    }

    /// The first step: a drain when an earlier attempt timed out (its late reply must not be
    /// taken for this command's) or a banner is pending, else the send.
    pub(crate) fn start(&mut self, engine: &mut Engine) -> Step {
        // Lines already buffered arrived before the command was sent: they cannot answer it
        // (a banner among them is reported by the drain).
        engine.drained();
        if std::mem::take(&mut engine.dirty) || engine.banner.is_some() {
            self.after_drain = AfterDrain::Resend;
            return Step::Drain;
        }
        Step::Send(self.bytes.clone())
    }

    /// The bytes were written at `now`.
    pub(crate) fn sent(&mut self, now: Instant) -> Step {
        let deadline = now + self.timeout;
        self.deadline = Some(deadline);
        self.got_bytes = false;
        self.unexpected = None;
        Step::Recv(deadline)
    }

    /// Bytes arrived.
    pub(crate) fn received(&mut self, engine: &mut Engine, bytes: &[u8]) -> Step {
        self.got_bytes = true;
        engine.silent = 0;
        engine.decoder.push(bytes);
        while let Some(line) = engine.decoder.next_line() {
            match classify(line, &self.command) {
                Line::Answer(r) => return Step::Done(Ok(r)),
                Line::Banner(text) => {
                    if engine.banner.is_none() {
                        engine.restarts += 1;
                        engine.banner = Some(text);
                    }
                    return Step::Drain;
                }
                Line::NotFound => {
                    return self.failure(
                        engine,
                        ClientError::CommandNotFound {
                            command: self.line.clone(),
                        },
                    )
                }
                Line::Error(message) => {
                    return self.failure(
                        engine,
                        ClientError::Protocol {
                            command: self.line.clone(),
                            message,
                        },
                    )
                }
                Line::Stale(text) => {
                    self.unexpected = Some((text, "a reply to another command".into()));
                }
                Line::Garbled { text, problem } => {
                    let err = self.bad_reply(text, problem);
                    return self.failure(engine, err);
                }
            }
        }
        match self.deadline {
            Some(d) => Step::Recv(d),
            None => Step::Send(self.bytes.clone()),
        }
    }

    fn bad_reply(&self, reply: String, problem: String) -> ClientError {
        ClientError::BadReply {
            command: self.line.clone(),
            reply,
            problem,
            attempts: self.attempt,
        }
    }

    /// The deadline passed without a complete answer.
    pub(crate) fn timed_out(&mut self, engine: &mut Engine) -> Step {
        engine.dirty = true;
        if !self.got_bytes {
            engine.silent = engine.silent.saturating_add(1);
        }
        let err = match self.unexpected.take() {
            Some((text, problem)) => self.bad_reply(text, problem),
            None if engine.decoder.has_partial() => {
                self.bad_reply("<partial line>".into(), "no line terminator in time".into())
            }
            None => ClientError::Timeout {
                command: self.line.clone(),
                timeout: self.timeout,
                attempts: self.attempt,
            },
        };
        self.failure(engine, err)
    }

    fn failure(&mut self, engine: &mut Engine, err: ClientError) -> Step {
        if self.attempt < self.max_attempts {
            self.attempt += 1;
            self.after_drain = AfterDrain::Resend;
            return Step::Drain;
        }
        let err = match err {
            ClientError::Timeout { command, .. } if engine.silent >= engine.config.stall_after => {
                ClientError::Stalled {
                    command,
                    silent_attempts: engine.silent,
                }
            }
            ClientError::Timeout {
                command, timeout, ..
            } => ClientError::Timeout {
                command,
                timeout,
                attempts: self.attempt,
            },
            ClientError::BadReply {
                command,
                reply,
                problem,
                ..
            } => ClientError::BadReply {
                command,
                reply,
                problem,
                attempts: self.attempt,
            },
            other => other,
        };
        self.after_drain = AfterDrain::Fail(err);
        Step::Drain
    }

    /// The drain is over.
    pub(crate) fn drained(&mut self, engine: &mut Engine) -> Step {
        engine.drained();
        if let Some(banner) = engine.banner.take() {
            return Step::Done(Err(ClientError::Restarted {
                command: self.line.clone(),
                banner,
            }));
        }
        match std::mem::replace(&mut self.after_drain, AfterDrain::Resend) {
            AfterDrain::Resend => Step::Send(self.bytes.clone()),
            AfterDrain::Fail(err) => Step::Done(Err(err)),
        }
    }

    /// The link failed; `reconnected` tells whether the driver managed to reopen it.
    pub(crate) fn io_failed(&mut self, err: std::io::Error, reconnected: bool) -> Step {
        if reconnected && self.attempt < self.max_attempts {
            self.attempt += 1;
            self.after_drain = AfterDrain::Resend;
            return Step::Drain;
        }
        Step::Done(Err(ClientError::Io {
            command: self.line.clone(),
            source: err,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn banner_lines_are_recognised() {
        let cases = [
            (
                "ROM of minirobot KII, Edoardo Franzi, September 1, 2001 Rev. 6.01 beta",
                true,
            ),
            ("Serial Communication Protocol", true),
            (
                " khepera-emu: Khepera II firmware emulation (uKOS-style banner)",
                true,
            ),
            ("h,12,3", false),
            ("Command not found", false),
            ("z,Protocol error", false),
        ];
        for (line, want) in cases {
            assert_eq!(is_banner(line), want, "{line}");
        }
    }

    #[test]
    fn lines_are_classified_against_their_command() {
        let h = Command::ReadPosition;
        let cases: Vec<(Result<String, LineError>, &str)> = vec![
            (Ok("h,1,2".into()), "answer"),
            (Ok("d".into()), "stale"),
            (Ok("h,1".into()), "garbled"),
            (Ok("Command not found".into()), "not found"),
            (Ok("z,Protocol error".into()), "error"),
            (Ok("ROM of minirobot KII".into()), "banner"),
            (
                Err(LineError::NotAscii {
                    byte: 0xff,
                    offset: 2,
                }),
                "garbled",
            ),
        ];
        for (line, want) in cases {
            let got = match classify(line.clone(), &h) {
                Line::Answer(_) => "answer",
                Line::Stale(_) => "stale",
                Line::Garbled { .. } => "garbled",
                Line::NotFound => "not found",
                Line::Error(_) => "error",
                Line::Banner(_) => "banner",
            };
            assert_eq!(got, want, "{line:?}");
        }
    }

    #[test]
    fn timeouts_grow_with_the_wire_time_and_can_be_overridden() {
        let slow = ClientConfig::default();
        let fast = ClientConfig {
            baud: 115_200,
            ..ClientConfig::default()
        };
        let n = Command::ReadProximity;
        assert!(slow.timeout_for(&n) > fast.timeout_for(&n));
        assert!(slow.timeout_for(&n) > slow.timeout_for(&Command::SetSpeed { left: 0, right: 0 }));
        assert!(fast.timeout_for(&n) >= fast.base_timeout);
        let turret = Command::Turret {
            id: 1,
            order: "B".into(),
        };
        assert!(slow.timeout_for(&turret) > slow.timeout_for(&n));
        let mut custom = ClientConfig::default();
        custom
            .timeouts
            .insert(CommandKind::ReadProximity, Duration::from_secs(2));
        assert_eq!(custom.timeout_for(&n), Duration::from_secs(2));
        assert_eq!(
            custom.timeout_for(&Command::Tool(khepera_protocol::Tool::List)),
            custom.tool_timeout
        );
    }
}
