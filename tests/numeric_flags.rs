//! Every numeric flag of `khepera` and `khepera-emu` given a value out of its range (NaN,
//! infinities, negative, zero where it means nothing, too large): refused at once, before any
//! port or network is opened, with one error that names the flag and the value, never a panic.

mod common;

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use common::{emulator_binary, khepera_binary};

/// `khepera send` on a port that does not exist, with `flags`.
const SEND: &[&str] = &["send", "--port", "/nonexistent-port", "H"];
/// `khepera slam` on a port that does not exist.
const SLAM: &[&str] = &["slam", "--port", "/nonexistent-port"];

/// (the program is khepera-emu, the arguments, the text the error must hold)
const CASES: &[(bool, &[&str], &str)] = &[
    // The connection flags every robot-facing subcommand shares.
    (false, &["--baud", "1234"], "--baud 1234"),
    (false, &["--timeout-ms", "0"], "--timeout-ms 0"),
    (false, &["--timeout-ms", "-1"], "'-1'"),
    (false, &["--retries", "1000"], "--retries 1000"),
    // slam, demo and slam-compare share the model flags; slam is checked here.
    (false, &["@slam", "--particles", "0"], "--particles 0"),
    (false, &["@slam", "--p0", "NaN"], "--p0 NaN"),
    (false, &["@slam", "--noise-per-mm", "2"], "--noise-per-mm 2"),
    (false, &["@slam", "--slip", "-0.5"], "--slip -0.5"),
    (
        false,
        &["@slam", "--step-timeout-s", "inf"],
        "--step-timeout-s inf",
    ),
    (
        false,
        &["@slam", "--poll-interval-ms", "5000"],
        "--poll-interval-ms 5000",
    ),
    (
        false,
        &[
            "@slam",
            "--sigma-range-mm",
            "-1",
            "--sigma-bearing-deg",
            "10",
        ],
        "--sigma-range-mm -1",
    ),
    (
        false,
        &[
            "@slam",
            "--sigma-range-mm",
            "1",
            "--sigma-bearing-deg",
            "NaN",
        ],
        "--sigma-bearing-deg NaN",
    ),
    (false, &["@slam", "--resample", "neff:7"], "neff:7"),
    (
        false,
        &[
            "bridge",
            "--port",
            "/nonexistent-port",
            "--max-clients",
            "0",
        ],
        "--max-clients 0",
    ),
    (
        false,
        &[
            "bridge",
            "--port",
            "/nonexistent-port",
            "--idle-timeout",
            "100000",
        ],
        "--idle-timeout 100000",
    ),
    (
        false,
        &[
            "bridge",
            "--port",
            "/nonexistent-port",
            "--watchdog",
            "100000",
        ],
        "--watchdog 100000",
    ),
    (
        false,
        &[
            "monitor",
            "--port",
            "/nonexistent-port",
            "--interval-ms",
            "70000",
        ],
        "--interval-ms 70000",
    ),
    (
        false,
        &["monitor", "--port", "/nonexistent-port", "--count", "0"],
        "--count 0",
    ),
    (
        false,
        &[
            "calibrate",
            "--port",
            "/nonexistent-port",
            "--out",
            "t.json",
            "--samples",
            "0",
        ],
        "--samples 0",
    ),
    (
        false,
        &[
            "calibrate",
            "--port",
            "/nonexistent-port",
            "--out",
            "t.json",
            "--obstacle-mm",
            "-21",
        ],
        "--obstacle-mm -21",
    ),
    (
        false,
        &["ros2", "--port", "/nonexistent-port", "--rate", "0"],
        "--rate 0",
    ),
    (
        false,
        &["ros2", "--port", "/nonexistent-port", "--duration", "1e300"],
        "--duration 1e300",
    ),
    (
        false,
        &["ros2", "--port", "/nonexistent-port", "--watchdog-ms", "0"],
        "--watchdog-ms 0",
    ),
    (
        false,
        &["ros2", "--port", "/nonexistent-port", "--ir-residual", "-5"],
        "--ir-residual -5",
    ),
    (
        false,
        &[
            "ros2",
            "--port",
            "/nonexistent-port",
            "--ir-threshold",
            "2000",
        ],
        "--ir-threshold 2000",
    ),
    (false, &["slam-compare", "--seeds", "0"], "--seeds 0"),
    (false, &["synthetic", "--runs", "0"], "--runs 0"),
    (
        false,
        &["dataset", "victoria-park", "--max-time", "NaN"],
        "--max-time NaN",
    ),
    (
        false,
        &["dataset", "victoria-park", "--new-landmark-d2", "-1"],
        "--new-landmark-d2 -1",
    ),
    (
        false,
        &["dataset", "victoria-park", "--sigma-v", "0"],
        "--sigma-v 0",
    ),
    (
        false,
        &["dataset", "python-robotics", "--sigma-range", "inf"],
        "--sigma-range inf",
    ),
    (
        false,
        &["dataset", "indoor", "--particles", "1000000"],
        "--particles 1000000",
    ),
    (
        false,
        &["@csv", "--match-radius", "NaN"],
        "--match-radius NaN",
    ),
    (
        false,
        &["@csv", "--sigma-bearing", "-0.1"],
        "--sigma-bearing -0.1",
    ),
    (false, &["@csv", "--initial-pose", "1,2,NaN"], "1,2,NaN"),
    // khepera-emu.
    (
        true,
        &["--time-scale", "1e12"],
        "--time-scale 1000000000000",
    ),
    (true, &["--baud", "0"], "--baud 0"),
    (true, &["--robots", "0"], "--robots 0"),
    (true, &["--quiet-ms", "0"], "--quiet-ms 0"),
    (true, &["--max-clients", "0"], "--max-clients 0"),
    (
        true,
        &["--idle-timeout", "1000000"],
        "--idle-timeout 1000000",
    ),
    (true, &["--odometry-noise", "NaN"], "--odometry-noise NaN"),
    (true, &["--odometry-error", "0.1,NaN"], "0.1,NaN"),
    (true, &["--faults", "corrupt=2"], "corrupt"),
    (
        true,
        &["calibrate", "--out", "t.json", "--samples", "0"],
        "--samples 0",
    ),
    (true, &["bench", "--count", "5"], "--count 5"),
    (true, &["scale", "--robots", "0"], "--robots 0"),
    (true, &["scale", "--ticks", "0"], "--ticks 0"),
];

