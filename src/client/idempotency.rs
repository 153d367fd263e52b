//! Which commands may be sent twice without doubling an effect, and so may be retried.

use khepera_protocol::{Command, LedAction};

/// Whether repeating a command can change the outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Idempotency {
    /// Sending it twice leaves the robot as sending it once: retried after a missing or garbled
    /// reply.
    Idempotent,
    /// A repetition may double an effect or its effect is unknown: sent once, never retried.
    NotIdempotent,
}

/// The idempotency of a command and why, as documented in `docs/bridge.md`'s table.
///
/// | Command | Class | Why |
/// |---|---|---|
/// | `A`, `F` (PID gains), `J` (profile) | idempotent | they set values |
/// | `B`, `E`, `H`, `I`, `K`, `N`, `O` | idempotent | reads without side effects |
/// | `C` (position target) | idempotent | the target is absolute; a repeat re-targets the same point |
/// | `D` (speed), `P` (PWM) | idempotent | they set values |
/// | `G` (set counters) | idempotent | it sets values (a repeat also forgets motion between the two) |
/// | `L` off/on | idempotent | it sets a state |
/// | `L` toggle | **not** | a repeat undoes it |
/// | `R` (bus read) | **not** | an extension-bus register may clear on read (FIFOs, flags) |
/// | `W` (bus write) | idempotent | it writes a value to an address |
/// | `T` (turret order) | **not** | the turret's semantics are unknown to the client |
/// | tools (`restart`, `help`, `list`, `serial`) | **not** | multi-line or state-changing |
pub fn idempotency(command: &Command) -> Idempotency {
    use Idempotency::{Idempotent, NotIdempotent};
    match command {
        Command::Led {
            action: LedAction::Toggle,
            ..
        } => NotIdempotent,
        Command::ReadBus { .. } | Command::Turret { .. } | Command::Tool(_) => NotIdempotent,
        Command::SetSpeedPid { .. }
        | Command::ReadVersion
        | Command::SetPositionTarget { .. }
        | Command::SetSpeed { .. }
        | Command::ReadSpeed
        | Command::SetPositionPid { .. }
        | Command::SetPositionCounters { .. }
        | Command::ReadPosition
        | Command::ReadAnalog { .. }
        | Command::SetProfile(_)
        | Command::ReadMotionStatus
        | Command::Led { .. }
        | Command::ReadProximity
        | Command::ReadAmbient
        | Command::SetPwm { .. }
        | Command::WriteBus { .. } => Idempotent,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use khepera_protocol::Tool;

    #[test]
    fn the_documented_table() {
        let cases = [
            ("C,10,10", Idempotency::Idempotent),
            ("G,0,0", Idempotency::Idempotent),
            ("D,0,0", Idempotency::Idempotent),
            ("W,1,2", Idempotency::Idempotent),
            ("L,1,1", Idempotency::Idempotent),
            ("L,1,2", Idempotency::NotIdempotent),
            ("T,1,B", Idempotency::NotIdempotent),
            ("R,3", Idempotency::NotIdempotent),
            ("H", Idempotency::Idempotent),
        ];
        for (line, want) in cases {
            let c = Command::parse(line).expect(line);
            assert_eq!(idempotency(&c), want, "{line}");
        }
        assert_eq!(
            idempotency(&Command::Tool(Tool::Restart)),
            Idempotency::NotIdempotent
        );
    }
}
