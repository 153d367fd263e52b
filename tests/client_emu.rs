//! The client against the real emulator binary over a real pty: the typed API, the conformance
//! suite through injected corruption, detectable faults never returned as values, stalls,
//! restarts, an unplugged port (emulator killed) and `--reconnect`.

mod common;

use std::time::Duration;

use common::{Emulator, Options};
use khepera::client::conformance;
use khepera::client::{
    open_serial, Client, ClientConfig, ErrorKind, LoggingTransport, OpenError, SerialTransport,
};
use khepera::protocol::{ControlMode, LedAction, Profile, WheelProfile};

fn fast() -> ClientConfig {
    ClientConfig {
        base_timeout: Duration::from_millis(150),
        quiet: Duration::from_millis(20),
        tool_timeout: Duration::from_millis(500),
        ..ClientConfig::default()
    }
}

fn connect(emu: &Emulator, config: ClientConfig) -> Client<SerialTransport> {
    open_serial(&emu.link, 9600, config).unwrap_or_else(|e| panic!("open {:?}: {e}", emu.link))
}

fn faulty(spec: &str) -> Emulator {
    Emulator::start(Options {
        faults: Some(spec.into()),
        ..Options::default()
    })
}

#[test]
fn the_typed_api_drives_the_emulator() {
    let emu = Emulator::start(Options::default());
    let mut robot = connect(&emu, fast());
    assert_eq!(robot.version().expect("B").bios.to_string(), "6.01");
    robot.set_position_counters(0, 0).expect("G");
    robot
        .set_profile(Profile::PerWheel {
            left: WheelProfile::RESET,
            right: WheelProfile::RESET,
        })
        .expect("J");
    robot.move_to(1000, -1000).expect("C");
    let k = robot
        .wait_on_target(Duration::from_secs(20), Duration::from_millis(10))
        .expect("on target");
    assert_eq!([k.left.mode, k.right.mode], [ControlMode::Position; 2]);
    let h = robot.read_position().expect("H");
    assert!(
        (h.left - 1000).abs() <= 10 && (h.right + 1000).abs() <= 10,
        "{h:?}"
    );
    robot.set_speed(5, 5).expect("D");
    assert_eq!(
        robot.motion_status().expect("K").left.mode,
        ControlMode::Speed
    );
    robot.set_pwm(30, 30).expect("P");
    assert_eq!(
        robot.motion_status().expect("K").right.mode,
        ControlMode::Pwm
    );
    robot.stop().expect("stop");
    assert!(robot
        .read_proximity()
        .expect("N")
        .iter()
        .all(|v| *v <= 1023));
    assert!(robot.read_ambient().expect("O").iter().all(|v| *v <= 1023));
    robot.read_analog(6).expect("I");
    robot.read_speed().expect("E");
    for action in [LedAction::On, LedAction::Off, LedAction::Toggle] {
        robot.led(1, action).expect("L");
    }
    robot.write_bus(7, 3).expect("W");
    robot.read_bus(3).expect("R");
    robot.set_speed_pid(3800, 800, 100).expect("A");
    robot.set_position_pid(3000, 20, 4000).expect("F");
    assert_eq!(robot.restarts(), 0);
}

#[test]
fn conformance_passes_through_one_percent_corruption() {
    let emu = faulty("corrupt=0.01");
    let mut robot = connect(&emu, fast());
    let options = conformance::Options {
        attempts: 6,
        ..conformance::Options::default()
    };
    let results = conformance::run(&mut robot, &options, |_| {});
    let failed: Vec<String> = results
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.line())
        .collect();
    assert!(results.len() > 50, "only {} checks ran", results.len());
    assert!(failed.is_empty(), "failed checks:\n{failed:#?}");
}

