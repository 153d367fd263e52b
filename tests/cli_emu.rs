//! The `khepera` CLI against the real emulator over a pty: send, console, monitor, conformance,
//! bridge, session log and replay, and the user-facing errors.

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpStream;
use std::process::{Command as Process, Stdio};
use std::time::Duration;

use assert_cmd::Command;
use common::{khepera_binary, Emulator, Options};

fn stdout(output: &std::process::Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// Runs a subcommand (its name first), with the shared flags after it.
fn run(emu: &Emulator, args: &[&str]) -> std::process::Output {
    let mut cmd = Command::new(khepera_binary());
    cmd.arg(args[0])
        .env("KHEPERA_PORT", &emu.link)
        .args(["--timeout-ms", "400"])
        .args(&args[1..])
        .timeout(Duration::from_secs(60));
    cmd.output().expect("run khepera")
}

#[test]
fn send_prints_each_reply_checked_or_raw() {
    let emu = Emulator::start(Options::default());
    let out = run(&emu, &["send", "B", "G,0,0", "H", "X", "D,5", "I,9"]);
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[0].starts_with("b,"), "{text}");
    assert_eq!(
        &lines[1..],
        [
            "g",
            "h,0,0",
            "Command not found",
            "z,Protocol error",
            "z,Protocol error"
        ]
    );
}

