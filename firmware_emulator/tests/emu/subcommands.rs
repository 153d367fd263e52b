//! `khepera-emu calibrate` and `khepera-emu bench` through the binary.

use crate::common::{run, TempDir};

#[test]
fn calibrate_writes_the_lookup_table() {
    let dir = TempDir::new("calibrate");
    let out = dir.path().join("table.json");
    let cases: &[(&str, f64)] = &[("khepera2", 200.0), ("khepera", 100.0)];
    for &(robot, front_min) in cases {
        let (status, _, stderr) = run(&[
            "calibrate",
            "--out",
            out.to_str().unwrap(),
            "--samples",
            "3",
            "--robot",
            robot,
        ]);
        assert!(status.success(), "{robot}: {stderr}");
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        assert_eq!(json["format"], "khepera-emu-lookup/1");
        let cells = json["cells"].as_array().unwrap();
        assert_eq!(cells.len(), 16 * 11);
        // A square 40 mm ahead of the centre, on the axis: the front sensors see it.
        let cell = cells
            .iter()
            .find(|c| c["ahead_mm"] == 40 && c["lateral_mm"] == 0)
            .unwrap();
        let front = cell["means"][2].as_f64().unwrap();
        assert!(front > front_min, "{robot}: {cell}");
    }
}

#[test]
fn bench_prints_round_trip_and_ir_figures() {
    let (status, stdout, stderr) = run(&["bench", "--count", "20", "--json"]);
    assert!(status.success(), "{stderr}");
    let json: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let trips = json["round_trips"].as_array().unwrap();
    assert_eq!(trips.len(), 3);
    assert!(trips
        .iter()
        .all(|t| t["count"] == 20 && t["p50_us"].as_f64().unwrap() > 0.0));
    assert_eq!(
        json["ir_evaluations_per_second"].as_array().unwrap().len(),
        2
    );
}