#[test]
fn corrupted_replies_are_detected_never_returned() {
    let emu = faulty("corrupt=0.05");
    let mut robot = connect(
        &emu,
        ClientConfig {
            retries: 0,
            ..fast()
        },
    );
    // Counters at a known value while the robot stands still: every value read must be exactly it.
    let mut set = false;
    for _ in 0..20 {
        if robot.set_position_counters(1234, -5678).is_ok() {
            set = true;
            break;
        }
    }
    assert!(set, "G never acknowledged");
    let (mut good, mut detected) = (0, 0);
    for _ in 0..200 {
        match robot.read_position() {
            Ok(h) => {
                assert_eq!(
                    (h.left, h.right),
                    (1234, -5678),
                    "a corrupted reply became a value"
                );
                good += 1;
            }
            Err(e) => {
                // A slow, loaded machine may also miss replies: timeouts, even a stall.
                assert!(
                    matches!(
                        e.kind(),
                        ErrorKind::BadReply | ErrorKind::Timeout | ErrorKind::Stalled
                    ),
                    "{e}"
                );
                detected += 1;
            }
        }
    }
    // At 5 % a byte, a 13-byte reply is hit about half the time: both outcomes must occur.
    assert!(good > 0 && detected > 0, "good {good}, detected {detected}");
}

#[test]
fn a_stalled_robot_is_reported_as_stalled() {
    let emu = faulty("stall=5000,stall_rate=1");
    let mut robot = connect(
        &emu,
        ClientConfig {
            retries: 2,
            ..fast()
        },
    );
    let err = robot.read_position().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Stalled, "{err}");
}

#[test]
fn a_restarted_robot_is_reported_as_restarted() {
    let emu = faulty("restart=1");
    let mut robot = connect(&emu, fast());
    let err = robot.read_position().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Restarted, "{err}");
    assert_eq!(robot.restarts(), 1);
}

#[test]
fn killing_the_emulator_gives_an_io_error_without_hanging() {
    let mut emu = Emulator::start(Options::default());
    let mut robot = connect(&emu, fast());
    robot.read_position().expect("H");
    emu.kill();
    let err = robot.read_position().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Io, "{err}");
    let err = robot.stop().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Io, "{err}");
}

#[test]
fn reconnect_reopens_the_link_after_the_robot_comes_back() {
    let mut first = Emulator::start(Options::default());
    let link = first.link.clone();
    let mut robot = connect(
        &first,
        ClientConfig {
            reconnect: true,
            ..fast()
        },
    );
    robot.set_position_counters(50, 50).expect("G");
    first.kill();
    let second = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        Emulator::start(Options {
            link: Some(link),
            ..Options::default()
        })
    });
    // The read fails on the dead link and reopens the link when the new emulator publishes it.
    // The new robot's power-on banner went out while no host had its port open, so it is lost
    // as on a real line (spec 7); were it seen, it is reported as a restart, never hidden by
    // the retry. Either way the new robot's counters are zero.
    let h = match robot.read_position() {
        Err(e) if e.kind() == ErrorKind::Restarted => robot.read_position(),
        other => other,
    }
    .expect("H after reconnect");
    assert_eq!((h.left, h.right), (0, 0));
    drop(second.join().expect("second emulator"));
    drop(first);
}

#[test]
fn every_serial_protocol_baud_rate_opens() {
    for baud in khepera::protocol::command::BAUD_RATES {
        let emu = Emulator::start(Options {
            extra: vec!["--baud".into(), baud.to_string()],
            ..Options::default()
        });
        let mut robot =
            open_serial(&emu.link, baud, fast()).unwrap_or_else(|e| panic!("{baud}: {e}"));
        assert_eq!(robot.config().baud, baud);
        robot.version().unwrap_or_else(|e| panic!("{baud}: {e}"));
    }
}

#[tokio::test(flavor = "current_thread")]
async fn the_async_client_drives_the_emulator_with_tokio_serial() {
    let emu = Emulator::start(Options::default());
    let mut robot = khepera::client::open_serial_async(&emu.link, 9600, fast())
        .await
        .expect("open async");
    robot.set_position_counters(0, 0).await.expect("G");
    robot.move_to(500, 500).await.expect("C");
    let k = robot
        .wait_on_target(Duration::from_secs(20), Duration::from_millis(10))
        .await
        .expect("on target");
    assert!(k.on_target());
    let h = robot.read_position().await.expect("H");
    assert!((h.left - 500).abs() <= 10, "{h:?}");
    assert!(robot
        .read_proximity()
        .await
        .expect("N")
        .iter()
        .all(|v| *v <= 1023));
    robot.stop().await.expect("stop");
}