#[test]
fn user_facing_errors_say_what_is_wrong() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["send", "--port", "/dev/khepera-nonexistent", "B"],
            "no such serial port",
        ),
        (
            &["send", "--port", "/dev/null", "--baud", "1234", "B"],
            "not a Khepera serial-protocol rate",
        ),
        (&["send", "--port", "/dev/null", "B"], "is not a terminal"),
        (
            &["bridge", "--port", "/dev/null", "--listen", "0.0.0.0:4000"],
            "not a loopback address",
        ),
    ];
    for (args, want) in cases {
        let out = Command::new(khepera_binary())
            .args(*args)
            .timeout(Duration::from_secs(30))
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

#[test]
fn send_fails_when_the_robot_is_gone() {
    let mut emu = Emulator::start(Options::default());
    let link = emu.link.clone();
    emu.kill();
    let out = Command::new(khepera_binary())
        .args(["send", "--port"])
        .arg(&link)
        .arg("H")
        .timeout(Duration::from_secs(30))
        .output()
        .expect("run");
    assert!(!out.status.success());
    assert!(!String::from_utf8_lossy(&out.stderr).is_empty());
}

#[test]
fn console_reads_lines_from_stdin() {
    let emu = Emulator::start(Options::default());
    let out = Command::new(khepera_binary())
        .arg("console")
        .env("KHEPERA_PORT", &emu.link)
        .args(["--timeout-ms", "400"])
        .write_stdin("B\nD,5\nN\n:quit\n")
        .timeout(Duration::from_secs(60))
        .output()
        .expect("console");
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    assert!(
        text.contains("  # BIOS "),
        "the console explains replies: {text}"
    );
    let lines: Vec<&str> = text.lines().filter(|l| !l.starts_with("  # ")).collect();
    assert!(lines[0].starts_with("b,"), "{text}");
    assert_eq!(lines[1], "z,Protocol error");
    assert!(
        lines[2].starts_with("n,") && lines[2].split(',').count() == 9,
        "{text}"
    );
}

#[test]
fn monitor_runs_non_interactively() {
    let emu = Emulator::start(Options::default());
    let out = run(
        &emu,
        &["monitor", "--count", "2", "--interval-ms", "10", "--plain"],
    );
    assert!(out.status.success(), "{out:?}");
    let text = stdout(&out);
    assert!(text.contains("refresh 2"), "{text}");
    for row in [
        "position  H  left 0 right 0",
        "speed     E",
        "proximity N",
        "ambient   O",
        "status    K",
    ] {
        assert_eq!(text.matches(row).count(), 2, "{row}: {text}");
    }
    assert!(!text.contains("error:"), "{text}");
}

#[test]
fn conformance_safe_json_passes_on_the_emulator() {
    let emu = Emulator::start(Options::default());
    let out = run(&emu, &["conformance", "--safe", "--json"]);
    let text = stdout(&out);
    let mut checks = 0;
    for line in text.lines() {
        let v: serde_json::Value = serde_json::from_str(line).expect(line);
        assert_eq!(v["pass"], serde_json::Value::Bool(true), "{line}");
        let name = v["check"].as_str().unwrap_or_default();
        assert!(
            !name.contains("restart") && !name.contains("c_reaches"),
            "--safe ran {name}"
        );
        checks += 1;
    }
    assert!(checks > 40, "{text}");
    assert!(out.status.success(), "{out:?}");
}

#[test]
fn conformance_exits_non_zero_when_a_check_fails() {
    // A robot that reboots on every command answers with its banner: every check fails fast.
    let emu = Emulator::start(Options {
        faults: Some("restart=1".into()),
        ..Options::default()
    });
    let out = run(&emu, &["conformance", "--safe", "--retries", "0"]);
    assert!(!out.status.success());
    assert!(stdout(&out).contains("FAIL "), "{}", stdout(&out));
}

#[test]
fn a_session_log_replays_offline() {
    let emu = Emulator::start(Options::default());
    let log = emu.dir().join("session.log");
    let log_arg = log.to_string_lossy().into_owned();
    let live = run(&emu, &["send", "--log", &log_arg, "B", "G,7,8", "H", "X"]);
    assert!(live.status.success(), "{live:?}");
    let text = std::fs::read_to_string(&log).expect("log");
    assert!(text.starts_with("# khepera session log v1"));
    assert!(text.contains(" tx ") && text.contains(" rx "));
    let replayed = Command::new(khepera_binary())
        .args([
            "send",
            "--port",
            &format!("replay:{log_arg}"),
            "B",
            "G,7,8",
            "H",
            "X",
        ])
        .timeout(Duration::from_secs(30))
        .output()
        .expect("replay");
    assert!(replayed.status.success(), "{replayed:?}");
    assert_eq!(stdout(&replayed), stdout(&live));
    assert!(stdout(&live).contains("h,7,8"));
}

#[test]
fn the_bridge_serves_several_tcp_clients() {
    let emu = Emulator::start(Options::default());
    let mut bridge = Process::new(khepera_binary())
        .args([
            "bridge",
            "--listen",
            "127.0.0.1:0",
            "--timeout-ms",
            "400",
            "--port",
        ])
        .arg(&emu.link)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("bridge");
    let mut first = String::new();
    BufReader::new(bridge.stdout.take().expect("stdout"))
        .read_line(&mut first)
        .expect("listening line");
    let addr = first
        .trim()
        .strip_prefix("bridge listening on ")
        .unwrap_or_else(|| panic!("{first:?}"))
        .to_string();
    let clients: Vec<_> = (0..3)
        .map(|i| {
            let addr = addr.clone();
            std::thread::spawn(move || {
                let mut stream = TcpStream::connect(&addr).expect("connect");
                stream
                    .set_read_timeout(Some(Duration::from_secs(10)))
                    .expect("timeout");
                let mut reader = BufReader::new(stream.try_clone().expect("clone"));
                let mut replies = Vec::new();
                for _ in 0..5 {
                    stream
                        .write_all(format!("L,0,{}\nB\nX\n", i % 2).as_bytes())
                        .expect("write");
                    for _ in 0..3 {
                        let mut line = String::new();
                        reader.read_line(&mut line).expect("reply");
                        replies.push(line);
                    }
                }
                replies
            })
        })
        .collect();
    for client in clients {
        let replies = client.join().expect("client");
        for chunk in replies.chunks(3) {
            assert_eq!(chunk[0], "l\r\n");
            assert!(
                chunk[1].starts_with("b,") && chunk[1].ends_with("\r\n"),
                "{chunk:?}"
            );
            assert_eq!(chunk[2], "Command not found\r\n");
        }
    }
    let via_cli = Command::new(khepera_binary())
        .args(["send", "--port", &format!("tcp:{addr}"), "G,3,4", "H"])
        .timeout(Duration::from_secs(30))
        .output()
        .expect("send over tcp");
    assert_eq!(stdout(&via_cli), "g\nh,3,4\n", "{via_cli:?}");
    let _ = bridge.kill();
    let _ = bridge.wait();
}

#[test]
fn ports_lists_without_failing() {
    let out = Command::new(khepera_binary())
        .arg("ports")
        .timeout(Duration::from_secs(30))
        .output()
        .expect("ports");
    assert!(out.status.success(), "{out:?}");
}
