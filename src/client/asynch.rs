//! [`AsyncClient`]: the same client over tokio I/O (a `tokio-serial` port, a TCP stream, an
//! in-memory duplex), for controllers that read sensors while the robot moves.
//!
//! It runs the same exchange engine as the blocking [`crate::client::Client`]: the same checks,
//! retries, idempotency rules, restart and stall detection. Only tokio's I/O traits are imported
//! here (tokio-serial's stream also implements std's, which would make `read`/`write_all`
//! ambiguous).

use std::io;
use std::path::Path;
use std::time::{Duration, Instant};

use khepera_protocol::command::BAUD_RATES;
use khepera_protocol::{Command, LedAction, Profile, Response, Tool};
use tokio::io::{AsyncRead, AsyncReadExt, AsyncWrite, AsyncWriteExt};
use tokio_serial::{DataBits, FlowControl, Parity, SerialPortBuilderExt, SerialStream, StopBits};

use super::engine::{ClientConfig, Engine, Exchange, Step};
use super::error::{ClientError, Result};
use super::serial::OpenError;
use super::typed::{typed_api, unexpected, MotionStatus, Version, Wheels};

const CHUNK: usize = 512;

/// An async Khepera client over any tokio byte stream. [`ClientConfig::reconnect`] is not
/// supported here: an I/O error ends in [`ClientError::Io`]; open a new client to go on.
#[derive(Debug)]
pub struct AsyncClient<T> {
    io: T,
    engine: Engine,
    buf: Vec<u8>,
}

