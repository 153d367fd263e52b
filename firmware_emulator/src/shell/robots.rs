//! [`Robots`]: what the serve loop serves, one firmware per link. A [`Session`] holds every
//! robot of one world, link `i` driving robot `i`, and handles commands as they come; a
//! [`Fleet`] hands them to the world in the order of [`crate::schedule`]'s rule, holding a
//! command back until its turn.

use std::time::Instant;

use khepera_protocol::LineError;

use crate::error::Result;
use crate::schedule::Fleet;
use crate::session::{Outgoing, Session};

/// The robots behind the links of one serve loop (robot `i` answers on link `i`).
pub trait Robots {
    /// How many robots (and links) there are.
    fn count(&self) -> usize;
    /// Robot `robot`'s power-on banner.
    fn power_on(&mut self, robot: usize) -> Vec<u8>;
    /// Robot `robot` handles one decoded line.
    fn handle(&mut self, robot: usize, line: Result<&str, &LineError>) -> Result<Outgoing>;
    /// Robot `robot`'s line speed now.
    fn baud(&self, robot: usize) -> u32;
    /// A host opened robot `robot`'s port (or connected to it) at `now`.
    fn opened(&mut self, _robot: usize, _now: Instant) {}
    /// A line for robot `robot` has been decoded at `now`; it will be handled later.
    fn arrived(&mut self, _robot: usize, _line: Result<&str, &LineError>, _now: Instant) {}
    /// True when robot `robot`'s first line that [`Robots::arrived`] may be handled at `now`.
    fn may_go(&mut self, _robot: usize, _now: Instant) -> bool {
        true
    }
    /// The last character of robot `robot`'s reply leaves at `at`.
    fn reply_ends(&mut self, _robot: usize, _at: Instant) {}
    /// When a line held back by [`Robots::may_go`] should be looked at again.
    fn wake_at(&self) -> Option<Instant> {
        None
    }
}

impl Robots for Session {
    fn count(&self) -> usize {
        self.robot_count()
    }

    fn power_on(&mut self, robot: usize) -> Vec<u8> {
        self.power_on_robot(robot)
    }

    fn handle(&mut self, robot: usize, line: Result<&str, &LineError>) -> Result<Outgoing> {
        self.handle_robot(robot, line)
    }

    fn baud(&self, robot: usize) -> u32 {
        self.robot_baud(robot)
    }
}

impl Robots for Fleet {
    fn count(&self) -> usize {
        self.session().robot_count()
    }

    fn power_on(&mut self, robot: usize) -> Vec<u8> {
        self.session_mut().power_on_robot(robot)
    }

    fn handle(&mut self, robot: usize, line: Result<&str, &LineError>) -> Result<Outgoing> {
        Fleet::handle(self, robot, line, Instant::now())
    }

    fn baud(&self, robot: usize) -> u32 {
        self.session().robot_baud(robot)
    }

    fn opened(&mut self, robot: usize, now: Instant) {
        Fleet::busy_until(self, robot, now);
    }

    fn arrived(&mut self, robot: usize, line: Result<&str, &LineError>, now: Instant) {
        Fleet::arrived(self, robot, line, now);
    }

    fn may_go(&mut self, robot: usize, now: Instant) -> bool {
        Fleet::may_go(self, robot, now)
    }

    fn reply_ends(&mut self, robot: usize, at: Instant) {
        Fleet::busy_until(self, robot, at);
    }

    fn wake_at(&self) -> Option<Instant> {
        Fleet::wake_at(self)
    }
}
