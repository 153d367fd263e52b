//! Fuzz-style properties, one per input family: plans, worlds (the controller's and the
//! emulator's), Bailey's config.ini, data-set rows and `dataset csv` files. Whatever the text, the parser returns a
//! value or an error, never panics, and every value it returns is within the documented limits.
//! (Replies: `protocol/tests/properties.rs`.)

use std::path::Path;

use khepera::experiments::bailey::Scenario;
use khepera::experiments::csv_files::{
    read_controls, read_observations, MAX_ANGLE_RAD, MAX_RANGE_M, MAX_SPEED_M_S, MAX_TIME_S,
    MAX_TURN_RATE_RAD_S,
};
use khepera::experiments::{parse_rows, Column, MAX_DATA_ROWS};
use khepera::slam::plan::{Plan, MAX_STEPS, MAX_STEP_MM};
use khepera::slam::world::World;
use proptest::prelude::*;

/// Text close to each format's alphabet, and arbitrary text.
fn near(alphabet: &'static str) -> impl Strategy<Value = String> {
    prop_oneof![
        prop::collection::vec(
            prop::sample::select(alphabet.chars().collect::<Vec<_>>()),
            0..400
        )
        .prop_map(|c| c.into_iter().collect()),
        any::<String>(),
    ]
}

/// A number as a config file or a data row might hold one, wild values included.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| v.to_string()),
        (-1e3..1e3f64).prop_map(|v| format!("{v:.3}")),
        prop::sample::select(vec![
            "0", "-0", "-5", "1e9", "1e-9", "1e300", "NaN", "inf", "-inf", "", "x", "3.0.1",
        ])
        .prop_map(str::to_string),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn plans_parse_or_refuse(text in near("straightunlefrigwhes 0123456789.-#\n")) {
        if let Ok(plan) = Plan::parse("fuzz", &text) {
            prop_assert!(!plan.steps.is_empty() && plan.steps.len() <= MAX_STEPS);
            for s in &plan.steps {
                prop_assert!(s.left_mm.abs() <= MAX_STEP_MM && s.right_mm.abs() <= MAX_STEP_MM);
            }
        }
    }

    #[test]
    fn controller_worlds_parse_or_refuse(text in near("0123-4 \n#{}\":,[]")) {
        let _ = World::from_arena("fuzz", &text);
        let _ = World::from_export_json(&text);
    }

    #[test]
    fn emulator_worlds_parse_or_refuse_and_start_on_the_floor(
        rows in prop::collection::vec(prop::collection::vec(prop::sample::select(vec![0i32, 0, 0, 1, 2, 3, 4, -90]), 100..104), 100..104),
        junk in near("0123-4 \n#x"),
    ) {
        let text: String = rows
            .iter()
            .map(|r| r.iter().map(i32::to_string).collect::<Vec<_>>().join(" ") + "\n")
            .collect();
        for text in [text, junk] {
            if let Ok(world) = khepera_emulator::world::parse_arena("fuzz", &text) {
                let start = world.start();
                prop_assert_eq!(world.colour_at(start.x, start.y), 0, "the robot starts in a wall");
            }
        }
    }

    #[test]
    fn data_rows_parse_or_refuse(text in near("0123456789.-e \n#"), cols in 1usize..5) {
        let columns: Vec<Column> = (0..cols)
            .map(|_| Column { name: "v", min: -100.0, max: 100.0 })
            .collect();
        if let Ok(rows) = parse_rows(Path::new("fuzz.dat"), &text, &columns) {
            prop_assert!(rows.len() <= MAX_DATA_ROWS);
            for r in rows {
                prop_assert_eq!(r.len(), cols);
                prop_assert!(r.iter().all(|v| (-100.0..=100.0).contains(v)));
            }
        }
    }
}

/// A CSV file: a header (sometimes wrong) and rows of wild numbers.
fn csv_text(header: &'static str, columns: usize) -> impl Strategy<Value = String> {
    let row = prop::collection::vec(number(), columns - 1..=columns + 1).prop_map(|v| v.join(","));
    (
        prop_oneof![4 => Just(header.to_string()), 1 => near("t,vrangebid ")],
        prop::collection::vec(row, 0..20),
    )
        .prop_map(|(head, rows)| format!("{head}\n{}\n", rows.join("\n")))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// `dataset csv` controls and observations: rows within the documented ranges, or an error
    /// naming the file.
    #[test]
    fn csv_rows_parse_or_refuse(
        controls in csv_text("t,v,omega", 3),
        observations in csv_text("t,range,bearing,id", 4),
    ) {
        let dir = tempfile::tempdir().unwrap();
        let (c, o) = (dir.path().join("controls.csv"), dir.path().join("observations.csv"));
        std::fs::write(&c, &controls).unwrap();
        std::fs::write(&o, &observations).unwrap();
        match read_controls(&c) {
            Ok(rows) => {
                prop_assert!(!rows.is_empty());
                for r in rows {
                    prop_assert!(r.t.abs() <= MAX_TIME_S && r.v.abs() <= MAX_SPEED_M_S);
                    prop_assert!(r.omega.abs() <= MAX_TURN_RATE_RAD_S);
                }
            }
            Err(e) => prop_assert!(e.to_string().contains("controls.csv"), "{}", e),
        }
        match read_observations(&o, true) {
            Ok(rows) => {
                for r in rows {
                    prop_assert!(r.t.abs() <= MAX_TIME_S && r.bearing.abs() <= MAX_ANGLE_RAD);
                    prop_assert!((0.0..=MAX_RANGE_M).contains(&r.range) && r.id.is_some());
                }
            }
            Err(e) => prop_assert!(e.to_string().contains("observations.csv"), "{}", e),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Bailey's own config.ini with one value replaced: loaded within range, or refused with
    /// the key named.
    #[test]
    fn bailey_config_values_are_checked(line in 0usize..40, value in number()) {
        let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/bailey-webmap");
        let ini = std::fs::read_to_string(data.join("config.ini")).unwrap();
        let mut key = None;
        let changed: String = ini
            .lines()
            .enumerate()
            .map(|(i, l)| match l.split_once('=') {
                Some((k, _)) if i == line && !l.trim_start().starts_with(['#', '%', ';']) => {
                    key = Some(k.trim().to_string());
                    format!("{k}= {value}\n")
                }
                _ => format!("{l}\n"),
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("config.ini"), changed).unwrap();
        std::fs::copy(data.join("example_webmap.txt"), dir.path().join("example_webmap.txt")).unwrap();
        match Scenario::load(dir.path()) {
            Ok(sc) => {
                let p = sc.params;
                prop_assert!(p.particles >= 1 && p.particles <= 100_000);
                prop_assert!(p.dt_controls >= 1e-3 && p.sigma_r > 0.0 && p.max_range > 0.0);
                prop_assert!([p.v, p.wheel_base, p.sigma_v, p.sigma_b].iter().all(|v| v.is_finite()));
            }
            Err(e) => {
                if let Some(k) = key {
                    let text = e.to_string();
                    prop_assert!(text.contains(&k) || text.contains("not a number"), "{}", text);
                }
            }
        }
    }
}
