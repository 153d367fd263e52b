//! The client against the in-memory scripted transport: every detectable fault of a reply ends in
//! a typed error (never a value), retries happen only for idempotent commands, and the retry
//! budget is honoured. Table-driven.

use khepera::client::{Client, ClientConfig, ClientError, ErrorKind, Reaction, ScriptTransport};
use khepera::protocol::{Command, LedAction};

fn config() -> ClientConfig {
    ClientConfig {
        flush_on_open: false,
        ..ClientConfig::default()
    }
}

fn client(script: ScriptTransport) -> Client<ScriptTransport> {
    Client::new(script, config()).expect("script client")
}

/// A 400-character line with its terminator (the decoder's limit is 256).
const OVERLONG: &[u8] = &{
    let mut line = [b'7'; 402];
    line[0] = b'h';
    line[1] = b',';
    line[400] = b'\r';
    line[401] = b'\n';
    line
};

/// One H exchange whose only reply is `reply`: with retries=0 the client must report `want`.
#[test]
fn every_detectable_fault_of_a_reply_is_an_error() {
    let cases: &[(&str, &[u8], ErrorKind)] = &[
        ("non-ASCII byte", b"h,1\xff2,3\r\n", ErrorKind::BadReply),
        ("control byte", b"h,12,\x013\r\n", ErrorKind::BadReply),
        ("unknown letter", b"x,12,3\r\n", ErrorKind::BadReply),
        ("upper-case letter", b"H,12,3\r\n", ErrorKind::BadReply),
        ("too few fields", b"h,12\r\n", ErrorKind::BadReply),
        ("too many fields", b"h,1,2,3\r\n", ErrorKind::BadReply),
        ("not a number", b"h,1a,3\r\n", ErrorKind::BadReply),
        (
            "beyond 32 bits",
            b"h,99999999999,3\r\n",
            ErrorKind::BadReply,
        ),
        ("another command's reply", b"e,1,2\r\n", ErrorKind::BadReply),
        ("overlong line", OVERLONG, ErrorKind::BadReply),
        ("no terminator", b"h,12,3", ErrorKind::BadReply),
        ("missing reply", b"", ErrorKind::Timeout),
        (
            "command not found",
            b"Command not found\r\n",
            ErrorKind::CommandNotFound,
        ),
        (
            "protocol error",
            b"z,Protocol error\r\n",
            ErrorKind::Protocol,
        ),
        (
            "banner",
            b"ROM of minirobot KII, Edoardo Franzi\r\nSerial Communication Protocol\r\n",
            ErrorKind::Restarted,
        ),
    ];
    for (name, reply, want) in cases {
        let script = ScriptTransport::new().on("H", Reaction::Reply(reply.to_vec()));
        let mut c = Client::new(
            script,
            ClientConfig {
                retries: 0,
                stall_after: 5,
                ..config()
            },
        )
        .expect("client");
        let got = c.read_position();
        match got {
            Ok(v) => panic!("{name}: a faulty reply was returned as a value: {v:?}"),
            Err(e) => assert_eq!(e.kind(), *want, "{name}: {e}"),
        }
    }
}

/// Range errors are refused before anything is sent.
#[test]
fn out_of_range_values_are_not_sent() {
    let mut c = client(ScriptTransport::new());
    let calls: Vec<(&str, Result<(), ClientError>)> = vec![
        ("D 128", c.set_speed(128, 0)),
        ("D -128", c.set_speed(0, -128)),
        ("P 256", c.set_pwm(256, 0)),
        ("L 2", c.led(2, LedAction::On)),
        ("C 2^23", c.move_to(1 << 23, 0)),
        ("W 64", c.write_bus(1, 64)),
        ("I 7", c.read_analog(7).map(|_| ())),
        ("R 64", c.read_bus(64).map(|_| ())),
        ("T 32", c.turret(32, "B").map(|_| ())),
    ];
    for (name, result) in calls {
        assert_eq!(result.unwrap_err().kind(), ErrorKind::Range, "{name}");
    }
    assert!(c.transport_mut().sent().is_empty());
}

/// An idempotent command is retried after each kind of bad reply; a good reply then wins.
#[test]
fn idempotent_commands_are_retried_until_a_good_reply() {
    let faults: &[&[u8]] = &[
        b"h,1\xff,2\r\n",
        b"",
        b"Command not found\r\n",
        b"z,Protocol error\r\n",
        b"h,1\r\n",
    ];
    for fault in faults {
        let script = ScriptTransport::new()
            .on("H", Reaction::Reply(fault.to_vec()))
            .reply("H", "h,7,-7");
        let mut c = client(script);
        let h = c.read_position().expect("second attempt answers");
        assert_eq!((h.left, h.right), (7, -7), "{fault:?}");
        assert_eq!(c.transport_mut().sent(), ["H", "H"], "{fault:?}");
    }
}

