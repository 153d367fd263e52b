//! Every file flag of `khepera` and `khepera-emu` against `/dev/zero` and against a FIFO whose
//! writer never stops: each is refused with one error naming the file and its byte limit, in
//! bounded time and memory (the limit is on the bytes read, not on the size the file system
//! records). Also: `slam` checks its setup (truth, world, output directory) before the port is
//! opened. Output files: a FIFO nobody reads is refused at once (opening it for writing would
//! wait for a reader), one with a reader is written, a device such as `/dev/zero` is written.

mod common;

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::{emulator_binary, khepera_binary, Emulator, Options};

/// A data-set directory with one file replaced by `bad` (the other files copied from data/).
fn data_dir(set: &str, files: &[&str], replaced: &str, bad: &Path, dir: &Path) -> PathBuf {
    let out = dir.join(set);
    std::fs::create_dir_all(&out).unwrap();
    for f in files {
        let src = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data")
            .join(set)
            .join(f);
        if *f == replaced {
            std::os::unix::fs::symlink(bad, out.join(f)).unwrap();
        } else {
            std::fs::copy(src, out.join(f)).unwrap();
        }
    }
    out
}

/// A FIFO with a writer that writes `0 ` until its reader goes away.
fn endless_fifo(path: &Path) {
    nix::unistd::mkfifo(path, nix::sys::stat::Mode::S_IRWXU).expect("mkfifo");
    let path = path.to_path_buf();
    std::thread::spawn(move || {
        let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&path) else {
            return;
        };
        let chunk = b"0 ".repeat(32 * 1024);
        while f.write_all(&chunk).is_ok() {}
    });
}

/// One file flag: the program, its arguments for a bad file at `bad` (in scratch directory
/// `dir`), and the limit the error must name.
type Case = (
    &'static str,
    fn(&Path, &Path) -> (PathBuf, Vec<String>),
    &'static str,
);

