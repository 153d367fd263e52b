//! [`Session`]: the robots of a [`Scene`] with their links' clocks and faults, and the truth
//! log. Lines in (for one robot), timed bytes out; the transports (pty, TCP) only move bytes
//! and honour the timing.
//!
//! Each robot has its own line: its own baud rate, faults and, with the link clock, its own
//! link time (the exchanges on that line only). The scene is one world: a command for robot k
//! is handled once the scene has run up to the command's time, `max(link time of k, scene
//! time)`. In which order to hand the robots' commands over so that a run replays is the
//! caller's concern: [`crate::schedule`].

use std::time::Duration;

use khepera_protocol::LineError;

use crate::clock::{Clock, ClockMode};
use crate::error::Result;
use crate::faults::{FaultInjector, FaultSpec};
use crate::firmware::Firmware;
use crate::scene::{robot_seed, Scene};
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

/// The characters a decoded line took on the wire, terminator included.
pub fn line_chars(line: Result<&str, &LineError>) -> usize {
    match line {
        Ok(l) => l.len() + 1,
        Err(LineError::TooLong { length, .. }) => length + 1,
        Err(LineError::NotAscii { offset, .. }) => offset + 2,
    }
}

/// One robot's line: its clock, speed and faults.
#[derive(Debug)]
struct Line {
    clock: Clock,
    baud: u32,
    faults: Option<FaultInjector>,
}

/// The scene's robots plus their lines' clocks and faults, and the truth log.
#[derive(Debug)]
pub struct Session {
    scene: Scene,
    lines: Vec<Line>,
    truth: Option<TruthWriter>,
}

impl Session {
    /// A session around one robot's `firmware` (its world's objects movable).
    pub fn new(firmware: Firmware, config: &SessionConfig) -> Session {
        Session::with_scene(Scene::single(firmware), config)
    }

    /// A session around every robot of `scene`; robot k's faults are seeded
    /// [`robot_seed`]`(config.fault_seed, k)`.
    pub fn with_scene(scene: Scene, config: &SessionConfig) -> Session {
        let lines = (0..scene.robot_count())
            .map(|k| Line {
                clock: Clock::new(config.clock, config.processing),
                baud: config.baud,
                faults: config
                    .faults
                    .map(|spec| FaultInjector::new(spec, robot_seed(config.fault_seed, k))),
            })
            .collect();
        Session {
            scene,
            lines,
            truth: None,
        }
    }

    /// Logs the true poses at every command to `truth`.
    pub fn with_truth(mut self, truth: TruthWriter) -> Session {
        self.truth = Some(truth);
        self
    }

    /// The scene.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Robot 1's firmware.
    pub fn firmware(&self) -> &Firmware {
        self.scene.firmware(0)
    }

    /// How simulated time advances.
    pub fn clock_mode(&self) -> ClockMode {
        self.lines[0].clock.mode()
    }

    /// The number of robots (one line each).
    pub fn robot_count(&self) -> usize {
        self.lines.len()
    }

    /// Robot 1's baud rate (changed by the `serial` tool).
    pub fn baud(&self) -> u32 {
        self.robot_baud(0)
    }

    /// Robot `k`'s baud rate.
    pub fn robot_baud(&self, k: usize) -> u32 {
        self.lines[k].baud
    }

    /// Robot 1's power-on banner.
    pub fn power_on(&mut self) -> Vec<u8> {
        self.power_on_robot(0)
    }

    /// Robot `k`'s power-on banner.
    pub fn power_on_robot(&mut self, k: usize) -> Vec<u8> {
        self.scene.firmware(k).banner()
    }

    /// The simulated time at which robot `k` would handle a command of `chars` characters
    /// arriving now (what [`crate::schedule`] orders by).
    pub fn stamp(&self, k: usize, chars: usize) -> SimTime {
        let line = &self.lines[k];
        line.clock
            .peek_command(chars, line.baud)
            .max(self.scene.now())
    }

    /// Handles one decoded line on robot 1 (`Err` for an overlong or non-ASCII one).
    pub fn handle(&mut self, line: Result<&str, &LineError>) -> Result<Outgoing> {
        self.handle_robot(0, line)
    }

    /// Handles one decoded line on robot `k` (0-based).
    pub fn handle_robot(&mut self, k: usize, line: Result<&str, &LineError>) -> Result<Outgoing> {
        let chars = line_chars(line);
        let link = &mut self.lines[k];
        let t = link.clock.command(chars, link.baud).max(self.scene.now());
        link.clock.catch_up(t);
        self.scene.advance_to(t);
        let mut hold_ms = 0;
        let restart = link.faults.as_mut().is_some_and(FaultInjector::restart_now);
        let bytes = if restart {
            log::info!("fault: spontaneous restart of robot {}", k + 1);
            self.scene.reset(k);
            self.scene.firmware(k).banner()
        } else {
            self.scene.handle_decoded(k, line)
        };
        if let Some(truth) = self.truth.as_mut() {
            truth.record(&self.scene, k, line.unwrap_or("?"))?;
        }
        let bytes = match link.faults.as_mut() {
            Some(f) => {
                hold_ms += f.stall_ms() + f.delay_ms();
                f.mangle(&bytes)
            }
            None => bytes,
        };
        let hold = hold_ms * MS;
        link.clock.hold(hold);
        link.clock.reply(bytes.len(), link.baud);
        let baud = link.baud;
        if let Some(new) = self.scene.take_baud_request(k) {
            log::info!("serial: robot {} line speed now {new} baud", k + 1);
            link.baud = new;
        }
        Ok(Outgoing {
            bytes,
            processing: Duration::from_nanos(link.clock.processing()),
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
    fn with_the_wall_clock_one_robot_s_command_moves_the_world_for_all() {
        let scene = Scene::new(
            World::load("empty").unwrap(),
            FirmwareConfig::default(),
            2,
            3,
        )
        .unwrap();
        let config = SessionConfig {
            clock: ClockMode::Wall { scale: 10.0 },
            ..SessionConfig::default()
        };
        let mut s = Session::with_scene(scene, &config);
        let start = s.scene().firmware(1).pose();
        s.handle_robot(1, Ok("D,-10,-10")).unwrap(); // robot 2 backs away from the top wall
        std::thread::sleep(Duration::from_millis(100)); // a simulated second at 10 ×
        s.handle_robot(0, Ok("H")).unwrap(); // robot 1 talks; robot 2 has driven on
        let p = s.scene().firmware(1).pose();
        let moved = (p.x - start.x).hypot(p.y - start.y);
        assert!(s.scene().now() >= 1_000_000_000, "{}", s.scene().now());
        assert!(moved > 75.0, "robot 2 moved {moved} mm"); // 80 mm/s
        assert_eq!(s.handle_robot(1, Ok("E")).unwrap().bytes, b"e,-10,-10\r\n");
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
