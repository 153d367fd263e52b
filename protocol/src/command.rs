//! Commands, host to robot: [`Command`], its checks and its encoder; the parser,
//! [`Command::parse`], is in the `parse` submodule.

use std::fmt::Write as _;

use crate::error::RangeError;

mod parse;

/// Largest absolute wheel speed of `D`, in pulses per 10 ms (spec 2.1: "Maximum 127").
pub const MAX_SPEED: i32 = 127;
/// Largest absolute PWM of `P` (spec 2.1: −255..+255).
pub const MAX_PWM: i32 = 255;
/// Largest absolute position target of `C`, in pulses (spec 2.1 and 3: (2^23)−2).
pub const MAX_POSITION_TARGET: i32 = (1 << 23) - 2;
/// Highest A/D channel of `I` on a Khepera II (spec 2.1: channels 0..6).
pub const MAX_ANALOG_CHANNEL: u8 = 6;
/// Highest extension-bus relative address of `R` and `W` (spec 2.1: 0..63).
pub const MAX_BUS_ADDRESS: u8 = 63;
/// Highest turret id of `T` (spec 2.1: 0..31).
pub const MAX_TURRET_ID: u8 = 31;
/// Largest `J` maximum speed, in pulses per 10 ms (the `D` limit; our decision, spec 7).
pub const MAX_PROFILE_SPEED: i32 = 127;
/// Largest `J` acceleration, in (1/256 pulse)/10 ms² (one byte; our decision, spec 7).
pub const MAX_PROFILE_ACCELERATION: i32 = 255;
/// Longest turret order passed inside `T` (so that a `T` line stays within a decoder's limit).
pub const MAX_TURRET_ORDER_LEN: usize = 128;
/// The baud rates of the serial-protocol running modes (spec 1.1).
pub const BAUD_RATES: [u32; 5] = [9600, 19200, 38400, 57600, 115200];

/// The 18 protocol command letters (spec 2.1), without their arguments.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CommandKind {
    /// `A`: set the speed-controller PID.
    SetSpeedPid,
    /// `B`: read the software version.
    ReadVersion,
    /// `C`: set a position target.
    SetPositionTarget,
    /// `D`: set the wheel speeds.
    SetSpeed,
    /// `E`: read the measured wheel speeds.
    ReadSpeed,
    /// `F`: set the position-controller PID.
    SetPositionPid,
    /// `G`: set the position counters.
    SetPositionCounters,
    /// `H`: read the position counters.
    ReadPosition,
    /// `I`: read an A/D channel.
    ReadAnalog,
    /// `J`: set the position-mode speed profile.
    SetProfile,
    /// `K`: read the motion-controller status.
    ReadMotionStatus,
    /// `L`: change a LED.
    Led,
    /// `N`: read the proximity sensors.
    ReadProximity,
    /// `O`: read the ambient-light sensors.
    ReadAmbient,
    /// `P`: set the PWM.
    SetPwm,
    /// `R`: read a byte on the extension bus.
    ReadBus,
    /// `T`: pass an order to a turret.
    Turret,
    /// `W`: write a byte on the extension bus.
    WriteBus,
}

impl CommandKind {
    /// All 18 kinds, in letter order.
    pub const ALL: [CommandKind; 18] = [
        CommandKind::SetSpeedPid,
        CommandKind::ReadVersion,
        CommandKind::SetPositionTarget,
        CommandKind::SetSpeed,
        CommandKind::ReadSpeed,
        CommandKind::SetPositionPid,
        CommandKind::SetPositionCounters,
        CommandKind::ReadPosition,
        CommandKind::ReadAnalog,
        CommandKind::SetProfile,
        CommandKind::ReadMotionStatus,
        CommandKind::Led,
        CommandKind::ReadProximity,
        CommandKind::ReadAmbient,
        CommandKind::SetPwm,
        CommandKind::ReadBus,
        CommandKind::Turret,
        CommandKind::WriteBus,
    ];

