//! Client-shaped tests (issue 17): programs written for the real robot, as they open, read and
//! leave the port. Each would break on a line that keeps stale bytes, bursts replies, ignores the
//! host's speed or never settles its controllers.

use std::io::Read;
use std::os::fd::AsFd;
use std::time::{Duration, Instant};

use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::termios::BaudRate;

use crate::common::{Client, Emu};

fn paced(baud: &str) -> Emu {
    Emu::start(&["--clock", "link", "--seed", "1", "--baud", baud])
}

/// Waits until the client has unread input, without reading it.
fn wait_readable(c: &Client) {
    let mut fds = [PollFd::new(c.file_ref().as_fd(), PollFlags::POLLIN)];
    assert_eq!(poll(&mut fds, PollTimeout::from(5000u16)).unwrap(), 1);
}

/// True when the 1-minute load average exceeds the CPUs available.
fn overloaded() -> bool {
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get()) as f64;
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<f64>().ok())
        .is_some_and(|load| load > cpus)
}

#[test]
fn an_opener_that_never_flushes_reads_its_own_reply_first() {
    let emu = Emu::link_clock("empty");
    // Fresh emulator: the power-on banner went out to a closed port.
    let mut first = Client::open(&emu.link);
    assert!(first.ask("N").starts_with("n,"));
    first.send(b"G,7,-7\nN\nO\n");
    wait_readable(&first);
    std::thread::sleep(Duration::from_millis(50));
    drop(first); // leaves g, n, o unread
                 // A real port stays closed for a while between two programs; the emulator needs a moment
                 // to see the close (inotify) before the next opener reads.
    std::thread::sleep(Duration::from_millis(100));
    for _ in 0..3 {
        let mut next = Client::open(&emu.link);
        let h = next.ask("H");
        assert_eq!(h, "h,7,-7", "stale bytes or lost state");
        next.send(b"B\n");
        drop(next); // closes before its reply is read
        std::thread::sleep(Duration::from_millis(100));
    }
    let mut last = Client::open(&emu.link);
    assert!(last.ask("B").starts_with("b,6.01,"));
}

#[test]
fn a_50_ms_timeout_reader_at_9600_loses_no_n_reply() {
    // A read call that gives up after 50 ms without a byte, as RXTX, MATLAB and pyserial
    // clients configure it: a streamed reply always has its next byte well within that.
    let emu = paced("9600");
    let mut c = Client::open(&emu.link);
    let (mut lost, mut buf) = (0, [0u8; 64]);
    for _ in 0..500 {
        c.send(b"N\n");
        let mut line = Vec::new();
        while !line.ends_with(b"\r\n") {
            let mut fds = [PollFd::new(c.file_ref().as_fd(), PollFlags::POLLIN)];
            if poll(&mut fds, PollTimeout::from(50u16)).unwrap_or(0) == 0 {
                lost += 1;
                let _ = c.read_some(Duration::from_millis(300));
                break;
            }
            let n = c.file_ref().read(&mut buf).unwrap_or(0);
            line.extend_from_slice(&buf[..n]);
        }
        assert!(lost > 0 || line.starts_with(b"n,"), "{line:?}");
    }
    // The target is 0 lost on an idle machine. Where the machine is overloaded (a 1-minute load
    // average above the number of CPUs), the emulator's process can be kept off the CPU for
    // more than 50 ms, as any program's: then at most 1 % may be lost (the old burst behaviour
    // lost 1.5 % and most replies arrived after 47 ms).
    let allowed = if overloaded() { 5 } else { 0 };
    eprintln!("50 ms-timeout reader at 9600: {lost} of 500 N replies lost (allowed {allowed})");
    assert!(
        lost <= allowed,
        "{lost} N replies lost of 500 with a 50 ms timeout"
    );
}

