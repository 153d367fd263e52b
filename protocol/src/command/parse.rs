//! The firmware-side reading of a command line: [`Command::parse`].

use super::{
    valid_turret_order, valid_word, Command, CommandKind, LedAction, Profile, Tool, WheelProfile,
    BAUD_RATES, MAX_ANALOG_CHANNEL, MAX_BUS_ADDRESS, MAX_TURRET_ID,
};
use crate::error::CommandParseError;
use crate::fields::{parse_int, split_fields};

impl Command {
    /// Parses one command line (without its terminator) the way the firmware reads it.
    ///
    /// Spaces around fields are tolerated. An unknown letter or word (lower-case letters
    /// included) is [`CommandParseError::Unknown`]; a known one with a wrong argument count or a
    /// bad field is [`CommandParseError::Malformed`]. Speeds, PWM and targets are not range-checked
    /// here (the firmware clamps them); LED, channel, address and byte values are.
    pub fn parse(line: &str) -> Result<Command, CommandParseError> {
        let line = line.trim_matches(' ');
        let first = match line.chars().next() {
            Some(c) => c,
            None => return Err(CommandParseError::Unknown(String::new())),
        };
        if first.is_ascii_lowercase() {
            return parse_tool(line);
        }
        let kind = match CommandKind::from_letter(first) {
            Some(k) => k,
            None => return Err(CommandParseError::Unknown(line.to_string())),
        };
        let name = kind.name();
        let rest = &line[first.len_utf8()..];
        let rest = rest.trim_start_matches(' ');
        if !rest.is_empty() && !rest.starts_with(',') {
            return Err(CommandParseError::Malformed {
                command: name,
                reason: format!("expected ',' after the letter, found {rest:?}"),
            });
        }
        let args_text = rest.strip_prefix(',');
        let fields: Vec<&str> = args_text.map(split_fields).unwrap_or_default();
        let malformed = |reason: String| CommandParseError::Malformed {
            command: name,
            reason,
        };
        let count = |n: usize| -> Result<(), CommandParseError> {
            if fields.len() == n {
                Ok(())
            } else {
                Err(malformed(format!(
                    "expected {n} arguments, got {}",
                    fields.len()
                )))
            }
        };
        let int = |i: usize, field: &str| -> Result<i64, CommandParseError> {
            parse_int(fields[i])
                .ok_or_else(|| malformed(format!("{field} = {:?} is not an integer", fields[i])))
        };
        let i32_at = |i: usize, field: &str| -> Result<i32, CommandParseError> {
            let v = int(i, field)?;
            i32::try_from(v).map_err(|_| malformed(format!("{field} = {v} does not fit 32 bits")))
        };
        let ranged = |i: usize, field: &str, max: i64| -> Result<u8, CommandParseError> {
            let v = int(i, field)?;
            if (0..=max).contains(&v) {
                Ok(v as u8)
            } else {
                Err(malformed(format!(
                    "{field} = {v} is out of range 0..={max}"
                )))
            }
        };
        Ok(match kind {
            CommandKind::SetSpeedPid | CommandKind::SetPositionPid => {
                count(3)?;
                let (kp, ki, kd) = (i32_at(0, "Kp")?, i32_at(1, "Ki")?, i32_at(2, "Kd")?);
                if kind == CommandKind::SetSpeedPid {
                    Command::SetSpeedPid { kp, ki, kd }
                } else {
                    Command::SetPositionPid { kp, ki, kd }
                }
            }
            CommandKind::SetPositionTarget
            | CommandKind::SetSpeed
            | CommandKind::SetPositionCounters
            | CommandKind::SetPwm => {
                count(2)?;
                let (left, right) = (i32_at(0, "left")?, i32_at(1, "right")?);
                match kind {
                    CommandKind::SetPositionTarget => Command::SetPositionTarget { left, right },
                    CommandKind::SetSpeed => Command::SetSpeed { left, right },
                    CommandKind::SetPositionCounters => {
                        Command::SetPositionCounters { left, right }
                    }
                    _ => Command::SetPwm { left, right },
                }
            }
            CommandKind::ReadVersion
            | CommandKind::ReadSpeed
            | CommandKind::ReadPosition
            | CommandKind::ReadMotionStatus
            | CommandKind::ReadProximity
            | CommandKind::ReadAmbient => {
                count(0)?;
                match kind {
                    CommandKind::ReadVersion => Command::ReadVersion,
                    CommandKind::ReadSpeed => Command::ReadSpeed,
                    CommandKind::ReadPosition => Command::ReadPosition,
                    CommandKind::ReadMotionStatus => Command::ReadMotionStatus,
                    CommandKind::ReadProximity => Command::ReadProximity,
                    _ => Command::ReadAmbient,
                }
            }
            CommandKind::ReadAnalog => {
                count(1)?;
                Command::ReadAnalog {
                    channel: ranged(0, "channel", MAX_ANALOG_CHANNEL.into())?,
                }
            }
            CommandKind::SetProfile => {
                let wheel = |i: usize| -> Result<WheelProfile, CommandParseError> {
                    let max_speed = i32_at(i, "max_speed")?;
                    let acceleration = i32_at(i + 1, "acceleration")?;
                    Ok(WheelProfile {
                        max_speed,
                        acceleration,
                    })
                };
                match fields.len() {
                    2 => Command::SetProfile(Profile::Both(wheel(0)?)),
                    4 => Command::SetProfile(Profile::PerWheel {
                        left: wheel(0)?,
                        right: wheel(2)?,
                    }),
                    n => return Err(malformed(format!("expected 4 (or 2) arguments, got {n}"))),
                }
            }
            CommandKind::Led => {
                count(2)?;
                let led = ranged(0, "led", 1)?;
                let code = int(1, "action")?;
                let action = LedAction::from_code(code)
                    .ok_or_else(|| malformed(format!("action = {code} is out of range 0..=2")))?;
                Command::Led { led, action }
            }
            CommandKind::ReadBus => {
                count(1)?;
                Command::ReadBus {
                    address: ranged(0, "rel_address", MAX_BUS_ADDRESS.into())?,
                }
            }
            CommandKind::WriteBus => {
                count(2)?;
                Command::WriteBus {
                    data: ranged(0, "data", 255)?,
                    address: ranged(1, "rel_address", MAX_BUS_ADDRESS.into())?,
                }
            }
            CommandKind::Turret => return parse_turret(args_text),
        })
    }
}

