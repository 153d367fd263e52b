//! Property tests: round trips of every valid command and reply, no panics on arbitrary input,
//! and the line decoder's resynchronisation and chunking invariance.

use khepera_protocol::command::{BAUD_RATES, MAX_POSITION_TARGET, MAX_PWM, MAX_SPEED};
use khepera_protocol::FirmwareVersion;
use khepera_protocol::{
    AckKind, Command, ControlMode, Eol, LedAction, LineDecoder, LineError, Profile, Response, Tool,
    WheelProfile, DEFAULT_MAX_LINE,
};
use proptest::prelude::*;
use proptest::sample::select;

fn wheel_profile() -> impl Strategy<Value = WheelProfile> {
    (0..=127i32, 0..=255i32).prop_map(|(max_speed, acceleration)| WheelProfile {
        max_speed,
        acceleration,
    })
}

fn tool() -> impl Strategy<Value = Tool> {
    prop_oneof![
        Just(Tool::Restart),
        Just(Tool::List),
        Just(Tool::KTeam),
        Just(Tool::Net),
        Just(Tool::Memory),
        Just(Tool::Process),
        Just(Tool::Help(None)),
        "[A-Za-z0-9_-]{1,32}".prop_map(|m| Tool::Help(Some(m))),
        select(BAUD_RATES.to_vec()).prop_map(Tool::Serial),
    ]
}

/// Every valid command: each variant with its arguments drawn from their whole valid range.
fn command() -> impl Strategy<Value = Command> {
    let speed = -MAX_SPEED..=MAX_SPEED;
    let pwm = -MAX_PWM..=MAX_PWM;
    let target = -MAX_POSITION_TARGET..=MAX_POSITION_TARGET;
    let pid = (any::<i32>(), any::<i32>(), any::<i32>());
    prop_oneof![
        pid.prop_map(|(kp, ki, kd)| Command::SetSpeedPid { kp, ki, kd }),
        Just(Command::ReadVersion),
        (target.clone(), target)
            .prop_map(|(left, right)| Command::SetPositionTarget { left, right }),
        (speed.clone(), speed).prop_map(|(left, right)| Command::SetSpeed { left, right }),
        Just(Command::ReadSpeed),
        pid.prop_map(|(kp, ki, kd)| Command::SetPositionPid { kp, ki, kd }),
        (any::<i32>(), any::<i32>())
            .prop_map(|(left, right)| Command::SetPositionCounters { left, right }),
        Just(Command::ReadPosition),
        (0..=6u8).prop_map(|channel| Command::ReadAnalog { channel }),
        wheel_profile().prop_map(|p| Command::SetProfile(Profile::Both(p))),
        (wheel_profile(), wheel_profile())
            .prop_map(|(left, right)| Command::SetProfile(Profile::PerWheel { left, right })),
        Just(Command::ReadMotionStatus),
        (
            0..=1u8,
            select(vec![LedAction::Off, LedAction::On, LedAction::Toggle])
        )
            .prop_map(|(led, action)| Command::Led { led, action }),
        Just(Command::ReadProximity),
        Just(Command::ReadAmbient),
        (pwm.clone(), pwm).prop_map(|(left, right)| Command::SetPwm { left, right }),
        (0..=63u8).prop_map(|address| Command::ReadBus { address }),
        (0..=31u8, "[A-Z]([ -~]{0,40}[!-~])?")
            .prop_map(|(id, order)| Command::Turret { id, order }),
        (any::<u8>(), 0..=63u8).prop_map(|(data, address)| Command::WriteBus { data, address }),
        tool().prop_map(Command::Tool),
    ]
}

fn wheel_status() -> impl Strategy<Value = khepera_protocol::WheelStatus> {
    (
        any::<bool>(),
        select(vec![
            ControlMode::Speed,
            ControlMode::Position,
            ControlMode::Pwm,
        ]),
        any::<i32>(),
    )
        .prop_map(|(on_target, mode, error)| khepera_protocol::WheelStatus {
            on_target,
            mode,
            error,
        })
}

/// Every valid reply.
fn response() -> impl Strategy<Value = Response> {
    let version = (0..=99u8, 0..=99u8).prop_map(|(major, minor)| FirmwareVersion { major, minor });
    let speed = -254..=254i32;
    let readings = prop::array::uniform8(0..=1023u16);
    prop_oneof![
        select(AckKind::ALL.to_vec()).prop_map(Response::Ack),
        (version.clone(), version)
            .prop_map(|(bios, protocol)| Response::Version { bios, protocol }),
        (speed.clone(), speed).prop_map(|(left, right)| Response::Speed { left, right }),
        (any::<i32>(), any::<i32>()).prop_map(|(left, right)| Response::Position { left, right }),
        (0..=1023u16).prop_map(Response::Analog),
        (wheel_status(), wheel_status())
            .prop_map(|(left, right)| Response::MotionStatus { left, right }),
        readings.clone().prop_map(Response::Proximity),
        readings.prop_map(Response::Ambient),
        any::<u8>().prop_map(Response::BusByte),
        (0..=31u8, "[ -~]{0,60}").prop_map(|(id, reply)| Response::Turret { id, reply }),
        Just(Response::CommandNotFound),
        "[ -~]{0,60}".prop_map(Response::Error),
    ]
}

fn eol() -> impl Strategy<Value = Eol> {
    select(vec![Eol::Lf, Eol::Cr, Eol::CrLf])
}

/// Text close to the protocol's alphabet, to reach deep into the parsers.
fn protocol_like() -> impl Strategy<Value = String> {
    prop_oneof![
        "[A-Za-z][A-Za-z0-9,+. -]{0,40}",
        "[ABCDEFGHIJKLNOPRTW](,-?[0-9]{1,12}){0,6}",
        "[abcdefhijklnoprtwz](,-?[0-9]{1,12}){0,9}",
        "(restart|help|list|serial)( [A-Za-z0-9]{0,8}){0,3}",
        any::<String>(),
    ]
}