fn khepera(args: &[&str]) -> (PathBuf, Vec<String>) {
    (
        khepera_binary(),
        args.iter().map(|s| s.to_string()).collect(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// `dataset csv` on the engine's example files, with `replaced` (flag, bad path) instead.
fn csv(replaced: &[&str], out: &Path) -> (PathBuf, Vec<String>) {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("fastslam/examples/data");
    let mut args = vec!["dataset".to_string(), "csv".into()];
    for flag in ["--controls", "--observations"] {
        if replaced[0] != flag {
            let file = data.join(format!("{}.csv", &flag[2..]));
            args.extend([flag.to_string(), file.display().to_string()]);
        }
    }
    args.extend(replaced.iter().map(|a| a.to_string()));
    args.extend([
        "--out".to_string(),
        out.join("csv-out").display().to_string(),
    ]);
    (khepera_binary(), args)
}

const CASES: &[Case] = &[
    (
        "slam --plan",
        |bad, _| khepera(&["slam", "--port", "/nonexistent", "--plan", s(bad)]),
        "1048576-byte limit for plan files",
    ),
    (
        "slam --table",
        |bad, _| {
            khepera(&[
                "slam",
                "--port",
                "/nonexistent",
                "--sensor-model",
                "lookup",
                "--table",
                s(bad),
            ])
        },
        "16777216-byte limit for table files",
    ),
    (
        "slam --world",
        |bad, _| khepera(&["slam", "--port", "/nonexistent", "--world", s(bad)]),
        "41943040-byte limit for world files",
    ),
    (
        "slam --truth",
        |bad, _| {
            khepera(&[
                "slam",
                "--port",
                "/nonexistent",
                "--truth",
                s(bad),
                "--world",
                "empty",
            ])
        },
        "268435456-byte limit for run and truth files",
    ),
    (
        "score --truth",
        |bad, dir| {
            khepera(&[
                "score",
                "--truth",
                s(bad),
                "--world",
                "empty",
                "--run",
                s(dir),
            ])
        },
        "268435456-byte limit for run and truth files",
    ),
    (
        "send --port replay:",
        |bad, _| {
            let port = format!("replay:{}", s(bad));
            khepera(&["send", "--port", &port, "H"])
        },
        "268435456-byte limit for session logs",
    ),
    (
        "dataset victoria-park --data",
        |bad, dir| {
            let files = ["inputs.dat", "measurements.dat", "gps.dat"];
            let data = data_dir("victoria-park", &files, "inputs.dat", bad, dir);
            khepera(&[
                "dataset",
                "victoria-park",
                "--data",
                s(&data),
                "--out",
                s(dir),
            ])
        },
        "67108864-byte limit for data-set files",
    ),
    (
        "dataset bailey --data",
        |bad, dir| {
            let files = ["config.ini", "example_webmap.txt"];
            let data = data_dir("bailey-webmap", &files, "config.ini", bad, dir);
            khepera(&["dataset", "bailey", "--data", s(&data), "--out", s(dir)])
        },
        "67108864-byte limit for data-set files",
    ),
    (
        "dataset csv --controls",
        |bad, dir| csv(&["--controls", s(bad)], dir),
        "268435456-byte limit for CSV data files",
    ),
    (
        "dataset csv --observations",
        |bad, dir| csv(&["--observations", s(bad)], dir),
        "268435456-byte limit for CSV data files",
    ),
    (
        "dataset csv --truth",
        |bad, dir| csv(&["--truth", s(bad)], dir),
        "268435456-byte limit for CSV data files",
    ),
    (
        "dataset csv --landmarks",
        |bad, dir| csv(&["--landmarks", s(bad)], dir),
        "268435456-byte limit for CSV data files",
    ),
    (
        "khepera-emu --world ARENA",
        |bad, _| (emulator_binary(), vec!["--world".into(), s(bad).into()]),
        "41943040-byte limit for ARENA files",
    ),
    (
        "khepera-emu --world image",
        |bad, dir| {
            let png = dir.join("world.png");
            std::os::unix::fs::symlink(bad, &png).unwrap();
            (emulator_binary(), vec!["--world".into(), s(&png).into()])
        },
        "67108864-byte limit for image worlds",
    ),
];

fn check(kind: &str, make_bad: fn(&Path) -> PathBuf) {
    for (name, args, limit) in CASES {
        let dir = tempfile::tempdir().unwrap();
        let bad = make_bad(dir.path());
        let (program, args) = args(&bad, dir.path());
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        eprintln!("{name} on {kind}");
        // Bounded time: the limit's worth of bytes, not the whole (endless) input.
        refused(program, &args, limit);
    }
}

#[test]
fn every_file_flag_refuses_dev_zero_at_its_limit() {
    check("/dev/zero", |_| PathBuf::from("/dev/zero"));
}

#[test]
fn every_file_flag_refuses_an_endless_fifo_at_its_limit() {
    check("an endless FIFO", |dir| {
        let fifo = dir.join("fifo");
        endless_fifo(&fifo);
        fifo
    });
}

#[test]
fn demo_refuses_an_unknown_world_before_it_starts() {
    let out = Command::new(khepera_binary())
        .args(["demo", "--world", "nope-no-such-world"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("nope-no-such-world"), "{stderr}");
    assert!(
        !stderr.contains("khepera demo:"),
        "started anyway:\n{stderr}"
    );
}

#[test]
fn slam_checks_its_setup_before_opening_the_port() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.txt");
    std::fs::write(&garbage, "this is not a truth file\n1,2\n").unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--truth", s(&garbage), "--world", "empty"], "truth"),
        (&["--world", "nope-no-such-world"], "nope-no-such-world"),
        (&["--out", "/proc/version/out"], "output directory"),
        (
            &["--table", s(&garbage)],
            "is not used by --sensor-model weighted",
        ),
        (&["--step-timeout-s", "-1"], "--step-timeout-s -1"),
        (&["--particles", "-5"], "-5"),
    ];
    for (args, want) in cases {
        let out = Command::new(khepera_binary())
            .args(["slam", "--port", "/nonexistent-port"])
            .args(*args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} succeeded");
        assert!(
            stderr.contains(want),
            "{args:?}: want {want:?} in:\n{stderr}"
        );
        assert!(
            !stderr.contains("nonexistent-port"),
            "{args:?}: the port was opened before the setup was checked:\n{stderr}"
        );
    }
}

/// `program args` fails within 30 s with `want` on stderr.
fn refused(program: PathBuf, args: &[&str], want: &str) {
    let started = Instant::now();
    let out = Command::new(program)
        .args(args)
        .env("ROS_DOMAIN_ID", "231")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    assert!(
        stderr.contains(want),
        "{args:?}: want {want:?} in:\n{stderr}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(30),
        "{args:?} took {:?}",
        started.elapsed()
    );
}

#[test]
fn output_files_never_wait_for_a_fifo_reader() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo");
    nix::unistd::mkfifo(&fifo, nix::sys::stat::Mode::S_IRWXU).expect("mkfifo");
    let emu = Emulator::start(Options::default());
    let port = emu.link.display().to_string();
    let unread = "no process reads this FIFO";
    refused(
        khepera_binary(),
        &["send", "--port", &port, "--log", s(&fifo), "H"],
        unread,
    );
    refused(
        khepera_binary(),
        &["ros2", "--port", "/nonexistent", "--record", s(&fifo)],
        unread,
    );
    refused(
        khepera_binary(),
        &["slam", "--port", "/nonexistent", "--record", s(&fifo)],
        unread,
    );
    // The emulator's truth file is read back during a run: only a regular file will do.
    for bad in [s(&fifo), "/dev/zero"] {
        refused(emulator_binary(), &["--truth", bad], "not a regular file");
    }
    // A FIFO with a reader (`--log >(gzip > log.gz)`) and a device are written as usual.
    // The reader here is this test, holding the FIFO open (read and write: no wait).
    let mut reader = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&fifo)
        .unwrap();
    for log in [s(&fifo), "/dev/zero"] {
        let out = Command::new(khepera_binary())
            .args(["send", "--port", &port, "--log", log, "H"])
            .output()
            .unwrap();
        assert!(out.status.success(), "--log {log}: {out:?}");
    }
    let flags = nix::fcntl::OFlag::O_RDWR | nix::fcntl::OFlag::O_NONBLOCK;
    nix::fcntl::fcntl(&reader, nix::fcntl::FcntlArg::F_SETFL(flags)).unwrap();
    let mut logged = Vec::new();
    let _ = std::io::Read::read_to_end(&mut reader, &mut logged);
    let logged = String::from_utf8_lossy(&logged);
    assert!(logged.contains(" tx "), "the FIFO's reader got {logged:?}");
    // An MCAP recording seeks back over what it wrote: a pipe is refused before the node runs.
    refused(
        khepera_binary(),
        &[
            "ros2",
            "--port",
            &port,
            "--record",
            s(&fifo),
            "--duration",
            "1",
        ],
        "seekable",
    );
}