fn parse_turret(args: Option<&str>) -> Result<Command, CommandParseError> {
    let malformed = |reason: String| CommandParseError::Malformed {
        command: "T",
        reason,
    };
    let args = args.ok_or_else(|| malformed("expected T,<id>,<order>".into()))?;
    let (id_text, order) = args
        .split_once(',')
        .ok_or_else(|| malformed("expected T,<id>,<order>".into()))?;
    let id = parse_int(id_text.trim_matches(' '))
        .filter(|v| (0..=i64::from(MAX_TURRET_ID)).contains(v))
        .ok_or_else(|| {
            malformed(format!(
                "turret id {id_text:?} is not in 0..={MAX_TURRET_ID}"
            ))
        })?;
    let order = order.trim_matches(' ');
    if !valid_turret_order(order) {
        return Err(malformed(format!(
            "turret order {order:?} must start with an upper-case letter"
        )));
    }
    Ok(Command::Turret {
        id: id as u8,
        order: order.to_string(),
    })
}

fn parse_tool(line: &str) -> Result<Command, CommandParseError> {
    let mut words = line.split(' ').filter(|w| !w.is_empty());
    let word = words.next().unwrap_or("");
    let arg = words.next();
    let extra = words.next();
    let malformed =
        |command: &'static str, reason: String| CommandParseError::Malformed { command, reason };
    let no_argument = |name: &'static str, tool: Tool| match arg {
        None => Ok(tool),
        Some(_) => Err(malformed(name, "takes no argument".into())),
    };
    let tool = match word {
        "restart" => no_argument("restart", Tool::Restart)?,
        "list" => no_argument("list", Tool::List)?,
        "k-team" => no_argument("k-team", Tool::KTeam)?,
        "k" if arg == Some("team") && extra.is_none() => Tool::KTeam,
        "net" => no_argument("net", Tool::Net)?,
        "memory" => no_argument("memory", Tool::Memory)?,
        "process" => no_argument("process", Tool::Process)?,
        "help" if extra.is_some() => {
            return Err(malformed("help", "takes at most one argument".into()))
        }
        "help" => match arg {
            None => Tool::Help(None),
            Some(m) if valid_word(m) => Tool::Help(Some(m.to_string())),
            Some(m) => return Err(malformed("help", format!("bad module name {m:?}"))),
        },
        "serial" => {
            let text = match (arg, extra) {
                (Some(t), None) => t,
                _ => return Err(malformed("serial", "expected serial <baud>".into())),
            };
            let baud = parse_int(text)
                .and_then(|v| u32::try_from(v).ok())
                .filter(|b| BAUD_RATES.contains(b))
                .ok_or_else(|| {
                    malformed(
                        "serial",
                        format!("baud {text:?} is not one of {BAUD_RATES:?}"),
                    )
                })?;
            Tool::Serial(baud)
        }
        _ => return Err(CommandParseError::Unknown(line.to_string())),
    };
    Ok(Command::Tool(tool))
}
