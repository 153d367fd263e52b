//! The serve loop: one thread, one `ppoll` over every link's pty (and its clients' inotify
//! events), the TCP listeners and clients, with a timeout until the next character is due.
//! It never sleeps on one client: every host's line is a [`Channel`](super::channel::Channel)
//! stepped when its time comes, so paced replies to the pty and to TCP clients stream at once.

use std::net::TcpListener;
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use nix::poll::{ppoll, PollFd, PollFlags};
use nix::sys::time::TimeSpec;

use super::port::PtyPort;
use super::pty::Pty;
use super::robots::Robots;
use super::signals::stop_requested;
use super::tcp::{self, Client, TcpPolicy};
use crate::error::{EmuError, Result};
use crate::session::Session;

/// Longest wait between two checks of the stop signals and idle clients.
const MAX_WAIT: Duration = Duration::from_millis(100);
/// Read buffer size.
const READ_CHUNK: usize = 4096;

/// How the shell behaves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeOptions {
    /// Time replies at the baud rate (streamed, a character time apart).
    pub pacing: bool,
    /// Garble what passes when the host's port speed differs from the robot's.
    pub baud_check: bool,
    /// Seed of the garbling.
    pub seed: u64,
    /// The TCP clients' limits.
    pub tcp: TcpPolicy,
}

impl Default for ServeOptions {
    fn default() -> Self {
        ServeOptions {
            pacing: true,
            baud_check: true,
            seed: 0,
            tcp: TcpPolicy::default(),
        }
    }
}

/// One robot's ports: its pty and, optionally, a TCP listener for more hosts on its line.
#[derive(Debug)]
pub struct Link {
    /// The pty.
    pub pty: Pty,
    /// TCP clients of the same robot.
    pub tcp: Option<TcpListener>,
}

/// Serves `robots` on `links` (link `i` is robot `i`) until SIGINT, SIGTERM or SIGHUP. Each
/// robot's power-on banner goes out first (lost unless a client already has the port open).
pub fn serve(robots: &mut dyn Robots, links: Vec<Link>, options: ServeOptions) -> Result<()> {
    serve_while(robots, links, options, || !stop_requested())
}

/// [`serve`] while `running()` is true (checked at least every 100 ms) instead of until a
/// signal: for a program that runs the emulator on a thread of its own and stops it itself.
pub fn serve_while(
    robots: &mut dyn Robots,
    links: Vec<Link>,
    options: ServeOptions,
    running: impl Fn() -> bool,
) -> Result<()> {
    let mut ports = Vec::new();
    let mut listeners = Vec::new();
    for (i, link) in links.into_iter().enumerate() {
        let seed = options.seed.wrapping_add(i as u64);
        let mut port = PtyPort::new(link.pty, i, options.pacing, options.baud_check, seed);
        port.power_on(robots);
        ports.push(port);
        if let Some(l) = link.tcp {
            listeners.push((i, l));
        }
    }
    let mut clients: Vec<Client> = Vec::new();
    let mut buf = vec![0u8; READ_CHUNK];
    while running() {
        let wait = next_wait(&ports, &clients, robots.wake_at());
        let ready = wait_for_input(&ports, &listeners, &clients, wait)?;
        let now = Instant::now();
        for port in &mut ports {
            port.track_clients(robots, &mut buf, now)?;
        }
        for (port, &readable) in ports.iter_mut().zip(&ready.ptys) {
            if readable {
                port.read_input(robots, &mut buf, now)?;
            }
        }
        for (&(robot, ref l), &readable) in listeners.iter().zip(&ready.listeners) {
            if readable {
                accept(l, robot, &options, &mut clients, robots);
            }
        }
        for (c, &readable) in clients.iter_mut().zip(&ready.clients) {
            if readable {
                read_client(c, robots, &mut buf, now)?;
            }
        }
        let now = Instant::now();
        for port in &mut ports {
            port.step(now, robots)?;
        }
        for c in &mut clients {
            c.channel.step(now, robots, &mut c.wire)?;
            c.wire.flush();
            if options
                .tcp
                .idle_timeout
                .is_some_and(|t| now.duration_since(c.last_input) > t)
            {
                log::info!("tcp: {} idle; disconnecting it", c.peer);
                c.refuse_idle(now.duration_since(c.last_input).as_secs());
            }
        }
        for mut c in extract_dead(&mut clients) {
            log::info!("tcp: {} disconnected", c.peer);
            c.channel.hang_up(robots)?;
        }
    }
    Ok(())
}

