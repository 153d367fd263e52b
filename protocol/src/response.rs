//! Replies, robot to host: [`Response`], its parser and its encoder.

use std::fmt::Write as _;

use crate::command::{Command, CommandKind, MAX_TURRET_ID};
use crate::error::{RangeError, ReplyParseError};
use crate::fields::parse_reply_int;
use crate::version::FirmwareVersion;

/// Largest value of a 10-bit reading (proximity, ambient, A/D).
pub const MAX_READING: u16 = 1023;
/// Largest absolute measured wheel speed an `e` reply may carry, pulses per 10 ms: twice the
/// top speed of 127 (a wheel driven by its own motor cannot turn faster; more is a changed digit).
pub const MAX_MEASURED_SPEED: i32 = 254;
/// The exact text of the unknown-command reply (spec 2.3).
pub const COMMAND_NOT_FOUND: &str = "Command not found";
/// The message of the firmware's reply to a malformed command (spec 2.3 and 7).
pub const PROTOCOL_ERROR: &str = "Protocol error";

/// The set commands whose reply is their lower-case letter alone.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AckKind {
    /// `a`, the reply to `A`.
    SpeedPid,
    /// `c`, the reply to `C`.
    PositionTarget,
    /// `d`, the reply to `D`.
    Speed,
    /// `f`, the reply to `F`.
    PositionPid,
    /// `g`, the reply to `G`.
    PositionCounters,
    /// `j`, the reply to `J`.
    Profile,
    /// `l`, the reply to `L`.
    Led,
    /// `p`, the reply to `P`.
    Pwm,
    /// `w`, the reply to `W`.
    BusWrite,
}

impl AckKind {
    /// All nine acknowledgements.
    pub const ALL: [AckKind; 9] = [
        AckKind::SpeedPid,
        AckKind::PositionTarget,
        AckKind::Speed,
        AckKind::PositionPid,
        AckKind::PositionCounters,
        AckKind::Profile,
        AckKind::Led,
        AckKind::Pwm,
        AckKind::BusWrite,
    ];

    /// The command this acknowledges.
    pub fn command_kind(self) -> CommandKind {
        match self {
            AckKind::SpeedPid => CommandKind::SetSpeedPid,
            AckKind::PositionTarget => CommandKind::SetPositionTarget,
            AckKind::Speed => CommandKind::SetSpeed,
            AckKind::PositionPid => CommandKind::SetPositionPid,
            AckKind::PositionCounters => CommandKind::SetPositionCounters,
            AckKind::Profile => CommandKind::SetProfile,
            AckKind::Led => CommandKind::Led,
            AckKind::Pwm => CommandKind::SetPwm,
            AckKind::BusWrite => CommandKind::WriteBus,
        }
    }

    /// The acknowledgement of a command kind, if its reply is the bare letter.
    pub fn for_command(kind: CommandKind) -> Option<AckKind> {
        AckKind::ALL.into_iter().find(|a| a.command_kind() == kind)
    }

    /// The reply letter.
    pub fn letter(self) -> char {
        self.command_kind().reply_letter()
    }
}

/// The motion controller's mode for one wheel, as `K` reports it (spec 2.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ControlMode {
    /// `0`: speed mode (after `D`).
    Speed,
    /// `1`: position mode (after `C`).
    Position,
    /// `2`: PWM mode (after `P`).
    Pwm,
}

impl ControlMode {
    /// The wire value.
    pub fn code(self) -> i32 {
        match self {
            ControlMode::Speed => 0,
            ControlMode::Position => 1,
            ControlMode::Pwm => 2,
        }
    }

    /// The mode for a wire value.
    pub fn from_code(code: i64) -> Option<ControlMode> {
        match code {
            0 => Some(ControlMode::Speed),
            1 => Some(ControlMode::Position),
            2 => Some(ControlMode::Pwm),
            _ => None,
        }
    }
}

/// One wheel's motion status in a `K` reply.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct WheelStatus {
    /// T: true when the wheel is on target (1), false while still moving (0).
    pub on_target: bool,
    /// M: the controller's mode.
    pub mode: ControlMode,
    /// E: the controller's position or speed error.
    pub error: i32,
}