fn decode_all(decoder: &mut LineDecoder) -> Vec<Result<String, LineError>> {
    std::iter::from_fn(|| decoder.next_line()).collect()
}

/// A byte stream mixing valid command and reply lines, garbage and terminators.
fn stream() -> impl Strategy<Value = Vec<u8>> {
    let piece = prop_oneof![
        (command(), eol()).prop_map(|(c, e)| c.encode(e).expect("valid command")),
        response().prop_map(|r| r.encode().expect("valid reply")),
        prop::collection::vec(any::<u8>(), 0..40),
        select(vec![b"\r".to_vec(), b"\n".to_vec(), b"\r\n".to_vec()]),
    ];
    prop::collection::vec(piece, 0..12).prop_map(|pieces| pieces.concat())
}

proptest! {
    #[test]
    fn every_valid_command_round_trips(c in command(), eol in eol()) {
        prop_assert_eq!(c.validate(), Ok(()));
        let line = c.to_line().expect("valid command encodes");
        prop_assert_eq!(Command::parse(&line), Ok(c.clone()));
        let mut decoder = LineDecoder::default();
        decoder.push(&c.encode(eol).expect("valid command encodes"));
        prop_assert_eq!(decode_all(&mut decoder), vec![Ok(line)]);
    }

    #[test]
    fn every_valid_reply_round_trips(r in response()) {
        prop_assert_eq!(r.validate(), Ok(()));
        let line = r.to_line().expect("valid reply encodes");
        prop_assert_eq!(Response::parse(&line), Ok(r.clone()));
        let bytes = r.encode().expect("valid reply encodes");
        prop_assert!(bytes.ends_with(b"\r\n"));
        let mut decoder = LineDecoder::default();
        decoder.push(&bytes);
        prop_assert_eq!(decode_all(&mut decoder), vec![Ok(line)]);
    }

    #[test]
    fn a_letter_in_a_numeric_reply_is_refused(
        r in response().prop_filter("numeric replies", |r| {
            matches!(r.letter(), Some('e' | 'h' | 'i' | 'k' | 'n' | 'o' | 'r')) && r.to_line().is_ok_and(|l| l.len() > 1)
        }),
        at in any::<prop::sample::Index>(),
        by in "[!-~]".prop_filter("not a digit nor a sign", |s| !s.starts_with(|c: char| c.is_ascii_digit() || c == '-')),
    ) {
        let line = r.to_line().expect("valid reply");
        let at = 1 + at.index(line.len() - 1);
        let mut changed = line.clone().into_bytes();
        changed[at] = by.as_bytes()[0];
        let changed = String::from_utf8(changed).expect("ASCII");
        if changed != line {
            prop_assert!(Response::parse(&changed).is_err(), "{} accepted as {:?}", changed, Response::parse(&changed));
        }
    }

    #[test]
    fn command_parse_never_panics_and_is_stable(text in protocol_like()) {
        if let Ok(c) = Command::parse(&text) {
            // A line the firmware accepts re-encodes (unless out of range) to an equivalent one.
            if let Ok(line) = c.to_line() {
                prop_assert_eq!(Command::parse(&line), Ok(c));
            }
        }
    }

    #[test]
    fn reply_parse_never_panics_and_is_stable(text in protocol_like()) {
        if let Ok(r) = Response::parse(&text) {
            let line = r.to_line().expect("a parsed reply is valid");
            prop_assert_eq!(Response::parse(&line), Ok(r));
        }
    }

    #[test]
    fn parsers_never_panic_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = Command::parse(&text);
        let _ = Response::parse(&text);
    }

    #[test]
    fn decoder_never_panics_and_bounds_its_lines(
        bytes in prop::collection::vec(any::<u8>(), 0..2000),
        max_line in 1usize..300,
    ) {
        let mut decoder = LineDecoder::new(max_line);
        decoder.push(&bytes);
        for line in decode_all(&mut decoder).into_iter().flatten() {
            prop_assert!(!line.is_empty() && line.len() <= max_line);
            prop_assert!(line.bytes().all(|b| (0x20..=0x7e).contains(&b)));
        }
    }

    #[test]
    fn decoder_resynchronises_after_garbage(
        garbage in prop::collection::vec(any::<u8>(), 0..600),
        c in command(),
        eol in eol(),
    ) {
        let mut decoder = LineDecoder::default();
        decoder.push(&garbage);
        decoder.push(b"\n");
        decoder.push(&c.encode(eol).expect("valid command"));
        let items = decode_all(&mut decoder);
        let line = c.to_line().expect("valid command");
        prop_assert_eq!(items.last(), Some(&Ok(line)));
        // Garbage costs at most the lines it holds, and an overlong one is reported once.
        let too_long = items.iter().filter(|i| matches!(i, Err(LineError::TooLong { .. }))).count();
        prop_assert!(too_long <= garbage.len() / (DEFAULT_MAX_LINE + 1));
    }

    #[test]
    fn chunking_does_not_change_the_lines(bytes in stream(), max_line in 8usize..64) {
        let mut whole = LineDecoder::new(max_line);
        whole.push(&bytes);
        let want = decode_all(&mut whole);
        for chunk in 1..=bytes.len().max(1) {
            let mut decoder = LineDecoder::new(max_line);
            let mut got = Vec::new();
            for piece in bytes.chunks(chunk) {
                decoder.push(piece);
                got.extend(decode_all(&mut decoder));
            }
            prop_assert_eq!(&got, &want, "chunk size {}", chunk);
        }
    }
}