    /// The upper-case command letter.
    pub fn letter(self) -> char {
        match self {
            CommandKind::SetSpeedPid => 'A',
            CommandKind::ReadVersion => 'B',
            CommandKind::SetPositionTarget => 'C',
            CommandKind::SetSpeed => 'D',
            CommandKind::ReadSpeed => 'E',
            CommandKind::SetPositionPid => 'F',
            CommandKind::SetPositionCounters => 'G',
            CommandKind::ReadPosition => 'H',
            CommandKind::ReadAnalog => 'I',
            CommandKind::SetProfile => 'J',
            CommandKind::ReadMotionStatus => 'K',
            CommandKind::Led => 'L',
            CommandKind::ReadProximity => 'N',
            CommandKind::ReadAmbient => 'O',
            CommandKind::SetPwm => 'P',
            CommandKind::ReadBus => 'R',
            CommandKind::Turret => 'T',
            CommandKind::WriteBus => 'W',
        }
    }

    /// The lower-case letter the robot's reply starts with.
    pub fn reply_letter(self) -> char {
        self.letter().to_ascii_lowercase()
    }

    /// The kind for an upper-case letter, if it is one of the 18.
    pub fn from_letter(letter: char) -> Option<CommandKind> {
        CommandKind::ALL.into_iter().find(|k| k.letter() == letter)
    }

    /// The letter as a one-character string (for error messages).
    pub fn name(self) -> &'static str {
        const NAMES: [&str; 18] = [
            "A", "B", "C", "D", "E", "F", "G", "H", "I", "J", "K", "L", "N", "O", "P", "R", "T",
            "W",
        ];
        NAMES[CommandKind::ALL
            .iter()
            .position(|k| *k == self)
            .unwrap_or(0)]
    }
}

/// What `L` does to a LED.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LedAction {
    /// `0`: switch off.
    Off,
    /// `1`: switch on.
    On,
    /// `2`: toggle.
    Toggle,
}

impl LedAction {
    /// The wire value (0, 1 or 2).
    pub fn code(self) -> i32 {
        match self {
            LedAction::Off => 0,
            LedAction::On => 1,
            LedAction::Toggle => 2,
        }
    }

    /// The action for a wire value.
    pub fn from_code(code: i64) -> Option<LedAction> {
        match code {
            0 => Some(LedAction::Off),
            1 => Some(LedAction::On),
            2 => Some(LedAction::Toggle),
            _ => None,
        }
    }
}

/// One wheel's position-mode profile (`J`): maximum speed and acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct WheelProfile {
    /// Maximum speed in pulses per 10 ms (0..=127; reset value 20).
    pub max_speed: i32,
    /// Acceleration in (1/256 pulse)/10 ms² (0..=255; reset value 64).
    pub acceleration: i32,
}

impl WheelProfile {
    /// The firmware's reset values (spec 2.1): max speed 20, acceleration 64.
    pub const RESET: WheelProfile = WheelProfile {
        max_speed: 20,
        acceleration: 64,
    };
}

/// The arguments of `J`: the manual's 4-argument form or KiKS's 2-argument form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Profile {
    /// `J,max_speed,acc`: KiKS's form, the same profile for both wheels.
    Both(WheelProfile),
    /// `J,max_speed_left,acc_left,max_speed_right,acc_right`: the manual's form.
    PerWheel {
        /// The left wheel's profile.
        left: WheelProfile,
        /// The right wheel's profile.
        right: WheelProfile,
    },
}

impl Profile {
    /// The (left, right) profiles this sets.
    pub fn wheels(&self) -> (WheelProfile, WheelProfile) {
        match *self {
            Profile::Both(p) => (p, p),
            Profile::PerWheel { left, right } => (left, right),
        }
    }
}

/// The firmware's tool words that share the serial line (spec 2.2).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Tool {
    /// `restart`: the same as a hardware reset; the banner is printed again.
    ///
    /// Wire: `restart\n` → the banner, ending in `Serial Communication Protocol\r\n`.
    Restart,
    /// `help` or `help <module>`: multi-line help text.
    ///
    /// Wire: `help\n` or `help D\n` → several lines of text.
    Help(Option<String>),
    /// `list`: multi-line list of the firmware's modules.
    ///
    /// Wire: `list\n` → several lines of text.
    List,
    /// `k-team` (or `k team`): multi-line information about K-Team and the firmware.
    ///
    /// Wire: `k-team\n` → several lines of text.
    KTeam,
    /// `net`: multi-line list of the extension turrets fitted, with their ids.
    ///
    /// Wire: `net\n` → several lines of text.
    Net,
    /// `memory`: multi-line memory usage.
    ///
    /// Wire: `memory\n` → e.g. `First free ROM address: 16'00012490, used 57%\r\n` and more.
    Memory,
    /// `process`: multi-line list of the running processes.
    ///
    /// Wire: `process\n` → e.g. `Process N. 00000000  IDLE process ...\r\n` and more.
    Process,
    /// `serial <baud>`: switch the line to another baud rate (one of [`BAUD_RATES`]).
    ///
    /// Wire: `serial 38400\n`; the line then runs at 38400 baud.
    Serial(u32),
}