/// A reply line from the robot (spec 2.1 and 2.3). Every reply ends in CR LF on the wire.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum Response {
    /// `a`, `c`, `d`, `f`, `g`, `j`, `l`, `p` or `w`: a set command was accepted.
    ///
    /// Wire: `d\r\n` (the reply to `D,10,10`).
    Ack(AckKind),
    /// `b,<bios>,<protocol>`: the software versions, each in the firmware's `d.dd` form.
    ///
    /// Wire: `b,6.01,6.00\r\n`.
    Version {
        /// The BIOS version.
        bios: FirmwareVersion,
        /// The protocol version.
        protocol: FirmwareVersion,
    },
    /// `e,left,right`: measured wheel speeds in pulses per 10 ms, each within
    /// ±[`MAX_MEASURED_SPEED`].
    ///
    /// Wire: `e,10,-10\r\n`.
    Speed {
        /// Left wheel.
        left: i32,
        /// Right wheel.
        right: i32,
    },
    /// `h,left,right`: the 32-bit position counters in pulses.
    ///
    /// Wire: `h,1234,-5678\r\n`.
    Position {
        /// Left counter.
        left: i32,
        /// Right counter.
        right: i32,
    },
    /// `i,value`: a 10-bit A/D value (channel 6: current in mA).
    ///
    /// Wire: `i,142\r\n`.
    Analog(u16),
    /// `k,T_l,M_l,E_l,T_r,M_r,E_r`: the motion-controller status of both wheels.
    ///
    /// Wire: `k,1,1,0,1,1,0\r\n` (both on target, position mode, no error).
    MotionStatus {
        /// Left wheel.
        left: WheelStatus,
        /// Right wheel.
        right: WheelStatus,
    },
    /// `n,v0,…,v7`: 10-bit proximity readings, sensors 0..7 (left 90° clockwise to back left).
    ///
    /// Wire: `n,0,0,12,1023,50,3,0,0\r\n`.
    Proximity([u16; 8]),
    /// `o,v0,…,v7`: 10-bit ambient readings (high = dark), same order.
    ///
    /// Wire: `o,480,490,500,470,495,500,500,488\r\n`.
    Ambient([u16; 8]),
    /// `r,data`: a byte read from the extension bus.
    ///
    /// Wire: `r,255\r\n`.
    BusByte(u8),
    /// `t,<id>,<reply>`: a turret's reply; `reply` may hold commas.
    ///
    /// Wire: `t,1,b,1,0\r\n`; an empty `reply` is written `t,1\r\n`.
    Turret {
        /// The turret id.
        id: u8,
        /// The turret's reply text after the id.
        reply: String,
    },
    /// `Command not found`: the letter or word is not a command (lower-case letters included).
    ///
    /// Wire: `Command not found\r\n`, with no letter prefix. Parsing ignores its case.
    CommandNotFound,
    /// `z,<message>`: an error.
    ///
    /// Wire: `z,Protocol error\r\n` (a wrong argument count, a field that is not an integer, an
    /// LED, channel or address out of range) or e.g. `z,Turret order not supported\r\n`.
    Error(String),
}

fn printable(text: &str) -> bool {
    text.bytes().all(|b| (0x20..=0x7e).contains(&b))
}

fn text_error(field: &'static str, len: usize) -> RangeError {
    RangeError {
        command: "reply",
        field,
        value: len as i64,
        min: 0,
        max: 0,
    }
}

impl Response {
    /// `z,Protocol error`, the firmware's answer to a malformed command.
    pub fn protocol_error() -> Response {
        Response::Error(PROTOCOL_ERROR.to_string())
    }