impl<T: AsyncRead + AsyncWrite + Unpin> AsyncClient<T> {
    /// A client on `io`; flushes stale input first when [`ClientConfig::flush_on_open`].
    pub async fn new(io: T, config: ClientConfig) -> Result<AsyncClient<T>> {
        let flush = config.flush_on_open;
        let mut client = AsyncClient {
            io,
            engine: Engine::new(config),
            buf: vec![0; CHUNK],
        };
        if flush {
            client.flush().await.map_err(|source| ClientError::Io {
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

    /// How many times the reset banner appeared after open.
    pub fn restarts(&self) -> u32 {
        self.engine.restarts
    }

    /// The underlying stream.
    pub fn get_mut(&mut self) -> &mut T {
        &mut self.io
    }

    async fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.io.write_all(bytes).await?;
        self.io.flush().await
    }

    /// Reads with a timeout: `Ok(0)` when the timeout passed, EOF is an error.
    async fn recv(&mut self, timeout: Duration) -> io::Result<usize> {
        match tokio::time::timeout(timeout, self.io.read(&mut self.buf)).await {
            Err(_) => Ok(0),
            Ok(Ok(0)) => Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                "end of file on the link",
            )),
            Ok(result) => result,
        }
    }

    async fn drain(&mut self) -> io::Result<()> {
        let quiet = self.engine.config.quiet_period();
        let end = Instant::now() + self.engine.config.drain_limit;
        loop {
            let now = Instant::now();
            if now >= end {
                break;
            }
            let n = self.recv(quiet.min(end - now)).await?;
            if n == 0 {
                break;
            }
            let bytes = self.buf[..n].to_vec();
            self.engine.absorb(&bytes);
        }
        self.engine.drained();
        Ok(())
    }

    /// Sends an empty line and drains stale input (a banner here is expected, not a restart).
    pub async fn flush(&mut self) -> io::Result<()> {
        let restarts = self.engine.restarts;
        let eol = self.engine.config.eol.as_bytes().to_vec();
        self.send(&eol).await?;
        self.drain().await?;
        self.engine.banner = None;
        self.engine.restarts = restarts;
        Ok(())
    }

    /// Sends a protocol command and returns its checked reply (see `Client::execute`).
    pub async fn execute(&mut self, command: &Command) -> Result<Response> {
        if let Command::Tool(_) = command {
            return Err(ClientError::Usage {
                command: command.to_line().unwrap_or_default(),
                problem: "a tool word has a multi-line reply: use AsyncClient::tool".into(),
            });
        }
        let mut exchange = Exchange::new(&self.engine, command)?;
        let mut step = exchange.start(&mut self.engine);
        loop {
            step = match step {
                Step::Send(bytes) => match self.send(&bytes).await {
                    Ok(()) => exchange.sent(Instant::now()),
                    Err(e) => exchange.io_failed(e, false),
                },
                Step::Recv(deadline) => {
                    let now = Instant::now();
                    if now >= deadline {
                        exchange.timed_out(&mut self.engine)
                    } else {
                        match self.recv(deadline - now).await {
                            Ok(0) => exchange.timed_out(&mut self.engine),
                            Ok(n) => {
                                let bytes = self.buf[..n].to_vec();
                                exchange.received(&mut self.engine, &bytes)
                            }
                            Err(e) => exchange.io_failed(e, false),
                        }
                    }
                }
                Step::Drain => match self.drain().await {
                    Ok(()) => exchange.drained(&mut self.engine),
                    Err(e) => exchange.io_failed(e, false),
                },
                Step::Done(result) => return result,
            };
        }
    }

    /// Runs a tool word and returns its output lines (see `Client::tool`; `serial` is refused
    /// here because a generic stream has no baud rate to follow it).
    pub async fn tool(&mut self, tool: &Tool) -> Result<Vec<String>> {
        let command = Command::Tool(tool.clone());
        let (line, bytes) = self.engine.encode(&command)?;
        if let Tool::Serial(_) = tool {
            return Err(ClientError::Usage {
                command: line,
                problem: "serial <baud> is only supported by the blocking client".into(),
            });
        }
        let io_err = |source| ClientError::Io {
            command: line.clone(),
            source,
        };
        self.drain().await.map_err(io_err)?;
        self.send(&bytes).await.map_err(io_err)?;
        let quiet = self.engine.config.quiet_period();
        let first = self.engine.config.tool_timeout;
        let end = Instant::now() + first + self.engine.config.drain_limit;
        let mut deadline = Instant::now() + first;
        let mut lines = Vec::new();
        loop {
            let now = Instant::now();
            if now >= deadline.min(end) || lines.len() >= super::sync::MAX_REPLY_LINES {
                break;
            }
            let n = self.recv(deadline.min(end) - now).await.map_err(io_err)?;
            if n == 0 {
                break;
            }
            let bytes = self.buf[..n].to_vec();
            self.engine.decoder.push(&bytes);
            while let Some(l) = self.engine.decoder.next_line() {
                lines.push(l.unwrap_or_else(|e| format!("<{e}>")));
            }
            if !lines.is_empty() {
                deadline = Instant::now() + quiet;
            }
        }
        self.engine.drained();
        self.engine.banner = None;
        if lines.is_empty() {
            return Err(ClientError::Timeout {
                command: line,
                timeout: first,
                attempts: 1,
            });
        }
        Ok(lines)
    }

    typed_api!([async] [.await]);

    /// Polls `K` every `poll` until both wheels are on target, for at most `limit`.
    pub async fn wait_on_target(
        &mut self,
        limit: Duration,
        poll: Duration,
    ) -> Result<MotionStatus> {
        let end = Instant::now() + limit;
        loop {
            let status = self.motion_status().await?;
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
            tokio::time::sleep(poll).await;
        }
    }
}

/// Opens a serial port with tokio-serial (8N2, raw) and an [`AsyncClient`] on it. Must be called
/// inside a tokio runtime.
pub async fn open_serial_async(
    path: impl AsRef<Path>,
    baud: u32,
    mut config: ClientConfig,
) -> std::result::Result<AsyncClient<SerialStream>, OpenError> {
    let name = path.as_ref().to_string_lossy().into_owned();
    if !BAUD_RATES.contains(&baud) {
        return Err(OpenError::BadBaud { baud });
    }
    let stream = tokio_serial::new(name.clone(), baud)
        .data_bits(DataBits::Eight)
        .parity(Parity::None)
        .stop_bits(StopBits::Two)
        .flow_control(FlowControl::None)
        .open_native_async()
        .map_err(|e| super::serial::classify_open_error(&name, e))?;
    config.baud = baud;
    Ok(AsyncClient::new(stream, config).await?)
}
