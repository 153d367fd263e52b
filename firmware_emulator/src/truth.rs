//! Ground truth (`--truth FILE`): the true pose at every command, and the world's obstacles.
//!
//! `FILE` is CSV with the header
//! `time_s,x_mm,y_mm,heading_rad,left_counter,right_counter,command`: simulated time in seconds,
//! the true pose in the world frame (see [`crate::world`]; heading in (−π, π]), both encoder
//! counters as `H` would report them, and the command's first letter or word. Beside it,
//! `<FILE without extension>.obstacles.json` holds the world's obstacles ([`ObstacleExport`];
//! its circles are the objects' ARENA places).
//!
//! With several robots every robot's commands go to `FILE`, each row ending in the robot's
//! number (1-based) under the extra header column `robot`. With several robots or any ball or
//! cylinder, `<FILE without extension>.bodies.csv` ([`BODIES_HEADER`]) follows every body: at
//! each command, one row for each robot and object that moved since the last row written for
//! it (every body at the first command), so each body's trajectory can be read back at the
//! resolution of the commands.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{EmuError, Result};
use crate::scene::{ObjectKind, Scene};
use crate::time::seconds;
use crate::world::{ObstacleExport, World};

/// The CSV header.
pub const HEADER: &str = "time_s,x_mm,y_mm,heading_rad,left_counter,right_counter,command";
/// The bodies file's header: `body` numbers robots and objects from 1 within their `kind`
/// (`robot`, `ball`, `cylinder`); objects have no heading (empty).
pub const BODIES_HEADER: &str = "time_s,kind,body,x_mm,y_mm,heading_rad";

/// The obstacles file that goes with truth file `path`: same folder, same stem,
/// `.obstacles.json`.
pub fn obstacles_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "truth".into());
    path.with_file_name(format!("{stem}.obstacles.json"))
}

/// The bodies file that goes with truth file `path`: same folder, same stem, `.bodies.csv`.
pub fn bodies_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "truth".into());
    path.with_file_name(format!("{stem}.bodies.csv"))
}

/// The bodies file and the last pose written for each body (robots, then objects).
#[derive(Debug)]
struct Bodies {
    path: PathBuf,
    out: BufWriter<File>,
    last: Vec<Option<(f64, f64, f64)>>,
}

/// Writes the truth CSV (and the bodies CSV of a scene with several robots or objects).
#[derive(Debug)]
pub struct TruthWriter {
    path: PathBuf,
    out: BufWriter<File>,
    robots: usize,
    bodies: Option<Bodies>,
}

fn create_csv(path: &Path, header: &str) -> Result<BufWriter<File>> {
    let io = |what: &str, e| EmuError::io(format!("{what} {}", path.display()), e);
    // The truth is read back while the emulator runs (`khepera slam --truth`), and opening a
    // FIFO for writing would wait for a reader: only a regular file (or a new one) will do.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        let e = std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            "not a regular file (the truth is a CSV file read back during the run)",
        );
        return Err(io("creating", e));
    }
    let mut out = BufWriter::new(File::create(path).map_err(|e| io("creating", e))?);
    writeln!(out, "{header}").map_err(|e| io("writing", e))?;
    out.flush().map_err(|e| io("writing", e))?;
    Ok(out)
}

impl TruthWriter {
    /// Creates `path` (and its obstacles file from `world`) for one robot.
    pub fn create(path: &Path, world: &World) -> Result<TruthWriter> {
        TruthWriter::for_robots(path, world, 1)
    }

    /// Creates `path`, its obstacles file and, for several robots or a world with objects,
    /// its bodies file, for `robots` robots in `world`.
    pub fn for_robots(path: &Path, world: &World, robots: usize) -> Result<TruthWriter> {
        let header = if robots > 1 {
            format!("{HEADER},robot")
        } else {
            HEADER.to_string()
        };
        let out = create_csv(path, &header)?;
        let export: ObstacleExport = world.export();
        let json = serde_json::to_string_pretty(&export).unwrap_or_default();
        let obstacles = obstacles_path(path);
        std::fs::write(&obstacles, json + "\n")
            .map_err(|e| EmuError::io(format!("writing {}", obstacles.display()), e))?;
        let bodies = if robots > 1 || !world.objects().is_empty() {
            let path = bodies_path(path);
            Some(Bodies {
                out: create_csv(&path, BODIES_HEADER)?,
                path,
                last: vec![None; robots + world.objects().len()],
            })
        } else {
            None
        };
        Ok(TruthWriter {
            path: path.to_path_buf(),
            out,
            robots,
            bodies,
        })
    }

    /// Appends robot `k`'s state after `command` (its first word, sanitised), and the bodies
    /// that moved.
    pub fn record(&mut self, scene: &Scene, k: usize, command: &str) -> Result<()> {
        let fw = scene.firmware(k);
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
        let robot = if self.robots > 1 {
            format!(",{}", k + 1)
        } else {
            String::new()
        };
        writeln!(
            self.out,
            "{:.6},{:.3},{:.3},{:.6},{l},{r},{word}{robot}",
            seconds(fw.now()),
            p.x,
            p.y,
            p.heading()
        )
        .and_then(|()| self.out.flush())
        .map_err(|e| EmuError::io(format!("writing {}", self.path.display()), e))?;
        match self.bodies.as_mut() {
            Some(b) => b.record(scene),
            None => Ok(()),
        }
    }
}

impl Bodies {
    fn record(&mut self, scene: &Scene) -> Result<()> {
        let t = seconds(scene.now());
        let robots = (0..scene.robot_count()).map(|k| {
            let p = scene.firmware(k).pose();
            ("robot", k + 1, (p.x, p.y, p.heading()), true)
        });
        let (mut balls, mut cylinders) = (0, 0);
        let objects = scene.objects().iter().map(|o| {
            let (kind, n) = match o.kind {
                ObjectKind::Ball => ("ball", &mut balls),
                ObjectKind::Cylinder => ("cylinder", &mut cylinders),
            };
            *n += 1;
            (kind, *n, (o.x, o.y, 0.0), false)
        });
        let mut text = String::new();
        for ((kind, n, pose, heading), last) in robots.chain(objects).zip(self.last.iter_mut()) {
            if *last == Some(pose) {
                continue;
            }
            *last = Some(pose);
            let h = if heading {
                format!("{:.6}", pose.2)
            } else {
                String::new()
            };
            text.push_str(&format!(
                "{t:.6},{kind},{n},{:.3},{:.3},{h}\n",
                pose.0, pose.1
            ));
        }
        self.out
            .write_all(text.as_bytes())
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
