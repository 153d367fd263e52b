//! The TCP bridge: one serial robot shared by several TCP clients. Requests are serialized onto
//! the one serial line; each reply goes back to the client that asked.
//!
//! A TCP client speaks the robot's protocol: it sends command lines (CR, LF or CR LF) and gets
//! reply lines ending in CR LF, exactly as on the serial line. Every request goes through
//! [`Client::request_line`], so replies are checked and retried; when the client gives up, the
//! asker gets the robot's own error line (`Command not found`, `z,…`) or `z,bridge: <error>`.
//! A tool's multi-line output is passed on line by line.
//!
//! Exposure and safety ([`BridgeConfig`]): at most [`BridgeConfig::max_clients`] clients at once
//! and each one disconnected after [`BridgeConfig::idle_timeout`] without a byte; a client that
//! is refused or timed out gets one line `refused: <reason>\r\n` before the close
//! ([`super::TcpLink`] reports that reason). The robot is stopped (`D,0,0`) when the bridge
//! exits, and, while it moves, when the last client disconnects or no client has sent a line for
//! [`BridgeConfig::watchdog`].

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

use khepera_protocol::{Command, LineDecoder};

use super::error::{ClientError, ErrorKind};
use super::sync::Client;
use super::transport::Transport;

/// Default of [`BridgeConfig::max_clients`].
pub const MAX_CLIENTS: usize = 8;
/// Default of [`BridgeConfig::idle_timeout`].
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(300);
/// Default of [`BridgeConfig::watchdog`].
pub const WATCHDOG: Duration = Duration::from_secs(10);

/// How many clients a bridge serves, for how long, and when it stops the robot by itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BridgeConfig {
    /// Most TCP clients served at once; one more is refused (`refused: too many clients`).
    pub max_clients: usize,
    /// A client that sends nothing for this long is disconnected (`refused: idle for …`);
    /// `None`: never.
    pub idle_timeout: Option<Duration>,
    /// Stop the robot when the last client disconnects while it moves.
    pub stop_when_alone: bool,
    /// Stop the robot when it moves and no client has sent a line for this long (`None`: never).
    pub watchdog: Option<Duration>,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        BridgeConfig {
            max_clients: MAX_CLIENTS,
            idle_timeout: Some(IDLE_TIMEOUT),
            stop_when_alone: true,
            watchdog: Some(WATCHDOG),
        }
    }
}

/// Whether the robot moves after `line` (`None`: the line does not change that).
fn moves_after(line: &str) -> Option<bool> {
    match Command::parse(line).ok()? {
        Command::SetSpeed { left, right } | Command::SetPwm { left, right } => {
            Some(left != 0 || right != 0)
        }
        Command::SetPositionTarget { .. } => Some(true),
        _ => None,
    }
}

struct Request {
    line: String,
    reply: Sender<Vec<String>>,
}

/// Keeps printable ASCII only (a `z,` message must be).
fn printable(text: &str) -> String {
    text.chars()
        .map(|c| if (' '..='~').contains(&c) { c } else { '?' })
        .collect()
}

/// The reply lines a TCP client gets for a failed request.
pub fn error_lines(error: &ClientError) -> Vec<String> {
    match error {
        ClientError::CommandNotFound { .. } => vec!["Command not found".into()],
        ClientError::Protocol { message, .. } => vec![format!("z,{}", printable(message))],
        other => vec![format!("z,bridge: {}", printable(&other.to_string()))],
    }
}

fn serve_connection(
    stream: TcpStream,
    requests: Sender<Request>,
    active: Arc<AtomicBool>,
    idle_timeout: Option<Duration>,
) {
    let peer = stream
        .peer_addr()
        .map(|a| a.to_string())
        .unwrap_or_default();
    log::info!("bridge: {peer} connected");
    let result = (|| -> io::Result<()> {
        stream.set_read_timeout(idle_timeout)?;
        let mut reader = stream.try_clone()?;
        let mut writer = stream;
        let mut decoder = LineDecoder::default();
        let mut buf = [0u8; 512];
        loop {
            let n = match reader.read(&mut buf) {
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut
                    ) =>
                {
                    let idle = idle_timeout.map_or(0, |t| t.as_secs());
                    let line = format!("refused: idle for {idle} s\r\n");
                    let _ = writer.write_all(line.as_bytes());
                    return Ok(());
                }
                other => other?,
            };
            if n == 0 || !active.load(Ordering::SeqCst) {
                return Ok(());
            }
            decoder.push(&buf[..n]);
            while let Some(line) = decoder.next_line() {
                let lines = match line {
                    Ok(line) => {
                        let (tx, rx) = mpsc::channel();
                        let request = Request { line, reply: tx };
                        if requests.send(request).is_err() {
                            return Ok(());
                        }
                        match rx.recv() {
                            Ok(lines) => lines,
                            Err(_) => return Ok(()),
                        }
                    }
                    Err(e) => vec![format!("z,bridge: {}", printable(&e.to_string()))],
                };
                let mut out = Vec::new();
                for line in lines {
                    out.extend_from_slice(line.as_bytes());
                    out.extend_from_slice(b"\r\n");
                }
                writer.write_all(&out)?;
                writer.flush()?;
            }
        }
    })();
    if let Err(e) = result {
        log::info!("bridge: {peer}: {e}");
    }
    log::info!("bridge: {peer} left");
}