/// A command the host sends to the robot (spec 2.1 and 2.2).
///
/// Each variant's documentation shows its exact wire form; the line terminator (CR or LF, see
/// [`Eol`]) is added by [`Command::encode`].
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Command {
    /// `A,Kp,Ki,Kd` → `a`: set the speed-controller PID gains (reset values 3800, 800, 100).
    ///
    /// Wire: `A,3800,800,100\n` → `a\r\n`.
    SetSpeedPid {
        /// Proportional gain.
        kp: i32,
        /// Integral gain.
        ki: i32,
        /// Derivative gain.
        kd: i32,
    },
    /// `B` → `b,<bios>,<protocol>`: read the software versions.
    ///
    /// Wire: `B\n` → `b,6.01,6.00\r\n`.
    ReadVersion,
    /// `C,left,right` → `c`: absolute position targets in pulses, |target| ≤ 2^23−2.
    ///
    /// Wire: `C,1000,1000\n` → `c\r\n` (drives 80 mm forward).
    SetPositionTarget {
        /// Left wheel target, pulses.
        left: i32,
        /// Right wheel target, pulses.
        right: i32,
    },
    /// `D,left,right` → `d`: wheel speeds in pulses per 10 ms, |speed| ≤ 127.
    ///
    /// Wire: `D,10,-10\n` → `d\r\n`.
    SetSpeed {
        /// Left wheel speed.
        left: i32,
        /// Right wheel speed.
        right: i32,
    },
    /// `E` → `e,left,right`: read the measured wheel speeds.
    ///
    /// Wire: `E\n` → `e,10,10\r\n`.
    ReadSpeed,
    /// `F,Kp,Ki,Kd` → `f`: set the position-controller PID gains (reset values 3000, 20, 4000).
    ///
    /// Wire: `F,3000,20,4000\n` → `f\r\n`.
    SetPositionPid {
        /// Proportional gain.
        kp: i32,
        /// Integral gain.
        ki: i32,
        /// Derivative gain.
        kd: i32,
    },
    /// `G,left,right` → `g`: set the 32-bit position counters, in pulses.
    ///
    /// Wire: `G,0,0\n` → `g\r\n`.
    SetPositionCounters {
        /// Left counter.
        left: i32,
        /// Right counter.
        right: i32,
    },
    /// `H` → `h,left,right`: read the position counters.
    ///
    /// Wire: `H\n` → `h,1234,-5678\r\n`.
    ReadPosition,
    /// `I,channel` → `i,value`: read A/D channel 0..6 (6 = current in mA).
    ///
    /// Wire: `I,6\n` → `i,142\r\n`.
    ReadAnalog {
        /// The channel, 0..=6.
        channel: u8,
    },
    /// `J,ms_l,acc_l,ms_r,acc_r` or `J,ms,acc` → `j`: position-mode profile.
    ///
    /// Wire: `J,20,64,20,64\n` → `j\r\n` ([`Profile::PerWheel`]); `J,20,64\n` → `j\r\n`
    /// ([`Profile::Both`]).
    SetProfile(Profile),
    /// `K` → `k,T_l,M_l,E_l,T_r,M_r,E_r`: read the motion-controller status.
    ///
    /// Wire: `K\n` → `k,1,1,0,1,1,0\r\n` (after a finished `C` move).
    ReadMotionStatus,
    /// `L,led,action` → `l`: LED 0 (lateral) or 1 (frontal), off/on/toggle.
    ///
    /// Wire: `L,1,2\n` → `l\r\n` (toggle the front LED).
    Led {
        /// The LED, 0 or 1.
        led: u8,
        /// What to do with it.
        action: LedAction,
    },
    /// `N` → `n,v0,…,v7`: read the 8 proximity sensors.
    ///
    /// Wire: `N\n` → `n,0,0,12,1023,50,3,0,0\r\n`.
    ReadProximity,
    /// `O` → `o,v0,…,v7`: read the 8 ambient-light sensors.
    ///
    /// Wire: `O\n` → `o,480,490,500,470,495,500,500,488\r\n`.
    ReadAmbient,
    /// `P,left,right` → `p`: raw PWM, |pwm| ≤ 255.
    ///
    /// Wire: `P,255,-255\n` → `p\r\n`.
    SetPwm {
        /// Left PWM.
        left: i32,
        /// Right PWM.
        right: i32,
    },
    /// `R,address` → `r,data`: read extension-bus byte at relative address 0..63.
    ///
    /// Wire: `R,0\n` → `r,255\r\n`.
    ReadBus {
        /// The relative address, 0..=63.
        address: u8,
    },
    /// `T,id,order` → `t,id,…`: pass `order` (itself a letter and comma-separated arguments,
    /// e.g. `B` or `H,0`) to turret `id` (0..=31).
    ///
    /// Wire: `T,1,B\n` → `t,1,b,1,0\r\n`; without that turret, e.g. `z,Turret order not supported\r\n`.
    Turret {
        /// The turret id.
        id: u8,
        /// The order for the turret, without terminator.
        order: String,
    },
    /// `W,data,address` → `w`: write a byte on the extension bus. Data first, then address.
    ///
    /// Wire: `W,255,63\n` → `w\r\n`.
    WriteBus {
        /// The byte to write.
        data: u8,
        /// The relative address, 0..=63.
        address: u8,
    },
    /// A tool word: `restart`, `help [module]`, `list`, `serial <baud>` (spec 2.2).
    ///
    /// Wire: e.g. `list\n` → several lines of text, each ending in `\r\n`.
    Tool(Tool),
}

