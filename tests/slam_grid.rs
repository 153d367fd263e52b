//! Grid FastSLAM end to end: `khepera demo --mapper grid --plan explore:SECONDS` on the walls
//! arena in `khepera-emu` (link clock, no pacing, fixed seeds), the map in the ROS map_server
//! format, scored against the emulator's truth; clear errors for bad grid and explore flags.

mod common;

use std::path::Path;
use std::process::Command;

use common::{emulator_binary, khepera_binary};

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

fn f(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

#[test]
fn grid_slam_explores_the_walls_arena_and_saves_a_map_server_map() {
    emulator_binary();
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(khepera_binary())
        .args([
            "demo",
            "--world",
            "walls",
            "--mapper",
            "grid",
            "--plan",
            "explore:60",
        ])
        .args([
            "--particles",
            "30",
            "--seed",
            "1",
            "--emu-seed",
            "1",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "demo failed:\n{stderr}");
    assert!(
        stderr.contains("grid mapper") || String::from_utf8_lossy(&out.stdout).contains("IoU"),
        "{stderr}"
    );
    let s = json(&dir.path().join("score.json"));
    assert_eq!(f(&s, "steps_matched"), f(&s, "steps_total"), "{s}");
    assert!(f(&s, "steps_total") > 50.0, "the exploration moved: {s}");
    for key in ["map_precision", "map_recall", "map_iou"] {
        let v = f(&s, key);
        assert!((0.0..=1.0).contains(&v), "{key}: {s}");
    }
    assert!(f(&s, "map_cells_seen") > 500.0, "{s}");
    // Measured with these seeds (the calibrating particles at their defaults, which pay off
    // once the robot is back on mapped ground, some 60 s into the run): pose RMSE 47.2 mm
    // against dead reckoning's 107.8 mm (docs/results.md has 5 seeds of 100 particles). Bounds:
    // 1.5 × the RMSE, and clearly better than dead reckoning.
    let (rmse, odometry) = (f(&s, "pose_rmse_mm"), f(&s, "odometry_rmse_mm"));
    assert!(rmse < 71.0 && rmse < 0.7 * odometry, "{s}");
    let map = json(&dir.path().join("map.json"));
    assert_eq!(map["mapper"], "grid");
    let grid = &map["grid"];
    let (w, h) = (f(grid, "width") as usize, f(grid, "height") as usize);
    let pgm = std::fs::read(dir.path().join("map.pgm")).unwrap();
    let header = format!("P5\n{w} {h} 255\n");
    assert!(pgm.starts_with(header.as_bytes()), "{:?}", &pgm[..16]);
    assert_eq!(pgm.len(), header.len() + w * h);
    assert!(pgm[header.len()..]
        .iter()
        .all(|p| [0, 205, 254].contains(p)));
    assert!(
        f(grid, "occupied_cells") > 20.0 && f(grid, "free_cells") > 500.0,
        "{grid}"
    );
    let yaml = std::fs::read_to_string(dir.path().join("map.yaml")).unwrap();
    for line in [
        "image: map.pgm",
        "resolution: 0.01",
        "negate: 0",
        "occupied_thresh: 0.65",
        "free_thresh: 0.196",
    ] {
        assert!(yaml.contains(line), "{line} not in\n{yaml}");
    }
    assert!(yaml.contains("origin: ["));
    let png = std::fs::read(dir.path().join("map.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
}

#[test]
fn bad_grid_and_explore_flags_are_refused_before_the_port_is_opened() {
    // (flags, fragment of the error)
    let cases: [(&[&str], &str); 4] = [
        (&["--plan", "explore:0"], "explore:0"),
        (&["--plan", "explore:soon"], "seconds"),
        (
            &["--mapper", "grid", "--grid-resolution-mm", "0"],
            "--grid-resolution-mm",
        ),
        (
            &["--mapper", "grid", "--grid-likelihood-exponent", "2"],
            "--grid-likelihood-exponent",
        ),
    ];
    for (flags, fragment) in cases {
        let out = Command::new(khepera_binary())
            .args(["slam", "--port", "/nonexistent/tty"])
            .args(flags)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && stderr.contains(fragment),
            "{flags:?}: {stderr}"
        );
        assert!(
            !stderr.contains("nonexistent"),
            "{flags:?}: checked after opening: {stderr}"
        );
    }
}
