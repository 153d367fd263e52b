//! [`Channel`]: one host's side of a robot's serial line, as a UART would time it. Characters
//! the host sends arrive one character time (11 bits at the robot's baud) apart; the firmware
//! handles one command at a time, once its line has arrived and the previous reply has left;
//! the reply's first character reaches the host after the processing time (plus any fault
//! hold) and one character time, each next one a character time later (spec 7, "Link timing").
//! Without pacing only the fault hold is waited. Nothing here sleeps: the serve loop asks
//! [`Channel::next_due`] and calls [`Channel::step`] when that time has come.
//!
//! Every decoded line is announced to the robots ([`Robots::arrived`]) and handed over only when
//! [`Robots::may_go`] says its turn has come (several robots in one world, [`crate::schedule`]);
//! a line held back makes the channel wait for the next step instead of being due, and its
//! reply is timed from when it was handled.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use khepera_protocol::{LineDecoder, LineError};

use super::robots::Robots;
use crate::error::Result;
use crate::time::link_time;

/// Where a channel's reply bytes go.
pub trait Wire {
    /// The reply as the host receives it (garbled when the host's speed is not `baud`).
    fn shape(&mut self, reply: Vec<u8>, baud: u32) -> Vec<u8>;
    /// Hands bytes to the host (or drops them: a port nobody has open).
    fn deliver(&mut self, bytes: &[u8]);
}

/// A command line that has arrived, waiting for the firmware.
#[derive(Debug)]
struct Pending {
    line: Result<String, LineError>,
    at: Instant,
    announced: bool,
}

/// One host's line to robot `robot`.
#[derive(Debug)]
pub struct Channel {
    robot: usize,
    pacing: bool,
    decoder: LineDecoder,
    pending: VecDeque<Pending>,
    out: VecDeque<u8>,
    next_byte: Option<Instant>,
    byte_time: Duration,
    rx_free: Instant,
    tx_free: Instant,
    held: bool,
}

fn char_time(baud: u32) -> Duration {
    Duration::from_nanos(link_time(1, baud))
}

impl Channel {
    /// A quiet line to robot `robot`; `pacing` times it at the baud rate.
    pub fn new(robot: usize, pacing: bool, now: Instant) -> Channel {
        Channel {
            robot,
            pacing,
            decoder: LineDecoder::default(),
            pending: VecDeque::new(),
            out: VecDeque::new(),
            next_byte: None,
            byte_time: Duration::ZERO,
            rx_free: now,
            tx_free: now,
            held: false,
        }
    }

    /// The robot this channel talks to.
    pub fn robot(&self) -> usize {
        self.robot
    }

    /// Bytes from the host, read at `now`, arriving at the robot's `baud`.
    pub fn receive(&mut self, bytes: &[u8], baud: u32, now: Instant) {
        let step = if self.pacing {
            char_time(baud)
        } else {
            Duration::ZERO
        };
        let mut start = 0;
        for (i, &b) in bytes.iter().enumerate() {
            self.rx_free = self.rx_free.max(now) + step;
            if b == b'\r' || b == b'\n' {
                self.decoder.push(&bytes[start..=i]);
                start = i + 1;
                self.collect();
            }
        }
        self.decoder.push(&bytes[start..]);
        self.collect();
    }

    fn collect(&mut self) {
        while let Some(line) = self.decoder.next_line() {
            self.pending.push_back(Pending {
                line,
                at: self.rx_free,
                announced: false,
            });
        }
    }

    /// When [`Channel::step`] next has something to do, if ever (a line held back waits for the
    /// robots' [`Robots::wake_at`]).
    pub fn next_due(&self) -> Option<Instant> {
        self.next_byte.or_else(|| {
            let p = self.pending.front().filter(|_| !self.held)?;
            Some(p.at.max(self.tx_free))
        })
    }

    /// Tells the robots about the lines decoded since the last call.
    fn announce(&mut self, robots: &mut dyn Robots, now: Instant) {
        for p in self.pending.iter_mut().filter(|p| !p.announced) {
            robots.arrived(self.robot, p.line.as_deref(), now);
            p.announced = true;
        }
    }