/// The terminator the host puts after a command (spec 1.3: CR or LF are both accepted).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Eol {
    /// `\n`, what most clients send (our default).
    #[default]
    Lf,
    /// `\r`, what RoadNarrows sends.
    Cr,
    /// `\r\n`; the firmware sees an empty line after it, which it ignores.
    CrLf,
}

impl Eol {
    /// The terminator's bytes.
    pub fn as_bytes(self) -> &'static [u8] {
        match self {
            Eol::Lf => b"\n",
            Eol::Cr => b"\r",
            Eol::CrLf => b"\r\n",
        }
    }
}

fn check(
    command: &'static str,
    field: &'static str,
    value: i64,
    min: i64,
    max: i64,
) -> Result<(), RangeError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(RangeError {
            command,
            field,
            value,
            min,
            max,
        })
    }
}

fn check_profile(side: &'static str, p: &WheelProfile) -> Result<(), RangeError> {
    let (speed_field, acc_field) = match side {
        "left" => ("max_speed_left", "acceleration_left"),
        "right" => ("max_speed_right", "acceleration_right"),
        _ => ("max_speed", "acceleration"),
    };
    check(
        "J",
        speed_field,
        p.max_speed.into(),
        0,
        MAX_PROFILE_SPEED.into(),
    )?;
    check(
        "J",
        acc_field,
        p.acceleration.into(),
        0,
        MAX_PROFILE_ACCELERATION.into(),
    )
}

/// True when `order` is a turret order we can carry: an upper-case letter, then printable ASCII,
/// not ending in a space (the parser trims trailing spaces, so such an order would not survive a
/// round trip).
fn valid_turret_order(order: &str) -> bool {
    order.len() <= MAX_TURRET_ORDER_LEN
        && order.as_bytes().first().is_some_and(u8::is_ascii_uppercase)
        && !order.ends_with(' ')
        && order.bytes().all(|b| (0x20..=0x7e).contains(&b))
}

fn valid_word(word: &str) -> bool {
    !word.is_empty()
        && word.len() <= 32
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_')
}

impl Command {
    /// `D,left,right`, checked: each speed within ±127.
    pub fn set_speed(left: i32, right: i32) -> Result<Command, RangeError> {
        let c = Command::SetSpeed { left, right };
        c.validate().map(|()| c)
    }

    /// `C,left,right`, checked: each target within ±(2^23−2).
    pub fn set_position_target(left: i32, right: i32) -> Result<Command, RangeError> {
        let c = Command::SetPositionTarget { left, right };
        c.validate().map(|()| c)
    }

