//! Grid FastSLAM end to end: `khepera demo` (its default: grid SLAM, `--plan explore:90`) on the
//! walls arena in `khepera-emu` (link clock, no pacing, fixed seeds), the map in the ROS map_server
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
fn the_demo_explores_the_walls_arena_with_grid_slam_and_saves_a_map_server_map() {
    emulator_binary();
    let dir = tempfile::tempdir().unwrap();
    // The demo's defaults: walls, grid SLAM, explore:90, 100 particles, the 1 % wheel error.
    let out = Command::new(khepera_binary())
        .args(["demo", "--seed", "1", "--emu-seed", "1", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "demo failed:\n{stderr}");
    assert!(
        stderr.contains("on walls") && stderr.contains("grid SLAM"),
        "{stderr}"
    );
    assert!(
        stderr.contains("steps (explore:90, decided as it went)"),
        "{stderr}"
    );
    assert!(
        stdout.contains("dead reckoning") && stdout.contains("IoU"),
        "{stdout}"
    );
    // The listing is what the run wrote, the map server map included.
    for file in [
        "map.pgm",
        "map.yaml",
        "map.png",
        "score.json",
        "estimate.png",
        "truth.obstacles.json",
    ] {
        let listed = format!("{}", dir.path().join(file).display());
        assert!(
            stdout.lines().any(|l| l.trim() == listed),
            "{file}:\n{stdout}"
        );
    }
    let s = json(&dir.path().join("score.json"));
    assert_eq!(f(&s, "steps_matched"), f(&s, "steps_total"), "{s}");
    assert!(f(&s, "steps_total") > 200.0, "the exploration moved: {s}");
    for key in ["map_precision", "map_recall", "map_iou", "map_iou_1cell"] {
        let v = f(&s, key);
        assert!((0.0..=1.0).contains(&v), "{key}: {s}");
    }
    assert!(f(&s, "map_cells_seen") > 1000.0, "{s}");
    // Measured with these seeds: pose RMSE 53.9 mm against dead reckoning's 198.2 mm, IoU 0.17
    // (0.55 within one cell; docs/results.md has 5 seeds). Bounds: 1.5 × the RMSE, and at most
    // half of dead reckoning's (issue 13's target).
    let (rmse, odometry) = (f(&s, "pose_rmse_mm"), f(&s, "odometry_rmse_mm"));
    assert!(rmse < 81.0 && rmse < 0.5 * odometry, "{s}");
    assert!(f(&s, "map_iou_1cell") > 0.4, "{s}");
    let map = json(&dir.path().join("map.json"));
    assert_eq!(map["mapper"], "grid");
    assert_eq!(map["plan"], "explore:90");
    assert_eq!(map["particles"], 100);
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
