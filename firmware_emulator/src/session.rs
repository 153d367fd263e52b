//! [`Session`]: the firmware with its clock, faults and truth log. Lines in, timed bytes out;
//! the transports (pty, TCP) only move bytes and honour the timing.

use std::time::Duration;

use khepera_protocol::LineError;

use crate::clock::{Clock, ClockMode};
use crate::error::Result;
use crate::faults::{FaultInjector, FaultSpec};
use crate::firmware::Firmware;
use crate::time::{SimTime, MS};
use crate::truth::TruthWriter;

/// Default firmware processing time per command (simulated; also used for pacing).
pub const DEFAULT_PROCESSING: SimTime = 2 * MS;

/// A session's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct SessionConfig {
    /// The line's baud rate (link time and pacing).
    pub baud: u32,
    /// The clock mode.
    pub clock: ClockMode,
    /// Firmware processing time per command, ns.
    pub processing: SimTime,
    /// Faults to inject, if any.
    pub faults: Option<FaultSpec>,
    /// Seed of the fault injector.
    pub fault_seed: u64,
}

impl Default for SessionConfig {
    fn default() -> Self {
        SessionConfig {
            baud: 9600,
            clock: ClockMode::Link,
            processing: DEFAULT_PROCESSING,
            faults: None,
            fault_seed: 0,
        }
    }
}

/// A reply ready to go out, with its timing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Outgoing {
    /// The bytes (possibly empty, possibly mangled by faults).
    pub bytes: Vec<u8>,
    /// The firmware's processing time before the first character leaves (waited when pacing).
    pub processing: Duration,
    /// Extra hold from a delay or stall fault (always waited).
    pub hold: Duration,
    /// The line speed the reply goes out at (one character is 11 bits at this rate).
    pub baud: u32,
}

/// The firmware plus clock, faults and truth.
#[derive(Debug)]
pub struct Session {
    firmware: Firmware,
    clock: Clock,
    baud: u32,
    faults: Option<FaultInjector>,
    truth: Option<TruthWriter>,
}

impl Session {
    /// A session around `firmware`.
    pub fn new(firmware: Firmware, config: &SessionConfig) -> Session {
        Session {
            firmware,
            clock: Clock::new(config.clock, config.processing),
            baud: config.baud,
            faults: config
                .faults
                .map(|spec| FaultInjector::new(spec, config.fault_seed)),
            truth: None,
        }
    }

    /// Logs the true pose at every command to `truth`.
    pub fn with_truth(mut self, truth: TruthWriter) -> Session {
        self.truth = Some(truth);
        self
    }

    /// The firmware.
    pub fn firmware(&self) -> &Firmware {
        &self.firmware
    }

    /// The current baud rate (changed by the `serial` tool).
    pub fn baud(&self) -> u32 {
        self.baud
    }

    /// The power-on banner.
    pub fn power_on(&mut self) -> Vec<u8> {
        self.firmware.banner()
    }

    /// Handles one decoded line (`Err` for an overlong or non-ASCII one).
    pub fn handle(&mut self, line: Result<&str, &LineError>) -> Result<Outgoing> {
        let chars = match line {
            Ok(l) => l.len() + 1,
            Err(LineError::TooLong { length, .. }) => length + 1,
            Err(LineError::NotAscii { offset, .. }) => offset + 2,
        };
        let t = self.clock.command(chars, self.baud);
        self.firmware.advance_to(t);
        let mut hold_ms = 0;
        let restart = self.faults.as_mut().is_some_and(FaultInjector::restart_now);
        let bytes = if restart {
            log::info!("fault: spontaneous restart");
            self.firmware.reset();
            self.firmware.banner()
        } else {
            self.firmware.handle_decoded(line)
        };
        if let Some(truth) = self.truth.as_mut() {
            truth.record(&self.firmware, line.unwrap_or("?"))?;
        }
        let bytes = match self.faults.as_mut() {
            Some(f) => {
                hold_ms += f.stall_ms() + f.delay_ms();
                f.mangle(&bytes)
            }
            None => bytes,
        };
        let hold = hold_ms * MS;
        self.clock.hold(hold);
        self.clock.reply(bytes.len(), self.baud);
        let baud = self.baud;
        if let Some(new) = self.firmware.take_baud_request() {
            log::info!("serial: line speed now {new} baud");
            self.baud = new;
        }
        Ok(Outgoing {
            bytes,
            processing: Duration::from_nanos(self.clock.processing()),
            hold: Duration::from_nanos(hold),
            baud,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::firmware::FirmwareConfig;
    use crate::world::World;

    fn session(faults: Option<&str>) -> Session {
        let fw = Firmware::new(World::load("empty").unwrap(), FirmwareConfig::default(), 1);
        let config = SessionConfig {
            faults: faults.map(|s| FaultSpec::parse(s).unwrap()),
            ..SessionConfig::default()
        };
        Session::new(fw, &config)
    }

    #[test]
    fn link_time_moves_the_robot() {
        let mut s = session(None);
        s.handle(Ok("D,10,10")).unwrap();
        for _ in 0..50 {
            s.handle(Ok("H")).unwrap();
        }
        // 51 exchanges of 11..13 characters at 9600 baud plus 2 ms processing each.
        let t = s.firmware().now();
        assert!(t > 700 * MS && t < 900 * MS, "{t}");
        // Facing +y at 80 mm/s, minus the motor lag (τ = 20 ms) and the last tick boundary.
        let dy = s.firmware().pose().y - World::load("empty").unwrap().start().y;
        let want = 80.0 * crate::time::seconds(t);
        assert!(dy < want && dy > want - 3.0, "{dy} vs {want}");
    }

    #[test]
    fn delay_and_stall_faults_hold_the_reply_and_the_link_clock() {
        let cases: &[(&str, u64)] = &[
            ("delay=1,delay_ms=50", 50),
            ("stall=70,stall_rate=1", 70),
            ("stall=70,stall_rate=1,delay=1,delay_ms=5", 75),
            ("delay=0", 0),
        ];
        for &(spec, ms) in cases {
            let mut s = session(Some(spec));
            let out = s.handle(Ok("H")).unwrap();
            assert_eq!(out.hold, Duration::from_millis(ms), "{spec}");
            assert_eq!(out.bytes, b"h,0,0\r\n", "{spec}");
            let t0 = s.firmware().now();
            s.handle(Ok("H")).unwrap();
            // The second command waits behind the first one's hold, in simulated time too.
            assert!(s.firmware().now() - t0 >= ms * MS, "{spec}");
        }
    }

    #[test]
    fn a_restart_fault_prints_the_banner_instead_of_the_reply() {
        let mut s = session(Some("restart=1"));
        let out = s.handle(Ok("B")).unwrap();
        assert!(String::from_utf8(out.bytes)
            .unwrap()
            .contains("Serial Communication Protocol"));
    }
}