    /// `P,left,right`, checked: each PWM within ±255.
    pub fn set_pwm(left: i32, right: i32) -> Result<Command, RangeError> {
        let c = Command::SetPwm { left, right };
        c.validate().map(|()| c)
    }

    /// `L,led,action`, checked: LED 0 or 1.
    pub fn led(led: u8, action: LedAction) -> Result<Command, RangeError> {
        let c = Command::Led { led, action };
        c.validate().map(|()| c)
    }

    /// `I,channel`, checked: channel 0..=6.
    pub fn read_analog(channel: u8) -> Result<Command, RangeError> {
        let c = Command::ReadAnalog { channel };
        c.validate().map(|()| c)
    }

    /// `R,address`, checked: address 0..=63.
    pub fn read_bus(address: u8) -> Result<Command, RangeError> {
        let c = Command::ReadBus { address };
        c.validate().map(|()| c)
    }

    /// `W,data,address`, checked: address 0..=63.
    pub fn write_bus(data: u8, address: u8) -> Result<Command, RangeError> {
        let c = Command::WriteBus { data, address };
        c.validate().map(|()| c)
    }

    /// `J` in the manual's 4-argument form, checked.
    pub fn set_profile(left: WheelProfile, right: WheelProfile) -> Result<Command, RangeError> {
        let c = Command::SetProfile(Profile::PerWheel { left, right });
        c.validate().map(|()| c)
    }

    /// `T,id,order`, checked: id 0..=31, order an upper-case letter then printable ASCII.
    pub fn turret(id: u8, order: impl Into<String>) -> Result<Command, RangeError> {
        let c = Command::Turret {
            id,
            order: order.into(),
        };
        c.validate().map(|()| c)
    }

    /// The command letter's kind, or `None` for a tool word.
    pub fn kind(&self) -> Option<CommandKind> {
        Some(match self {
            Command::SetSpeedPid { .. } => CommandKind::SetSpeedPid,
            Command::ReadVersion => CommandKind::ReadVersion,
            Command::SetPositionTarget { .. } => CommandKind::SetPositionTarget,
            Command::SetSpeed { .. } => CommandKind::SetSpeed,
            Command::ReadSpeed => CommandKind::ReadSpeed,
            Command::SetPositionPid { .. } => CommandKind::SetPositionPid,
            Command::SetPositionCounters { .. } => CommandKind::SetPositionCounters,
            Command::ReadPosition => CommandKind::ReadPosition,
            Command::ReadAnalog { .. } => CommandKind::ReadAnalog,
            Command::SetProfile(_) => CommandKind::SetProfile,
            Command::ReadMotionStatus => CommandKind::ReadMotionStatus,
            Command::Led { .. } => CommandKind::Led,
            Command::ReadProximity => CommandKind::ReadProximity,
            Command::ReadAmbient => CommandKind::ReadAmbient,
            Command::SetPwm { .. } => CommandKind::SetPwm,
            Command::ReadBus { .. } => CommandKind::ReadBus,
            Command::Turret { .. } => CommandKind::Turret,
            Command::WriteBus { .. } => CommandKind::WriteBus,
            Command::Tool(_) => return None,
        })
    }

