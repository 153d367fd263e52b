//! `khepera dataset csv`: a simulated square path with landmarks (known association recovers it,
//! dead reckoning does not), the PythonRobotics scenario exported with `--export` (the same
//! figures as `dataset python-robotics`), and bad files (one error naming file, line and column;
//! nothing written to `--out`).

use std::fmt::Write as _;
use std::path::Path;

use assert_cmd::Command;
use khepera::experiments::python_robotics;
use rand::{rngs::StdRng, SeedableRng};
use rand_distr::{Distribution, Normal};

fn khepera(args: &[&str]) -> (bool, serde_json::Value, String) {
    let out = Command::cargo_bin("khepera")
        .unwrap()
        .args(args)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let json = serde_json::from_str(stdout.trim()).unwrap_or(serde_json::Value::Null);
    (
        out.status.success(),
        json,
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn num(v: &serde_json::Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing in {v}"))
}

/// A robot driving a 10 m square (1 m/s, turning on the spot at the corners) among 12
/// landmarks, odometry 10 Hz with noise and a turn-rate bias, sightings within 8 m at 5 Hz.
fn write_square(dir: &Path, seed: u64) {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = |s: f64| Normal::new(0.0, s).unwrap();
    let landmarks: Vec<(f64, f64)> = (0..12)
        .map(|i| {
            let a = i as f64 * std::f64::consts::TAU / 12.0;
            (5.0 + 8.0 * a.cos(), 5.0 + 8.0 * a.sin())
        })
        .collect();
    let (mut controls, mut obs, mut truth) = (
        String::from("t,v,omega\n"),
        String::from("t,range,bearing,id\n"),
        String::from("t,x,y,theta\n"),
    );
    let (dt, mut pose, mut t) = (0.1, (0.0f64, 0.0f64, 0.0f64), 0.0);
    writeln!(truth, "0,0,0,0").unwrap();
    for side in 0..4 {
        // 10 s straight, then a quarter turn in 2 s.
        let segments = [(100, 1.0, 0.0), (20, 0.0, std::f64::consts::FRAC_PI_4)];
        for (steps, v, w) in segments {
            for k in 0..steps {
                let (v_odo, w_odo) = (
                    v + n(0.05).sample(&mut rng),
                    w + 0.03 + n(0.02).sample(&mut rng),
                );
                writeln!(controls, "{t:?},{v_odo:?},{w_odo:?}").unwrap();
                pose.0 += dt * v * pose.2.cos();
                pose.1 += dt * v * pose.2.sin();
                pose.2 += dt * w;
                t += dt;
                writeln!(truth, "{t:?},{:?},{:?},{:?}", pose.0, pose.1, pose.2).unwrap();
                if (k + side) % 2 == 0 {
                    for (id, (lx, ly)) in landmarks.iter().enumerate() {
                        let (dx, dy) = (lx - pose.0, ly - pose.1);
                        let r = dx.hypot(dy);
                        if r < 8.0 {
                            let b = dy.atan2(dx) - pose.2;
                            let (r, b) =
                                (r + n(0.1).sample(&mut rng), b + n(0.02).sample(&mut rng));
                            writeln!(obs, "{t:?},{r:?},{b:?},{id}").unwrap();
                        }
                    }
                }
            }
        }
    }
    writeln!(controls, "{t:?},0,0").unwrap();
    let mut lm = String::from("id,x,y\n");
    for (id, (x, y)) in landmarks.iter().enumerate() {
        writeln!(lm, "{id},{x:?},{y:?}").unwrap();
    }
    for (name, text) in [
        ("controls.csv", controls),
        ("observations.csv", obs),
        ("truth.csv", truth),
        ("landmarks.csv", lm),
    ] {
        std::fs::write(dir.join(name), text).unwrap();
    }
}

fn files(dir: &Path) -> Vec<String> {
    ["controls", "observations", "truth", "landmarks"]
        .iter()
        .flat_map(|f| {
            [
                format!("--{f}"),
                dir.join(format!("{f}.csv")).display().to_string(),
            ]
        })
        .collect()
}

/// `khepera dataset csv --json` with 50 particles on the square in `dir`, with `extra` flags: the
/// report, the pose RMSE and dead reckoning's, m.
fn square_run(dir: &Path, extra: &[&str]) -> (serde_json::Value, f64, f64) {
    let mut args: Vec<String> = ["dataset", "csv", "--particles", "50", "--json"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(files(dir));
    args.extend(["--sigma-range", "0.3", "--sigma-bearing", "0.05"].map(String::from));
    args.extend(extra.iter().map(|s| s.to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let (ok, v, err) = khepera(&args);
    assert!(ok, "{err}");
    let (slam, dr) = (
        num(&v, "pose_rmse_m"),
        num(&v, "dead_reckoning_pose_rmse_m"),
    );
    (v, slam, dr)
}

#[test]
fn known_association_recovers_a_square_path_that_dead_reckoning_loses() {
    let dir = tempfile::tempdir().unwrap();
    write_square(dir.path(), 4);
    let out = dir.path().join("out");
    let out_arg = out.display().to_string();
    let (v, slam, dr) = square_run(dir.path(), &["--out", &out_arg]);
    // One seed: bounds that every one of 230 runs measured (seeds 1..130 at 50 particles, two
    // generators) met; how good the typical run is, is checked over seeds below.
    assert!(
        slam < dr / 3.0,
        "pose RMSE {slam} m, dead reckoning {dr} m: {v}"
    );
    assert_eq!(num(&v, "landmarks"), 12.0, "{v}");
    assert_eq!(
        num(&v, "matched_landmarks") + num(&v, "false_landmarks"),
        12.0,
        "{v}"
    );
    for key in [
        "heading_rmse_rad",
        "nees_mean",
        "wall_time_s",
        "real_time_factor",
        "steps",
        "observations",
        "seed",
    ] {
        assert!(v[key].is_number(), "{key}: {v}");
    }
    for file in ["trajectory.csv", "map.csv", "paths.svg", "paths.png"] {
        assert!(out.join(file).exists(), "{file}");
    }
    check_paths_png(&out.join("paths.png"));
}

/// Over filter seeds, 50 particles of FastSLAM 1.0 end anywhere from 0.08 to 1.5 m on this
/// square (measured over seeds 1..130 with ChaCha12 and with xoshiro256++ as the filter's
/// generator: medians 0.34 and 0.35 m, 15–17 % of runs above 0.6 m, none above 1.6 m, a third of
/// dead reckoning's 4.8 m). Checked over 10 seeds: each run under a third of dead reckoning's
/// error, and the median under 0.6 m (missed by about 1 % of such seed sets).
#[test]
fn known_association_beats_dead_reckoning_at_every_seed() {
    let dir = tempfile::tempdir().unwrap();
    write_square(dir.path(), 4);
    let mut rmse = Vec::new();
    for seed in 1..=10 {
        let (_, slam, dr) = square_run(dir.path(), &["--seed", &seed.to_string()]);
        assert!(slam < dr / 3.0, "seed {seed}: {slam} m against {dr} m");
        rmse.push(slam);
    }
    rmse.sort_by(f64::total_cmp);
    let median = (rmse[4] + rmse[5]) / 2.0;
    assert!(median < 0.6, "median {median} m of {rmse:?}");
}

/// Looks at `paths.png` (`khepera::plot`, 1400 × 800): the truth (black), dead reckoning
/// (orange) and estimate (blue) are drawn on the map (the left 775 px), again in the legend at the
/// top right, outside the data, and as the error chart's lines under it (dead reckoning and
/// estimate).
fn check_paths_png(path: &Path) {
    let png = image::open(path).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (1400, 800));
    let count = |colour: [u8; 3], inside: &dyn Fn(u32, u32) -> bool| {
        png.enumerate_pixels()
            .filter(|(x, y, p)| p.0 == colour && inside(*x, *y))
            .count()
    };
    let map = |x: u32, _: u32| x < 775;
    let legend = |x: u32, y: u32| x > 775 && y < 420;
    let chart = |x: u32, y: u32| x > 775 && y > 460;
    for (what, colour, in_chart) in [
        ("truth", [0, 0, 0], false),
        ("dead reckoning", [240, 140, 0], true),
        ("estimate", [30, 60, 220], true),
    ] {
        let (m, l, c) = (
            count(colour, &map),
            count(colour, &legend),
            count(colour, &chart),
        );
        assert!(m >= 200, "{what}: {m} pixels on the map");
        assert!(l >= 20, "{what}: {l} pixels in the legend");
        assert!(
            !in_chart || c >= 100,
            "{what}: {c} pixels in the error chart"
        );
    }
}

#[test]
fn the_exported_python_robotics_scenario_gives_the_same_figures() {
    let dir = tempfile::tempdir().unwrap();
    let export = dir.path().join("export");
    let out = dir.path().join("out").display().to_string();
    let export_s = export.display().to_string();
    let common = ["--particles", "30", "--seed", "5", "--json", "--out", &out];
    let mut args = vec!["dataset", "python-robotics", "--export", &export_s];
    args.extend(common);
    let (ok, pr, err) = khepera(&args);
    assert!(ok, "{err}");
    let sig = [
        python_robotics::FILTER_SIGMA_V,
        python_robotics::FILTER_SIGMA_OMEGA,
        python_robotics::FILTER_SIGMA_RANGE,
        python_robotics::FILTER_SIGMA_BEARING,
    ]
    .map(|s| format!("{s:?}"));
    let files = files(&export);
    let mut args: Vec<&str> = vec!["dataset", "csv", "--match-radius", "3"];
    args.extend(files.iter().map(String::as_str));
    args.extend([
        "--sigma-v",
        &sig[0],
        "--sigma-omega",
        &sig[1],
        "--sigma-range",
        &sig[2],
        "--sigma-bearing",
        &sig[3],
        "--resample",
        "neff:0.6666666666666666",
    ]);
    args.extend(common);
    let (ok, csv, err) = khepera(&args);
    assert!(ok, "{err}");
    for (a, b) in [
        ("pose_rmse_m", "pose_rmse_m"),
        ("dead_reckoning_rmse_m", "dead_reckoning_pose_rmse_m"),
        ("landmark_rmse_m", "landmark_rmse_m"),
        ("nees_mean", "nees_mean"),
        ("observations", "observations"),
        ("steps", "steps"),
    ] {
        let (x, y) = (num(&pr, a), num(&csv, b));
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(1.0),
            "{a} {x} vs {b} {y}"
        );
    }
}

#[test]
fn bad_files_name_file_line_and_column_and_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let good = (
        "t,v,omega\n0,1,0\n1,1,0\n",
        "t,range,bearing,id\n0.5,2,0.1,3\n",
    );
    // (controls, observations, extra flags, expected location in the message)
    let cases: [(&str, &str, &[&str], &str); 6] = [
        (
            "t,v,omega\n0,1,0\n2,1,0\n1,1,0\n",
            good.1,
            &[],
            "controls.csv:4:1",
        ),
        ("t,speed,omega\n0,1,0\n", good.1, &[], "controls.csv:1:2"),
        (
            "t,v,omega\n0,1,0\n1,NaN,0\n",
            good.1,
            &[],
            "controls.csv:3:2",
        ),
        (
            "t,v,omega\n0,1,0\n1,1,inf\n",
            good.1,
            &[],
            "controls.csv:3:3",
        ),
        (
            good.0,
            "t,range,bearing\n0.5,2,0.1\n",
            &["--association", "known"],
            "observations.csv:2:4",
        ),
        (
            good.0,
            "t,range,bearing,id\n0.5,2,0.1,x\n",
            &[],
            "observations.csv:2:4",
        ),
    ];
    for (i, (controls, obs, extra, want)) in cases.iter().enumerate() {
        let c = dir.path().join("controls.csv");
        let o = dir.path().join("observations.csv");
        std::fs::write(&c, controls).unwrap();
        std::fs::write(&o, obs).unwrap();
        let out = dir.path().join(format!("out{i}"));
        let (c, o, out_s) = (
            c.display().to_string(),
            o.display().to_string(),
            out.display().to_string(),
        );
        let mut args = vec![
            "dataset",
            "csv",
            "--controls",
            &c,
            "--observations",
            &o,
            "--out",
            &out_s,
        ];
        args.extend(extra.iter());
        let (ok, _, err) = khepera(&args);
        assert!(!ok, "case {i} succeeded");
        assert!(err.contains(want), "case {i}: want {want} in {err}");
        assert_eq!(err.trim().lines().count(), 1, "case {i}: one line: {err}");
        assert!(!out.exists(), "case {i}: {out_s} written");
    }
}