/// Serves one robot on `pty` and, optionally, TCP clients of `listener` (see [`serve`]).
pub fn serve_session(
    session: &mut Session,
    pty: Pty,
    listener: Option<TcpListener>,
    options: ServeOptions,
) -> Result<()> {
    let links = vec![Link { pty, tcp: listener }];
    serve(session, links, options)
}

fn extract_dead(clients: &mut Vec<Client>) -> Vec<Client> {
    let (dead, alive) = std::mem::take(clients)
        .into_iter()
        .partition(Client::is_dead);
    *clients = alive;
    dead
}

/// Until the next character is due, a held-back command should be looked at again (`wake`) or
/// the next check of the stop signals.
fn next_wait(ports: &[PtyPort], clients: &[Client], wake: Option<Instant>) -> Duration {
    let due = ports
        .iter()
        .map(|p| &p.channel)
        .chain(clients.iter().map(|c| &c.channel))
        .filter_map(|c| c.next_due())
        .chain(wake)
        .min();
    due.map_or(MAX_WAIT, |t| {
        t.saturating_duration_since(Instant::now()).min(MAX_WAIT)
    })
}

/// Which descriptors have input.
struct Ready {
    ptys: Vec<bool>,
    listeners: Vec<bool>,
    clients: Vec<bool>,
}

fn wait_for_input(
    ports: &[PtyPort],
    listeners: &[(usize, TcpListener)],
    clients: &[Client],
    wait: Duration,
) -> Result<Ready> {
    let input = PollFlags::POLLIN;
    let mut fds = Vec::with_capacity(2 * ports.len() + listeners.len() + clients.len());
    for p in ports {
        fds.push(PollFd::new(p.pty().watch().fd(), input));
        fds.push(PollFd::new(p.pty().master_fd(), input));
    }
    for (_, l) in listeners {
        fds.push(PollFd::new(l.as_fd(), input));
    }
    for c in clients {
        let mut flags = input;
        if c.wire.has_backlog() {
            flags |= PollFlags::POLLOUT;
        }
        fds.push(PollFd::new(c.wire.stream().as_fd(), flags));
    }
    let timeout = TimeSpec::from_duration(wait);
    match ppoll(&mut fds, Some(timeout), None) {
        Ok(_) | Err(nix::errno::Errno::EINTR) => {}
        Err(e) => return Err(EmuError::sys("ppoll", e)),
    }
    let has_input = |f: &PollFd| {
        f.revents().is_some_and(|r| {
            r.intersects(PollFlags::POLLIN | PollFlags::POLLHUP | PollFlags::POLLERR)
        })
    };
    let n = 2 * ports.len();
    Ok(Ready {
        ptys: (0..ports.len())
            .map(|i| has_input(&fds[2 * i + 1]))
            .collect(),
        listeners: fds[n..n + listeners.len()].iter().map(has_input).collect(),
        clients: fds[n + listeners.len()..].iter().map(has_input).collect(),
    })
}

fn accept(
    l: &TcpListener,
    robot: usize,
    options: &ServeOptions,
    clients: &mut Vec<Client>,
    robots: &mut dyn Robots,
) {
    while let Ok((stream, peer)) = l.accept() {
        let max = options.tcp.max_clients;
        if clients.len() >= max {
            log::warn!("tcp: refusing {peer}: {max} clients already");
            tcp::refuse(stream, &format!("too many clients ({max})"));
            continue;
        }
        match Client::new(stream, peer, robot, options.pacing) {
            Ok(c) => {
                log::info!("tcp: client {peer} connected");
                robots.opened(robot, Instant::now());
                clients.push(c);
            }
            Err(e) => log::warn!("tcp: {peer}: {e}"),
        }
    }
}

fn read_client(
    c: &mut Client,
    robots: &mut dyn Robots,
    buf: &mut [u8],
    now: Instant,
) -> Result<()> {
    loop {
        match c.read(buf) {
            Ok(Some(0)) => return Ok(()),
            Ok(Some(n)) => {
                c.last_input = now;
                let baud = robots.baud(c.channel.robot());
                c.channel.receive(&buf[..n], baud, now);
            }
            Ok(None) | Err(_) => {
                c.close();
                return Ok(());
            }
        }
    }
}
