//! Real third-party clients open the link: a pyserial script and picocom. CI installs both
//! (`pip install pyserial`, `apt-get install -y picocom`) and runs with `CI=true`, where a missing
//! one fails the test; locally it is skipped with a message saying what to install.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{Emu, TIMEOUT};

fn available(program: &str, args: &[&str]) -> bool {
    Command::new(program)
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// True when the tool was found. A missing one fails the test under `CI=true` (CI must install
/// it, so its absence is a broken setup, not a pass); elsewhere the test is skipped, saying so.
fn found_or_skip(found: bool, what: &str, install: &str) -> bool {
    let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
    assert!(
        found || !ci,
        "{what} not found and CI=true: install it ({install})"
    );
    if !found {
        eprintln!("SKIPPED: {what} not found ({install}); under CI=true this fails");
    }
    found
}

const PYSERIAL_SCRIPT: &str = r#"
import sys, serial
port = serial.Serial(sys.argv[1], 9600, stopbits=serial.STOPBITS_TWO, timeout=5)
port.reset_input_buffer()
def ask(cmd):
    port.write((cmd + "\n").encode())
    return port.readline().decode()
# Drain the banner: ask B until a b, line comes.
for _ in range(20):
    if ask("B").startswith("b,"):
        break
else:
    sys.exit("no b, reply")
assert ask("G,100,-100") == "g\r\n"
assert ask("H") == "h,100,-100\r\n", "H"
n = ask("N")
assert n.startswith("n,") and len(n.strip().split(",")) == 9, n
assert ask("X") == "Command not found\r\n"
assert ask("D,5") == "z,Protocol error\r\n"
print("ok")
"#;

#[test]
fn pyserial_opens_the_link_and_gets_correct_replies() {
    let found = available("python3", &["-c", "import serial"]);
    if !found_or_skip(found, "python3 with pyserial", "pip install pyserial") {
        return;
    }
    let emu = Emu::link_clock("empty");
    let out = Command::new("python3")
        .args(["-c", PYSERIAL_SCRIPT])
        .arg(&emu.link)
        .output()
        .expect("running python3");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && stdout.trim() == "ok",
        "pyserial script failed: {stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn picocom_opens_the_link_and_gets_correct_replies() {
    let found = available("picocom", &["--help"]) || available("sh", &["-c", "command -v picocom"]);
    if !found_or_skip(found, "picocom", "apt-get install -y picocom") {
        return;
    }
    let emu = Emu::link_clock("empty");
    // picocom sends what it reads on stdin; --exit-after ends it once the line is idle.
    let mut child = Command::new("picocom")
        .args(["-q", "-b", "9600", "--exit-after", "1500"])
        .arg(&emu.link)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting picocom");
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        std::thread::sleep(Duration::from_millis(300));
        stdin
            .write_all(b"G,42,43\rH\rX\r")
            .expect("writing to picocom");
        std::thread::sleep(Duration::from_millis(300));
    }
    let deadline = Instant::now() + TIMEOUT;
    while child.try_wait().ok().flatten().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    let out = child.wait_with_output().expect("picocom output");
    let text = String::from_utf8_lossy(&out.stdout);
    for want in ["g\r\n", "h,42,43\r\n", "Command not found\r\n"] {
        assert!(
            text.contains(want),
            "picocom saw {text:?}, missing {want:?}"
        );
    }
}
