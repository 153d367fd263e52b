//! Ground truth (`--truth FILE`): the true pose at every command, and the world's obstacles.
//!
//! `FILE` is CSV with the header
//! `time_s,x_mm,y_mm,heading_rad,left_counter,right_counter,command`: simulated time in seconds,
//! the true pose in the world frame (see [`crate::world`]; heading in (−π, π]), both encoder
//! counters as `H` would report them, and the command's first letter or word. Beside it,
//! `<FILE without extension>.obstacles.json` holds the world's obstacles ([`ObstacleExport`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{EmuError, Result};
use crate::firmware::Firmware;
use crate::time::seconds;
use crate::world::{ObstacleExport, World};

/// The CSV header.
pub const HEADER: &str = "time_s,x_mm,y_mm,heading_rad,left_counter,right_counter,command";

/// The obstacles file that goes with truth file `path`: same folder, same stem,
/// `.obstacles.json`.
pub fn obstacles_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "truth".into());
    path.with_file_name(format!("{stem}.obstacles.json"))
}

/// Writes the truth CSV.
#[derive(Debug)]
pub struct TruthWriter {
    path: PathBuf,
    out: BufWriter<File>,
}

impl TruthWriter {
    /// Creates `path` (and its obstacles file from `world`).
    pub fn create(path: &Path, world: &World) -> Result<TruthWriter> {
        let io = |what: &str, p: &Path, e| EmuError::io(format!("{what} {}", p.display()), e);
        let mut out = BufWriter::new(File::create(path).map_err(|e| io("creating", path, e))?);
        writeln!(out, "{HEADER}").map_err(|e| io("writing", path, e))?;
        out.flush().map_err(|e| io("writing", path, e))?;
        let export: ObstacleExport = world.export();
        let json = serde_json::to_string_pretty(&export).unwrap_or_default();
        let obstacles = obstacles_path(path);
        std::fs::write(&obstacles, json + "\n").map_err(|e| io("writing", &obstacles, e))?;
        Ok(TruthWriter {
            path: path.to_path_buf(),
            out,
        })
    }

    /// Appends the firmware's state after `command` (its first word, sanitised).
    pub fn record(&mut self, fw: &Firmware, command: &str) -> Result<()> {
        let p = fw.pose();
        let [l, r] = fw.counters();
        let word: String = command
            .split([',', ' '])
            .next()
            .unwrap_or("")
            .chars()
            .filter(|c| c.is_ascii_alphanumeric() || *c == '-')
            .take(16)
            .collect();
        writeln!(
            self.out,
            "{:.6},{:.3},{:.3},{:.6},{l},{r},{word}",
            seconds(fw.now()),
            p.x,
            p.y,
            p.heading()
        )
        .and_then(|()| self.out.flush())
        .map_err(|e| EmuError::io(format!("writing {}", self.path.display()), e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacles_file_sits_beside_the_truth_file() {
        let cases = [
            ("run/truth.csv", "run/truth.obstacles.json"),
            ("t", "t.obstacles.json"),
        ];
        for (truth, want) in cases {
            assert_eq!(obstacles_path(Path::new(truth)), PathBuf::from(want));
        }
    }
}