/// The retry budget: `retries` extra attempts, then the error of the last one.
#[test]
fn the_retry_budget_is_bounded() {
    for retries in [0u32, 1, 3] {
        let mut script = ScriptTransport::new();
        for _ in 0..=retries {
            script = script.on("N", Reaction::Reply(b"n,1,2,3\r\n".to_vec()));
        }
        let mut c = Client::new(
            script,
            ClientConfig {
                retries,
                ..config()
            },
        )
        .expect("client");
        match c.read_proximity() {
            Err(ClientError::BadReply { attempts, .. }) => assert_eq!(attempts, retries + 1),
            other => panic!("retries {retries}: {other:?}"),
        }
        assert_eq!(c.transport_mut().remaining(), 0);
    }
}

/// Non-idempotent commands are sent once whatever happens.
#[test]
fn non_idempotent_commands_are_never_retried() {
    let cases: Vec<(&str, Command)> = vec![
        ("L,1,2", Command::led(1, LedAction::Toggle).unwrap()),
        ("T,1,B", Command::turret(1, "B").unwrap()),
        ("R,3", Command::read_bus(3).unwrap()),
    ];
    for (line, command) in cases {
        let script = ScriptTransport::new().on(line, Reaction::Silence);
        let mut c = client(script);
        let err = c.execute(&command).unwrap_err();
        assert_eq!(err.kind(), ErrorKind::Timeout, "{line}: {err}");
        assert_eq!(c.transport_mut().sent(), [line]);
    }
}

/// Stale replies (a late answer to an earlier command) are skipped; the right one is taken.
#[test]
fn a_stale_reply_is_skipped() {
    let script = ScriptTransport::new().on("E", Reaction::Reply(b"d\r\ne,3,4\r\n".to_vec()));
    let mut c = client(script);
    let e = c.read_speed().expect("speed");
    assert_eq!((e.left, e.right), (3, 4));
}

/// Repeated silence is a stall, an isolated one a timeout.
#[test]
fn repeated_silence_is_a_stall() {
    let script = ScriptTransport::new()
        .on("H", Reaction::Silence)
        .on("H", Reaction::Silence)
        .on("H", Reaction::Silence)
        .on("H", Reaction::Silence);
    let mut c = client(script);
    assert_eq!(c.read_position().unwrap_err().kind(), ErrorKind::Stalled);

    let script = ScriptTransport::new().on("L,0,2", Reaction::Silence);
    let mut c = client(script);
    assert_eq!(
        c.led(0, LedAction::Toggle).unwrap_err().kind(),
        ErrorKind::Timeout
    );
}

/// The banner on open is flushed silently; a banner later is a restart, reported once.
#[test]
fn banner_on_open_is_flushed_and_a_later_one_is_a_restart() {
    let banner = b"ROM of minirobot KII, Edoardo Franzi, September 1, 2001 Rev. 6.01\r\nSerial Communication Protocol\r\n";
    let script = ScriptTransport::new()
        .with_input(banner)
        .reply("B", "b,6.01,6.00")
        .on("H", Reaction::Reply(banner.to_vec()))
        .reply("H", "h,0,0");
    let mut c = Client::new(script, ClientConfig::default()).expect("open");
    assert_eq!(c.version().expect("version").bios.to_string(), "6.01");
    assert_eq!(c.restarts(), 0);
    assert_eq!(c.read_position().unwrap_err().kind(), ErrorKind::Restarted);
    assert_eq!(c.restarts(), 1);
    assert_eq!(c.read_position().expect("after restart").left, 0);
}

/// An unplugged link is an I/O error, without reconnect.
#[test]
fn an_unplugged_link_is_an_io_error() {
    let script = ScriptTransport::new().on("H", Reaction::Unplug);
    let mut c = client(script);
    assert_eq!(c.read_position().unwrap_err().kind(), ErrorKind::Io);
    assert_eq!(c.read_position().unwrap_err().kind(), ErrorKind::Io);
}

/// Pipelined commands are matched to their replies in order, and a missing one is refetched.
#[test]
fn pipelining_matches_replies_in_order() {
    let script = ScriptTransport::new()
        .reply("B", "b,1.00,2.00")
        .on("H", Reaction::Silence)
        .reply("K", "k,1,1,0,1,1,0")
        .reply("H", "h,5,6");
    let mut c = client(script);
    let commands = [
        Command::ReadVersion,
        Command::ReadPosition,
        Command::ReadMotionStatus,
    ];
    let results = c.pipeline(&commands);
    assert!(results.iter().all(Result::is_ok), "{results:?}");
    assert_eq!(
        results[1].as_ref().ok(),
        Some(&khepera::protocol::Response::Position { left: 5, right: 6 })
    );
}