#[test]
fn replies_stream_a_character_at_a_time_and_tcp_is_served_meanwhile() {
    let emu = Emu::start(&["--clock", "link", "--seed", "1", "--tcp", "0"]);
    let tcp_line = emu
        .stdout_rest
        .recv_timeout(crate::common::TIMEOUT)
        .unwrap();
    let addr = tcp_line.trim_start_matches("tcp ").to_string();
    let mut c = Client::open(&emu.link);
    let t0 = Instant::now();
    c.send(b"N\n");
    let (mut reads, mut got) = (0, Vec::new());
    while !got.ends_with(b"\r\n") {
        got.extend(c.read_some(Duration::from_millis(500)));
        reads += 1;
    }
    let took = t0.elapsed();
    // 2 command characters, 2 ms, then one character time (1.146 ms) per reply character.
    let line_time = Duration::from_micros(1146 * (got.len() as u64 + 2) + 2000);
    assert!(took >= line_time, "{took:?} < {line_time:?}: not paced");
    assert!(reads >= 5, "the reply came in {reads} reads: a burst");
    // Five paced N to a TCP client (about 0.25 s) do not hold up one B on the pty.
    let mut tcp = std::net::TcpStream::connect(&addr).unwrap();
    std::io::Write::write_all(&mut tcp, b"N\nN\nN\nN\nN\n").unwrap();
    std::thread::sleep(Duration::from_millis(20));
    assert!(c.ask("B").starts_with("b,"));
    tcp.set_nonblocking(true).unwrap();
    let mut early = [0u8; 512];
    let n = tcp.read(&mut early).unwrap_or(0);
    let lines = early[..n].windows(2).filter(|w| w == b"\r\n").count();
    assert!(lines < 5, "the pty's B waited for all five TCP replies");
}

#[test]
fn a_host_at_the_wrong_speed_reads_garbage_and_one_warning_names_both_speeds() {
    let emu = Emu::capturing(&["--clock", "link", "--no-pacing", "--seed", "1"]);
    let mut c = Client::open(&emu.link);
    c.set_speed(BaudRate::B38400);
    let mut all = Vec::new();
    for _ in 0..5 {
        c.send(b"B\n");
        all.extend(c.read_some(Duration::from_millis(200)));
    }
    let text = String::from_utf8_lossy(&all);
    assert!(!text.contains("b,6.01"), "clean reply at 38400: {text:?}");
    drop(c);
    std::thread::sleep(Duration::from_millis(100));
    // A client that sets no speed gets the robot's again, as on a real port.
    let mut c = Client::open(&emu.link);
    assert!(c.ask("B").starts_with("b,6.01,"));
    let warnings: Vec<String> = emu
        .stderr_now()
        .into_iter()
        .filter(|l| l.contains("warning"))
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("38400") && warnings[0].contains("9600"));
    // With the check off the same host reads clean replies.
    let emu = Emu::start(&["--clock", "link", "--no-pacing", "--no-baud-check"]);
    let mut c = Client::open(&emu.link);
    c.set_speed(BaudRate::B38400);
    assert!(c.ask("B").starts_with("b,6.01,"));
}

#[test]
fn the_tool_words_answer_in_the_firmwares_multi_line_form() {
    let emu = Emu::link_clock("empty");
    let mut c = emu.client();
    let cases: &[(&str, usize, &str)] = &[
        ("k-team", 3, "K-Team S.A."),
        ("k team", 3, "K-Team S.A."),
        ("net", 2, "No turret fitted"),
        ("memory", 3, "First free ROM address:"),
        ("process", 4, "IDLE process"),
    ];
    for &(word, count, text) in cases {
        let lines = c.ask_lines(word);
        assert_eq!(lines.len(), count, "{word}: {lines:?}");
        assert!(lines.iter().any(|l| l.contains(text)), "{word}: {lines:?}");
    }
    let memory = c.ask_lines("memory");
    assert_eq!(memory[0], "First free ROM address:   16'00012490, used 57%");
}

#[test]
fn the_controllers_settle_exactly_through_the_pty() {
    let emu = Emu::link_clock("empty");
    let mut c = emu.client();
    let cases: &[&[&str]] = &[
        &["C,122,122"],
        &["C,51,-51"],
        &["C,510,-510"],
        &["C,1000,1000"],
        &["G,0,0", "C,510,-510"],
    ];
    for seq in cases {
        c.ask("G,0,0");
        for command in *seq {
            assert_eq!(c.ask(command).len(), 1, "{command}");
        }
        let target = seq.last().unwrap().trim_start_matches("C,");
        let mut polls = 0;
        while !c.ask("K").starts_with("k,1,1,0,1,1,0") {
            polls += 1;
            assert!(polls < 2000, "{seq:?}: never on target");
        }
        for _ in 0..20 {
            c.ask("H");
        }
        assert_eq!(c.ask("H"), format!("h,{target}"), "{seq:?}");
        assert_eq!(c.ask("E"), "e,0,0", "{seq:?}");
        assert_eq!(c.ask("K"), "k,1,1,0,1,1,0", "{seq:?}");
        c.ask("D,0,0");
        for _ in 0..20 {
            c.ask("H");
        }
        assert_eq!(c.ask("E"), "e,0,0", "{seq:?} then D,0,0");
        assert_eq!(c.ask("K"), "k,1,0,0,1,0,0", "{seq:?} then D,0,0");
    }
}
