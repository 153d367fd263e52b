//! The pty behaves like a serial port: path, link, reconnects, pipelining, garbage, TCP.

use std::io::{BufRead, BufReader, Write};
use std::os::fd::AsRawFd;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};

use crate::common::{Client, Emu, TIMEOUT};

#[test]
fn prints_the_path_publishes_the_link_and_removes_it_on_a_stop_signal() {
    use nix::sys::signal::Signal;
    for sig in [Signal::SIGTERM, Signal::SIGINT, Signal::SIGHUP] {
        let mut emu = Emu::link_clock("empty");
        assert!(
            emu.pty.starts_with("/dev/pts/") && emu.pty.exists(),
            "{:?}",
            emu.pty
        );
        let mut raw = Client::open(&emu.link);
        // The power-on banner went out while nobody had the port open: it is lost.
        assert!(raw.ask("N").starts_with("n,"));
        drop(raw);
        let status = emu.signal(sig);
        assert!(status.success(), "{sig}: {status:?}");
        assert!(
            std::fs::symlink_metadata(&emu.link).is_err(),
            "{sig}: link still there"
        );
    }
}

#[test]
fn pipelined_commands_are_answered_in_order() {
    let emu = Emu::link_clock("empty");
    let mut c = emu.client();
    c.send(b"B\nH\nE\nK\nX\nD,5\nG,1,2\r\nH\rN\nO\n");
    let want = [
        "b,",
        "h,0,0",
        "e,0,0",
        "k,",
        "Command not found",
        "z,Protocol error",
        "g",
        "h,1,2",
        "n,",
        "o,",
    ];
    for w in want {
        let line = c.line();
        assert!(line.starts_with(w), "expected {w:?}, got {line:?}");
    }
}

#[test]
fn a_hundred_reconnects_even_after_an_exclusive_lock() {
    let emu = Emu::link_clock("empty");
    for i in 0..100 {
        let deadline = Instant::now() + TIMEOUT;
        let mut c = loop {
            // A client killed while holding TIOCEXCL leaves the lock (the emulator holds the
            // slave, so there is no last close): the emulator clears it. Root ignores the lock,
            // so run as root this only shows that reconnecting works.
            match Client::try_open(&emu.link) {
                Ok(c) => break c,
                Err(_) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(20))
                }
                Err(e) => panic!("round {i}: {e}"),
            }
        };
        c.sync();
        assert_eq!(c.ask("G,5,-5"), "g", "round {i}");
        assert_eq!(c.ask("H"), "h,5,-5", "round {i}");
        if i % 10 == 0 {
            // SAFETY: TIOCEXCL on an open tty fd, no argument.
            let r = unsafe { nix::libc::ioctl(c.raw_fd(), nix::libc::TIOCEXCL) };
            assert_eq!(r, 0);
        }
    }
}

#[test]
fn random_bytes_then_a_valid_command_is_still_answered() {
    let emu = Emu::link_clock("empty");
    let mut c = emu.client();
    let mut rng = rand::rngs::StdRng::seed_from_u64(99);
    for round in 0..5 {
        let junk: Vec<u8> = (0..2000).map(|_| rng.random::<u8>()).collect();
        c.send(&junk);
        c.send(b"\nG,7,7\nH\n");
        let mut seen = 0;
        loop {
            let line = c.line();
            if line == "h,7,7" {
                break;
            }
            seen += 1;
            assert!(seen < 3000, "round {round}: no h,7,7 after the junk");
        }
    }
}

#[test]
fn serves_the_same_firmware_over_tcp() {
    let emu = Emu::start(&[
        "--world",
        "empty",
        "--clock",
        "link",
        "--no-pacing",
        "--seed",
        "2",
        "--tcp",
        "0",
    ]);
    let tcp_line = emu.stdout_rest.recv_timeout(TIMEOUT).expect("tcp line");
    let addr = tcp_line.strip_prefix("tcp ").expect("tcp ADDR");
    assert!(addr.starts_with("127.0.0.1:"), "{addr}");
    let stream = std::net::TcpStream::connect(addr).expect("connect");
    stream.set_read_timeout(Some(TIMEOUT)).unwrap();
    let mut w = stream.try_clone().unwrap();
    let mut r = BufReader::new(stream);
    w.write_all(b"G,3,4\nH\n").unwrap();
    let mut line = String::new();
    r.read_line(&mut line).unwrap();
    assert_eq!(line, "g\r\n");
    line.clear();
    r.read_line(&mut line).unwrap();
    assert_eq!(line, "h,3,4\r\n");
    // The pty sees the same robot.
    let mut c = emu.client();
    assert_eq!(c.ask("H"), "h,3,4");
}

impl Client {
    pub fn raw_fd(&self) -> i32 {
        self.file_ref().as_raw_fd()
    }
}
