//! The TCP policy (loopback unless --allow-remote, --max-clients, --idle-timeout, a refused client
//! reads why) and link ownership (a live link is refused unless --force, a dangling one taken over).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::TcpStream;
use std::time::{Duration, Instant};

use crate::common::{run, Emu, TempDir, TIMEOUT};

fn tcp_emu(extra: &[&str]) -> (Emu, String) {
    let mut args = vec!["--clock", "link", "--no-pacing", "--tcp", "0"];
    args.extend_from_slice(extra);
    let emu = Emu::start(&args);
    let line = emu.stdout_rest.recv_timeout(TIMEOUT).expect("tcp line");
    let addr = line.strip_prefix("tcp ").expect("tcp ADDR").to_string();
    (emu, addr)
}

fn ask(stream: &TcpStream, command: &str) -> String {
    (&*stream)
        .write_all(format!("{command}\n").as_bytes())
        .unwrap();
    let mut line = String::new();
    BufReader::new(stream).read_line(&mut line).unwrap();
    line
}

#[test]
fn a_client_beyond_the_limit_reads_why_and_an_idle_one_is_closed() {
    let (_emu, addr) = tcp_emu(&["--max-clients", "1", "--idle-timeout", "1"]);
    let first = TcpStream::connect(&addr).unwrap();
    first.set_read_timeout(Some(TIMEOUT)).unwrap();
    assert!(ask(&first, "B").starts_with("b,6.01,"));
    let mut second = TcpStream::connect(&addr).unwrap();
    second.set_read_timeout(Some(TIMEOUT)).unwrap();
    let mut text = String::new();
    second.read_to_string(&mut text).unwrap();
    assert!(
        text.starts_with("refused: too many clients") && text.ends_with("\r\n"),
        "{text:?}"
    );
    // The first, silent for over a second, is told why and closed.
    let t0 = Instant::now();
    let mut rest = String::new();
    (&first).read_to_string(&mut rest).unwrap();
    assert!(rest.starts_with("refused: idle for "), "{rest:?}");
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    // Its place is free again.
    let third = TcpStream::connect(&addr).unwrap();
    third.set_read_timeout(Some(TIMEOUT)).unwrap();
    assert!(ask(&third, "B").starts_with("b,"));
}

#[test]
fn tcp_beyond_loopback_needs_allow_remote() {
    let (status, _, stderr) = run(&["--tcp", "0.0.0.0:0"]);
    assert_eq!(status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("--allow-remote"), "{stderr}");
    let (_emu, addr) = tcp_emu(&["--allow-remote"]);
    assert!(addr.starts_with("127.0.0.1:"), "{addr}");
}

#[test]
fn a_live_link_is_refused_unless_forced_and_a_dangling_one_taken_over() {
    let emu = Emu::link_clock("empty");
    let link = emu.link.to_string_lossy().into_owned();
    let (status, stdout, stderr) = run(&["--link", &link]);
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(stdout.is_empty(), "{stdout}");
    assert!(
        stderr.contains("live") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(std::fs::read_link(&emu.link).unwrap(), emu.pty, "untouched");
    let dir = TempDir::new("dangling");
    let dangling = dir.path().join("robot");
    std::os::unix::fs::symlink("/dev/pts/does-not-exist", &dangling).unwrap();
    let (mut taker, pty) = spawn_on(&dangling, &[]);
    assert_eq!(
        std::fs::read_link(&dangling).unwrap().to_string_lossy(),
        pty
    );
    let (mut forcer, forced_pty) = spawn_on(&dangling, &["--force"]);
    assert_eq!(
        std::fs::read_link(&dangling).unwrap().to_string_lossy(),
        forced_pty,
        "--force takes a live link over"
    );
    let mut notes = String::new();
    for child in [&mut taker, &mut forcer] {
        stop(child);
        let mut text = String::new();
        child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut text)
            .unwrap();
        notes.push_str(&text);
    }
    assert!(notes.contains("gone; taking it over"), "{notes}");
    assert!(notes.contains("--force: taking link"), "{notes}");
    assert!(
        std::fs::symlink_metadata(&dangling).is_err(),
        "removed on exit"
    );
}

/// Starts the binary on `link`; returns it and the pty path it printed.
fn spawn_on(link: &std::path::Path, extra: &[&str]) -> (std::process::Child, String) {
    let mut child = std::process::Command::new(crate::common::binary())
        .arg("--link")
        .arg(link)
        .args(extra)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut pty = String::new();
    out.read_line(&mut pty).unwrap();
    (child, pty.trim().to_string())
}

fn stop(child: &mut std::process::Child) {
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM);
    let _ = child.wait();
}
