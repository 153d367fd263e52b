//! The typed API: one method per protocol command, shared by the blocking and the async client
//! through a macro (the bodies differ only by `.await`).

use khepera_protocol::{Command, FirmwareVersion, Response, WheelStatus};

use super::error::ClientError;

/// A value per wheel.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Wheels {
    /// The left wheel.
    pub left: i32,
    /// The right wheel.
    pub right: i32,
}

/// The reply to `B`.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Version {
    /// The BIOS version, e.g. `6.01`.
    pub bios: FirmwareVersion,
    /// The protocol version, e.g. `6.00`.
    pub protocol: FirmwareVersion,
}

/// The reply to `K`: both wheels' motion-controller status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct MotionStatus {
    /// The left wheel.
    pub left: WheelStatus,
    /// The right wheel.
    pub right: WheelStatus,
}

impl MotionStatus {
    /// True when both wheels are on target (a `C` move has finished).
    pub fn on_target(&self) -> bool {
        self.left.on_target && self.right.on_target
    }
}

/// The error for a reply of the right letter but an unexpected variant; cannot happen after
/// [`Response::answers`], reported rather than panicking.
pub(crate) fn unexpected(command: &Command, reply: &Response) -> ClientError {
    ClientError::BadReply {
        command: command.to_line().unwrap_or_default(),
        reply: reply.to_line().unwrap_or_else(|_| format!("{reply:?}")),
        problem: "not the reply this command has".into(),
        attempts: 1,
    }
}

