//! [`PtyPort`]: a robot's serial port on a pty, as a host sees a real one. Bytes the robot
//! sends while no client has the port open are lost; a client that opens it starts with an
//! empty input queue; when the last client closes it the speed returns to the robot's. A
//! client whose port runs at another speed than the robot's gets (and sends) what a UART at
//! its speed would make of the robot's characters (spec 7).

use std::collections::HashSet;

use rand::rngs::StdRng;
use rand::SeedableRng;

use super::channel::{Channel, Wire};
use super::pty::Pty;
use super::robots::Robots;
use super::uart;
use super::watch::PortChange;
use crate::error::{EmuError, Result};

/// The pty side of a [`Channel`]: delivery to whoever has the port open, garbling at a speed
/// mismatch.
#[derive(Debug)]
pub struct PtyWire {
    pty: Pty,
    open: bool,
    stale: bool,
    baud_check: bool,
    rng: StdRng,
    warned: HashSet<(u32, u32)>,
}

impl PtyWire {
    /// The host's speed when it differs from the robot's `baud` (and the check is on).
    fn mismatch(&mut self, baud: u32) -> Option<u32> {
        if !self.baud_check {
            return None;
        }
        let host = self.pty.client_speed();
        log::trace!("pty: host at {host:?} baud, robot at {baud}");
        let host = host.filter(|&h| h != baud)?;
        if self.warned.insert((host, baud)) {
            eprintln!(
                "khepera-emu: warning: the host's port {} is at {host} baud and the robot's \
                 line at {baud}: each side reads the other's characters garbled, as on a real \
                 serial line (set the host to {baud} baud, or pass --no-baud-check)",
                self.pty.path().display()
            );
        }
        Some(host)
    }

    /// What the robot receives from bytes the host sent.
    fn inbound(&mut self, bytes: &[u8], baud: u32) -> Vec<u8> {
        match self.mismatch(baud) {
            Some(host) => uart::resample(bytes, host, baud, &mut self.rng),
            None => bytes.to_vec(),
        }
    }
}

impl Wire for PtyWire {
    fn shape(&mut self, reply: Vec<u8>, baud: u32) -> Vec<u8> {
        if !self.open {
            return reply;
        }
        match self.mismatch(baud) {
            Some(host) => uart::resample(&reply, baud, host, &mut self.rng),
            None => reply,
        }
    }

    fn deliver(&mut self, bytes: &[u8]) {
        if !self.open {
            return;
        }
        if std::mem::take(&mut self.stale) {
            self.pty.discard_unread();
        }
        match self.pty.write(bytes) {
            Ok(0) => {}
            Ok(n) => log::debug!("pty: the client's input buffer is full: {n} bytes lost"),
            Err(e) => log::warn!("pty: writing: {e}"),
        }
    }
}

/// A robot's port on a pty.
#[derive(Debug)]
pub struct PtyPort {
    /// The pty and delivery.
    pub wire: PtyWire,
    /// The line to the robot.
    pub channel: Channel,
}

impl PtyPort {
    /// Serves robot `robot` on `pty`; `seed` seeds the garbling at a speed mismatch.
    pub fn new(pty: Pty, robot: usize, pacing: bool, baud_check: bool, seed: u64) -> PtyPort {
        PtyPort {
            wire: PtyWire {
                pty,
                open: false,
                stale: false,
                baud_check,
                rng: StdRng::seed_from_u64(seed),
                warned: HashSet::new(),
            },
            channel: Channel::new(robot, pacing, std::time::Instant::now()),
        }
    }

    /// The pty.
    pub fn pty(&self) -> &Pty {
        &self.wire.pty
    }

    /// Applies the clients' comings and goings, in order, before the input of this round is
    /// read. A client that opens a port nobody had open starts with an empty input queue (a
    /// second client joining one already open disturbs nothing); when the port opens, or the
    /// last client closes it, after a client wrote, the bytes waiting are the earlier client's:
    /// they are read and executed first, their replies lost, so that they never reach a later
    /// client.
    pub fn track_clients(
        &mut self,
        robots: &mut dyn Robots,
        buf: &mut [u8],
        now: std::time::Instant,
    ) -> Result<()> {
        let changes = self.wire.pty.watch_mut().changes();
        let mut wrote = false;
        for &change in &changes {
            match change {
                PortChange::Wrote => wrote = true,
                PortChange::Opened { first: false } => {
                    log::info!("pty: another client opened the port");
                    robots.opened(self.channel.robot(), now);
                }
                PortChange::Opened { first: true } => {
                    log::info!("pty: a client opened the port");
                    robots.opened(self.channel.robot(), now);
                    self.wire.open = false;
                    self.settle_earlier(robots, buf, now, std::mem::take(&mut wrote))?;
                    self.wire.open = true;
                    self.wire.stale = true;
                }
                PortChange::ClientClosed => self.wire.pty.clear_exclusive(),
                PortChange::LastClosed => {
                    log::info!("pty: the last client closed the port");
                    self.wire.open = false;
                    self.settle_earlier(robots, buf, now, std::mem::take(&mut wrote))?;
                    self.wire.pty.clear_exclusive();
                }
            }
        }
        // Back to the robot's speed only if no new client has opened (and set a speed) since.
        if changes.contains(&PortChange::LastClosed) && !self.wire.open {
            self.wire.pty.set_speed(robots.baud(self.channel.robot()))?;
        }
        Ok(())
    }

    /// Ends an earlier client's session on a closed port: what it wrote (if it `wrote` since the
    /// last read) is executed with its replies lost, and what waits unread is discarded.
    fn settle_earlier(
        &mut self,
        robots: &mut dyn Robots,
        buf: &mut [u8],
        now: std::time::Instant,
        wrote: bool,
    ) -> Result<()> {
        if wrote {
            self.read_input(robots, buf, now)?;
        }
        self.channel.hang_up(robots)?;
        self.wire.pty.discard_unread();
        Ok(())
    }

    /// Reads what the host sent into the channel.
    pub fn read_input(
        &mut self,
        robots: &mut dyn Robots,
        buf: &mut [u8],
        now: std::time::Instant,
    ) -> Result<()> {
        loop {
            let n = self
                .wire
                .pty
                .read(buf)
                .map_err(|e| EmuError::io("reading the pty", e))?;
            if n == 0 {
                return Ok(());
            }
            let baud = robots.baud(self.channel.robot());
            let bytes = self.wire.inbound(&buf[..n], baud);
            self.channel.receive(&bytes, baud, now);
        }
    }

    /// Runs the channel up to `now`.
    pub fn step(&mut self, now: std::time::Instant, robots: &mut dyn Robots) -> Result<()> {
        self.channel.step(now, robots, &mut self.wire)
    }

    /// Delivers the power-on banner (lost unless a client already has the port open).
    pub fn power_on(&mut self, robots: &mut dyn Robots) {
        let banner = robots.power_on(self.channel.robot());
        let baud = robots.baud(self.channel.robot());
        let shaped = self.wire.shape(banner, baud);
        self.wire.deliver(&shaped);
    }
}
