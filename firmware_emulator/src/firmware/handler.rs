//! Command in, reply out: the protocol semantics of every command (spec 2 and 7).

use khepera_protocol::command::{MAX_POSITION_TARGET, MAX_PWM, MAX_SPEED};
use khepera_protocol::{
    AckKind, Command, LedAction, LineError, Response, Tool, WheelProfile, WheelStatus,
};

use super::analog::{self, AnalogInputs};
use super::{text, Firmware, SENSOR_SLOT};
use crate::robot::Drive;

/// The reply to a turret order: no turret is fitted.
pub const NO_TURRET: &str = "Turret order not supported";

fn encode(r: Response) -> Vec<u8> {
    r.encode()
        .unwrap_or_else(|_| b"z,Protocol error\r\n".to_vec())
}

fn clamp_profile(p: WheelProfile) -> WheelProfile {
    WheelProfile {
        max_speed: p.max_speed.clamp(0, MAX_SPEED),
        acceleration: p.acceleration.clamp(1, 255),
    }
}

impl Firmware {
    /// Handles one line as the decoder delivered it: a bad (overlong or non-ASCII) line is an
    /// unknown command.
    pub fn handle_decoded(&mut self, line: Result<&str, &LineError>) -> Vec<u8> {
        match line {
            Ok(l) => self.handle_line(l),
            Err(_) => encode(Response::CommandNotFound),
        }
    }

    /// Handles one command line (without terminator) at the current simulated time; returns the
    /// reply bytes (CR LF terminated; empty for an empty line or `serial`, several lines for
    /// `help`, `list` and the banner after `restart`).
    pub fn handle_line(&mut self, line: &str) -> Vec<u8> {
        if line.is_empty() {
            return Vec::new();
        }
        match Command::parse(line) {
            Ok(command) => self.execute(command),
            Err(e) if e.is_unknown() => encode(Response::CommandNotFound),
            Err(_) => encode(Response::protocol_error()),
        }
    }

    fn ack(kind: AckKind) -> Vec<u8> {
        encode(Response::Ack(kind))
    }

