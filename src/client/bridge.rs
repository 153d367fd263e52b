//! The TCP bridge: one serial robot shared by several TCP clients. Requests are serialized onto
//! the one serial line; each reply goes back to the client that asked.
//!
//! A TCP client speaks the robot's protocol: it sends command lines (CR, LF or CR LF) and gets
//! reply lines ending in CR LF, exactly as on the serial line. Every request goes through
//! [`Client::request_line`], so replies are checked and retried; when the client gives up, the
//! asker gets the robot's own error line (`Command not found`, `z,…`) or `z,bridge: <error>`.
//! A tool's multi-line output is passed on line by line.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::Arc;
use std::thread;
use std::time::Duration;

use khepera_protocol::LineDecoder;

use super::error::{ClientError, ErrorKind};
use super::sync::Client;
use super::transport::Transport;

/// Most TCP clients served at once.
pub const MAX_CLIENTS: usize = 16;
/// A TCP client that sends nothing for this long is disconnected.
pub const IDLE_TIMEOUT: Duration = Duration::from_secs(600);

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

fn serve_connection(stream: TcpStream, requests: Sender<Request>, active: Arc<AtomicBool>) {
    let peer = stream
        .peer_addr()
        .map(|a| a.to_string())
        .unwrap_or_default();
    log::info!("bridge: {peer} connected");
    let result = (|| -> io::Result<()> {
        stream.set_read_timeout(Some(IDLE_TIMEOUT))?;
        let mut reader = stream.try_clone()?;
        let mut writer = stream;
        let mut decoder = LineDecoder::default();
        let mut buf = [0u8; 512];
        loop {
            let n = reader.read(&mut buf)?;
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

fn accept_loop(listener: TcpListener, requests: Sender<Request>, active: Arc<AtomicBool>) {
    let clients = Arc::new(std::sync::atomic::AtomicUsize::new(0));
    for stream in listener.incoming() {
        if !active.load(Ordering::SeqCst) {
            return;
        }
        let Ok(mut stream) = stream else { continue };
        if clients.load(Ordering::SeqCst) >= MAX_CLIENTS {
            let _ = stream.write_all(b"z,bridge: too many clients\r\n");
            continue;
        }
        let _ = stream.set_nodelay(true);
        let (requests, active, clients) = (requests.clone(), active.clone(), clients.clone());
        clients.fetch_add(1, Ordering::SeqCst);
        thread::spawn(move || {
            serve_connection(stream, requests, active);
            clients.fetch_sub(1, Ordering::SeqCst);
        });
    }
}

/// Runs the bridge until [`BridgeHandle::stop`] or an I/O error on the serial side (unplugged
/// and not reconnected), which is returned. Requests from all TCP clients are executed one at a
/// time, in arrival order.
pub fn serve<T: Transport>(
    client: &mut Client<T>,
    listener: TcpListener,
    handle: &BridgeHandle,
) -> Result<(), ClientError> {
    let (tx, rx): (Sender<Request>, Receiver<Request>) = mpsc::channel();
    let active = handle.active.clone();
    {
        let active = active.clone();
        thread::spawn(move || accept_loop(listener, tx, active));
    }
    while active.load(Ordering::SeqCst) {
        let request = match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(r) => r,
            Err(mpsc::RecvTimeoutError::Timeout) => continue,
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
        };
        log::debug!("bridge: request {:?}", request.line);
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
