//! The run's files in `--out DIR`: `map.json`, `trajectory.csv`, `particles.csv` (and the plots,
//! see `plots`). The frame is the robot's start pose: `(0, 0, 0)`, x forward at the start, y to
//! its left; mm and radians.
//!
//! * `map.json` ([`MapFile`]): the best particle's landmarks with covariance and existence count,
//!   the final pose estimate, the run's settings and how it ended.
//! * `trajectory.csv`: one row per step (row 0 = the start), the weighted-mean pose and its
//!   standard deviations, the wheel travel commanded and measured (encoders), the effective sample
//!   size, whether it resampled, the measurement used: header
//!   `step,kind,left_mm,right_mm,enc_left,enc_right,x,y,heading_rad,std_x,std_y,std_heading,ess,resampled,samples,measured,range_mm,bearing_rad,range_std_mm,bearing_std_rad`
//!   (the last two: the measurement's own standard deviations from the sensor model).
//! * `particles.csv`: every particle after every step: `step,particle,x,y,heading_rad,weight`.

use std::io::Write;
use std::path::Path;

use serde::{Deserialize, Serialize};

/// The value of `map.json`'s `format` field.
pub const MAP_FORMAT: &str = "khepera-slam-map/1";

/// The header of `trajectory.csv`.
pub const TRAJECTORY_HEADER: &str = "step,kind,left_mm,right_mm,enc_left,enc_right,x,y,heading_rad,std_x,std_y,std_heading,ess,resampled,samples,measured,range_mm,bearing_rad,range_std_mm,bearing_std_rad";

/// One landmark in `map.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapLandmark {
    /// The landmark's id in the filter.
    pub id: usize,
    /// Mean x, mm.
    pub x: f64,
    /// Mean y, mm.
    pub y: f64,
    /// Position covariance, mm².
    pub cov: [[f64; 2]; 2],
    /// Existence counter (+1 per observation, −1 per miss in range).
    pub count: i32,
    /// Times observed.
    pub observed: u32,
}

/// A pose in `map.json`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PoseOut {
    /// x, mm.
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// Heading, rad.
    pub heading_rad: f64,
}

/// `map.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapFile {
    /// Always [`MAP_FORMAT`].
    pub format: String,
    /// The frame's description.
    pub frame: String,
    /// The plan's name.
    pub plan: String,
    /// The sensor model's name (`ir-beams` for the grid mapper).
    pub sensor_model: String,
    /// `landmarks` or `grid` (files written before the grid mapper: landmarks).
    #[serde(default = "landmarks_name")]
    pub mapper: String,
    /// Number of particles.
    pub particles: usize,
    /// The resampling mode.
    pub resample: String,
    /// The seed of the filter's RNG.
    pub seed: u64,
    /// Steps in the plan (0 for an exploration, whose steps are decided as it goes).
    pub steps_planned: usize,
    /// Steps run.
    pub steps_done: usize,
    /// How the run ended: `completed`, `interrupted` or `error: ...`.
    pub ended: String,
    /// Steps that had a measurement.
    pub measurements: usize,
    /// Resampling steps.
    pub resamples: usize,
    /// The final weighted-mean pose.
    pub pose: PoseOut,
    /// The best particle's landmarks.
    pub landmarks: Vec<MapLandmark>,
    /// The grid mapper's most likely map: where it lies and the files that hold it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub grid: Option<GridFile>,
}

fn landmarks_name() -> String {
    "landmarks".into()
}

/// The grid map's entry in `map.json`: the cells are in `image` (ROS `map_server` format, see
/// [`crate::slam::grid::export`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridFile {
    /// Cell side, mm.
    pub resolution_mm: f64,
    /// Start-frame position of the grid's lower-left corner, mm.
    pub origin_mm: [f64; 2],
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// The PGM image (beside map.json).
    pub image: String,
    /// The map_server YAML.
    pub yaml: String,
    /// The PNG preview.
    pub png: String,
    /// Cells mapped occupied (probability above 0.65).
    pub occupied_cells: usize,
    /// Cells mapped free (probability below 0.196).
    pub free_cells: usize,
    /// The most bytes the particles' cells took at any step.
    pub map_bytes_peak: usize,
}

impl MapFile {
    /// Reads a `map.json`.
    pub fn load(path: &Path) -> Result<MapFile, String> {
        let text = read_bounded(path)?;
        let m: MapFile = serde_json::from_str(&text)
            .map_err(|e| format!("{}: not a map.json: {e}", path.display()))?;
        if m.format != MAP_FORMAT {
            return Err(format!(
                "{}: format {:?} is not {MAP_FORMAT}",
                path.display(),
                m.format
            ));
        }
        Ok(m)
    }

    /// Writes it as pretty JSON.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        std::fs::write(
            path,
            serde_json::to_string_pretty(self).expect("a map serialises"),
        )
    }
}

/// One row of `trajectory.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajectoryRow {
    /// Step number (0 = the start).
    pub step: usize,
    /// `start`, `straight`, `turn` or `wheels`.
    pub kind: String,
    /// Commanded left wheel travel, mm.
    pub left_mm: f64,
    /// Commanded right wheel travel, mm.
    pub right_mm: f64,
    /// Left encoder after the step, pulses.
    pub enc_left: i64,
    /// Right encoder after the step, pulses.
    pub enc_right: i64,
    /// Weighted-mean pose x, mm.
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// Heading, rad.
    pub heading: f64,
    /// Standard deviations of the particles' x, y, heading.
    pub std: [f64; 3],
    /// Effective sample size after the update.
    pub ess: f64,
    /// Whether the step resampled.
    pub resampled: bool,
    /// Proximity readings averaged.
    pub samples: usize,
    /// The measurement used `[range mm, bearing rad, range std mm, bearing std rad]`, if any.
    pub measurement: Option<[f64; 4]>,
}

