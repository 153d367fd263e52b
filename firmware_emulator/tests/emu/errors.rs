//! Bad worlds and bad flags: one clear message naming the problem, exit status 2.

use crate::common::{run, TempDir};

#[test]
fn bad_world_files_exit_2_naming_the_file_and_the_problem() {
    let dir = TempDir::new("worlds");
    let write = |name: &str, bytes: &[u8]| {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        p.to_string_lossy().into_owned()
    };
    let ragged = write("ragged.txt", b"0 0 0\n0 0\n");
    let codes = write(
        "codes.txt",
        format!("{}\n", vec!["9"; 100].join(" "))
            .repeat(100)
            .as_bytes(),
    );
    let tiny = write("tiny.txt", b"0 0\n0 0\n");
    let all_wall = write(
        "all_wall.txt",
        format!("{}\n", vec!["1"; 100].join(" "))
            .repeat(100)
            .as_bytes(),
    );
    let not_png = write("broken.png", b"\x89PNG\r\n\x1a\nthis is no image");
    // A valid PGM header for a 5000 × 5000 image: too large an arena.
    let huge = write("huge.pgm", b"P5\n5000 5000\n255\n");
    let missing = dir
        .path()
        .join("missing.txt")
        .to_string_lossy()
        .into_owned();
    let cases: Vec<(&str, &str)> = vec![
        (&ragged, "row has 2 values"),
        (&codes, "code 9"),
        (&tiny, "below the minimum"),
        (&all_wall, "inside a wall"),
        (&not_png, "not a readable"),
        (&huge, "maximum arena"),
        (&missing, "no such file"),
    ];
    for (path, want) in cases {
        let (status, stdout, stderr) = run(&["--world", path]);
        assert_eq!(status.code(), Some(2), "{path}: {stderr}");
        assert!(stdout.is_empty(), "{path}: printed {stdout:?}");
        assert_eq!(stderr.lines().count(), 1, "{path}: {stderr:?}");
        assert!(
            stderr.contains(path) && stderr.contains(want),
            "{path}: {stderr:?} should say {want:?}"
        );
    }
}

#[test]
fn bad_flags_exit_2() {
    let cases: &[&[&str]] = &[
        &["--faults", "wobble=1"],
        &["--faults", "drop=2"],
        &["--clock", "sundial"],
        &["--time-scale", "0"],
        &["--time-scale", "1e12"],
        &["--faults", "corrupt=0.1,corrupt=0.2"],
        &["--odometry-error", "0.1"],
        &["--odometry-noise", "0.7"],
        &["--tcp", "not an address"],
    ];
    for args in cases {
        let (status, stdout, stderr) = run(args);
        assert_eq!(status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}");
    }
}
