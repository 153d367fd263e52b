//! [`Schedule`]: in which order the robots' commands reach the one world, so that a link-clock
//! run with several clients replays bit for bit, whatever order their bytes arrive in.
//!
//! # The ordering rule
//!
//! Every robot's line has its own link clock (the link time of that line's exchanges only), so
//! each command has a simulated time that depends on its own line alone: its **stamp**
//! ([`Session::stamp`]). Commands are handed to the world in the order of `(stamp, robot
//! index)`: the earliest first, and of two commands with the same stamp, the lower robot's.
//! The world runs up to each command's stamp before the command is handled, all robots and
//! objects together in 10 ms ticks.
//!
//! To know that no earlier command is still on its way, a robot's command waits until every
//! other robot either has a command waiting (with a later stamp, or an equal stamp and a higher
//! index) or is **idle**. A robot is idle until a host opens its port, and once its line has
//! been quiet (no host opened it, nothing received, no command waiting, the last reply's last
//! character sent) for the quiet period (`khepera-emu --quiet-ms`, default 50 ms), as a port
//! without a client is: a client that has stopped talking, or one that drives several robots from one thread and is
//! waiting for another robot's reply, does not hold the world. An idle robot's next command is
//! stamped no earlier than the world's time (its clock catches up).
//!
//! So: clients that keep their robots busy (pipelined scripts, one thread per robot answering
//! at once) and clients that drive all robots from one thread replay exactly, provided each
//! sends its first command within the quiet period of opening its port (open all ports first);
//! a client that pauses longer than the quiet period in the middle of a run is treated as idle
//! there, which depends on wall time. With the wall clock there is nothing to order: commands are handled as
//! they arrive, at the wall time of their arrival.

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use khepera_protocol::LineError;

use crate::clock::ClockMode;
use crate::error::Result;
use crate::session::{line_chars, Outgoing, Session};

/// Default quiet period after which a robot's line counts as idle.
pub const DEFAULT_QUIET: Duration = Duration::from_millis(50);

/// The robots' waiting commands (their lengths, in arrival order) and idle flags.
#[derive(Debug, Clone, Default)]
pub struct Schedule {
    waiting: Vec<VecDeque<usize>>,
    idle: Vec<bool>,
}

impl Schedule {
    /// A schedule for `robots` robots, all idle.
    pub fn new(robots: usize) -> Schedule {
        Schedule {
            waiting: vec![VecDeque::new(); robots],
            idle: vec![true; robots],
        }
    }

    /// A command of `chars` characters (terminator included) has arrived for robot `k`: it
    /// waits its turn, and the robot is no longer idle.
    pub fn arrive(&mut self, k: usize, chars: usize) {
        self.waiting[k].push_back(chars);
        self.idle[k] = false;
    }

    /// Robot `k`'s first waiting command has been handled.
    pub fn handled(&mut self, k: usize) {
        self.waiting[k].pop_front();
    }

    /// A command of `chars` characters for robot `k` has been handled: the first waiting one of
    /// that length (two hosts on one robot's line may be served out of arrival order), else the
    /// first.
    pub fn handled_chars(&mut self, k: usize, chars: usize) {
        match self.waiting[k].iter().position(|&c| c == chars) {
            Some(i) => {
                self.waiting[k].remove(i);
            }
            None => self.handled(k),
        }
    }

    /// Marks robot `k` idle (no client, or a quiet line) or busy; a robot with commands
    /// waiting is never idle.
    pub fn set_idle(&mut self, k: usize, idle: bool) {
        self.idle[k] = idle && self.waiting[k].is_empty();
    }

    /// True when robot `k` is idle.
    pub fn is_idle(&self, k: usize) -> bool {
        self.idle[k]
    }

    /// Commands waiting for robot `k`.
    pub fn waiting(&self, k: usize) -> usize {
        self.waiting[k].len()
    }

    /// The robot whose first waiting command goes next by the ordering rule, if one may go now.
    pub fn turn(&self, session: &Session) -> Option<usize> {
        let heads: Vec<Option<u64>> = self
            .waiting
            .iter()
            .enumerate()
            .map(|(k, q)| q.front().map(|&chars| session.stamp(k, chars)))
            .collect();
        let (k, _) = heads
            .iter()
            .enumerate()
            .filter_map(|(k, s)| s.map(|s| (k, s)))
            .min_by_key(|&(k, s)| (s, k))?;
        let wall = matches!(session.clock_mode(), ClockMode::Wall { .. });
        let clear = wall || (0..heads.len()).all(|j| j == k || heads[j].is_some() || self.idle[j]);
        clear.then_some(k)
    }