/// Generates the typed methods. `$($a)*` is `async` or nothing, `$($w)*` is `.await` or nothing.
macro_rules! typed_api {
    ([$($a:tt)*] [$($w:tt)*]) => {
        /// `A,Kp,Ki,Kd`: sets the speed-controller PID gains (reset values 3800, 800, 100).
        pub $($a)* fn set_speed_pid(&mut self, kp: i32, ki: i32, kd: i32) -> Result<()> {
            self.ack(Command::SetSpeedPid { kp, ki, kd }) $($w)*
        }

        /// `B`: reads the BIOS and protocol versions.
        pub $($a)* fn version(&mut self) -> Result<Version> {
            let c = Command::ReadVersion;
            match self.execute(&c) $($w)* ? {
                Response::Version { bios, protocol } => Ok(Version { bios, protocol }),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `C,left,right`: moves each wheel to an **absolute** position (pulses, 0.08 mm) with the
        /// trapezoidal profile of `J`. Returns when the robot accepted it; poll
        /// `motion_status` (K) until `on_target()`. Idempotent, so retried.
        pub $($a)* fn move_to(&mut self, left: i32, right: i32) -> Result<()> {
            let c = Command::set_position_target(left, right)?;
            self.ack(c) $($w)*
        }

        /// `D,left,right`: wheel speeds in pulses per 10 ms (8 mm/s), each within ±127.
        pub $($a)* fn set_speed(&mut self, left: i32, right: i32) -> Result<()> {
            let c = Command::set_speed(left, right)?;
            self.ack(c) $($w)*
        }

        /// `D,0,0` with at least 5 attempts: the stop to send on an error or Ctrl-C. It first
        /// drains whatever a failed exchange left on the line.
        pub $($a)* fn stop(&mut self) -> Result<()> {
            let saved = self.config().retries;
            self.config_mut().retries = saved.max(4);
            let result = self.ack(Command::SetSpeed { left: 0, right: 0 }) $($w)*;
            self.config_mut().retries = saved;
            result
        }

        /// `E`: the measured wheel speeds, pulses per 10 ms.
        pub $($a)* fn read_speed(&mut self) -> Result<Wheels> {
            let c = Command::ReadSpeed;
            match self.execute(&c) $($w)* ? {
                Response::Speed { left, right } => Ok(Wheels { left, right }),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `F,Kp,Ki,Kd`: sets the position-controller PID gains (reset values 3000, 20, 4000).
        pub $($a)* fn set_position_pid(&mut self, kp: i32, ki: i32, kd: i32) -> Result<()> {
            self.ack(Command::SetPositionPid { kp, ki, kd }) $($w)*
        }

        /// `G,left,right`: sets the two 32-bit position counters (pulses).
        pub $($a)* fn set_position_counters(&mut self, left: i32, right: i32) -> Result<()> {
            self.ack(Command::SetPositionCounters { left, right }) $($w)*
        }

        /// `H`: reads the two position counters (pulses, signed 32-bit).
        pub $($a)* fn read_position(&mut self) -> Result<Wheels> {
            let c = Command::ReadPosition;
            match self.execute(&c) $($w)* ? {
                Response::Position { left, right } => Ok(Wheels { left, right }),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `I,channel`: a 10-bit A/D value; channel 0..=6 (6 = current in mA).
        pub $($a)* fn read_analog(&mut self, channel: u8) -> Result<u16> {
            let c = Command::read_analog(channel)?;
            match self.execute(&c) $($w)* ? {
                Response::Analog(v) => Ok(v),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `J,…`: the position-mode profile (max speed and acceleration per wheel).
        pub $($a)* fn set_profile(&mut self, profile: Profile) -> Result<()> {
            let c = Command::SetProfile(profile);
            c.validate()?;
            self.ack(c) $($w)*
        }

        /// `K`: the motion-controller status (on target, mode, error) of both wheels.
        pub $($a)* fn motion_status(&mut self) -> Result<MotionStatus> {
            let c = Command::ReadMotionStatus;
            match self.execute(&c) $($w)* ? {
                Response::MotionStatus { left, right } => Ok(MotionStatus { left, right }),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `L,led,action`: LED 0 (lateral) or 1 (frontal). A toggle is never retried.
        pub $($a)* fn led(&mut self, led: u8, action: LedAction) -> Result<()> {
            let c = Command::led(led, action)?;
            self.ack(c) $($w)*
        }

        /// `N`: the 8 proximity readings (0..1023), left 90° clockwise to back left.
        pub $($a)* fn read_proximity(&mut self) -> Result<[u16; 8]> {
            let c = Command::ReadProximity;
            match self.execute(&c) $($w)* ? {
                Response::Proximity(v) => Ok(v),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `O`: the 8 ambient-light readings (high = dark), same order as `N`.
        pub $($a)* fn read_ambient(&mut self) -> Result<[u16; 8]> {
            let c = Command::ReadAmbient;
            match self.execute(&c) $($w)* ? {
                Response::Ambient(v) => Ok(v),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `P,left,right`: raw PWM, each within ±255 (open loop; K reports mode 2).
        pub $($a)* fn set_pwm(&mut self, left: i32, right: i32) -> Result<()> {
            let c = Command::set_pwm(left, right)?;
            self.ack(c) $($w)*
        }

        /// `R,address`: reads an extension-bus byte, address 0..=63. Never retried.
        pub $($a)* fn read_bus(&mut self, address: u8) -> Result<u8> {
            let c = Command::read_bus(address)?;
            match self.execute(&c) $($w)* ? {
                Response::BusByte(v) => Ok(v),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `T,id,order`: passes an order to turret `id` and returns the reply text after the id.
        /// Never retried.
        pub $($a)* fn turret(&mut self, id: u8, order: &str) -> Result<String> {
            let c = Command::turret(id, order)?;
            match self.execute(&c) $($w)* ? {
                Response::Turret { reply, .. } => Ok(reply),
                other => Err(unexpected(&c, &other)),
            }
        }

        /// `W,data,address`: writes an extension-bus byte, address 0..=63.
        pub $($a)* fn write_bus(&mut self, data: u8, address: u8) -> Result<()> {
            let c = Command::write_bus(data, address)?;
            self.ack(c) $($w)*
        }

        /// `restart`: resets the robot (like its reset button) and returns the banner it prints.
        /// Its counters, speeds, profile and PID gains are back at their reset values.
        pub $($a)* fn restart(&mut self) -> Result<Vec<String>> {
            self.tool(&Tool::Restart) $($w)*
        }

        /// `help` or `help <module>`: the firmware's help text.
        pub $($a)* fn help(&mut self, module: Option<&str>) -> Result<Vec<String>> {
            self.tool(&Tool::Help(module.map(str::to_string))) $($w)*
        }

        /// `list`: the firmware's modules.
        pub $($a)* fn list(&mut self) -> Result<Vec<String>> {
            self.tool(&Tool::List) $($w)*
        }

        $($a)* fn ack(&mut self, c: Command) -> Result<()> {
            match self.execute(&c) $($w)* ? {
                Response::Ack(_) => Ok(()),
                other => Err(unexpected(&c, &other)),
            }
        }
    };
}

pub(crate) use typed_api;
