//! `khepera ros2` and `khepera slam --ros2` against implementations we did not write: Eclipse
//! Cyclone DDS (its Python binding, with hand-written IDL for the standard types) subscribes and
//! publishes, and the MCAP recordings are decoded with the `mcap` and `mcap-ros2-support` Python
//! packages. The Python environment is a venv under `target/` made on first use (pip install);
//! without Python or pip the tests fail, they never pass silently.
//!
//! Each test uses its own `ROS_DOMAIN_ID` (from the process id), so parallel runs do not talk to
//! each other.

#![cfg(feature = "ros2")]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::{Mutex, OnceLock};
use std::time::{Duration, Instant};

use common::{khepera_binary, Emulator, Options};
use serde_json::Value;

/// The Python packages the tests use (installed into the venv on first use).
const PACKAGES: [&str; 3] = ["cyclonedds", "mcap", "mcap-ros2-support"];

/// target/ (the parent of the profile directory holding this test's binary).
fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let mut dir = exe.parent().expect("deps dir").to_path_buf();
    if dir.ends_with("deps") {
        dir.pop();
    }
    dir.pop();
    dir
}

/// The venv's python, created (and the packages installed) once.
fn python() -> PathBuf {
    static VENV: OnceLock<PathBuf> = OnceLock::new();
    VENV.get_or_init(|| {
        let venv = target_dir().join("ros2-venv");
        let py = venv.join("bin").join("python");
        let ready = venv.join(".khepera-ready");
        if ready.exists() {
            return py;
        }
        let status = Command::new("python3")
            .args(["-m", "venv"])
            .arg(&venv)
            .status()
            .unwrap_or_else(|e| {
                panic!("python3 is needed for the ROS 2 interop tests (install python3 and python3-venv): {e}")
            });
        assert!(status.success(), "python3 -m venv {} failed", venv.display());
        let out = Command::new(&py)
            .args(["-m", "pip", "install", "--quiet", "--disable-pip-version-check"])
            .args(PACKAGES)
            .output()
            .expect("run pip");
        assert!(
            out.status.success(),
            "pip install {PACKAGES:?} failed (network or PyPI unreachable?):\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::write(&ready, PACKAGES.join("\n")).expect("mark the venv ready");
        py
    })
    .clone()
}

/// A DDS domain of this process's own: `k` = 0, 1, ... per test.
fn domain(k: u32) -> String {
    ((std::process::id() % 50) * 4 + k + 1).to_string()
}

/// Runs `interop.py ARGS` in `domain` and parses its JSON line.
fn interop(domain: &str, args: &[&str]) -> Value {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/ros2/interop.py");
    let out = Command::new(python())
        .arg(&script)
        .args(args)
        .env("ROS_DOMAIN_ID", domain)
        .output()
        .expect("run interop.py");
    assert!(
        out.status.success(),
        "interop.py {args:?} failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().last().unwrap_or_default();
    serde_json::from_str(line).unwrap_or_else(|e| panic!("interop.py printed {text:?}: {e}"))
}

/// An emulator in real time (the watchdog is wall-clock), paced at 115200 baud.
fn emulator() -> Emulator {
    Emulator::start(Options {
        clock: "wall",
        no_pacing: false,
        extra: vec!["--baud".into(), "115200".into()],
        ..Options::default()
    })
}

/// `khepera ros2 --port LINK --baud 115200 --namespace NS EXTRA` in `domain`, stderr to a file.
fn node(emu: &Emulator, domain: &str, ns: &str, extra: &[&str]) -> Child {
    node_on(emu, &emu.link, "ros2.stderr", domain, ns, extra)
}

/// [`node`] on `port` (one of the emulator's robots), stderr to `stderr` in its directory.
fn node_on(
    emu: &Emulator,
    port: &Path,
    stderr: &str,
    domain: &str,
    ns: &str,
    extra: &[&str],
) -> Child {
    let stderr = std::fs::File::create(emu.dir().join(stderr)).expect("stderr file");
    Command::new(khepera_binary())
        .arg("ros2")
        .arg("--port")
        .arg(port)
        .args(["--baud", "115200", "--namespace", ns])
        .args(extra)
        .env("ROS_DOMAIN_ID", domain)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .expect("spawn khepera ros2")
}

/// SIGTERM, then the exit status (killed after 10 s).
fn terminate(mut child: Child) -> std::process::ExitStatus {
    let pid = nix::unistd::Pid::from_raw(child.id() as i32);
    let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM);
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline {
        if let Ok(Some(status)) = child.try_wait() {
            return status;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = child.kill();
    panic!("khepera ros2 did not exit within 10 s of SIGTERM");
}

/// `khepera send --port LINK --baud 115200 LINES` (after the node let go of the port).
fn send(emu: &Emulator, lines: &[&str]) -> Output {
    Command::new(khepera_binary())
        .arg("send")
        .arg("--port")
        .arg(&emu.link)
        .args(["--baud", "115200"])
        .args(lines)
        .output()
        .expect("run khepera send")
}

/// The tests share the machine's two cores: one DDS test at a time keeps the timings honest.
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|e| e.into_inner())
}

fn f(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn cyclone_dds_reads_odom_ranges_scan_joints_drives_cmd_vel_and_the_mcap_decodes() {
    let _one = serial();
    let d = domain(0);
    let emu = emulator();
    let mcap = emu.dir().join("run.mcap");
    let child = node(
        &emu,
        &d,
        "k1",
        &["--record", mcap.to_str().expect("utf-8 path")],
    );
    let r = interop(&d, &["robot", "k1"]);
    let status = terminate(child);
    let stderr = std::fs::read_to_string(emu.dir().join("ros2.stderr")).unwrap_or_default();
    assert!(status.success(), "{status}: {stderr}");
    eprintln!("interop: {r}");
    assert_eq!(r["odom_frame"], "odom");
    assert_eq!(r["odom_child"], "base_link");
    assert!(f(&r, "idle_odom_hz") >= 10.0, "{r}");
    assert!(f(&r, "odom_age_ms_median") < 100.0, "{r}");
    assert_eq!(r["cov_symmetric"], true);
    assert_eq!(r["ps0_frame"], "ps0");
    assert_eq!(r["ps0_radiation_type"], 1);
    // Nothing in front of sensor 0 in the empty arena: max_range.
    assert!(
        (f(&r, "ps0_range") - f(&r, "ps0_max_range")).abs() < 1e-6,
        "{r}"
    );
    assert_eq!(r["scan_bins"], 72);
    assert_eq!(
        r["joint_names"],
        serde_json::json!(["left_wheel_joint", "right_wheel_joint"])
    );
    // 0.05 m/s → D,6,6 (48 mm/s): moving within a second, about 0.1 m in 2 s.
    assert!(f(&r, "cmd_to_motion_ms") < 1000.0, "{r}");
    assert!((f(&r, "moving_speed") - 0.048).abs() < 0.02, "{r}");
    assert!(f(&r, "moved_x") > 0.05 && f(&r, "moved_x") < 0.12, "{r}");
    // The watchdog: stopped within 0.5 s (+ a cycle and the deceleration).
    assert!(f(&r, "watchdog_stop_ms") < 1000.0, "{r}");
    assert!(f(&r, "final_speed").abs() < 1e-6, "{r}");
    assert!(f(&r, "coast_x").abs() < 0.04, "{r}");
    assert!(stderr.contains("odom"), "{stderr}");

    let m = interop(&d, &["mcap", mcap.to_str().expect("utf-8 path")]);
    eprintln!("mcap: {m}");
    assert_eq!(m["profile"], "ros2");
    assert_eq!(
        m["schemas"]["/k1/odom"],
        serde_json::json!(["nav_msgs/msg/Odometry", "ros2msg", "cdr"])
    );
    assert_eq!(m["odom_child"], "base_link");
    assert_eq!(m["odom_cov_len"], 36);
    assert_eq!(m["scan_bins"], 72);
    for topic in [
        "/k1/odom",
        "/k1/tf",
        "/k1/joint_states",
        "/k1/ps0",
        "/k1/ps7",
        "/k1/scan",
        "/k1/ls3",
        "/k1/proximity/raw",
        "/k1/ambient/raw",
        "/k1/tf_static",
        "/diagnostics",
    ] {
        assert!(
            m["counts"][topic].as_u64().unwrap_or(0) > 0,
            "{topic} missing from the recording: {m}"
        );
    }
    assert!(m["counts"]["/k1/odom"].as_u64().unwrap_or(0) > 50, "{m}");
}

#[test]
fn sigterm_stops_the_wheels_even_without_the_watchdog() {
    let _one = serial();
    let d = domain(1);
    let emu = emulator();
    let child = node(&emu, &d, "k9", &["--watchdog-ms", "60000"]);
    let r = interop(&d, &["cmd", "k9", "0.08", "0", "1.5"]);
    // Moving (the speed is differentiated from the counters on a loaded host: loose).
    assert!(f(&r, "last_speed") > 0.04, "{r}");
    // Still moving (the watchdog is 60 s); SIGTERM must send D,0,0.
    let status = terminate(child);
    assert!(status.success(), "{status}");
    let out = send(&emu, &["E"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.trim(), "e,0,0", "{out:?}");
}

/// An ARENA world 600 × 400 mm with three start cells 150 mm apart on row 300, facing +y
/// (300 mm free ahead of each robot).
fn fleet_world(dir: &Path) -> PathBuf {
    let mut rows = vec![vec!["0"; 600]; 400];
    for col in [150, 300, 450] {
        rows[299][col - 1] = "-90";
    }
    let text: Vec<String> = rows.iter().map(|r| r.join(" ")).collect();
    let path = dir.join("fleet.txt");
    std::fs::write(&path, text.join("\n")).expect("writing the fleet world");
    path
}

#[test]
fn a_fleet_of_three_in_one_world_each_cmd_vel_moves_only_its_own_robot() {
    let _one = serial();
    let d = domain(2);
    let names = ["k1", "k2", "k3"];
    let worlds = tempfile::tempdir().expect("tempdir");
    // One emulator, one world, three robots (one per start cell), one pty and node each.
    let emu = Emulator::start(Options {
        world: fleet_world(worlds.path()).to_string_lossy().into_owned(),
        clock: "wall",
        no_pacing: false,
        extra: ["--baud", "115200", "--robots", "3"]
            .map(String::from)
            .to_vec(),
        ..Options::default()
    });
    let nodes: Vec<Child> = names
        .iter()
        .enumerate()
        .map(|(k, ns)| {
            let mut port = emu.link.clone().into_os_string();
            port.push(format!("-{}", k + 1));
            node_on(
                &emu,
                Path::new(&port),
                &format!("ros2-{ns}.stderr"),
                &d,
                ns,
                &[],
            )
        })
        .collect();
    let mut args = vec!["fleet"];
    args.extend(names);
    let r = interop(&d, &args);
    for child in nodes {
        assert!(terminate(child).success());
    }
    eprintln!("fleet: {r}");
    for driven in names {
        for other in names {
            let moved = r["moves"][driven][other]
                .as_f64()
                .unwrap_or_else(|| panic!("{r}"));
            if driven == other {
                assert!(
                    moved > 0.04,
                    "{driven}'s cmd_vel moved it only {moved} m: {r}"
                );
            } else {
                assert!(
                    moved < 0.005,
                    "{driven}'s cmd_vel moved {other} by {moved} m: {r}"
                );
            }
        }
    }
}

/// `khepera slam --ros2-namespace k1 --record` on a fresh fig11 emulator with `extra` flags, in
/// domain `k`; the recording as `interop.py mcap` reads it.
fn recorded_slam_run(name: &str, k: u32, extra: &[&str]) -> Value {
    let emu = Emulator::start(Options {
        world: "fig11".into(),
        ..Options::default()
    });
    let out = emu.dir().join(name);
    let mcap = emu.dir().join(format!("{name}.mcap"));
    let run = Command::new(khepera_binary())
        .args(["slam", "--port"])
        .arg(&emu.link)
        .args(["--world", "fig11"])
        .args(extra)
        .args(["--seed", "1", "--ros2-namespace", "k1", "--record"])
        .arg(&mcap)
        .arg("--out")
        .arg(&out)
        .env("ROS_DOMAIN_ID", domain(k))
        .output()
        .expect("run khepera slam");
    assert!(run.status.success(), "{run:?}");
    interop(&domain(k), &["mcap", mcap.to_str().expect("utf-8 path")])
}

#[test]
fn slam_ros2_records_pose_particles_landmarks_and_the_world_as_a_decodable_bag() {
    let m = recorded_slam_run("slam", 3, &[]);
    eprintln!("slam mcap: {m}");
    let schemas = [
        ("/k1/tf", "tf2_msgs/msg/TFMessage"),
        (
            "/k1/slam/pose",
            "geometry_msgs/msg/PoseWithCovarianceStamped",
        ),
        ("/k1/slam/particles", "geometry_msgs/msg/PoseArray"),
        ("/k1/slam/landmarks", "visualization_msgs/msg/MarkerArray"),
        ("/k1/slam/obstacles", "visualization_msgs/msg/MarkerArray"),
    ];
    for (topic, schema) in schemas {
        assert_eq!(m["schemas"][topic][0], schema, "{topic}: {m}");
    }
    let steps = m["counts"]["/k1/slam/pose"].as_u64().unwrap_or(0);
    assert!(steps > 10, "{m}");
    assert_eq!(m["counts"]["/k1/tf"].as_u64(), Some(steps), "{m}");
    assert_eq!(m["counts"]["/k1/slam/obstacles"].as_u64(), Some(1), "{m}");
}

#[test]
fn over_tcp_and_replayed_from_its_session_log_the_node_publishes_the_same_odometry() {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let emu = Emulator::start(Options {
        extra: vec!["--tcp".into(), port.to_string()],
        ..Options::default()
    });
    let d = domain(4);
    let log = emu.dir().join("session.log");
    let live = emu.dir().join("live.mcap");
    let replayed = emu.dir().join("replayed.mcap");
    let run = |port: &str, extra: &[&std::ffi::OsStr]| {
        Command::new(khepera_binary())
            .args(["ros2", "--port", port, "--rate", "20"])
            .args(extra)
            .env("ROS_DOMAIN_ID", &d)
            .output()
            .expect("run khepera ros2")
    };
    let out = run(
        &format!("tcp:127.0.0.1:{port}"),
        &[
            "--duration".as_ref(),
            "1.5".as_ref(),
            "--log".as_ref(),
            log.as_os_str(),
            "--record".as_ref(),
            live.as_os_str(),
        ],
    );
    assert!(out.status.success(), "{out:?}");
    // The replay runs the same schedule until the log ends (where the live run sent D,0,0).
    let out = run(
        &format!("replay:{}", log.display()),
        &["--record".as_ref(), replayed.as_os_str()],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("replay diverged"),
        "{stderr}"
    );
    let a = interop(&d, &["mcap", live.to_str().expect("utf-8")]);
    let b = interop(&d, &["mcap", replayed.to_str().expect("utf-8")]);
    let odom = |m: &Value| m["counts"]["/odom"].as_u64().unwrap_or(0);
    assert!(odom(&a) > 10, "{a}");
    assert_eq!(odom(&a), odom(&b), "live {a}\nreplayed {b}");
    assert_eq!(a["counts"]["/scan"], b["counts"]["/scan"]);
}

#[test]
fn slam_ros2_with_the_grid_mapper_records_the_map_as_an_occupancy_grid() {
    let m = recorded_slam_run(
        "slam-grid",
        5,
        &[
            "--mapper",
            "grid",
            "--plan",
            "explore:10",
            "--particles",
            "10",
        ],
    );
    eprintln!("slam grid mcap: {m}");
    assert_eq!(
        m["schemas"]["/k1/map"][0], "nav_msgs/msg/OccupancyGrid",
        "{m}"
    );
    let steps = m["counts"]["/k1/slam/pose"].as_u64().unwrap_or(0);
    assert!(steps > 10, "{m}");
    assert_eq!(m["counts"]["/k1/map"].as_u64(), Some(steps), "{m}");
    // The last map: 10 mm cells, in `map`, cropped to what was seen, free space in it (a short
    // exploration of fig11 meets no wall; tests/slam_grid.rs checks walls in the saved map).
    let map = &m["map"];
    assert_eq!(map["frame"], "map", "{m}");
    assert!((f(map, "resolution") - 0.01).abs() < 1e-6, "{m}");
    assert_eq!(f(map, "cells"), f(map, "width") * f(map, "height"), "{m}");
    assert!(f(map, "free") > 50.0, "{m}");
    assert!(f(map, "unknown") > 0.0, "{m}");
}

#[test]
fn a_malformed_namespace_is_refused_before_the_port_is_opened() {
    let out = Command::new(khepera_binary())
        .args(["ros2", "--port", "/nonexistent/robot", "--namespace", "9k"])
        .stdin(Stdio::null())
        .output()
        .expect("run khepera ros2");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{stderr}");
    assert!(stderr.contains("bad ROS 2 name \"9k\""), "{stderr}");
    assert!(!stderr.contains("/nonexistent/robot"), "{stderr}");
}