    /// Checks every field against its range: readings 0..=1023, turret id 0..=31, texts printable.
    pub fn validate(&self) -> Result<(), RangeError> {
        let reading = |field: &'static str, v: u16| {
            if v <= MAX_READING {
                Ok(())
            } else {
                Err(RangeError {
                    command: "reply",
                    field,
                    value: v.into(),
                    min: 0,
                    max: MAX_READING.into(),
                })
            }
        };
        match self {
            Response::Analog(v) => reading("analog value", *v),
            Response::Speed { left, right } => [*left, *right].iter().try_for_each(|v| {
                if v.abs() <= MAX_MEASURED_SPEED {
                    Ok(())
                } else {
                    Err(RangeError {
                        command: "reply",
                        field: "measured speed",
                        value: (*v).into(),
                        min: (-MAX_MEASURED_SPEED).into(),
                        max: MAX_MEASURED_SPEED.into(),
                    })
                }
            }),
            Response::Proximity(vs) => vs.iter().try_for_each(|v| reading("proximity value", *v)),
            Response::Ambient(vs) => vs.iter().try_for_each(|v| reading("ambient value", *v)),
            Response::Turret { id, reply } => {
                if *id > MAX_TURRET_ID {
                    return Err(RangeError {
                        command: "reply",
                        field: "turret id",
                        value: (*id).into(),
                        min: 0,
                        max: MAX_TURRET_ID.into(),
                    });
                }
                if printable(reply) {
                    Ok(())
                } else {
                    Err(text_error("turret reply (printable ASCII)", reply.len()))
                }
            }
            Response::Error(message) if !printable(message) => {
                Err(text_error("error message (printable ASCII)", message.len()))
            }
            _ => Ok(()),
        }
    }

    /// The reply's line without its terminator, after [`Response::validate`].
    pub fn to_line(&self) -> Result<String, RangeError> {
        self.validate()?;
        let mut s = String::new();
        let mut push_ints = |letter: char, values: &[i64]| {
            s.push(letter);
            for v in values {
                let _ = write!(s, ",{v}");
            }
        };
        match self {
            Response::Ack(kind) => push_ints(kind.letter(), &[]),
            Response::Version { bios, protocol } => {
                let _ = write!(s, "b,{bios},{protocol}");
            }
            Response::Speed { left, right } => push_ints('e', &[(*left).into(), (*right).into()]),
            Response::Position { left, right } => {
                push_ints('h', &[(*left).into(), (*right).into()])
            }
            Response::Analog(v) => push_ints('i', &[(*v).into()]),
            Response::MotionStatus { left, right } => {
                let wheel = |w: &WheelStatus| {
                    [i64::from(w.on_target), w.mode.code().into(), w.error.into()]
                };
                let (l, r) = (wheel(left), wheel(right));
                push_ints('k', &[l[0], l[1], l[2], r[0], r[1], r[2]]);
            }
            Response::Proximity(vs) => push_ints('n', &vs.map(i64::from)),
            Response::Ambient(vs) => push_ints('o', &vs.map(i64::from)),
            Response::BusByte(b) => push_ints('r', &[(*b).into()]),
            Response::Turret { id, reply } if reply.is_empty() => {
                let _ = write!(s, "t,{id}");
            }
            Response::Turret { id, reply } => {
                let _ = write!(s, "t,{id},{reply}");
            }
            Response::CommandNotFound => s.push_str(COMMAND_NOT_FOUND),
            Response::Error(message) => {
                let _ = write!(s, "z,{message}");
            }
        }
        Ok(s)
    }

    /// The reply's bytes with its CR LF terminator, after [`Response::validate`].
    pub fn encode(&self) -> Result<Vec<u8>, RangeError> {
        let mut bytes = self.to_line()?.into_bytes();
        bytes.extend_from_slice(b"\r\n");
        Ok(bytes)
    }

    /// The letter the reply starts with (`None` for `Command not found`).
    pub fn letter(&self) -> Option<char> {
        Some(match self {
            Response::Ack(kind) => kind.letter(),
            Response::Version { .. } => 'b',
            Response::Speed { .. } => 'e',
            Response::Position { .. } => 'h',
            Response::Analog(_) => 'i',
            Response::MotionStatus { .. } => 'k',
            Response::Proximity(_) => 'n',
            Response::Ambient(_) => 'o',
            Response::BusByte(_) => 'r',
            Response::Turret { .. } => 't',
            Response::Error(_) => 'z',
            Response::CommandNotFound => return None,
        })
    }

    /// True when this is the reply the firmware gives to `command` on success: the right letter
    /// (and, for `T`, the same turret id). Errors (`z,…`, `Command not found`) answer nothing.
    pub fn answers(&self, command: &Command) -> bool {
        match (command, self) {
            (Command::Turret { id, .. }, Response::Turret { id: rid, .. }) => id == rid,
            (Command::Tool(_), _) => false,
            (c, r) => match (c.kind(), r) {
                (_, Response::Error(_) | Response::CommandNotFound) => false,
                (Some(kind), r) => r.letter() == Some(kind.reply_letter()),
                (None, _) => false,
            },
        }
    }

    /// Parses one reply line (without its terminator).
    pub fn parse(line: &str) -> Result<Response, ReplyParseError> {
        let first = line.chars().next().ok_or(ReplyParseError::Empty)?;
        if line.eq_ignore_ascii_case(COMMAND_NOT_FOUND) {
            return Ok(Response::CommandNotFound);
        }
        let unknown = || ReplyParseError::UnknownLetter(line.chars().take(64).collect());
        if !first.is_ascii_lowercase() {
            return Err(unknown());
        }
        let rest = &line[1..];
        if !rest.is_empty() && !rest.starts_with(',') {
            return Err(unknown());
        }
        let body = rest.strip_prefix(',');
        match first {
            'b' => return parse_version(body),
            't' => return parse_turret(body),
            'z' => {
                let message = body.ok_or(ReplyParseError::FieldCount {
                    letter: 'z',
                    expected: 1,
                    got: 0,
                })?;
                if !printable(message) {
                    return Err(bad_field('z', "message", message, "not printable ASCII"));
                }
                return Ok(Response::Error(message.to_string()));
            }
            _ => {}
        }
        let kind = CommandKind::from_letter(first.to_ascii_uppercase()).ok_or_else(unknown)?;
        let fields: Vec<&str> = body.map(|b| b.split(',').collect()).unwrap_or_default();
        let count = |n: usize| {
            if fields.len() == n {
                Ok(())
            } else {
                Err(ReplyParseError::FieldCount {
                    letter: first,
                    expected: n,
                    got: fields.len(),
                })
            }
        };
        let int =
            |i: usize, name: &'static str, min: i64, max: i64| -> Result<i64, ReplyParseError> {
                let v = parse_reply_int(fields[i])
                    .ok_or_else(|| bad_field(first, name, fields[i], "not an integer"))?;
                if (min..=max).contains(&v) {
                    Ok(v)
                } else {
                    Err(bad_field(first, name, fields[i], "out of range"))
                }
            };
        let i32_at = |i: usize, name: &'static str| {
            int(i, name, i32::MIN.into(), i32::MAX.into()).map(|v| v as i32)
        };
        let readings = |name: &'static str| -> Result<[u16; 8], ReplyParseError> {
            count(8)?;
            let mut out = [0u16; 8];
            for (i, slot) in out.iter_mut().enumerate() {
                *slot = int(i, name, 0, MAX_READING.into())? as u16;
            }
            Ok(out)
        };
        if let Some(ack) = AckKind::for_command(kind) {
            count(0)?;
            return Ok(Response::Ack(ack));
        }
        Ok(match kind {
            CommandKind::ReadSpeed => {
                count(2)?;
                let speed = |i: usize, name: &'static str| {
                    let max = i64::from(MAX_MEASURED_SPEED);
                    int(i, name, -max, max).map(|v| v as i32)
                };
                Response::Speed {
                    left: speed(0, "speed_left")?,
                    right: speed(1, "speed_right")?,
                }
            }
            CommandKind::ReadPosition => {
                count(2)?;
                Response::Position {
                    left: i32_at(0, "pos_left")?,
                    right: i32_at(1, "pos_right")?,
                }
            }
            CommandKind::ReadAnalog => {
                count(1)?;
                Response::Analog(int(0, "value", 0, MAX_READING.into())? as u16)
            }
            CommandKind::ReadMotionStatus => {
                count(6)?;
                let wheel = |base: usize| -> Result<WheelStatus, ReplyParseError> {
                    let on_target = int(base, "T", 0, 1)? == 1;
                    let mode = ControlMode::from_code(int(base + 1, "M", 0, 2)?)
                        .ok_or_else(|| bad_field(first, "M", fields[base + 1], "out of range"))?;
                    let error = i32_at(base + 2, "E")?;
                    Ok(WheelStatus {
                        on_target,
                        mode,
                        error,
                    })
                };
                Response::MotionStatus {
                    left: wheel(0)?,
                    right: wheel(3)?,
                }
            }
            CommandKind::ReadProximity => Response::Proximity(readings("proximity")?),
            CommandKind::ReadAmbient => Response::Ambient(readings("ambient")?),
            CommandKind::ReadBus => {
                count(1)?;
                Response::BusByte(int(0, "data", 0, 255)? as u8)
            }
            _ => return Err(unknown()),
        })
    }
}

