//! The clock: how simulated time advances between commands.
//!
//! * [`ClockMode::Link`]: deterministic. Time advances only by the link time of each exchange
//!   (11 bits a character at the baud rate, command and reply) plus a fixed processing time per
//!   command, as KiKS did (spec 6.7). A run with the same seed and the same bytes replays bit
//!   for bit, whatever the host's speed.
//! * [`ClockMode::Wall`]: real time since start, times a scale factor.

use std::time::Instant;

use crate::time::{link_time, SimTime};

/// How simulated time advances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockMode {
    /// Link time plus processing time only (deterministic).
    Link,
    /// Wall-clock time since start, multiplied by `scale` (> 0).
    Wall {
        /// Simulated seconds per real second.
        scale: f64,
    },
}

/// The simulated clock.
#[derive(Debug, Clone)]
pub struct Clock {
    mode: ClockMode,
    origin: Instant,
    link: SimTime,
    processing: SimTime,
    last: SimTime,
}

impl Clock {
    /// A clock in `mode`, with `processing` ns of firmware time per command.
    pub fn new(mode: ClockMode, processing: SimTime) -> Clock {
        Clock {
            mode,
            origin: Instant::now(),
            link: 0,
            processing,
            last: 0,
        }
    }

    /// The mode.
    pub fn mode(&self) -> ClockMode {
        self.mode
    }

    /// The processing time per command.
    pub fn processing(&self) -> SimTime {
        self.processing
    }

    fn now(&mut self) -> SimTime {
        let t = match self.mode {
            ClockMode::Link => self.link,
            ClockMode::Wall { scale } => {
                (self.origin.elapsed().as_secs_f64() * scale.max(0.0) * 1e9) as SimTime
            }
        };
        self.last = self.last.max(t);
        self.last
    }

    /// A command of `chars` characters (terminator included) has arrived at `baud`: the time at
    /// which the firmware handles it.
    pub fn command(&mut self, chars: usize, baud: u32) -> SimTime {
        if self.mode == ClockMode::Link {
            self.link += link_time(chars, baud) + self.processing;
        }
        self.now()
    }

    /// The time [`Clock::command`] would return for a command of `chars` characters at `baud`,
    /// without taking it.
    pub fn peek_command(&self, chars: usize, baud: u32) -> SimTime {
        match self.mode {
            ClockMode::Link => {
                (self.link + link_time(chars, baud) + self.processing).max(self.last)
            }
            ClockMode::Wall { .. } => self.last,
        }
    }

    /// The world is already at `t`: a link clock behind it jumps there (its line was idle).
    pub fn catch_up(&mut self, t: SimTime) {
        if self.mode == ClockMode::Link {
            self.link = self.link.max(t);
        }
        self.last = self.last.max(t);
    }

    /// The reply of `chars` characters has been sent at `baud`.
    pub fn reply(&mut self, chars: usize, baud: u32) {
        if self.mode == ClockMode::Link {
            self.link += link_time(chars, baud);
        }
    }

    /// The firmware was busy for `ns` (a stall or delay fault).
    pub fn hold(&mut self, ns: SimTime) {
        if self.mode == ClockMode::Link {
            self.link += ns;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn link_clock_counts_characters_and_processing() {
        let mut c = Clock::new(ClockMode::Link, 1_000_000);
        assert_eq!(c.command(2, 9600), link_time(2, 9600) + 1_000_000);
        c.reply(7, 9600);
        c.hold(5);
        assert_eq!(
            c.command(2, 9600),
            2 * link_time(2, 9600) + link_time(7, 9600) + 2_000_000 + 5
        );
    }
}
