//! The experiment subcommands print one JSON object with the keys scripts rely on.

use assert_cmd::Command;

#[test]
fn json_outputs_carry_the_contract_keys() {
    let out_dir = std::env::temp_dir().join(format!("khepera-fastslam-cli-{}", std::process::id()));
    let out = out_dir.to_string_lossy().to_string();
    let sim_keys: &[&str] = &[
        "pose_rmse_m",
        "landmark_rmse_m",
        "nees_mean",
        "landmark_nees_mean",
        "false_landmarks",
        "landmarks_found",
        "wall_time_s",
    ];
    let cases: [(&[&str], &[&str]); 5] = [
        (
            &["synthetic", "--runs", "2", "--seed", "3"],
            &[
                "position_mse_filtered",
                "position_mse_dead_reckoning",
                "orientation_mse_filtered",
                "orientation_mse_dead_reckoning",
                "landmarks_found",
            ],
        ),
        (
            &[
                "synthetic",
                "--runs",
                "2",
                "--sensor-noise",
                "matched",
                "--association",
                "ml-greedy",
            ],
            &["position_mse_ratio", "orientation_mse_ratio"],
        ),
        (
            &["dataset", "python-robotics", "--particles", "10"],
            sim_keys,
        ),
        (
            &[
                "dataset",
                "indoor",
                "--particles",
                "5",
                "--association",
                "sampled",
            ],
            sim_keys,
        ),
        (
            &[
                "dataset",
                "bailey",
                "--particles",
                "5",
                "--association",
                "ml",
            ],
            sim_keys,
        ),
    ];
    for (args, keys) in cases {
        let assert = Command::cargo_bin("khepera")
            .unwrap()
            .args(args)
            .args(["--json", "--out", &out])
            .assert()
            .success();
        let stdout = String::from_utf8(assert.get_output().stdout.clone()).unwrap();
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
        for k in keys {
            assert!(
                v.get(k).is_some_and(|x| x.is_number()),
                "{args:?}: key {k} missing or not a number in {stdout}"
            );
        }
    }
    assert!(out_dir.join("paths.svg").exists());
    std::fs::remove_dir_all(out_dir).ok();
}

#[test]
fn bad_arguments_fail_with_one_message() {
    let cases: [&[&str]; 5] = [
        &["synthetic", "--runs", "0"],
        &["synthetic", "--sensor-noise", "exact"],
        &["dataset", "victoria-park", "--association", "known"],
        &["dataset", "bailey", "--data", "/nonexistent/dir"],
        &["dataset", "python-robotics", "--resample", "sometimes"],
    ];
    for args in cases {
        let assert = Command::cargo_bin("khepera")
            .unwrap()
            .args(args)
            .assert()
            .failure();
        let stderr = String::from_utf8(assert.get_output().stderr.clone()).unwrap();
        assert!(stderr.contains("error"), "{args:?}: {stderr}");
    }
}

#[test]
fn bench_finds_the_data_sets_from_anywhere_or_says_which_flag_to_pass() {
    let elsewhere = tempfile::tempdir().unwrap();
    let missing = Command::cargo_bin("khepera")
        .unwrap()
        .current_dir(elsewhere.path())
        .args(["bench", "--runs", "1", "--max-particles", "1", "--data"])
        .arg(elsewhere.path())
        .assert()
        .failure();
    let stderr = String::from_utf8(missing.get_output().stderr.clone()).unwrap();
    assert!(
        stderr.contains("bailey-webmap") && stderr.contains("--data DIR"),
        "{stderr}"
    );
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let ok = Command::cargo_bin("khepera")
        .unwrap()
        .current_dir(elsewhere.path())
        .args(["bench", "--runs", "1", "--max-particles", "1", "--data"])
        .arg(&data)
        .assert()
        .success();
    let stdout = String::from_utf8(ok.get_output().stdout.clone()).unwrap();
    assert!(
        stdout.contains("| PythonRobotics scenario, fastslam2")
            && stdout.contains("| ours, best (s) | median (s) |"),
        "{stdout}"
    );
}