/// The command line of one case: `@slam` and `@csv` expand to a subcommand with its required
/// flags, a bare connection flag goes to `send`.
fn command_line(emulator: bool, args: &[&str]) -> Vec<String> {
    let csv = Path::new(env!("CARGO_MANIFEST_DIR")).join("fastslam/examples/data");
    let mut line: Vec<String> = Vec::new();
    let rest = match args.first() {
        _ if emulator => args,
        Some(&"@slam") => {
            line.extend(SLAM.iter().map(|s| s.to_string()));
            &args[1..]
        }
        Some(&"@csv") => {
            line.extend(["dataset", "csv"].map(String::from));
            for file in ["controls", "observations"] {
                line.push(format!("--{file}"));
                line.push(csv.join(format!("{file}.csv")).display().to_string());
            }
            &args[1..]
        }
        Some(flag) if flag.starts_with("--") => {
            line.extend(SEND[..3].iter().map(|s| s.to_string()));
            line.extend(args.iter().map(|s| s.to_string()));
            line.push(SEND[3].to_string());
            return line;
        }
        _ => args,
    };
    line.extend(rest.iter().map(|s| s.to_string()));
    line
}

#[test]
fn every_numeric_flag_names_its_bad_value() {
    let dir = tempfile::tempdir().unwrap();
    let mut failures = Vec::new();
    for &(emulator, args, want) in CASES {
        let program = if emulator {
            emulator_binary()
        } else {
            khepera_binary()
        };
        let line = command_line(emulator, args);
        let started = Instant::now();
        let out = Command::new(program)
            .args(&line)
            .current_dir(dir.path())
            .env("ROS_DOMAIN_ID", "233")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let problem = if out.status.success() {
            Some("succeeded")
        } else if stderr.contains("panicked") {
            Some("panicked")
        } else if !stderr.contains(want) {
            Some("does not name the value")
        } else if stderr.contains("nonexistent-port") {
            Some("opened the port before checking its flags")
        } else if started.elapsed() > Duration::from_secs(10) {
            Some("took more than 10 s")
        } else {
            None
        };
        if let Some(p) = problem {
            failures.push(format!("{line:?}: {p} (want {want:?}):\n{stderr}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
