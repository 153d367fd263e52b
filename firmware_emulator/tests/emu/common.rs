//! Shared helpers: start the real `khepera-emu` binary, talk to it through its pty.

use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::os::fd::AsFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use khepera_protocol::LineDecoder;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::termios::{cfmakeraw, tcgetattr, tcsetattr, SetArg};

/// Generous bound on any single wait (the machine is shared and slow).
pub const TIMEOUT: Duration = Duration::from_secs(20);

/// The binary under test.
pub fn binary() -> &'static str {
    env!("CARGO_BIN_EXE_khepera-emu")
}

/// A unique temporary directory, removed on drop.
pub struct TempDir(PathBuf);

impl TempDir {
    pub fn new(tag: &str) -> TempDir {
        static COUNT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let dir =
            std::env::temp_dir().join(format!("khepera-emu-test-{}-{tag}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("creating a temp dir");
        TempDir(dir)
    }

    pub fn path(&self) -> &Path {
        &self.0
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A running emulator: its pty path, its link, killed (SIGTERM) on drop.
pub struct Emu {
    pub child: Child,
    pub pty: PathBuf,
    pub link: PathBuf,
    pub stdout_rest: mpsc::Receiver<String>,
    /// Stderr lines, when started with [`Emu::capturing`].
    pub stderr: Option<mpsc::Receiver<String>>,
    pub dir: TempDir,
}

fn lines_of(reader: impl Read + Send + 'static) -> mpsc::Receiver<String> {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        for line in BufReader::new(reader).lines() {
            match line {
                Ok(l) => {
                    if tx.send(l).is_err() {
                        break;
                    }
                }
                Err(_) => break,
            }
        }
    });
    rx
}

impl Emu {
    /// Starts `khepera-emu --link DIR/robot` with `args`; waits for the first stdout line.
    pub fn start(args: &[&str]) -> Emu {
        Emu::spawn(args, false, false)
    }

    /// Like [`Emu::start`], with `--truth DIR/truth.csv` (see [`Emu::truth`]).
    pub fn with_truth(args: &[&str]) -> Emu {
        Emu::spawn(args, true, false)
    }

    /// Like [`Emu::start`], with stderr captured (see [`Emu::stderr_now`]).
    pub fn capturing(args: &[&str]) -> Emu {
        Emu::spawn(args, false, true)
    }

    /// The stderr lines printed so far (with [`Emu::capturing`]).
    pub fn stderr_now(&self) -> Vec<String> {
        self.stderr
            .as_ref()
            .map(|rx| rx.try_iter().collect())
            .unwrap_or_default()
    }

    /// The truth file of [`Emu::with_truth`].
    pub fn truth(&self) -> PathBuf {
        self.dir.path().join("truth.csv")
    }

    fn spawn(args: &[&str], truth: bool, capture: bool) -> Emu {
        let dir = TempDir::new("emu");
        let link = dir.path().join("robot");
        let mut command = Command::new(binary());
        if truth {
            command.arg("--truth").arg(dir.path().join("truth.csv"));
        }
        let mut child = command
            .arg("--link")
            .arg(&link)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(if capture {
                Stdio::piped()
            } else {
                Stdio::inherit()
            })
            .spawn()
            .expect("starting khepera-emu");
        let rx = lines_of(child.stdout.take().expect("stdout"));
        let stderr = child.stderr.take().map(lines_of);
        let first = rx
            .recv_timeout(TIMEOUT)
            .expect("khepera-emu printed its pty path");
        let pty = PathBuf::from(first.trim());
        assert!(pty.starts_with("/dev/"), "first line {first:?}");
        assert_eq!(std::fs::read_link(&link).expect("the link exists"), pty);
        Emu {
            child,
            pty,
            link,
            stdout_rest: rx,
            stderr,
            dir,
        }
    }

    /// Starts one with the test defaults: link clock, no pacing, seed 1.
    pub fn link_clock(world: &str) -> Emu {
        Emu::start(&[
            "--world",
            world,
            "--clock",
            "link",
            "--no-pacing",
            "--seed",
            "1",
        ])
    }

    /// Opens a client on the link and flushes the banner.
    pub fn client(&self) -> Client {
        let mut c = Client::open(&self.link);
        c.sync();
        c
    }

    /// Sends SIGTERM and waits for the exit.
    pub fn stop(&mut self) -> ExitStatus {
        self.signal(nix::sys::signal::Signal::SIGTERM)
    }

