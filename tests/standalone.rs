//! The clone stands alone: no tracked file points outside the repository for its data, and the
//! `--data` defaults are resolved at run time (the working directory first, then the repository
//! the executable was built in), never fixed at build time.

use std::path::{Path, PathBuf};
use std::process::Command;

const REPO: &str = env!("CARGO_MANIFEST_DIR");

/// The files git tracks (the clone's content), relative to the repository.
fn tracked_files() -> Vec<PathBuf> {
    let out = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(REPO)
        .output()
        .expect("git ls-files (the tests run in a git checkout)");
    assert!(out.status.success(), "git ls-files failed");
    out.stdout
        .split(|&b| b == 0)
        .filter(|name| !name.is_empty())
        .map(|name| PathBuf::from(String::from_utf8_lossy(name).into_owned()))
        .collect()
}

#[test]
fn no_tracked_file_reads_the_folder_beside_the_clone() {
    // Spelled in two pieces so that this file does not match itself.
    let needles = [format!("../{}", "shared"), format!("/work/{}", "shared")];
    let files = tracked_files();
    assert!(files.len() > 50, "only {} tracked files", files.len());
    let mut hits = Vec::new();
    for file in &files {
        let Ok(bytes) = std::fs::read(Path::new(REPO).join(file)) else {
            continue; // deleted in the working tree
        };
        let text = String::from_utf8_lossy(&bytes);
        for needle in &needles {
            if text.contains(needle.as_str()) {
                hits.push(format!("{} names {needle}", file.display()));
            }
        }
    }
    assert!(
        hits.is_empty(),
        "files pointing outside the clone: {hits:#?}"
    );
}

/// `khepera dataset bailey --json` run in `cwd`: its report.
fn bailey_in(cwd: &Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_khepera"))
        .args(["dataset", "bailey", "--json", "--out"])
        .arg(cwd.join("out"))
        .current_dir(cwd)
        .output()
        .expect("run khepera");
    assert!(
        out.status.success(),
        "khepera dataset bailey in {}: {}",
        cwd.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn data_defaults_resolve_from_the_working_directory_then_the_executable() {
    // A copy of the repository's data with a changed particle count: run there, the copy is used.
    let copy = tempfile::tempdir().unwrap();
    let data = copy.path().join("data/bailey-webmap");
    std::fs::create_dir_all(&data).unwrap();
    let source = Path::new(REPO).join("data/bailey-webmap");
    let config = std::fs::read_to_string(source.join("config.ini")).unwrap();
    assert!(
        config.contains("NPARTICLES          = 100"),
        "config.ini changed"
    );
    let config = config.replace("NPARTICLES          = 100", "NPARTICLES          = 7");
    std::fs::write(data.join("config.ini"), config).unwrap();
    std::fs::copy(
        source.join("example_webmap.txt"),
        data.join("example_webmap.txt"),
    )
    .unwrap();
    assert_eq!(bailey_in(copy.path())["particles"], 7);
    // Nothing in the working directory: the repository the executable was built in.
    let empty = tempfile::tempdir().unwrap();
    assert_eq!(bailey_in(empty.path())["particles"], 100);
}

#[test]
fn a_missing_data_set_is_a_clear_error() {
    let out = Command::new(env!("CARGO_BIN_EXE_khepera"))
        .args([
            "dataset",
            "victoria-park",
            "--data",
            "/nonexistent/victoria",
        ])
        .output()
        .expect("run khepera");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("/nonexistent/victoria") && stderr.contains("--data"),
        "{stderr}"
    );
}