/// A running bridge's handle: the bound address, and a way to stop it.
#[derive(Debug, Clone)]
pub struct BridgeHandle {
    /// The address the bridge listens on (with the real port when asked for port 0).
    pub addr: SocketAddr,
    active: Arc<AtomicBool>,
}

impl BridgeHandle {
    /// Asks the bridge to stop (it returns within about 100 ms).
    pub fn stop(&self) {
        self.active.store(false, Ordering::SeqCst);
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_millis(100));
    }
}

/// Binds `addr` and returns the listener and its handle; [`serve`] then runs the bridge.
pub fn bind(addr: SocketAddr) -> io::Result<(TcpListener, BridgeHandle)> {
    let listener = TcpListener::bind(addr)?;
    let addr = listener.local_addr()?;
    Ok((
        listener,
        BridgeHandle {
            addr,
            active: Arc::new(AtomicBool::new(true)),
        },
    ))
}

fn accept_loop(
    listener: TcpListener,
    requests: Sender<Request>,
    active: Arc<AtomicBool>,
    clients: Arc<AtomicUsize>,
    config: BridgeConfig,
) {
    for stream in listener.incoming() {
        if !active.load(Ordering::SeqCst) {
            return;
        }
        let Ok(mut stream) = stream else { continue };
        if clients.load(Ordering::SeqCst) >= config.max_clients {
            let line = format!("refused: too many clients ({})\r\n", config.max_clients);
            let _ = stream.write_all(line.as_bytes());
            continue;
        }
        let _ = stream.set_nodelay(true);
        let (requests, active, clients) = (requests.clone(), active.clone(), clients.clone());
        clients.fetch_add(1, Ordering::SeqCst);
        thread::spawn(move || {
            serve_connection(stream, requests, active, config.idle_timeout);
            clients.fetch_sub(1, Ordering::SeqCst);
        });
    }
}

/// Sends `D,0,0`, logging why (a failure is logged too: the link may be gone).
fn stop_robot<T: Transport>(client: &mut Client<T>, why: &str) {
    match client.stop() {
        Ok(()) => log::info!("bridge: robot stopped ({why})"),
        Err(e) => log::warn!("bridge: could not stop the robot ({why}): {e}"),
    }
}

/// Runs the bridge until [`BridgeHandle::stop`] or an I/O error on the serial side (unplugged
/// and not reconnected), which is returned. Requests from all TCP clients are executed one at a
/// time, in arrival order. The robot is sent `D,0,0` before this returns, and while it runs as
/// `config` says.
pub fn serve<T: Transport>(
    client: &mut Client<T>,
    listener: TcpListener,
    handle: &BridgeHandle,
    config: &BridgeConfig,
) -> Result<(), ClientError> {
    let result = serve_requests(client, listener, handle, config);
    stop_robot(client, "the bridge is exiting");
    result
}

fn serve_requests<T: Transport>(
    client: &mut Client<T>,
    listener: TcpListener,
    handle: &BridgeHandle,
    config: &BridgeConfig,
) -> Result<(), ClientError> {
    let (tx, rx): (Sender<Request>, Receiver<Request>) = mpsc::channel();
    let active = handle.active.clone();
    let clients = Arc::new(AtomicUsize::new(0));
    {
        let (active, clients, config) = (active.clone(), clients.clone(), *config);
        thread::spawn(move || accept_loop(listener, tx, active, clients, config));
    }
    let mut moving = false;
    let mut last_line = Instant::now();
    while active.load(Ordering::SeqCst) {
        if moving {
            let alone = config.stop_when_alone && clients.load(Ordering::SeqCst) == 0;
            let silent = config.watchdog.is_some_and(|w| last_line.elapsed() >= w);
            if alone || silent {
                stop_robot(
                    client,
                    if alone {
                        "no client left"
                    } else {
                        "no line from any client in time"
                    },
                );
                moving = false;
            }
        }
        let request = match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(r) => r,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        log::debug!("bridge: request {:?}", request.line);
        last_line = Instant::now();
        moving = moves_after(&request.line).unwrap_or(moving);
        match client.request_line(&request.line) {
            Ok(lines) => {
                let _ = request.reply.send(lines);
            }
            Err(e) => {
                let _ = request.reply.send(error_lines(&e));
                if e.kind() == ErrorKind::Io {
                    active.store(false, Ordering::SeqCst);
                    return Err(e);
                }
            }
        }
    }
    Ok(())
}