    /// True when robot `k`'s first waiting command may be handled now. With the wall clock any
    /// robot may go at any time.
    pub fn may_go(&self, session: &Session, k: usize) -> bool {
        matches!(session.clock_mode(), ClockMode::Wall { .. }) || self.turn(session) == Some(k)
    }
}

/// A [`Session`] behind the ordering rule, with the quiet periods measured in wall time: what
/// the serve loop drives.
#[derive(Debug)]
pub struct Fleet {
    session: Session,
    schedule: Schedule,
    quiet: Duration,
    last: Vec<Option<Instant>>,
    held: Vec<bool>,
    progressed: bool,
}

impl Fleet {
    /// `session`'s robots, a line counting as idle after `quiet` without traffic (and before
    /// a host opens it).
    pub fn new(session: Session, quiet: Duration) -> Fleet {
        let n = session.robot_count();
        Fleet {
            session,
            schedule: Schedule::new(n),
            quiet,
            last: vec![None; n],
            held: vec![false; n],
            progressed: false,
        }
    }

    /// The session.
    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The session, to change it.
    pub fn session_mut(&mut self) -> &mut Session {
        &mut self.session
    }

    /// A line for robot `k` has arrived at `now` (it waits in the serve loop until
    /// [`Fleet::may_go`]).
    pub fn arrived(&mut self, k: usize, line: std::result::Result<&str, &LineError>, now: Instant) {
        self.schedule.arrive(k, line_chars(line));
        self.last[k] = Some(now);
    }

    /// True when robot `k`'s first waiting line may be handled at `now`.
    pub fn may_go(&mut self, k: usize, now: Instant) -> bool {
        self.progressed = false;
        for j in 0..self.last.len() {
            let quiet = self.last[j].is_none_or(|t| now.saturating_duration_since(t) >= self.quiet);
            self.schedule.set_idle(j, quiet);
        }
        let go = self.schedule.may_go(&self.session, k);
        self.held[k] = !go;
        go
    }

    /// Robot `k` handles its first waiting line at `now`.
    pub fn handle(
        &mut self,
        k: usize,
        line: std::result::Result<&str, &LineError>,
        now: Instant,
    ) -> Result<Outgoing> {
        let out = self.session.handle_robot(k, line)?;
        self.schedule.handled_chars(k, line_chars(line));
        self.last[k] = Some(self.last[k].map_or(now, |t| t.max(now)));
        self.held[k] = false;
        self.progressed = self.held.iter().any(|&h| h);
        Ok(out)
    }

    /// Robot `k`'s line is busy until `at` (a host opened its port, or its reply is still on
    /// its way until then): its quiet period starts no earlier.
    pub fn busy_until(&mut self, k: usize, at: Instant) {
        self.last[k] = Some(self.last[k].map_or(at, |t| t.max(at)));
    }

    /// When a command held back should be looked at again: at once when another robot's
    /// command was handled since, else when the first busy line goes quiet; `None` when nothing
    /// is held back.
    pub fn wake_at(&self) -> Option<Instant> {
        if !self.held.iter().any(|&h| h) {
            return None;
        }
        if self.progressed {
            return Some(Instant::now());
        }
        (0..self.last.len())
            .filter(|&j| self.schedule.waiting(j) == 0)
            .filter_map(|j| self.last[j].map(|t| t + self.quiet))
            .min()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::firmware::FirmwareConfig;
    use crate::scene::Scene;
    use crate::session::SessionConfig;
    use crate::world::test_world;

    /// Three robots side by side, 80 mm apart (10 mm between their bodies), facing +y.
    fn session() -> Session {
        let world = test_world(
            300,
            400,
            &[(200, 120, -90), (200, 200, -90), (200, 280, -90)],
        );
        let scene = Scene::new(world, FirmwareConfig::default(), 3, 4).unwrap();
        Session::with_scene(scene, &SessionConfig::default())
    }

    fn scripts() -> Vec<Vec<&'static str>> {
        vec![
            vec!["D,10,10", "N", "H", "N", "E", "N", "H"],
            vec!["D,-6,3", "H", "N", "N", "K", "N"],
            vec!["C,-500,800", "N", "N", "N", "H", "N", "N", "N"],
        ]
    }

