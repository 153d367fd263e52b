//! When the link goes: `khepera send` stops at the first link-level error (one error, not one
//! per remaining command), and `khepera slam --reconnect` gives up as long after the loss as
//! docs/bridge.md says (it reopens the port for up to 10 s).

mod common;

use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{khepera_binary, Emulator, Options};

#[test]
fn send_stops_at_the_first_link_error_and_goes_on_after_protocol_errors() {
    // A robot over TCP that answers two lines, then hangs up.
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        let mut writer = stream.try_clone().unwrap();
        // Empty lines (the client's flush on open) get no reply, as on the robot.
        let mut lines = BufReader::new(stream)
            .lines()
            .map_while(Result::ok)
            .filter(|l| !l.trim().is_empty());
        for reply in ["z,Protocol error", "h,1,2"] {
            if lines.next().is_none() {
                return;
            }
            let _ = writer.write_all(format!("{reply}\r\n").as_bytes());
        }
    });
    let mut commands = vec!["D,5".to_string(), "H".to_string()];
    commands.extend(std::iter::repeat_n("H".to_string(), 200));
    let out = Command::new(khepera_binary())
        .args([
            "send",
            "--timeout-ms",
            "200",
            "--port",
            &format!("tcp:{addr}"),
        ])
        .args(&commands)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert_eq!(
        stdout.lines().collect::<Vec<_>>(),
        ["z,Protocol error", "h,1,2"]
    );
    assert_eq!(stderr.matches("I/O error").count(), 1, "{stderr}");
    assert!(
        stderr.contains("stopped after 2 of 202 command(s)"),
        "{stderr}"
    );
}

#[test]
fn slam_reconnect_gives_up_ten_seconds_after_the_link_is_lost() {
    let mut emu = Emulator::start(Options::default());
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("long.plan");
    std::fs::write(&plan, "straight 1 50000\n").unwrap();
    let log = dir.path().join("session.log");
    let mut child = Command::new(khepera_binary())
        .args(["slam", "--reconnect", "--poll-interval-ms", "0", "--port"])
        .arg(&emu.link)
        .arg("--plan")
        .arg(&plan)
        .arg("--log")
        .arg(&log)
        .arg("--out")
        .arg(dir.path().join("run"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::read_to_string(&log).map_or(0, |l| l.matches(" \"C,").count()) < 5 {
        assert!(Instant::now() < deadline, "the robot never moved");
        std::thread::sleep(Duration::from_millis(20));
    }
    emu.kill();
    assert!(
        std::fs::symlink_metadata(&emu.link).is_err(),
        "the unplugged robot's link is still there"
    );
    let lost = Instant::now();
    let status = child.wait().unwrap();
    let took = lost.elapsed();
    eprintln!("slam --reconnect gave up {took:?} after the link was lost");
    assert!(!status.success());
    // 10 s of reopening, plus the last exchange's timeouts; not 10 s more for the final D,0,0.
    assert!(
        took >= Duration::from_secs(9) && took < Duration::from_secs(15),
        "gave up {took:?} after the link was lost"
    );
}
