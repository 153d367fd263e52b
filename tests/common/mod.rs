//! Shared helper of the integration tests: find (or build) the `khepera-emu` binary, start it on
//! a pty in a temporary directory, and kill it when the test is over.
//!
//! The emulator prints its pty slave path as its first stdout line and publishes the `--link`
//! symlink (`<tempdir>/robot`). Tests open either; [`Emulator::link`] is what a user would type.

#![allow(dead_code)]

use std::fs::File;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::sync::OnceLock;
use std::time::Duration;

/// How long the emulator may take to print its pty path.
const START_TIMEOUT: Duration = Duration::from_secs(20);

/// The directory holding the test binary's sibling executables: target/<profile>/.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe.parent().expect("deps dir");
    let dir = if deps.ends_with("deps") {
        deps.parent().expect("profile dir")
    } else {
        deps
    };
    dir.to_path_buf()
}

/// The `khepera-emu` binary: next to the test binary when it is newer than every source it is
/// built from (`cargo test --workspace` builds it with the tests), else built once with `$CARGO`
/// (same profile). Building it whenever it exists would compile a second copy of the emulator
/// and its dependencies: `cargo build -p` resolves their features apart from the workspace's.
pub fn emulator_binary() -> PathBuf {
    static BINARY: OnceLock<PathBuf> = OnceLock::new();
    BINARY
        .get_or_init(|| {
            let dir = profile_dir();
            let path = dir.join("khepera-emu");
            let cargo = std::env::var_os("CARGO");
            if let (Some(cargo), false) = (cargo, newer_than_its_sources(&path)) {
                let mut build = Command::new(cargo);
                build.args([
                    "build",
                    "-q",
                    "-p",
                    "khepera-emulator",
                    "--bin",
                    "khepera-emu",
                ]);
                if dir.file_name().is_some_and(|n| n == "release") {
                    build.arg("--release");
                }
                // The same target directory as this test binary (it may be a --target-dir).
                if let Some(target) = dir.parent() {
                    build.arg("--target-dir").arg(target);
                }
                let status = build.status().expect("run cargo build for khepera-emu");
                assert!(status.success(), "building khepera-emu failed");
            }
            assert!(path.exists(), "no khepera-emu at {}", path.display());
            path
        })
        .clone()
}

/// Whether `binary` exists and was written after every file of the emulator's and the protocol
/// crate's sources and manifests, the workspace manifest and the lock file last changed.
fn newer_than_its_sources(binary: &Path) -> bool {
    let modified = |p: &Path| std::fs::metadata(p).and_then(|m| m.modified()).ok();
    let Some(built) = modified(binary) else {
        return false;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut pending: Vec<PathBuf> = [
        "firmware_emulator/src",
        "firmware_emulator/Cargo.toml",
        "protocol/src",
        "protocol/Cargo.toml",
        "Cargo.toml",
        "Cargo.lock",
    ]
    .iter()
    .map(|p| root.join(p))
    .collect();
    while let Some(path) = pending.pop() {
        if path.is_dir() {
            let Ok(entries) = std::fs::read_dir(&path) else {
                return false;
            };
            pending.extend(entries.flatten().map(|e| e.path()));
        } else if modified(&path).is_none_or(|changed| changed > built) {
            return false;
        }
    }
    true
}

/// The `khepera` binary (built by cargo for integration tests).
pub fn khepera_binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_khepera"))
}

/// A running emulator on a pty.
pub struct Emulator {
    child: Child,
    dir: tempfile::TempDir,
    /// The pty slave path printed on the first line.
    pub slave: PathBuf,
    /// The stable symlink (`--link`).
    pub link: PathBuf,
    /// The TCP listener's address (`tcp ADDR`, the second line), with `--tcp` in the extras.
    pub tcp: Option<String>,
}

/// Options for [`Emulator::start`].
#[derive(Debug, Clone)]
pub struct Options {
    /// `--world`.
    pub world: String,
    /// `--seed`.
    pub seed: u64,
    /// `--clock link` (fast, deterministic) or `wall`.
    pub clock: &'static str,
    /// `--no-pacing`.
    pub no_pacing: bool,
    /// `--faults SPEC`.
    pub faults: Option<String>,
    /// Extra arguments.
    pub extra: Vec<String>,
    /// The `--link` path (default `<tempdir>/robot`), to restart an emulator on the same link.
    pub link: Option<PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            world: "empty".into(),
            seed: 1,
            clock: "link",
            no_pacing: true,
            faults: None,
            extra: Vec::new(),
            link: None,
        }
    }
}

impl Emulator {
    /// Starts the emulator with `--link <tempdir>/robot` and waits for its pty path.
    pub fn start(options: Options) -> Emulator {
        let dir = tempfile::tempdir().expect("tempdir");
        let link = options
            .link
            .clone()
            .unwrap_or_else(|| dir.path().join("robot"));
        let stderr = File::create(dir.path().join("emu.stderr")).expect("stderr file");
        let mut cmd = Command::new(emulator_binary());
        cmd.arg("--world")
            .arg(&options.world)
            .arg("--link")
            .arg(&link)
            .arg("--seed")
            .arg(options.seed.to_string())
            .arg("--clock")
            .arg(options.clock);
        if options.no_pacing {
            cmd.arg("--no-pacing");
        }
        if let Some(faults) = &options.faults {
            cmd.arg("--faults").arg(faults);
        }
        cmd.args(&options.extra);
        let mut child = cmd
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(stderr))
            .spawn()
            .expect("spawn khepera-emu");
        let stdout = child.stdout.take().expect("stdout");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            let mut first = String::new();
            let _ = reader.read_line(&mut first);
            let _ = tx.send(first);
            let mut second = String::new();
            let _ = reader.read_line(&mut second);
            let _ = tx.send(second);
            let mut sink = Vec::new();
            let _ = reader.read_to_end(&mut sink);
        });
        let first = match rx.recv_timeout(START_TIMEOUT) {
            Ok(line) if !line.trim().is_empty() => line,
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                let err =
                    std::fs::read_to_string(dir.path().join("emu.stderr")).unwrap_or_default();
                panic!("khepera-emu printed no pty path; stderr:\n{err}");
            }
        };
        let tcp = options
            .extra
            .iter()
            .any(|a| a == "--tcp")
            .then(|| rx.recv_timeout(START_TIMEOUT).unwrap_or_default())
            .and_then(|l| l.trim().strip_prefix("tcp ").map(str::to_string));
        Emulator {
            child,
            tcp,
            slave: PathBuf::from(first.trim()),
            link,
            dir,
        }
    }

    /// The temporary directory (for log files and the like).
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// The emulator's stderr so far.
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(self.dir.path().join("emu.stderr")).unwrap_or_default()
    }

    /// Kills the emulator now (an unplugged robot) and removes its link while it still points
    /// at this emulator's pty, as the device node of an unplugged USB adapter goes: a killed
    /// emulator cannot remove it itself, and the kernel soon gives its pty's number to the next
    /// pty opened (another test's emulator), which a client reopening the link would reach.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
        if std::fs::read_link(&self.link).is_ok_and(|target| target == self.slave) {
            let _ = std::fs::remove_file(&self.link);
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.kill();
    }
}