fn bad_field(
    letter: char,
    field: &'static str,
    text: &str,
    problem: &'static str,
) -> ReplyParseError {
    ReplyParseError::BadField {
        letter,
        field,
        text: text.chars().take(32).collect(),
        problem,
    }
}

fn parse_version(body: Option<&str>) -> Result<Response, ReplyParseError> {
    let fields: Vec<&str> = body.map(|b| b.split(',').collect()).unwrap_or_default();
    if fields.len() != 2 {
        return Err(ReplyParseError::FieldCount {
            letter: 'b',
            expected: 2,
            got: fields.len(),
        });
    }
    let version = |name: &'static str, text: &str| {
        text.parse::<FirmwareVersion>()
            .map_err(|_| bad_field('b', name, text, "not a version of the form d.dd"))
    };
    Ok(Response::Version {
        bios: version("bios", fields[0])?,
        protocol: version("protocol", fields[1])?,
    })
}

fn parse_turret(body: Option<&str>) -> Result<Response, ReplyParseError> {
    let body = body.ok_or(ReplyParseError::FieldCount {
        letter: 't',
        expected: 1,
        got: 0,
    })?;
    let (id_text, reply) = body.split_once(',').unwrap_or((body, ""));
    let id = parse_reply_int(id_text)
        .filter(|v| (0..=i64::from(MAX_TURRET_ID)).contains(v))
        .ok_or_else(|| bad_field('t', "turret id", id_text, "not a turret id 0..=31"))?;
    if !printable(reply) {
        return Err(bad_field('t', "reply", reply, "not printable ASCII"));
    }
    Ok(Response::Turret {
        id: id as u8,
        reply: reply.to_string(),
    })
}
