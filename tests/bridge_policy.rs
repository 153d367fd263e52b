//! `khepera bridge`'s TCP policy and its safety stops, against `khepera-emu` on its wall clock:
//! a client over `--max-clients` and an idle one get `refused: <reason>` (and `khepera send`
//! reports that reason), and the robot is stopped (D,0,0) when the last client leaves, when no
//! client writes for `--watchdog` seconds while it moves, and when the bridge gets SIGTERM or
//! SIGINT.
//! The emulator's own TCP listener refuses the same way, and `khepera send` reports its reason.

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{khepera_binary, Emulator, Options};

struct Bridge {
    child: Child,
    addr: String,
}

impl Drop for Bridge {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn wall_clock_robot() -> Emulator {
    Emulator::start(Options {
        clock: "wall",
        ..Options::default()
    })
}

fn bridge(emu: &Emulator, flags: &[&str]) -> Bridge {
    let mut child = Command::new(khepera_binary())
        .args(["bridge", "--listen", "127.0.0.1:0", "--port"])
        .arg(&emu.link)
        .args(flags)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("start the bridge");
    let mut line = String::new();
    BufReader::new(child.stdout.take().expect("stdout"))
        .read_line(&mut line)
        .expect("the bridge's first line");
    let addr = line
        .trim()
        .strip_prefix("bridge listening on ")
        .unwrap_or_else(|| panic!("unexpected first line {line:?}"))
        .to_string();
    Bridge { child, addr }
}

/// One line sent, one reply line read (CR LF stripped).
fn ask(stream: &mut TcpStream, line: &str) -> String {
    stream
        .write_all(format!("{line}\n").as_bytes())
        .expect("send");
    read_line(stream)
}

fn read_line(stream: &mut TcpStream) -> String {
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut out = Vec::new();
    let mut byte = [0u8; 1];
    while !out.ends_with(b"\r\n") {
        match stream.read(&mut byte) {
            Ok(1) => out.push(byte[0]),
            _ => break,
        }
    }
    String::from_utf8_lossy(&out).trim_end().to_string()
}

fn connect(addr: &str) -> TcpStream {
    TcpStream::connect(addr).expect("connect to the bridge")
}

/// True when E reads `e,0,0` within `within` (the motors settle once D,0,0 arrived).
fn stops_within(addr: &str, within: Duration) -> bool {
    let mut probe = connect(addr);
    let end = Instant::now() + within;
    while Instant::now() < end {
        if ask(&mut probe, "E") == "e,0,0" {
            return true;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    false
}

#[test]
fn a_client_over_the_limit_and_an_idle_one_are_told_why() {
    let emu = wall_clock_robot();
    let b = bridge(&emu, &["--max-clients", "2", "--idle-timeout", "1"]);
    let mut first = connect(&b.addr);
    let mut second = connect(&b.addr);
    assert!(ask(&mut first, "B").starts_with("b,"));
    assert!(ask(&mut second, "B").starts_with("b,"));
    let mut third = connect(&b.addr);
    assert_eq!(read_line(&mut third), "refused: too many clients (2)");
    let out = Command::new(khepera_binary())
        .args(["send", "--port", &format!("tcp:{}", b.addr), "H"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("too many clients (2)"), "{stderr}");
    assert!(!stderr.contains("end of file"), "{stderr}");
    // Both stay silent past the idle timeout: each is told, then closed, and places free up.
    let started = Instant::now();
    assert_eq!(read_line(&mut first), "refused: idle for 1 s");
    assert!(started.elapsed() < Duration::from_secs(5));
    assert_eq!(read_line(&mut second), "refused: idle for 1 s");
    assert!(ask(&mut connect(&b.addr), "B").starts_with("b,"));
}

#[test]
fn the_robot_stops_when_its_last_client_leaves() {
    let emu = wall_clock_robot();
    let b = bridge(&emu, &["--watchdog", "0"]);
    let mut driver = connect(&b.addr);
    assert_eq!(ask(&mut driver, "D,10,10"), "d");
    drop(driver);
    std::thread::sleep(Duration::from_millis(400));
    assert!(
        stops_within(&b.addr, Duration::from_secs(3)),
        "still moving"
    );
}

#[test]
fn the_robot_stops_when_no_client_writes_while_it_moves() {
    let emu = wall_clock_robot();
    let b = bridge(&emu, &["--watchdog", "1", "--keep-moving"]);
    let mut driver = connect(&b.addr);
    assert_eq!(ask(&mut driver, "D,10,10"), "d");
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(ask(&mut driver, "E"), "e,10,10", "not moving yet");
    std::thread::sleep(Duration::from_millis(1800));
    assert_eq!(
        ask(&mut driver, "E"),
        "e,0,0",
        "the watchdog did not stop it"
    );
}

/// The bridge gets `signal` while a client drives: it exits by itself (not killed by the
/// signal) and the robot, asked directly afterwards, stands still.
fn signal_stops_the_robot(signal: &str) {
    let emu = wall_clock_robot();
    let mut b = bridge(&emu, &["--watchdog", "0", "--keep-moving"]);
    let mut driver = connect(&b.addr);
    assert_eq!(ask(&mut driver, "D,10,10"), "d");
    let sent = Command::new("kill")
        .args([signal, &b.child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let status = b.child.wait().expect("the bridge exits");
    assert!(
        status.code().is_some(),
        "{signal}: killed by the signal instead of exiting: {status}"
    );
    // The port is free again: ask the robot directly.
    let mut robot =
        khepera::client::open_serial(&emu.link, 9600, Default::default()).expect("open the pty");
    std::thread::sleep(Duration::from_millis(300));
    let e = robot.read_speed().expect("E");
    assert_eq!(
        (e.left, e.right),
        (0, 0),
        "{signal}: still moving after the bridge exited"
    );
}

#[test]
fn sigterm_stops_the_robot_before_the_bridge_exits() {
    signal_stops_the_robot("-TERM");
}

#[test]
fn sigint_stops_the_robot_before_the_bridge_exits() {
    signal_stops_the_robot("-INT");
}

#[test]
fn the_emulators_tcp_refusal_reaches_the_client() {
    let emu = Emulator::start(Options {
        extra: [
            "--tcp",
            "127.0.0.1:0",
            "--max-clients",
            "1",
            "--idle-timeout",
            "1",
        ]
        .map(String::from)
        .to_vec(),
        ..Options::default()
    });
    let addr = emu.tcp.clone().expect("the emulator's tcp line");
    let send = || {
        Command::new(khepera_binary())
            .args(["send", "--port", &format!("tcp:{addr}"), "B"])
            .output()
            .unwrap()
    };
    let mut first = connect(&addr);
    assert!(ask(&mut first, "B").starts_with("b,"));
    let out = send();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("too many clients (1)"), "{stderr}");
    assert!(!stderr.contains("end of file"), "{stderr}");
    assert_eq!(read_line(&mut first), "refused: idle for 1 s");
    let out = send();
    assert!(out.status.success(), "{out:?}");
}