    /// Does everything due by `now`: hands the firmware the commands whose turn has come and
    /// delivers the reply bytes whose time has come.
    pub fn step(
        &mut self,
        now: Instant,
        robots: &mut dyn Robots,
        wire: &mut dyn Wire,
    ) -> Result<()> {
        self.announce(robots, now);
        let was_held = std::mem::take(&mut self.held);
        loop {
            if let Some(at) = self.next_byte {
                if at > now {
                    return Ok(());
                }
                let due = if self.byte_time.is_zero() {
                    self.out.len()
                } else {
                    let late = (now - at).as_nanos() / self.byte_time.as_nanos();
                    (late as usize).saturating_add(1).min(self.out.len())
                };
                let chunk: Vec<u8> = self.out.drain(..due).collect();
                wire.deliver(&chunk);
                let last = at + self.byte_time * (due.max(1) as u32 - 1);
                if self.out.is_empty() {
                    self.next_byte = None;
                    self.tx_free = last;
                } else {
                    self.next_byte = Some(last + self.byte_time);
                }
                continue;
            }
            let Some(ready) = self.next_due() else {
                return Ok(());
            };
            if ready > now {
                return Ok(());
            }
            if !robots.may_go(self.robot, now) {
                self.held = true;
                return Ok(());
            }
            // A line that waited its turn is handled now, not when it arrived.
            let ready = if was_held { now } else { ready };
            let Some(p) = self.pending.pop_front() else {
                return Ok(());
            };
            let out = robots.handle(self.robot, p.line.as_deref())?;
            let step = if self.pacing {
                char_time(out.baud)
            } else {
                Duration::ZERO
            };
            let mut base = ready + out.hold;
            if self.pacing {
                base += out.processing;
            }
            let chars = out.bytes.len() as u32;
            let shaped = if chars == 0 {
                Vec::new()
            } else {
                wire.shape(out.bytes, out.baud)
            };
            robots.reply_ends(self.robot, base + step * chars);
            if shaped.is_empty() {
                self.tx_free = base + step * chars;
                continue;
            }
            self.byte_time = step * chars / shaped.len() as u32;
            self.out.extend(shaped);
            self.next_byte = Some(base + self.byte_time);
        }
    }