/// `pipeline_once` judges each line against the next unanswered command.
#[test]
fn pipelined_replies_are_matched_in_order_or_reported() {
    type Want = [Result<(), ErrorKind>; 3];
    let cases: &[(&str, &[u8], Want)] = &[
        (
            "all answered",
            b"b,1.00,2.00\r\nh,5,6\r\nk,1,1,0,1,1,0\r\n",
            [Ok(()), Ok(()), Ok(())],
        ),
        (
            "the middle reply lost",
            b"b,1.00,2.00\r\nk,1,1,0,1,1,0\r\n",
            [Ok(()), Err(ErrorKind::BadReply), Ok(())],
        ),
        (
            "the middle reply garbled",
            b"b,1.00,2.00\r\nh,\xff\r\nk,1,1,0,1,1,0\r\n",
            [Ok(()), Err(ErrorKind::BadReply), Ok(())],
        ),
        (
            "a stale reply first",
            b"d\r\nb,1.00,2.00\r\nh,5,6\r\nk,1,1,0,1,1,0\r\n",
            [Ok(()), Ok(()), Ok(())],
        ),
        (
            "the last one missing",
            b"b,1.00,2.00\r\nh,5,6\r\n",
            [Ok(()), Ok(()), Err(ErrorKind::Timeout)],
        ),
        (
            "a restart midway",
            b"b,1.00,2.00\r\nROM of minirobot KII\r\n",
            [Ok(()), Err(ErrorKind::Restarted), Err(ErrorKind::Restarted)],
        ),
        (
            "an error reply",
            b"b,1.00,2.00\r\nz,Protocol error\r\nk,1,1,0,1,1,0\r\n",
            [Ok(()), Err(ErrorKind::Protocol), Ok(())],
        ),
    ];
    for (name, replies, want) in cases {
        // The script answers the whole burst on the last line.
        let script = ScriptTransport::new()
            .on("B", Reaction::Silence)
            .on("H", Reaction::Silence)
            .on("K", Reaction::Reply(replies.to_vec()));
        let mut c = client(script);
        let got: Vec<Result<(), ErrorKind>> = c
            .pipeline_once(&[
                Command::ReadVersion,
                Command::ReadPosition,
                Command::ReadMotionStatus,
            ])
            .into_iter()
            .map(|r| r.map(|_| ()).map_err(|e| e.kind()))
            .collect();
        assert_eq!(got, want.to_vec(), "{name}");
    }
}

type Outcome = (
    Result<khepera::client::Wheels, ErrorKind>,
    Result<[u16; 8], ErrorKind>,
    Result<(), ErrorKind>,
);

fn session<T: khepera::client::Transport>(c: &mut Client<T>) -> Outcome {
    (
        c.read_position().map_err(|e| e.kind()),
        c.read_proximity().map_err(|e| e.kind()),
        c.stop().map_err(|e| e.kind()),
    )
}

/// A session recorded through `LoggingTransport` replays to the same results, offline.
#[test]
fn a_recorded_session_replays_to_the_same_results() {
    use khepera::client::{LoggingTransport, ReplayTransport};
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("session.log");
    let script = ScriptTransport::new()
        .with_input(b"ROM of minirobot KII\r\nSerial Communication Protocol\r\n")
        .on("H", Reaction::Reply(b"h,1\xff\r\n".to_vec()))
        .reply("H", "h,4,5")
        .reply("N", "n,1,2,3,4,5,6,7,8")
        .reply("D,0,0", "d");
    let logged = LoggingTransport::create(script, &path).expect("log");
    let mut live = Client::new(logged, ClientConfig::default()).expect("live");
    let recorded = session(&mut live);
    drop(live);
    let replay = ReplayTransport::open(&path).expect("replay");
    let mut offline = Client::new(replay, ClientConfig::default()).expect("offline");
    assert_eq!(session(&mut offline), recorded);
    assert!(recorded.0.is_ok() && recorded.1.is_ok() && recorded.2.is_ok());
    // A run that diverges from the recording is an I/O error, not a silent pass.
    let replay = ReplayTransport::open(&path).expect("replay");
    let mut diverged = Client::new(replay, ClientConfig::default()).expect("diverged");
    assert_eq!(diverged.read_speed().unwrap_err().kind(), ErrorKind::Io);
}

