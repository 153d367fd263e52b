//! [`Robots`]: what the serve loop serves, one firmware per link. A [`Session`] is one robot;
//! a world with several robots implements the trait once, link `i` driving robot `i`.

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
        1
    }

    fn power_on(&mut self, _: usize) -> Vec<u8> {
        Session::power_on(self)
    }

    fn handle(&mut self, _: usize, line: Result<&str, &LineError>) -> Result<Outgoing> {
        Session::handle(self, line)
    }

    fn baud(&self, _: usize) -> u32 {
        Session::baud(self)
    }
}

impl Robots for Vec<Session> {
    fn count(&self) -> usize {
        self.len()
    }

    fn power_on(&mut self, robot: usize) -> Vec<u8> {
        self[robot].power_on()
    }

    fn handle(&mut self, robot: usize, line: Result<&str, &LineError>) -> Result<Outgoing> {
        self[robot].handle(line)
    }

    fn baud(&self, robot: usize) -> u32 {
        self[robot].baud()
    }
}
