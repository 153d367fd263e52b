//! `khepera calibrate` driven non-interactively (answers piped on stdin) against `khepera-emu`.

mod common;

use std::io::Write as _;
use std::process::{Command, Stdio};

use common::{khepera_binary, Emulator, Options};
use khepera::slam::sensor::LookupTable;

/// Runs `khepera calibrate` with `answers` on stdin; returns (success, stderr, table if written).
fn calibrate(answers: &str) -> (bool, String, Option<LookupTable>) {
    let emu = Emulator::start(Options {
        world: "empty".into(),
        seed: 4,
        ..Options::default()
    });
    let out = emu.dir().join("table.json");
    let mut child = Command::new(khepera_binary())
        .args(["calibrate", "--samples", "3", "--port"])
        .arg(&emu.link)
        .arg("--out")
        .arg(&out)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The child may stop reading early (q, a bad answer): a broken pipe is fine.
    let _ = child.stdin.take().unwrap().write_all(answers.as_bytes());
    let result = child.wait_with_output().unwrap();
    let table = out.exists().then(|| LookupTable::load(&out).unwrap());
    (
        result.status.success(),
        String::from_utf8_lossy(&result.stderr).into_owned(),
        table,
    )
}

#[test]
fn guided_calibration_by_piped_answers() {
    // (answers, succeeds, measured cells or the error fragment)
    let all = "\n".repeat(112);
    let cases: [(String, bool, usize, &str); 4] = [
        (all, true, 112, "wrote 112 positions"),
        ("\ns\n\nq\n".to_string(), true, 2, "wrote 2 positions"),
        (
            "\n\n".to_string(),
            false,
            0,
            "stdin ended at position 3 of 112",
        ),
        ("x\n".to_string(), false, 0, "unknown answer"),
    ];
    for (answers, ok, cells, fragment) in cases {
        let (success, stderr, table) = calibrate(&answers);
        assert_eq!(success, ok, "{stderr}");
        assert!(stderr.contains(fragment), "{stderr}");
        match table {
            Some(t) => {
                assert!(ok);
                assert_eq!(t.cells().count(), cells);
                assert_eq!(
                    (t.ahead_mm.len(), t.lateral_mm.len(), t.sensors.len()),
                    (11, 16, 8)
                );
                // Nothing was placed in the empty arena: every sensor reads its residual.
                assert!(
                    t.cells().all(|(_, _, m)| m.iter().all(|v| *v < 150.0)),
                    "{:?}",
                    t.cells().next()
                );
            }
            None => assert!(!ok, "no table written: {stderr}"),
        }
    }
}