/// Out-of-range and ill-shaped values in every kind of reply are errors, not values.
#[test]
fn out_of_range_reply_fields_are_errors() {
    let cases: &[(&str, Command, &str)] = &[
        ("N", Command::ReadProximity, "n,1,2,3,4,5,6,7,1024"),
        ("N", Command::ReadProximity, "n,1,2,3,4,5,6,7,-1"),
        ("N", Command::ReadProximity, "n,1,2,3,4,5,6,7"),
        ("O", Command::ReadAmbient, "o,1,2,3,4,5,6,7,8,9"),
        ("K", Command::ReadMotionStatus, "k,1,3,0,1,1,0"),
        ("K", Command::ReadMotionStatus, "k,2,1,0,1,1,0"),
        ("I,6", Command::ReadAnalog { channel: 6 }, "i,5000"),
        ("B", Command::ReadVersion, "b,5.01"),
        ("B", Command::ReadVersion, "b,5 01,5.00"),
        ("B", Command::ReadVersion, "b,0.1.0,0.1.0"),
        ("E", Command::ReadSpeed, "e,1,x"),
        ("D,0,0", Command::SetSpeed { left: 0, right: 0 }, "d,1"),
        (
            "T,1,B",
            Command::Turret {
                id: 1,
                order: "B".into(),
            },
            "t,2,b,1",
        ),
    ];
    for (line, command, reply) in cases {
        let script = ScriptTransport::new().reply(line, reply);
        let mut c = Client::new(
            script,
            ClientConfig {
                retries: 0,
                ..config()
            },
        )
        .expect("client");
        match c.execute(command) {
            Ok(v) => panic!("{reply:?} was returned as {v:?}"),
            Err(e) => assert_eq!(e.kind(), ErrorKind::BadReply, "{reply:?}: {e}"),
        }
    }
}

/// A duplicate reply left over from an earlier exchange is never taken for the next command's.
#[test]
fn a_leftover_duplicate_is_not_the_next_answer() {
    let script = ScriptTransport::new()
        .on("H", Reaction::Reply(b"h,1,1\r\nh,1,1\r\n".to_vec()))
        .reply("H", "h,2,2");
    let mut c = client(script);
    assert_eq!(c.read_position().expect("first").left, 1);
    assert_eq!(c.read_position().expect("second").left, 2);
}

/// `stop_on_drop` sends D,0,0 when the borrow ends, also when the motion failed with `?`.
#[test]
fn stop_on_drop_stops_the_robot_even_after_an_error() {
    let script = ScriptTransport::new()
        .reply("D,10,10", "d")
        .on("N", Reaction::Reply(b"n,\xff\r\n".to_vec()))
        .reply("D,0,0", "d");
    let mut c = Client::new(
        script,
        ClientConfig {
            retries: 0,
            ..config()
        },
    )
    .expect("client");
    let motion = |c: &mut Client<ScriptTransport>| -> Result<(), ClientError> {
        let mut robot = c.stop_on_drop();
        robot.set_speed(10, 10)?;
        robot.read_proximity()?;
        Ok(())
    };
    assert_eq!(motion(&mut c).unwrap_err().kind(), ErrorKind::BadReply);
    assert_eq!(c.transport_mut().sent(), ["D,10,10", "N", "D,0,0"]);
}

/// With `reconnect`, a cable glitch is retried transparently, a reboot behind it is reported.
#[test]
fn reconnect_retries_a_glitch_and_reports_a_reboot() {
    let banner: &[u8] = b"ROM of minirobot KII\r\nSerial Communication Protocol\r\n";
    let cases: &[(&str, &[u8], &[ErrorKind])] = &[
        ("cable glitch", b"", &[]),
        ("reboot", banner, &[ErrorKind::Restarted]),
    ];
    for (name, greeting, errors) in cases {
        let script = ScriptTransport::new()
            .on("H", Reaction::Unplug)
            .reply("H", "h,3,3")
            .reconnectable(greeting);
        let mut c = Client::new(
            script,
            ClientConfig {
                reconnect: true,
                ..config()
            },
        )
        .expect("client");
        let mut got = Vec::new();
        let value = loop {
            match c.read_position() {
                Ok(h) => break h,
                Err(e) if got.len() < 3 => got.push(e.kind()),
                Err(e) => panic!("{name}: {e}"),
            }
        };
        assert_eq!(&got, errors, "{name}");
        assert_eq!((value.left, value.right), (3, 3), "{name}");
    }
    // Without `reconnect` the same glitch is an I/O error.
    let script = ScriptTransport::new()
        .on("H", Reaction::Unplug)
        .reconnectable(b"");
    let mut c = client(script);
    assert_eq!(c.read_position().unwrap_err().kind(), ErrorKind::Io);
}