#[test]
fn a_second_opener_is_told_the_port_is_busy() {
    let emu = Emulator::start(Options::default());
    let _first = connect(&emu, fast());
    let err = open_serial(&emu.link, 9600, fast()).unwrap_err();
    assert!(matches!(err, OpenError::Busy { .. }), "{err}");
    assert!(err.to_string().contains("busy"), "{err}");
}

#[test]
fn tools_return_their_output_and_restart_is_expected() {
    let emu = Emulator::start(Options::default());
    let mut robot = connect(&emu, fast());
    assert!(!robot.help(None).expect("help").is_empty());
    assert!(!robot.help(Some("D")).expect("help D").is_empty());
    assert!(!robot.list().expect("list").is_empty());
    robot.set_position_counters(9, 9).expect("G");
    let banner = robot.restart().expect("restart");
    assert!(
        banner.iter().any(|l| khepera::client::is_banner(l)),
        "{banner:?}"
    );
    assert_eq!(
        robot.restarts(),
        0,
        "an asked-for restart is not an unexpected one"
    );
    let h = robot.read_position().expect("H after restart");
    assert_eq!((h.left, h.right), (0, 0));
    robot.set_serial_baud(9600).expect("serial 9600");
    robot.version().expect("B after serial");
}

#[test]
fn late_replies_are_not_taken_for_other_commands() {
    let emu = faulty("delay=0.3,delay_ms=250");
    let config = ClientConfig {
        base_timeout: Duration::from_millis(100),
        ..fast()
    };
    let log = emu.dir().join("late.log");
    let port = SerialTransport::open(&emu.link, 9600).expect("open");
    let logged = LoggingTransport::create(port, &log).expect("log");
    let mut robot = Client::new(logged, config).expect("client");
    let mut set = false;
    for _ in 0..10 {
        if robot.set_position_counters(321, -123).is_ok() {
            set = true;
            break;
        }
    }
    assert!(set, "G never acknowledged");
    let (mut calls, mut ok) = (0, 0);
    for _ in 0..4 {
        calls += 3;
        if let Ok(h) = robot.read_position() {
            assert_eq!((h.left, h.right), (321, -123));
            ok += 1;
        }
        if let Ok(e) = robot.read_speed() {
            assert_eq!((e.left, e.right), (0, 0));
            ok += 1;
        }
        if let Ok(k) = robot.motion_status() {
            assert!(k.on_target(), "{k:?}");
            ok += 1;
        }
    }
    assert!(
        ok >= calls - 2,
        "only {ok} of {calls} reads came through the retries"
    );
    let text = std::fs::read_to_string(&log).expect("log");
    let resent = text.matches(" tx 480a ").count()
        + text.matches(" tx 450a ").count()
        + text.matches(" tx 4b0a ").count();
    assert!(
        resent > calls,
        "no reply was delayed: the test proved nothing ({resent} sends)"
    );
}

#[test]
fn the_bridge_is_transparent_to_the_conformance_suite() {
    let emu = Emulator::start(Options::default());
    let mut serial = connect(&emu, fast());
    let (listener, handle) =
        khepera::client::bridge::bind("127.0.0.1:0".parse().expect("addr")).expect("bind");
    let addr = handle.addr;
    let server = {
        let handle = handle.clone();
        std::thread::spawn(move || {
            khepera::client::bridge::serve(&mut serial, listener, &handle, &Default::default())
        })
    };
    let stream = std::net::TcpStream::connect(addr).expect("connect");
    let mut robot = Client::new(stream, fast()).expect("client over TCP");
    let results = conformance::run(&mut robot, &conformance::Options::default(), |_| {});
    let failed: Vec<String> = results
        .iter()
        .filter(|r| !r.passed)
        .map(|r| r.line())
        .collect();
    assert!(results.len() > 50);
    assert!(failed.is_empty(), "through the bridge:\n{failed:#?}");
    handle.stop();
    server
        .join()
        .expect("bridge thread")
        .expect("bridge result");
}
