//! `khepera slam` completes a short plan against `khepera-emu` on its wall clock at 9600, 38400
//! and 115200 baud (replies paced at the line speed) and unpaced: the wait for a move is bounded
//! by time and the polls come at a steady rate, so neither a slow nor an instant line ends a
//! move early (an unpaced emulator used to spend a 2,000-poll budget in 0.15 s).

mod common;

use std::process::Command;

use common::{khepera_binary, Emulator, Options};

/// Four short steps: two straight, two turning (about 2 s of motion).
const PLAN: &str = "straight 20 2\nturn left 20 2\n";

fn completes(baud: u32, pacing: bool) {
    let emu = Emulator::start(Options {
        world: "empty".into(),
        clock: "wall",
        no_pacing: !pacing,
        extra: vec!["--baud".into(), baud.to_string()],
        ..Options::default()
    });
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("short.plan");
    std::fs::write(&plan, PLAN).unwrap();
    let out = dir.path().join("run");
    let o = Command::new(khepera_binary())
        .args(["slam", "--seed", "1", "--baud", &baud.to_string(), "--port"])
        .arg(&emu.link)
        .arg("--plan")
        .arg(&plan)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{baud} baud, pacing {pacing}: {stderr}");
    let map: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("map.json")).unwrap()).unwrap();
    assert_eq!(map["ended"], "completed", "{baud} baud, pacing {pacing}");
}

#[test]
fn slam_completes_at_9600_baud() {
    completes(9600, true);
}

#[test]
fn slam_completes_at_38400_baud() {
    completes(38400, true);
}

#[test]
fn slam_completes_at_115200_baud() {
    completes(115_200, true);
}

#[test]
fn slam_completes_unpaced() {
    completes(115_200, false);
}
