//! The serve loop: poll the pty (and TCP), hand lines to the session, write replies.

use std::net::TcpListener;
use std::os::fd::AsFd;
use std::time::Duration;

use khepera_protocol::LineDecoder;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};

use super::pty::Pty;
use super::signals::stop_requested;
use super::tcp::{Client, MAX_CLIENTS};
use crate::error::{EmuError, Result};
use crate::session::{Outgoing, Session};

/// How long a reply may wait for room in the pty buffer before it is dropped (no client).
const WRITE_TIMEOUT: Duration = Duration::from_millis(100);
/// Poll period: how often stop signals and exclusive locks are checked.
const POLL_MS: u16 = 100;
/// Read buffer size.
const READ_CHUNK: usize = 4096;

/// How the shell behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeOptions {
    /// Wait the line time of each exchange at the baud rate before replying.
    pub pacing: bool,
}

fn wait(out: &Outgoing, pacing: bool) {
    let d = if pacing {
        out.wire + out.hold
    } else {
        out.hold
    };
    if !d.is_zero() {
        std::thread::sleep(d);
    }
}

fn drain(session: &mut Session, decoder: &mut LineDecoder) -> Result<Vec<Outgoing>> {
    let mut outs = Vec::new();
    while let Some(line) = decoder.next_line() {
        log::debug!("<- {line:?}");
        let out = session.handle(line.as_deref())?;
        log::debug!("-> {:?}", String::from_utf8_lossy(&out.bytes));
        outs.push(out);
    }
    Ok(outs)
}

/// Serves `session` on `pty` (and TCP clients of `listener`) until SIGINT, SIGTERM or SIGHUP.
/// The power-on banner is written to the pty first.
pub fn serve(
    session: Session,
    pty: &Pty,
    listener: Option<&TcpListener>,
    options: ServeOptions,
) -> Result<()> {
    serve_while(session, pty, listener, options, || !stop_requested())
}

/// [`serve`] while `running()` is true (checked every poll period, 100 ms) instead of until a
/// signal: for a program that runs the emulator on a thread of its own and stops it itself.
pub fn serve_while(
    mut session: Session,
    pty: &Pty,
    listener: Option<&TcpListener>,
    options: ServeOptions,
    running: impl Fn() -> bool,
) -> Result<()> {
    let banner = session.power_on();
    let _ = pty.write(&banner, WRITE_TIMEOUT);
    let mut decoder = LineDecoder::default();
    let mut clients: Vec<Client> = Vec::new();
    let mut buf = vec![0u8; READ_CHUNK];
    while running() {
        pty.clear_exclusive();
        let (pty_ready, listen_ready, client_ready) = {
            let mut fds = vec![PollFd::new(pty.master_fd(), PollFlags::POLLIN)];
            if let Some(l) = listener {
                fds.push(PollFd::new(l.as_fd(), PollFlags::POLLIN));
            }
            for c in &clients {
                fds.push(PollFd::new(c.stream.as_fd(), PollFlags::POLLIN));
            }
            match poll(&mut fds, PollTimeout::from(POLL_MS)) {
                Ok(_) => {}
                Err(nix::errno::Errno::EINTR) => continue,
                Err(e) => return Err(EmuError::sys("poll", e)),
            }
            let ready = |f: &PollFd| {
                f.revents().is_some_and(|r| {
                    r.intersects(PollFlags::POLLIN | PollFlags::POLLHUP | PollFlags::POLLERR)
                })
            };
            let first_client = 1 + usize::from(listener.is_some());
            (
                ready(&fds[0]),
                listener.is_some() && ready(&fds[1]),
                fds[first_client..].iter().map(ready).collect::<Vec<_>>(),
            )
        };
        if pty_ready {
            let n = pty
                .read(&mut buf)
                .map_err(|e| EmuError::io("reading the pty", e))?;
            if n == 0 {
                // A hang-up without a reader: nothing to do but wait a little.
                std::thread::sleep(Duration::from_millis(5));
            }
            decoder.push(&buf[..n]);
            for out in drain(&mut session, &mut decoder)? {
                wait(&out, options.pacing);
                let dropped = pty
                    .write(&out.bytes, WRITE_TIMEOUT)
                    .map_err(|e| EmuError::io("writing the pty", e))?;
                if dropped > 0 {
                    log::warn!("no client is reading: {dropped} reply bytes dropped");
                }
            }
        }
        if listen_ready {
            if let Some(l) = listener {
                while let Ok((stream, peer)) = l.accept() {
                    if clients.len() >= MAX_CLIENTS {
                        log::warn!("tcp: refusing {peer}: {MAX_CLIENTS} clients already");
                        continue;
                    }
                    match Client::new(stream) {
                        Ok(c) => {
                            log::info!("tcp: client {peer} connected");
                            clients.push(c);
                        }
                        Err(e) => log::warn!("tcp: {peer}: {e}"),
                    }
                }
            }
        }
        let mut closed = Vec::new();
        for (i, ready) in client_ready.into_iter().enumerate() {
            if !ready {
                continue;
            }
            let c = &mut clients[i];
            match c.read(&mut buf) {
                Ok(Some(n)) => {
                    c.decoder.push(&buf[..n]);
                    for out in drain(&mut session, &mut c.decoder)? {
                        wait(&out, options.pacing);
                        if c.write(&out.bytes, WRITE_TIMEOUT).is_err() {
                            closed.push(i);
                            break;
                        }
                    }
                }
                Ok(None) | Err(_) => closed.push(i),
            }
        }
        closed.dedup();
        for i in closed.into_iter().rev() {
            log::info!("tcp: client disconnected");
            clients.remove(i);
        }
    }
    Ok(())
}
