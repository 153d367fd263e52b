//! A link-clock run replays bit for bit from its seed, faults included.

use std::time::Duration;

use crate::common::Emu;

/// Runs a fixed pipelined script and returns every byte the emulator sent back.
fn transcript(seed: &str, faults: Option<&str>) -> Vec<u8> {
    let mut args = vec![
        "--world",
        "fig15",
        "--clock",
        "link",
        "--no-pacing",
        "--seed",
        seed,
    ];
    if let Some(f) = faults {
        args.extend(["--faults", f]);
    }
    let emu = Emu::with_truth(&args);
    let mut c = crate::common::Client::open(&emu.link);
    let mut script = String::new();
    for i in 0..40 {
        script.push_str(match i % 8 {
            0 => "D,12,-7\n",
            1 => "N\n",
            2 => "H\n",
            3 => "E\n",
            4 => "O\n",
            5 => "K\n",
            6 => "C,300,900\n",
            _ => "I,6\n",
        });
    }
    c.send(script.as_bytes());
    let mut all = Vec::new();
    // The truth file gets a row per handled command just before its reply is written: once all
    // 40 rows are there, only the last bytes can still be on their way.
    let deadline = std::time::Instant::now() + crate::common::TIMEOUT;
    loop {
        all.extend(c.read_some(Duration::from_millis(50)));
        let rows = std::fs::read_to_string(emu.truth()).map_or(0, |t| t.lines().count());
        if rows > 40 {
            break;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "only {rows} truth rows"
        );
    }
    let mut quiet = 0;
    while quiet < 2 {
        let bytes = c.read_some(Duration::from_millis(300));
        if bytes.is_empty() {
            quiet += 1;
        } else {
            quiet = 0;
            all.extend(bytes);
        }
    }
    all
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_does_not() {
    let cases: &[(Option<&str>, bool)] = &[
        (None, true),
        (
            Some("corrupt=0.02,garble=0.02,drop=0.02,restart=0.01"),
            false,
        ),
    ];
    for &(faults, clean) in cases {
        let a = transcript("11", faults);
        let b = transcript("11", faults);
        assert!(a.len() > 500, "{faults:?}: only {} bytes", a.len());
        assert_eq!(a, b, "{faults:?}: two runs with seed 11 differ");
        let c = transcript("12", faults);
        assert_ne!(a, c, "{faults:?}: seeds 11 and 12 gave the same bytes");
        let ascii = a.iter().all(|b| b.is_ascii());
        assert_eq!(
            ascii, clean,
            "{faults:?}: corrupt bytes expected only with faults"
        );
    }
}