    /// The host went away or a new one came: its partial line and the reply still streaming
    /// are dropped. Commands that had arrived are still executed (the robot received them),
    /// their replies lost.
    pub fn hang_up(&mut self, robots: &mut dyn Robots) -> Result<()> {
        self.announce(robots, Instant::now());
        self.held = false;
        while let Some(p) = self.pending.pop_front() {
            robots.handle(self.robot, p.line.as_deref())?;
        }
        self.decoder.clear();
        self.out.clear();
        self.next_byte = None;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::firmware::{Firmware, FirmwareConfig};
    use crate::schedule::Fleet;
    use crate::session::{Session, SessionConfig};
    use crate::world::World;

    /// Records what arrives and when.
    #[derive(Default)]
    struct Recorder {
        got: Vec<(Instant, u8)>,
        at: Option<Instant>,
    }

    impl Wire for Recorder {
        fn shape(&mut self, reply: Vec<u8>, _: u32) -> Vec<u8> {
            reply
        }
        fn deliver(&mut self, bytes: &[u8]) {
            let at = self.at.expect("time set");
            self.got.extend(bytes.iter().map(|&b| (at, b)));
        }
    }

    fn session() -> Session {
        let fw = Firmware::new(World::load("empty").unwrap(), FirmwareConfig::default(), 1);
        Session::new(fw, &SessionConfig::default())
    }

    /// Steps the channel at every due time until it is idle; the recorded bytes.
    fn run(ch: &mut Channel, s: &mut Session) -> Vec<(Instant, u8)> {
        let mut rec = Recorder::default();
        while let Some(t) = ch.next_due() {
            rec.at = Some(t);
            ch.step(t, s, &mut rec).unwrap();
        }
        rec.got
    }

    /// A fresh session and channel at `t0` fed `bytes`, run until idle.
    struct Exchange {
        t0: Instant,
        session: Session,
        channel: Channel,
        got: Vec<(Instant, u8)>,
    }

    fn exchange(pacing: bool, bytes: &[u8]) -> Exchange {
        let t0 = Instant::now();
        let mut session = session();
        let mut channel = Channel::new(0, pacing, t0);
        channel.receive(bytes, 9600, t0);
        let got = run(&mut channel, &mut session);
        Exchange {
            t0,
            session,
            channel,
            got,
        }
    }

    #[test]
    fn paced_replies_stream_a_character_time_apart_after_the_processing_time() {
        let Exchange { t0, got, .. } = exchange(true, b"B\nH\n");
        let text: Vec<u8> = got.iter().map(|g| g.1).collect();
        assert_eq!(text, b"b,6.01,6.00\r\nh,0,0\r\n");
        let c = char_time(9600);
        let processing = Duration::from_millis(2);
        // B and LF arrive two character times after t0; processing; one character time.
        assert_eq!(got[0].0 - t0, 2 * c + processing + c);
        for w in got[..13].windows(2) {
            assert_eq!(w[1].0 - w[0].0, c);
        }
        // H waits for B's reply to finish, then its own processing.
        assert_eq!(got[13].0 - got[12].0, processing + c);
    }

    #[test]
    fn without_pacing_replies_leave_at_once_and_a_late_step_catches_up() {
        let Exchange {
            t0,
            session: mut s,
            got,
            ..
        } = exchange(false, b"N\n");
        assert!(got.iter().all(|g| g.0 == t0));
        let mut paced = Channel::new(0, true, t0);
        paced.receive(b"H\n", 9600, t0);
        let mut rec = Recorder::default();
        let late = t0 + Duration::from_secs(1);
        rec.at = Some(late);
        paced.step(late, &mut s, &mut rec).unwrap();
        assert_eq!(rec.got.len(), 7, "every byte due by then goes out");
        assert_eq!(paced.next_due(), None);
    }

    #[test]
    fn hang_up_executes_what_arrived_and_drops_the_rest() {
        let Exchange {
            t0,
            session: mut s,
            channel: mut ch,
            ..
        } = exchange(true, b"");
        ch.receive(b"G,5,5\nH\nD,1", 9600, t0);
        ch.hang_up(&mut s).unwrap();
        assert_eq!(ch.next_due(), None);
        ch.receive(b"H\n", 9600, t0);
        let text: Vec<u8> = run(&mut ch, &mut s).iter().map(|g| g.1).collect();
        assert_eq!(text, b"h,5,5\r\n");
    }

    #[test]
    fn a_line_held_back_for_its_turn_is_not_due_and_goes_once_the_other_line_is_quiet() {
        let scene = crate::scene::Scene::new(
            World::load("empty").unwrap(),
            FirmwareConfig::default(),
            2,
            1,
        )
        .unwrap();
        let quiet = Duration::from_millis(50);
        let mut fleet = Fleet::new(Session::with_scene(scene, &SessionConfig::default()), quiet);
        let t0 = Instant::now();
        Robots::opened(&mut fleet, 1, t0); // robot 2's host may send an earlier command
        let mut ch = Channel::new(0, false, t0);
        ch.receive(b"H\n", 9600, t0);
        let mut rec = Recorder {
            at: Some(t0),
            ..Recorder::default()
        };
        ch.step(t0, &mut fleet, &mut rec).unwrap();
        assert!(rec.got.is_empty(), "held back");
        assert_eq!(ch.next_due(), None, "not due: the loop waits for wake_at");
        assert_eq!(Robots::wake_at(&fleet), Some(t0 + quiet));
        let later = t0 + quiet;
        rec.at = Some(later);
        ch.step(later, &mut fleet, &mut rec).unwrap();
        let text: Vec<u8> = rec.got.iter().map(|g| g.1).collect();
        assert_eq!(text, b"h,0,0\r\n");
        assert!(rec.got.iter().all(|g| g.0 == later), "timed from its turn");
    }
}
