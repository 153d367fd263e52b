//! The client over real ptys (`TTYPort::pair`) with a small scripted responder thread on the
//! master side: the serial open path (8N2, timeouts), the banner flush, typed calls, garbage
//! resynchronisation and an unplugged port (the master closed) giving an I/O error, not a hang.

use std::io::{Read, Write};
use std::sync::{mpsc, Mutex};
use std::thread;
use std::time::Duration;

use khepera::client::{open_serial, ClientConfig, ErrorKind, OpenError};
use khepera::protocol::{Command, FirmwareVersion, Response};
use serialport::{SerialPort, TTYPort};

/// `TTYPort::pair` is not safe to call from parallel tests.
static PAIR: Mutex<()> = Mutex::new(());

const BANNER: &[u8] = b"ROM of minirobot KII, Edoardo Franzi, September 1, 2001 Rev. 6.01\r\n\
Serial Communication Protocol\r\n";

/// A responder: answers each command line with `answer(line)`; after `limit` lines it waits for
/// `unplug` and then drops the master (an unplugged cable).
fn responder(
    mut master: TTYPort,
    limit: usize,
    answer: fn(&str, usize) -> Vec<u8>,
    unplug: mpsc::Receiver<()>,
) -> thread::JoinHandle<()> {
    thread::spawn(move || {
        let _ = master.write_all(BANNER);
        let _ = master.set_timeout(Duration::from_secs(5));
        let mut line = Vec::new();
        let mut count = 0;
        let mut buf = [0u8; 64];
        while count < limit {
            let n = match master.read(&mut buf) {
                Ok(n) if n > 0 => n,
                _ => return,
            };
            for &b in &buf[..n] {
                if b != b'\n' && b != b'\r' {
                    line.push(b);
                    continue;
                }
                if line.is_empty() {
                    continue;
                }
                let text = String::from_utf8_lossy(&line).into_owned();
                line.clear();
                let _ = master.write_all(&answer(&text, count));
                count += 1;
            }
        }
        let _ = unplug.recv();
    })
}

/// A tiny firmware: the reply the codec says; the 2nd H reply is garbled once.
fn firmware(line: &str, count: usize) -> Vec<u8> {
    let reply = match Command::parse(line) {
        Ok(Command::ReadVersion) => Response::Version {
            bios: FirmwareVersion::new(6, 1),
            protocol: FirmwareVersion::new(6, 0),
        },
        Ok(Command::ReadPosition) if count == 1 => return b"h,1\xfe2,\r\n".to_vec(),
        Ok(Command::ReadPosition) => Response::Position {
            left: 12,
            right: -3,
        },
        Ok(Command::SetSpeed { .. }) => Response::Ack(khepera::protocol::AckKind::Speed),
        Ok(_) => Response::protocol_error(),
        Err(e) if e.is_unknown() => Response::CommandNotFound,
        Err(_) => Response::protocol_error(),
    };
    reply.encode().unwrap_or_default()
}

/// A pty pair: the master, the slave path, and the slave itself, to keep open until the client
/// has opened the path (a master read with no slave open fails with EIO).
fn pair() -> (TTYPort, String, TTYPort) {
    let _guard = PAIR.lock().unwrap_or_else(|e| e.into_inner());
    let (master, slave) = TTYPort::pair().expect("pty pair");
    let name = slave.name().expect("slave name");
    (master, name, slave)
}

#[test]
fn typed_calls_over_a_pty_with_banner_garbage_and_unplug() {
    let (master, path, slave) = pair();
    let (unplug, unplugged) = mpsc::channel();
    let handle = responder(master, 4, firmware, unplugged);
    let config = ClientConfig {
        base_timeout: Duration::from_millis(300),
        ..ClientConfig::default()
    };
    let mut robot = open_serial(&path, 9600, config).expect("open the pty");
    drop(slave);
    assert_eq!(robot.version().expect("B").bios.to_string(), "6.01");
    // The responder garbles this reply; the client retries and gets the good one.
    let h = robot.read_position().expect("H after a retry");
    assert_eq!((h.left, h.right), (12, -3));
    robot.set_speed(0, 0).expect("D");
    unplug.send(()).expect("unplug");
    handle.join().expect("responder");
    // The master is gone: an I/O error, promptly, not a hang or a value.
    let err = robot.read_position().unwrap_err();
    assert_eq!(err.kind(), ErrorKind::Io, "{err}");
}

#[test]
fn open_errors_say_what_to_do() {
    let cases: &[(&str, u32, &str)] = &[
        ("/dev/khepera-no-such-port", 9600, "no such serial port"),
        ("/dev/null", 12345, "not a Khepera serial-protocol rate"),
        ("/dev/null", 9600, "/dev/null is not a terminal"),
    ];
    for (path, baud, want) in cases {
        let err = open_serial(path, *baud, ClientConfig::default()).unwrap_err();
        assert!(err.to_string().contains(want), "{path}: {err}");
    }
    assert!(matches!(
        OpenError::PermissionDenied {
            path: "/dev/ttyUSB0".into()
        }
        .to_string(),
        s if s.contains("dialout")
    ));
}
