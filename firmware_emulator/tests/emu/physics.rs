//! The physics checks, through the pty, scored against the truth file.

use std::path::Path;

use crate::common::{Client, Emu};

/// Last truth row: (time, x, y, heading).
fn last_pose(truth: &Path) -> (f64, f64, f64, f64) {
    let text = std::fs::read_to_string(truth).expect("truth file");
    let last = text.lines().last().expect("a row");
    let f: Vec<f64> = last
        .split(',')
        .take(4)
        .map(|v| v.parse().unwrap())
        .collect();
    (f[0], f[1], f[2], f[3])
}

fn wait_on_target(c: &mut Client) {
    for _ in 0..5000 {
        if c.ask("K") == "k,1,1,0,1,1,0" {
            return;
        }
    }
    panic!("never on target");
}

fn start(world: &str) -> (Emu, std::path::PathBuf) {
    let emu = Emu::with_truth(&[
        "--world",
        world,
        "--clock",
        "link",
        "--no-pacing",
        "--seed",
        "3",
    ]);
    let truth = emu.truth();
    (emu, truth)
}

#[test]
fn c_1000_1000_ends_at_1000_1000_after_80_mm() {
    let (emu, truth) = start("empty");
    let mut c = emu.client();
    let (_, x0, y0, _) = last_pose(&truth);
    assert_eq!(c.ask("C,1000,1000"), "c");
    let k = c.ask("K");
    assert!(k.starts_with("k,0,1,"), "{k}");
    wait_on_target(&mut c);
    assert_eq!(c.ask("H"), "h,1000,1000");
    let (_, x, y, _) = last_pose(&truth);
    let d = ((x - x0).powi(2) + (y - y0).powi(2)).sqrt();
    assert!((d - 80.0).abs() < 0.01, "moved {d} mm");
    let obstacles = truth.with_file_name("truth.obstacles.json");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(obstacles).unwrap()).unwrap();
    assert_eq!(json["format"], "khepera-emu-obstacles/1");
    assert_eq!(
        (json["width_mm"].as_u64(), json["height_mm"].as_u64()),
        (Some(650), Some(500))
    );
}

#[test]
fn a_90_degree_spin_is_41_65_mm_a_wheel() {
    let (emu, truth) = start("empty");
    let mut c = emu.client();
    let (_, x0, y0, h0) = last_pose(&truth);
    // 41.65 mm = 520.6 pulses; the report's value, with the 53 mm wheel base.
    assert_eq!(c.ask("J,40,96,40,96"), "j");
    assert_eq!(c.ask("C,521,-521"), "c");
    wait_on_target(&mut c);
    let (_, x, y, h) = last_pose(&truth);
    let turned = (h0 - h).to_degrees(); // left forward, right back: clockwise
    let want = (2.0 * 521.0 * 0.08 / 53.0_f64).to_degrees(); // Δθ = (dR − dL) / wheel base
    assert!(
        (turned - want).abs() < 0.01,
        "turned {turned}°, want {want}°"
    );
    assert!((turned - 90.0).abs() < 0.2, "turned {turned}°");
    assert!(
        (x - x0).abs() < 1e-6 && (y - y0).abs() < 1e-6,
        "the centre moved"
    );
}

#[test]
fn e_lags_d_in_speed_mode() {
    let emu = Emu::link_clock("empty");
    let mut c = emu.client();
    assert_eq!(c.ask("D,20,20"), "d");
    assert_ne!(c.ask("E"), "e,20,20", "E must lag D");
    let mut settled = false;
    for _ in 0..50 {
        if c.ask("E") == "e,20,20" {
            settled = true;
            break;
        }
    }
    assert!(settled);
    assert_eq!(c.ask("D,0,0"), "d");
}

fn arena_file(dir: &Path, start_col: usize) -> std::path::PathBuf {
    // 200 × 200 mm, nothing inside; the border wall is at x ≥ 200. Start facing +x (360°).
    let mut text = String::from("# test arena: free 200 x 200, start on row 100 facing +x\n");
    for row in 1..=200 {
        let cells: Vec<String> = (1..=200)
            .map(|col| {
                if row == 100 && col == start_col {
                    "-360".into()
                } else {
                    "0".to_string()
                }
            })
            .collect();
        text.push_str(&cells.join(" "));
        text.push('\n');
    }
    let path = dir.join(format!("arena-{start_col}.txt"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn proximity_saturates_near_a_wall_and_reads_low_in_free_space() {
    let dir = crate::common::TempDir::new("arena");
    // Centre at x = 159.5: the front sensors are about 5 mm from the wall.
    let near = arena_file(dir.path(), 160);
    let emu = Emu::start(&[
        "--world",
        near.to_str().unwrap(),
        "--clock",
        "link",
        "--no-pacing",
        "--seed",
        "4",
    ]);
    let mut c = emu.client();
    let mut sum = [0.0; 2];
    for _ in 0..20 {
        let n: Vec<u32> = c.ask("N")[2..]
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(n[2] >= 900 && n[3] >= 900, "front {n:?}");
        assert!(n[6] < 100 && n[7] < 100, "back {n:?}");
        sum[0] += f64::from(n[2]);
        sum[1] += f64::from(n[3]);
    }
    assert!(sum[0] / 20.0 > 980.0 && sum[1] / 20.0 > 980.0, "{sum:?}");
    drop(emu);
    let free = Emu::link_clock("empty");
    let mut c = free.client();
    for _ in 0..20 {
        let n: Vec<u32> = c.ask("N")[2..]
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        assert!(n.iter().all(|v| *v < 100), "{n:?}");
    }
}

#[test]
fn the_wall_clock_moves_the_robot_in_real_time_with_pacing() {
    let emu = Emu::start(&[
        "--world",
        "empty",
        "--clock",
        "wall",
        "--time-scale",
        "2",
        "--seed",
        "5",
    ]);
    let mut c = emu.client();
    assert_eq!(c.ask("D,20,20"), "d");
    std::thread::sleep(std::time::Duration::from_millis(300));
    let h = c.ask("H");
    let counts: Vec<i64> = h[2..].split(',').map(|v| v.parse().unwrap()).collect();
    // At least 0.6 simulated seconds at 20 pulses a tick (minus the motor lag) have passed.
    assert!(counts.iter().all(|&v| v > 1000), "{h}");
    assert_eq!(c.ask("D,0,0"), "d");
}
