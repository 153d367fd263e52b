//! The link side of the controller: which client errors a poll survives, and encoder readings
//! guarded against replies that are corrupted yet still parse.

use crate::client::{Client, ClientError, ErrorKind, Transport};

/// Consecutive failed K/N polls (after the client's retries) tolerated within one move.
pub(crate) const MAX_POLL_FAILURES: usize = 10;

/// Readings of H taken to confirm an encoder count that is not the expected target.
const ENCODER_READS: usize = 5;

/// Pulses an encoder may end away from its C target and still count as on target.
const TARGET_TOLERANCE: i64 = 2;

/// Whether a client error may go away on the next exchange (a garbled, missing or refused
/// reply), as opposed to a dead, stalled or restarted robot.
pub(crate) fn transient(e: &ClientError) -> bool {
    matches!(
        e.kind(),
        ErrorKind::BadReply | ErrorKind::Timeout | ErrorKind::Protocol | ErrorKind::CommandNotFound
    )
}

/// Reads the encoders (H), guarding the odometry against a corrupted reply that still parses
/// (a dropped digit, which no client of this checksum-less protocol can detect): a reading within
/// [`TARGET_TOLERANCE`] of the expected C target is taken at once; otherwise H is read again until
/// two consecutive readings agree (at most [`ENCODER_READS`] reads; then the last one).
pub(crate) fn read_encoders<T: Transport>(
    robot: &mut Client<T>,
    expected: Option<(i64, i64)>,
) -> Result<(i64, i64), ClientError> {
    let mut previous: Option<(i64, i64)> = None;
    let mut last_error = None;
    for _ in 0..ENCODER_READS {
        let h = match robot.read_position() {
            Ok(h) => (i64::from(h.left), i64::from(h.right)),
            Err(e) if transient(&e) => {
                last_error = Some(e);
                continue;
            }
            Err(e) => return Err(e),
        };
        let on_target = expected.is_some_and(|t| {
            (h.0 - t.0).abs() <= TARGET_TOLERANCE && (h.1 - t.1).abs() <= TARGET_TOLERANCE
        });
        if on_target || previous == Some(h) {
            return Ok(h);
        }
        if previous.is_some() {
            log::warn!("encoder readings disagree: {previous:?} then {h:?}; reading again");
        }
        previous = Some(h);
    }
    match (previous, last_error) {
        (Some(h), _) => Ok(h),
        (None, Some(e)) => Err(e),
        (None, None) => Err(ClientError::Usage {
            command: "H".into(),
            problem: "no encoder reading was taken".into(),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::client::{ClientConfig, Reaction, ScriptTransport};

    fn client(replies: &[&str]) -> Client<ScriptTransport> {
        let mut script = ScriptTransport::new();
        for r in replies {
            script = script.reply("H", r);
        }
        let config = ClientConfig {
            flush_on_open: false,
            ..ClientConfig::default()
        };
        Client::new(script, config).unwrap()
    }

    #[test]
    fn encoder_readings_are_confirmed() {
        // (expected target, H replies, result, H commands sent)
        type Case<'a> = (Option<(i64, i64)>, &'a [&'a str], (i64, i64), usize);
        let cases: [Case<'_>; 5] = [
            (Some((100, 100)), &["h,100,100"], (100, 100), 1),
            (Some((100, 100)), &["h,101,98"], (101, 98), 1),
            // A dropped digit (10 instead of 100) parses; the next reading is on target.
            (Some((100, 100)), &["h,10,100", "h,100,100"], (100, 100), 2),
            // No target known (the start): two readings must agree.
            (None, &["h,5,-5", "h,5,-5"], (5, -5), 2),
            // The robot really is elsewhere: two agreeing readings are believed.
            (
                Some((100, 100)),
                &["h,70,70", "h,7,70", "h,7,70"],
                (7, 70),
                3,
            ),
        ];
        for (expected, replies, want, sent) in cases {
            let mut c = client(replies);
            assert_eq!(
                read_encoders(&mut c, expected).unwrap(),
                want,
                "{replies:?}"
            );
            assert_eq!(c.transport_mut().sent().len(), sent, "{replies:?}");
        }
    }

    #[test]
    fn a_dead_link_is_not_transient() {
        let script = ScriptTransport::new().on("H", Reaction::Unplug);
        let mut c = Client::new(
            script,
            ClientConfig {
                flush_on_open: false,
                ..ClientConfig::default()
            },
        )
        .unwrap();
        let e = read_encoders(&mut c, None).unwrap_err();
        assert!(!transient(&e), "{e}");
    }
}