    /// Feeds the scripts in the given arrival order (robot indices), all clients busy until
    /// their script ends; returns each robot's replies.
    fn run(arrival: &[usize]) -> Vec<Vec<u8>> {
        let mut s = session();
        let mut sched = Schedule::new(3);
        for k in 0..3 {
            sched.set_idle(k, false); // three clients, connected and busy from the start
        }
        let mut next = [0usize; 3];
        let mut queues = vec![std::collections::VecDeque::new(); 3];
        let mut replies = vec![Vec::new(); 3];
        let scripts = scripts();
        for &k in arrival {
            if let Some(line) = scripts[k].get(next[k]) {
                sched.arrive(k, line.len() + 1);
                queues[k].push_back(*line);
                next[k] += 1;
            }
            if next[k] == scripts[k].len() {
                sched.set_idle(k, true); // the client is done: it will go quiet
            }
            while let Some(r) = sched.turn(&s) {
                assert!(sched.may_go(&s, r));
                let line = queues[r].pop_front().unwrap();
                replies[r].extend(s.handle_robot(r, Ok(line)).unwrap().bytes);
                sched.handled(r);
                if next[r] == scripts[r].len() {
                    sched.set_idle(r, true);
                }
            }
        }
        assert!((0..3).all(|k| sched.waiting(k) == 0), "all handled");
        replies
    }

    #[test]
    fn any_arrival_order_gives_the_same_replies() {
        let lengths = scripts().iter().map(Vec::len).collect::<Vec<_>>();
        let round_robin: Vec<usize> = (0..8).flat_map(|_| 0..3).collect();
        let mut bursts = Vec::new();
        for k in [2, 0, 1] {
            bursts.extend(std::iter::repeat_n(k, lengths[k]));
        }
        let mut mixed = Vec::new();
        for i in 0..30usize {
            mixed.push((i * 7 + i / 3) % 3);
        }
        mixed.extend([0, 1, 2].iter().flat_map(|&k| std::iter::repeat_n(k, 8)));
        let reference = run(&round_robin);
        assert_eq!(run(&bursts), reference);
        assert_eq!(run(&mixed), reference);
        assert!(reference.iter().all(|r| !r.is_empty()));
        assert_ne!(
            arrival_order(&bursts),
            reference,
            "the rule is what makes them agree"
        );
    }

    /// The same scripts handled as they arrive, without the schedule.
    fn arrival_order(arrival: &[usize]) -> Vec<Vec<u8>> {
        let mut s = session();
        let mut next = [0usize; 3];
        let mut replies = vec![Vec::new(); 3];
        for &k in arrival {
            if let Some(line) = scripts()[k].get(next[k]) {
                replies[k].extend(s.handle_robot(k, Ok(line)).unwrap().bytes);
                next[k] += 1;
            }
        }
        replies
    }

    #[test]
    fn a_fleet_holds_a_command_until_the_other_line_goes_quiet() {
        let t0 = Instant::now();
        let quiet = Duration::from_millis(50);
        let mut f = Fleet::new(session(), quiet);
        f.arrived(1, Ok("H"), t0); // robot 2 talks, then its client thinks
        assert!(f.may_go(1, t0));
        f.handle(1, Ok("H"), t0).unwrap();
        f.arrived(0, Ok("N"), t0);
        let later = t0 + Duration::from_millis(10);
        assert!(
            !f.may_go(0, later),
            "robot 2 may still send an earlier command"
        );
        assert_eq!(f.wake_at(), Some(t0 + quiet));
        assert!(f.may_go(0, t0 + quiet), "robot 2's line went quiet");
        assert_eq!(f.wake_at(), None, "nothing held back");
        assert_eq!(f.handle(0, Ok("N"), t0 + quiet).unwrap().bytes[..2], *b"n,");
    }

    #[test]
    fn a_robot_with_a_busy_client_holds_the_others_until_it_is_idle() {
        let s = session();
        let mut sched = Schedule::new(3);
        sched.arrive(0, 2);
        sched.set_idle(1, false);
        assert!(
            !sched.may_go(&s, 0),
            "robot 2 may still send an earlier command"
        );
        sched.set_idle(1, true);
        assert!(sched.may_go(&s, 0));
        assert!(!sched.is_idle(0) && sched.waiting(0) == 1);
    }
}