    /// Sends `sig` and waits for the exit (killing it after [`TIMEOUT`]).
    pub fn signal(&mut self, sig: nix::sys::signal::Signal) -> ExitStatus {
        let pid = nix::unistd::Pid::from_raw(self.child.id() as i32);
        let _ = nix::sys::signal::kill(pid, sig);
        let deadline = Instant::now() + TIMEOUT;
        loop {
            if let Ok(Some(status)) = self.child.try_wait() {
                return status;
            }
            if Instant::now() > deadline {
                let _ = self.child.kill();
                return self.child.wait().expect("wait");
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }
}

impl Drop for Emu {
    fn drop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            self.stop();
        }
    }
}

/// A raw, non-blocking client on the pty (what a serial program does).
pub struct Client {
    file: File,
    decoder: LineDecoder,
}

impl Client {
    pub fn open(path: &Path) -> Client {
        Client::try_open(path).unwrap_or_else(|e| panic!("opening {}: {e}", path.display()))
    }

    pub fn try_open(path: &Path) -> std::io::Result<Client> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(nix::libc::O_NOCTTY | nix::libc::O_NONBLOCK)
            .open(path)?;
        let mut t = tcgetattr(&file).map_err(std::io::Error::from)?;
        cfmakeraw(&mut t);
        tcsetattr(&file, SetArg::TCSANOW, &t).map_err(std::io::Error::from)?;
        Ok(Client {
            file,
            decoder: LineDecoder::new(1024),
        })
    }

    /// Sets the port's speed, as a host program does.
    pub fn set_speed(&self, baud: nix::sys::termios::BaudRate) {
        let mut t = tcgetattr(&self.file).expect("tcgetattr");
        nix::sys::termios::cfsetspeed(&mut t, baud).expect("cfsetspeed");
        tcsetattr(&self.file, SetArg::TCSANOW, &t).expect("tcsetattr");
    }

    /// Sends `command`, then `B`: the lines before the `b,` reply (a multi-line tool's output).
    pub fn ask_lines(&mut self, command: &str) -> Vec<String> {
        self.send(format!("{command}\nB\n").as_bytes());
        let mut lines = Vec::new();
        loop {
            let l = self.line();
            if l.starts_with("b,") {
                return lines;
            }
            lines.push(l);
        }
    }

    pub fn file_ref(&self) -> &File {
        &self.file
    }

    pub fn send(&mut self, bytes: &[u8]) {
        let mut rest = bytes;
        let deadline = Instant::now() + TIMEOUT;
        while !rest.is_empty() {
            match self.file.write(rest) {
                Ok(n) => rest = &rest[n..],
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    assert!(Instant::now() < deadline, "write timed out");
                    std::thread::sleep(Duration::from_millis(1));
                }
                Err(e) => panic!("write: {e}"),
            }
        }
    }

    /// Raw bytes available within `wait`.
    pub fn read_some(&mut self, wait: Duration) -> Vec<u8> {
        let mut fds = [PollFd::new(self.file.as_fd(), PollFlags::POLLIN)];
        let ms = wait.as_millis().min(60_000) as u16;
        let mut out = Vec::new();
        if poll(&mut fds, PollTimeout::from(ms)).unwrap_or(0) > 0 {
            let mut buf = [0u8; 4096];
            if let Ok(n) = self.file.read(&mut buf) {
                out.extend_from_slice(&buf[..n]);
            }
        }
        out
    }

    /// The next line (CR LF stripped), waiting at most [`TIMEOUT`].
    pub fn line(&mut self) -> String {
        let deadline = Instant::now() + TIMEOUT;
        loop {
            if let Some(l) = self.decoder.next_line() {
                return l.unwrap_or_else(|e| format!("<bad line: {e}>"));
            }
            let left = deadline.saturating_duration_since(Instant::now());
            assert!(!left.is_zero(), "no reply line within {TIMEOUT:?}");
            let bytes = self.read_some(left.min(Duration::from_millis(200)));
            self.decoder.push(&bytes);
        }
    }

    /// Sends one command (LF added) and returns its one-line reply.
    pub fn ask(&mut self, command: &str) -> String {
        self.send(format!("{command}\n").as_bytes());
        self.line()
    }

    /// Drops stale input (the banner): sends B until a `b,` line comes back.
    pub fn sync(&mut self) {
        self.send(b"B\n");
        for _ in 0..50 {
            if self.line().starts_with("b,") {
                return;
            }
        }
        panic!("no b, reply while syncing");
    }
}

/// Runs the binary with `args` to completion; (status, stdout, stderr).
pub fn run(args: &[&str]) -> (ExitStatus, String, String) {
    let out = Command::new(binary())
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("running khepera-emu");
    (
        out.status,
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