    /// Checks every field against the protocol's ranges (spec 2.1, 3 and 7).
    pub fn validate(&self) -> Result<(), RangeError> {
        let speed = i64::from(MAX_SPEED);
        let pwm = i64::from(MAX_PWM);
        let target = i64::from(MAX_POSITION_TARGET);
        match self {
            Command::SetSpeed { left, right } => {
                check("D", "speed_left", (*left).into(), -speed, speed)?;
                check("D", "speed_right", (*right).into(), -speed, speed)
            }
            Command::SetPwm { left, right } => {
                check("P", "pwm_left", (*left).into(), -pwm, pwm)?;
                check("P", "pwm_right", (*right).into(), -pwm, pwm)
            }
            Command::SetPositionTarget { left, right } => {
                check("C", "pos_left", (*left).into(), -target, target)?;
                check("C", "pos_right", (*right).into(), -target, target)
            }
            Command::Led { led, .. } => check("L", "led", (*led).into(), 0, 1),
            Command::ReadAnalog { channel } => check(
                "I",
                "channel",
                (*channel).into(),
                0,
                MAX_ANALOG_CHANNEL.into(),
            ),
            Command::ReadBus { address } => check(
                "R",
                "rel_address",
                (*address).into(),
                0,
                MAX_BUS_ADDRESS.into(),
            ),
            Command::WriteBus { address, .. } => check(
                "W",
                "rel_address",
                (*address).into(),
                0,
                MAX_BUS_ADDRESS.into(),
            ),
            Command::SetProfile(Profile::Both(p)) => check_profile("both", p),
            Command::SetProfile(Profile::PerWheel { left, right }) => {
                check_profile("left", left)?;
                check_profile("right", right)
            }
            Command::Turret { id, order } => {
                check("T", "turret_id", (*id).into(), 0, MAX_TURRET_ID.into())?;
                if valid_turret_order(order) {
                    Ok(())
                } else {
                    Err(RangeError {
                        command: "T",
                        field:
                            "order (an upper-case letter, then printable ASCII, no trailing space)",
                        value: order.len() as i64,
                        min: 1,
                        max: MAX_TURRET_ORDER_LEN as i64,
                    })
                }
            }
            Command::Tool(Tool::Serial(baud)) => {
                if BAUD_RATES.contains(baud) {
                    Ok(())
                } else {
                    Err(RangeError {
                        command: "serial",
                        field: "baud (9600, 19200, 38400, 57600 or 115200)",
                        value: (*baud).into(),
                        min: 9600,
                        max: 115200,
                    })
                }
            }
            Command::Tool(Tool::Help(Some(module))) if !valid_word(module) => Err(RangeError {
                command: "help",
                field: "module (1..32 letters, digits, '-' or '_')",
                value: module.len() as i64,
                min: 1,
                max: 32,
            }),
            _ => Ok(()),
        }
    }

    /// The command's line without a terminator, after [`Command::validate`].
    pub fn to_line(&self) -> Result<String, RangeError> {
        self.validate()?;
        let mut s = String::new();
        let kind = match self {
            Command::Tool(tool) => {
                match tool {
                    Tool::Restart => s.push_str("restart"),
                    Tool::Help(None) => s.push_str("help"),
                    Tool::Help(Some(m)) => {
                        let _ = write!(s, "help {m}");
                    }
                    Tool::List => s.push_str("list"),
                    Tool::KTeam => s.push_str("k-team"),
                    Tool::Net => s.push_str("net"),
                    Tool::Memory => s.push_str("memory"),
                    Tool::Process => s.push_str("process"),
                    Tool::Serial(b) => {
                        let _ = write!(s, "serial {b}");
                    }
                }
                return Ok(s);
            }
            other => other.kind().unwrap_or(CommandKind::ReadVersion),
        };
        s.push(kind.letter());
        let ints: Vec<i32> = match self {
            Command::SetSpeedPid { kp, ki, kd } | Command::SetPositionPid { kp, ki, kd } => {
                vec![*kp, *ki, *kd]
            }
            Command::SetPositionTarget { left, right }
            | Command::SetSpeed { left, right }
            | Command::SetPositionCounters { left, right }
            | Command::SetPwm { left, right } => vec![*left, *right],
            Command::ReadAnalog { channel } => vec![(*channel).into()],
            Command::SetProfile(Profile::Both(p)) => vec![p.max_speed, p.acceleration],
            Command::SetProfile(Profile::PerWheel { left, right }) => {
                vec![
                    left.max_speed,
                    left.acceleration,
                    right.max_speed,
                    right.acceleration,
                ]
            }
            Command::Led { led, action } => vec![(*led).into(), action.code()],
            Command::ReadBus { address } => vec![(*address).into()],
            Command::WriteBus { data, address } => vec![(*data).into(), (*address).into()],
            Command::Turret { id, order } => {
                let _ = write!(s, ",{id},{order}");
                vec![]
            }
            _ => vec![],
        };
        for v in ints {
            let _ = write!(s, ",{v}");
        }
        Ok(s)
    }

    /// The command's bytes with the given terminator, after [`Command::validate`].
    pub fn encode(&self, eol: Eol) -> Result<Vec<u8>, RangeError> {
        let mut bytes = self.to_line()?.into_bytes();
        bytes.extend_from_slice(eol.as_bytes());
        Ok(bytes)
    }
}