impl TrajectoryRow {
    /// The CSV line (no newline).
    pub fn to_csv(&self) -> String {
        let (m, r, b, rs, bs) = match self.measurement {
            Some([r, b, rs, bs]) => (
                1,
                format!("{r:.3}"),
                format!("{b:.5}"),
                format!("{rs:.3}"),
                format!("{bs:.5}"),
            ),
            None => (
                0,
                String::new(),
                String::new(),
                String::new(),
                String::new(),
            ),
        };
        format!(
            "{},{},{:.4},{:.4},{},{},{:.3},{:.3},{:.5},{:.3},{:.3},{:.5},{:.2},{},{},{},{},{},{},{}",
            self.step,
            self.kind,
            self.left_mm,
            self.right_mm,
            self.enc_left,
            self.enc_right,
            self.x,
            self.y,
            self.heading,
            self.std[0],
            self.std[1],
            self.std[2],
            self.ess,
            u8::from(self.resampled),
            self.samples,
            m,
            r,
            b,
            rs,
            bs
        )
    }

    /// Parses one CSV line of [`TRAJECTORY_HEADER`].
    pub fn from_csv(line: &str) -> Result<TrajectoryRow, String> {
        let f: Vec<&str> = line.trim().split(',').collect();
        if f.len() != 20 {
            return Err(format!("{} fields, expected 20", f.len()));
        }
        let num = |i: usize| {
            f[i].trim()
                .parse::<f64>()
                .map_err(|_| format!("field {} ({:?}) is not a number", i + 1, f[i]))
        };
        let int = |i: usize| {
            f[i].trim()
                .parse::<i64>()
                .map_err(|_| format!("field {} ({:?}) is not an integer", i + 1, f[i]))
        };
        let measurement = if int(15)? == 1 {
            Some([num(16)?, num(17)?, num(18)?, num(19)?])
        } else {
            None
        };
        Ok(TrajectoryRow {
            step: int(0)?.max(0) as usize,
            kind: f[1].to_string(),
            left_mm: num(2)?,
            right_mm: num(3)?,
            enc_left: int(4)?,
            enc_right: int(5)?,
            x: num(6)?,
            y: num(7)?,
            heading: num(8)?,
            std: [num(9)?, num(10)?, num(11)?],
            ess: num(12)?,
            resampled: int(13)? == 1,
            samples: int(14)?.max(0) as usize,
            measurement,
        })
    }
}

/// Reads a `trajectory.csv`.
pub fn load_trajectory(path: &Path) -> Result<Vec<TrajectoryRow>, String> {
    let text = read_bounded(path)?;
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h.trim() == TRAJECTORY_HEADER => {}
        _ => {
            return Err(format!(
                "{}: the first line is not the trajectory.csv header",
                path.display()
            ))
        }
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            TrajectoryRow::from_csv(l).map_err(|e| format!("{}:{}: {e}", path.display(), i + 2))
        })
        .collect()
}

/// Writes `trajectory.csv`.
pub fn save_trajectory(path: &Path, rows: &[TrajectoryRow]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "{TRAJECTORY_HEADER}")?;
    for r in rows {
        writeln!(f, "{}", r.to_csv())?;
    }
    f.flush()
}

/// One particle at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParticleRow {
    /// Step number.
    pub step: usize,
    /// The particle's index.
    pub particle: usize,
    /// Pose x, mm.
    pub x: f64,
    /// Pose y, mm.
    pub y: f64,
    /// Heading, rad.
    pub heading: f64,
    /// Normalised weight.
    pub weight: f64,
}

/// Writes `particles.csv`.
pub fn save_particles(path: &Path, rows: &[ParticleRow]) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(f, "step,particle,x,y,heading_rad,weight")?;
    for r in rows {
        writeln!(
            f,
            "{},{},{:.3},{:.3},{:.5},{:.6e}",
            r.step, r.particle, r.x, r.y, r.heading, r.weight
        )?;
    }
    f.flush()
}

/// Largest run file read, bytes.
pub const MAX_RUN_FILE_BYTES: u64 = 256 << 20;

/// Reads a run or truth file of at most [`MAX_RUN_FILE_BYTES`].
pub fn read_bounded(path: &Path) -> Result<String, String> {
    crate::input::read_text(path, MAX_RUN_FILE_BYTES, "run and truth files")
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trajectory_rows_roundtrip() {
        let rows = [
            TrajectoryRow {
                step: 0,
                kind: "start".into(),
                left_mm: 0.0,
                right_mm: 0.0,
                enc_left: 0,
                enc_right: 0,
                x: 0.0,
                y: 0.0,
                heading: 0.0,
                std: [0.0; 3],
                ess: 50.0,
                resampled: false,
                samples: 0,
                measurement: None,
            },
            TrajectoryRow {
                step: 7,
                kind: "turn".into(),
                left_mm: 4.165,
                right_mm: -4.165,
                enc_left: -52,
                enc_right: 1200,
                x: 12.5,
                y: -3.25,
                heading: -1.5,
                std: [0.5, 0.25, 0.01],
                ess: 33.5,
                resampled: true,
                samples: 6,
                measurement: Some([45.5, 0.25, 1.0, 0.41888]),
            },
        ];
        for r in &rows {
            assert_eq!(&TrajectoryRow::from_csv(&r.to_csv()).unwrap(), r);
        }
        assert!(TrajectoryRow::from_csv("1,2,3").unwrap_err().contains("20"));
        let bad = rows[1].to_csv().replace("1200", "x");
        assert!(TrajectoryRow::from_csv(&bad)
            .unwrap_err()
            .contains("field 6"));
    }
}
