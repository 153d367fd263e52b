//! Walks every subcommand's `--help` of `khepera` and `khepera-emu` (the real binaries): each
//! prints, every flag that takes a value shows its default or is an input that has none, and the
//! SLAM subcommands share one flag vocabulary (docs/cli.md).

mod common;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// Flags that take a value but have no default because they name an input the user supplies
/// (or an optional override whose absence is described in words, checked separately).
const NO_DEFAULT: &[&str] = &[
    "port", "table", "truth", "world", "log", "run", "faults", "tcp", "link", "listen", "record",
    "duration",
];

/// The subcommands that run a SLAM filter and so must take the shared filter flags.
const SLAM: &[&str] = &[
    "slam",
    "demo",
    "slam-compare",
    "synthetic",
    "dataset victoria-park",
    "dataset bailey",
    "dataset python-robotics",
];

/// The shared filter flags (docs/cli.md).
const SHARED: &[&str] = &["algorithm", "particles", "resample", "association", "seed"];

/// Flag names the vocabulary replaced; no subcommand may take them any more.
const RETIRED: &[&str] = &[
    "fastslam",
    "range-std",
    "range-std-mm",
    "bearing-std-deg",
    "bearing-std",
];

fn help(binary: &Path, words: &[&str]) -> String {
    let out = Command::new(binary)
        .args(words)
        .arg("--help")
        .output()
        .expect("run --help");
    assert!(
        out.status.success(),
        "{} {} --help exited {}",
        binary.display(),
        words.join(" "),
        out.status
    );
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The subcommand names listed under `Commands:` (without `help`).
fn subcommands(text: &str) -> Vec<String> {
    text.lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| *name != "help")
        .map(str::to_string)
        .collect()
}

/// Every long flag with the text of its help block and whether it takes a value.
fn flags(text: &str) -> BTreeMap<String, (bool, String)> {
    let mut out: BTreeMap<String, (bool, String)> = BTreeMap::new();
    let mut current: Option<String> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        let long = trimmed
            .split_once(", ")
            .filter(|(short, _)| short.len() == 2 && short.starts_with('-'))
            .map_or(trimmed, |(_, long)| long);
        let head = long.strip_prefix("--");
        if let Some(head) = head.filter(|_| line.starts_with("  ")) {
            let name = head.split([' ', '.']).next().unwrap_or(head).to_string();
            let valued = head.split("  ").next().unwrap_or(head).contains('<');
            out.insert(name.clone(), (valued, format!("{head}\n")));
            current = Some(name);
        } else if let Some(entry) = current.as_ref().and_then(|name| out.get_mut(name)) {
            entry.1.push_str(line);
            entry.1.push('\n');
        }
    }
    out
}

/// All (words, help text) of a binary, recursing into nested subcommands.
fn walk(binary: &Path) -> Vec<(String, String)> {
    let mut todo = vec![Vec::<String>::new()];
    let mut all = Vec::new();
    while let Some(words) = todo.pop() {
        let args: Vec<&str> = words.iter().map(String::as_str).collect();
        let text = help(binary, &args);
        for sub in subcommands(&text) {
            let mut next = words.clone();
            next.push(sub);
            todo.push(next);
        }
        all.push((words.join(" "), text));
    }
    all
}

#[test]
fn every_valued_flag_shows_its_default() {
    let khepera = Path::new(env!("CARGO_BIN_EXE_khepera"));
    let emulator = common::emulator_binary();
    let mut missing = Vec::new();
    let mut walked = 0;
    for binary in [khepera, emulator.as_path()] {
        for (words, text) in walk(binary) {
            walked += 1;
            let usage = text.lines().find(|l| l.starts_with("Usage:")).unwrap_or("");
            for (flag, (valued, body)) in flags(&text) {
                let says_default = body.contains("[default:");
                let required = usage.contains(&format!("--{flag} "));
                if valued && !says_default && !required && !NO_DEFAULT.contains(&flag.as_str()) {
                    missing.push(format!("{} {words} --{flag}", binary.display()));
                }
            }
        }
    }
    assert!(walked >= 20, "only {walked} help pages walked");
    assert!(
        missing.is_empty(),
        "flags without a default in --help: {missing:#?}"
    );
}

#[test]
fn slam_subcommands_share_one_vocabulary() {
    let khepera = Path::new(env!("CARGO_BIN_EXE_khepera"));
    let pages = walk(khepera);
    for (words, text) in &pages {
        let flags = flags(text);
        for retired in RETIRED {
            assert!(
                !flags.contains_key(*retired),
                "khepera {words} still takes --{retired}"
            );
        }
        let khepera_units = matches!(words.as_str(), "slam" | "demo" | "slam-compare");
        for (flag, (_, body)) in &flags {
            if let Some(rest) = flag.strip_prefix("sigma-") {
                if khepera_units {
                    assert!(
                        rest.ends_with("-mm") || rest.ends_with("-deg"),
                        "khepera {words} --{flag}: the Khepera's noise flags carry their unit"
                    );
                } else {
                    assert!(
                        body.contains(" m") || body.contains("rad"),
                        "khepera {words} --{flag}: a data set's noise is in m or rad, say which"
                    );
                }
            }
        }
    }
    for name in SLAM {
        let (_, text) = pages
            .iter()
            .find(|(words, _)| words == name)
            .unwrap_or_else(|| panic!("no help page for khepera {name}"));
        let flags = flags(text);
        for shared in SHARED {
            assert!(
                flags.contains_key(*shared),
                "khepera {name} lacks --{shared}"
            );
        }
        let algorithm = &flags["algorithm"].1;
        for value in ["fastslam1", "fastslam2"] {
            assert!(
                algorithm.contains(value),
                "khepera {name} --algorithm: {value} missing"
            );
        }
        let resample = &flags["resample"].1;
        for value in ["always", "never", "neff:"] {
            assert!(
                resample.contains(value),
                "khepera {name} --resample: {value} missing"
            );
        }
    }
}