    fn execute(&mut self, command: Command) -> Vec<u8> {
        let target_limit = MAX_POSITION_TARGET;
        match command {
            Command::SetSpeedPid { kp, ki, kd } => {
                self.gains.speed = [kp, ki, kd];
                Self::ack(AckKind::SpeedPid)
            }
            Command::ReadVersion => encode(Response::Version {
                bios: self.config.bios,
                protocol: self.config.protocol,
            }),
            Command::SetPositionTarget { left, right } => {
                let targets = [left, right].map(|t| t.clamp(-target_limit, target_limit));
                for (w, t) in self.robot.wheels.iter_mut().zip(targets) {
                    w.set_target(t);
                }
                Self::ack(AckKind::PositionTarget)
            }
            Command::SetSpeed { left, right } => {
                for (w, s) in self.robot.wheels.iter_mut().zip([left, right]) {
                    w.drive = Drive::Speed {
                        target: f64::from(s.clamp(-MAX_SPEED, MAX_SPEED)),
                    };
                }
                Self::ack(AckKind::Speed)
            }
            Command::ReadSpeed => {
                let [l, r] = self.robot.wheels.map(|w| w.measured.round() as i32);
                encode(Response::Speed { left: l, right: r })
            }
            Command::SetPositionPid { kp, ki, kd } => {
                self.gains.position = [kp, ki, kd];
                Self::ack(AckKind::PositionPid)
            }
            Command::SetPositionCounters { left, right } => {
                self.robot.wheels[0].set_counter(left);
                self.robot.wheels[1].set_counter(right);
                Self::ack(AckKind::PositionCounters)
            }
            Command::ReadPosition => {
                let [left, right] = self.counters();
                encode(Response::Position { left, right })
            }
            Command::ReadAnalog { channel } => {
                let sensor = ((self.now / SENSOR_SLOT) % 8) as usize;
                let inputs = AnalogInputs {
                    reflected: self.proximity[sensor],
                    ambient: self.ambient[sensor],
                    wheel_speeds: self.robot.wheels.map(|w| w.measured),
                    leds_on: self.leds.iter().filter(|l| **l).count(),
                };
                encode(Response::Analog(analog::read(channel, &inputs)))
            }
            Command::SetProfile(profile) => {
                let (l, r) = profile.wheels();
                self.robot.wheels[0].profile = clamp_profile(l);
                self.robot.wheels[1].profile = clamp_profile(r);
                Self::ack(AckKind::Profile)
            }
            Command::ReadMotionStatus => {
                let [left, right] = self.robot.wheels.map(|w| WheelStatus {
                    on_target: w.on_target(),
                    mode: w.mode(),
                    error: w.error(),
                });
                encode(Response::MotionStatus { left, right })
            }
            Command::Led { led, action } => {
                let Some(state) = self.leds.get_mut(usize::from(led)) else {
                    return encode(Response::protocol_error());
                };
                *state = match action {
                    LedAction::Off => false,
                    LedAction::On => true,
                    LedAction::Toggle => !*state,
                };
                Self::ack(AckKind::Led)
            }
            Command::ReadProximity => encode(Response::Proximity(self.proximity)),
            Command::ReadAmbient => encode(Response::Ambient(self.ambient)),
            Command::SetPwm { left, right } => {
                for (w, p) in self.robot.wheels.iter_mut().zip([left, right]) {
                    w.drive = Drive::Pwm {
                        pwm: f64::from(p.clamp(-MAX_PWM, MAX_PWM)),
                    };
                }
                Self::ack(AckKind::Pwm)
            }
            Command::ReadBus { address } => match self.bus.get(usize::from(address)) {
                Some(&b) => encode(Response::BusByte(b)),
                None => encode(Response::protocol_error()),
            },
            Command::WriteBus { data, address } => match self.bus.get_mut(usize::from(address)) {
                Some(b) => {
                    *b = data;
                    Self::ack(AckKind::BusWrite)
                }
                None => encode(Response::protocol_error()),
            },
            Command::Turret { .. } => encode(Response::Error(NO_TURRET.into())),
            Command::Tool(Tool::Restart) => {
                self.reset();
                self.banner()
            }
            Command::Tool(Tool::Help(module)) => text::help(module.as_deref()).into_bytes(),
            Command::Tool(Tool::List) => text::list().into_bytes(),
            Command::Tool(Tool::KTeam) => text::k_team().into_bytes(),
            Command::Tool(Tool::Net) => text::net().into_bytes(),
            Command::Tool(Tool::Memory) => text::memory().into_bytes(),
            Command::Tool(Tool::Process) => text::process().into_bytes(),
            Command::Tool(Tool::Serial(baud)) => {
                self.baud_request = Some(baud);
                Vec::new()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::firmware::{Firmware, FirmwareConfig};
    use crate::time::MS;
    use crate::world::World;

    fn fw() -> Firmware {
        Firmware::new(World::load("empty").unwrap(), FirmwareConfig::default(), 42)
    }

    #[test]
    fn replies_to_every_command_and_error() {
        let cases: &[(&str, &str)] = &[
            ("A,3800,800,100", "a\r\n"),
            ("B", "b,6.01,6.00\r\n"),
            ("C,0,0", "c\r\n"),
            ("D,0,0", "d\r\n"),
            ("D,500,-500", "d\r\n"),
            ("E", "e,0,0\r\n"),
            ("F,3000,20,4000", "f\r\n"),
            ("G,12,-34", "g\r\n"),
            ("H", "h,12,-34\r\n"),
            ("I,6", "i,40\r\n"),
            ("I,0", "i,0\r\n"),
            ("I,7", "z,Protocol error\r\n"),
            ("J,20,64,20,64", "j\r\n"),
            ("J,40,96", "j\r\n"),
            ("J,40", "z,Protocol error\r\n"),
            ("D,0,0", "d\r\n"),
            ("K", "k,1,0,0,1,0,0\r\n"),
            ("L,1,2", "l\r\n"),
            ("L,2,1", "z,Protocol error\r\n"),
            ("P,300,-300", "p\r\n"),
            ("W,171,63", "w\r\n"),
            ("R,63", "r,171\r\n"),
            ("R,64", "z,Protocol error\r\n"),
            ("T,1,B", "z,Turret order not supported\r\n"),
            ("D,5", "z,Protocol error\r\n"),
            ("D,a,b", "z,Protocol error\r\n"),
            ("X", "Command not found\r\n"),
            ("d,1,1", "Command not found\r\n"),
            (" ", "Command not found\r\n"),
            ("", ""),
            ("serial 38400", ""),
        ];
        let mut f = fw();
        for (line, want) in cases {
            let got = String::from_utf8(f.handle_line(line)).unwrap();
            assert_eq!(&got, want, "{line:?}");
        }
        assert_eq!(f.take_baud_request(), Some(38400));
        assert_eq!(f.leds(), [false, true]);
    }

    #[test]
    fn restart_prints_the_banner_and_zeroes_the_counters() {
        let mut f = fw();
        f.handle_line("G,100,100");
        f.handle_line("W,1,2");
        let reply = String::from_utf8(f.handle_line("restart")).unwrap();
        assert!(
            reply.contains("Serial Communication Protocol\r\n"),
            "{reply}"
        );
        assert_eq!(f.handle_line("H"), b"h,0,0\r\n");
        assert_eq!(f.handle_line("R,2"), b"r,0\r\n");
        let list = String::from_utf8(f.handle_line("list")).unwrap();
        assert_eq!(list.lines().count(), 26);
        let help = String::from_utf8(f.handle_line("help D")).unwrap();
        assert!(help.starts_with("PR03 D"), "{help}");
    }

    #[test]
    fn the_reports_first_fig11_leg_is_free_for_a_khepera_only() {
        // 120 mm straight from the start: the square's edge is 29.5 mm from the centre line.
        let cases = [
            (FirmwareConfig::khepera(), true),
            (FirmwareConfig::khepera_ii(), false),
        ];
        for (config, free) in cases {
            let mut f = Firmware::new(World::load("fig11").unwrap(), config, 1);
            let start = f.pose();
            f.handle_line("J,40,96,40,96");
            f.handle_line("C,1500,1500");
            f.advance_to(5000 * MS);
            let p = f.pose();
            let moved = ((p.x - start.x).powi(2) + (p.y - start.y).powi(2)).sqrt();
            assert_eq!((moved - 120.0).abs() < 0.01, free, "moved {moved}");
            // Free: on target. Blocked: the wheels slip, the counters lag the 1500 pulses.
            let on_target = f.handle_line("H") == b"h,1500,1500\r\n";
            assert_eq!(on_target, free);
        }
    }

    #[test]
    fn readings_refresh_every_20_ms_of_simulated_time() {
        // Noise makes consecutive refreshes differ; within one 20 ms period they are equal.
        let mut f = Firmware::new(World::load("fig11").unwrap(), FirmwareConfig::default(), 8);
        f.advance_to(41 * MS);
        let a = f.handle_line("N");
        f.advance_to(59 * MS);
        assert_eq!(f.handle_line("N"), a, "same 20 ms period");
        let mut changed = false;
        for k in 3..20 {
            f.advance_to(k * 20 * MS + MS);
            changed |= f.handle_line("N") != a;
        }
        assert!(changed, "never refreshed");
    }

    #[test]
    fn speed_mode_e_lags_d_and_k_reports_modes() {
        let mut f = fw();
        f.handle_line("D,20,20");
        f.advance_to(10 * MS);
        let early = String::from_utf8(f.handle_line("E")).unwrap();
        assert_ne!(early, "e,20,20\r\n");
        f.advance_to(300 * MS);
        assert_eq!(f.handle_line("E"), b"e,20,20\r\n");
        f.handle_line("P,100,-100");
        assert_eq!(&f.handle_line("K")[..6], b"k,1,2,");
        f.handle_line("C,0,0");
        assert_eq!(&f.handle_line("K")[..6], b"k,0,1,");
    }

    #[test]
    fn e_and_k_read_zero_once_a_move_has_landed_and_after_d_0_0() {
        // The ±1 limit cycle: the loop stopped on the landing tick, freezing E at that tick's
        // increment, and a D,0,0 after it never ran a tick again (k,0,0,-1,0,0,1 for ever).
        // The pty test `the_controllers_settle_exactly_through_the_pty` runs the full list.
        let mut f = fw();
        f.handle_line("G,0,0");
        f.handle_line("C,510,-510");
        f.advance_to(10_000 * MS);
        assert_eq!(f.handle_line("H"), b"h,510,-510\r\n");
        assert_eq!(f.handle_line("E"), b"e,0,0\r\n");
        assert_eq!(f.handle_line("K"), b"k,1,1,0,1,1,0\r\n");
        f.handle_line("D,0,0");
        f.advance_to(11_000 * MS);
        assert_eq!(f.handle_line("E"), b"e,0,0\r\n");
        assert_eq!(f.handle_line("K"), b"k,1,0,0,1,0,0\r\n");
    }
}
