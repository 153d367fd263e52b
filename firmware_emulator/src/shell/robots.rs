//! [`Robots`]: what the serve loop serves, one firmware per link. A [`Session`] holds every
//! robot of one world, link `i` driving robot `i`.

use khepera_protocol::LineError;

use crate::error::Result;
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
