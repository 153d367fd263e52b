//! The look-up table (`table.json`) and the report's matching rule (figures 15–18).
//!
//! The table holds the mean readings of the sensors for a calibration obstacle (a 21 × 21 mm
//! square in the report) whose centre sits at each point of a grid in the robot frame. Format:
//!
//! ```json
//! {
//!   "format": "khepera-ir-table/1",
//!   "description": "free text: how and where it was measured",
//!   "obstacle_mm": [21, 21],
//!   "samples": 10,
//!   "sensors": [0, 1, 2, 3, 4, 5],
//!   "ahead_mm": [-30, -20, -10, 0, 10, 20, 30, 40, 50, 60, 70],
//!   "lateral_mm": [-70, -60, -50, -40, -30, -20, -10, 0, 10, 20, 30, 40, 50, 60, 70, 80],
//!   "means": [[[5.1, 4.8, 6.0, 5.2, 4.9, 5.3], null, ...], ...]
//! }
//! ```
//!
//! `ahead_mm` is the obstacle centre's distance in front of the robot's centre (robot x),
//! `lateral_mm` its distance to the left (robot y); both strictly increasing. `means[i][j]` is the
//! cell at `ahead_mm[i]`, `lateral_mm[j]`: one mean per entry of `sensors` (the six front sensors,
//! or all eight), or `null` where the obstacle cannot be placed (it would overlap the robot).
//! The report's grid is 11 positions ahead (−30..70 mm) × 16 laterally (−70..80 mm), 10 mm apart
//! (this is what its code does with its 11 × 16 table; the report's prose swaps the two names).

use std::path::Path;

use nalgebra::Matrix2;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::input::{read_text, InputError};

use super::{report_covariance, AveragedReading, Measurement, FRONT_SENSORS, SENSORS};

/// The value of the `format` field.
pub const TABLE_FORMAT: &str = "khepera-ir-table/1";

/// Largest table file read, bytes.
pub const MAX_TABLE_BYTES: u64 = 16 << 20;

/// Largest grid axis.
const MAX_AXIS: usize = 1000;

/// Why a table could not be loaded.
#[derive(Debug, Error)]
pub enum TableError {
    /// The file could not be read or written.
    #[error("table file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file could not be read, or is larger than `MAX_TABLE_BYTES`.
    #[error(transparent)]
    Input(#[from] InputError),
    /// The file is not valid JSON of this format.
    #[error("table file {path} is not a khepera IR table: {message}")]
    Format {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// The calibrated table: mean readings per grid cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LookupTable {
    /// Always [`TABLE_FORMAT`].
    pub format: String,
    /// How and where it was measured.
    #[serde(default)]
    pub description: String,
    /// The calibration obstacle's size (along robot x, along robot y), mm.
    #[serde(default)]
    pub obstacle_mm: Option<[f64; 2]>,
    /// Readings averaged per cell.
    #[serde(default)]
    pub samples: Option<usize>,
    /// The sensor indices each cell's means are given for, in order.
    pub sensors: Vec<usize>,
    /// Grid positions ahead of the robot's centre, mm, increasing.
    pub ahead_mm: Vec<f64>,
    /// Grid positions to the left of the robot's centre, mm, increasing.
    pub lateral_mm: Vec<f64>,
    /// `means[i][j][k]`: sensor `sensors[k]` with the obstacle at `ahead_mm[i]`, `lateral_mm[j]`.
    pub means: Vec<Vec<Option<Vec<f64>>>>,
}

impl LookupTable {
    /// The report's grid axes: ahead −30..70 mm (11), lateral −70..80 mm (16), 10 mm apart.
    pub fn report_grid() -> (Vec<f64>, Vec<f64>) {
        let ahead = (0..11).map(|i| -30.0 + 10.0 * i as f64).collect();
        let lateral = (0..16).map(|j| -70.0 + 10.0 * j as f64).collect();
        (ahead, lateral)
    }

    /// Checks the shape and values; the message names the problem.
    pub fn validate(&self) -> Result<(), String> {
        if self.format != TABLE_FORMAT {
            return Err(format!(
                "format is {:?}, expected {TABLE_FORMAT:?}",
                self.format
            ));
        }
        let front: Vec<usize> = (0..FRONT_SENSORS).collect();
        if self.sensors.len() < FRONT_SENSORS || self.sensors[..FRONT_SENSORS] != front[..] {
            return Err(format!(
                "sensors must start with 0..5, got {:?}",
                self.sensors
            ));
        }
        if self.sensors.len() > SENSORS || self.sensors.iter().enumerate().any(|(i, s)| *s != i) {
            return Err(format!(
                "sensors must be 0..5 or 0..7 in order, got {:?}",
                self.sensors
            ));
        }
        for (name, axis) in [
            ("ahead_mm", &self.ahead_mm),
            ("lateral_mm", &self.lateral_mm),
        ] {
            if axis.len() < 2 || axis.len() > MAX_AXIS {
                return Err(format!(
                    "{name} needs 2..={MAX_AXIS} positions, has {}",
                    axis.len()
                ));
            }
            if !axis.iter().all(|v| v.is_finite()) || axis.windows(2).any(|w| w[1] <= w[0]) {
                return Err(format!("{name} must be finite and strictly increasing"));
            }
        }
        if self.means.len() != self.ahead_mm.len() {
            return Err(format!(
                "means has {} rows, ahead_mm {}",
                self.means.len(),
                self.ahead_mm.len()
            ));
        }
        let mut cells = 0;
        for (i, row) in self.means.iter().enumerate() {
            if row.len() != self.lateral_mm.len() {
                return Err(format!(
                    "means[{i}] has {} cells, lateral_mm {}",
                    row.len(),
                    self.lateral_mm.len()
                ));
            }
            for (j, cell) in row.iter().enumerate() {
                if let Some(c) = cell {
                    if c.len() != self.sensors.len() {
                        return Err(format!(
                            "means[{i}][{j}] has {} values for {} sensors",
                            c.len(),
                            self.sensors.len()
                        ));
                    }
                    if !c
                        .iter()
                        .all(|v| v.is_finite() && (0.0..=1023.0).contains(v))
                    {
                        return Err(format!("means[{i}][{j}] has a value outside 0..1023"));
                    }
                    cells += 1;
                }
            }
        }
        if cells == 0 {
            return Err("no cell has readings".into());
        }
        Ok(())
    }

    /// Reads and validates a table file.
    pub fn load(path: &Path) -> Result<LookupTable, TableError> {
        let text = read_text(path, MAX_TABLE_BYTES, "table files")?;
        LookupTable::from_json(&text).map_err(|message| TableError::Format {
            path: path.display().to_string(),
            message,
        })
    }

    /// Parses and validates table JSON: this format, or `khepera-emu calibrate`'s
    /// `khepera-emu-lookup/1` (a list of cells `{ahead_mm, lateral_mm, means}`).
    pub fn from_json(text: &str) -> Result<LookupTable, String> {
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
        let table = if value.get("format").and_then(|f| f.as_str()) == Some(EMU_FORMAT) {
            let emu: EmuTable =
                serde_json::from_value(value).map_err(|e| format!("{EMU_FORMAT}: {e}"))?;
            emu.into_table()?
        } else {
            serde_json::from_value(value).map_err(|e| e.to_string())?
        };
        table.validate()?;
        Ok(table)
    }

    /// The table with every grid position that is unmeasured but whose mirror image (lateral
    /// negated) is measured filled from that image, sensors swapped left for right (0↔5, 1↔4,
    /// 2↔3, 6↔7): the Khepera's sensor ring is symmetric about its heading. The lateral axis
    /// grows to hold the mirrored positions. A table measured on one side only (such as a grid
    /// from −30 to 70 mm laterally) then covers both.
    pub fn mirrored(&self) -> LookupTable {
        let mut lateral: Vec<f64> = self.lateral_mm.iter().flat_map(|l| [*l, -*l]).collect();
        lateral.sort_by(f64::total_cmp);
        lateral.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let find = |axis: &[f64], v: f64| axis.iter().position(|x| (x - v).abs() < 1e-9);
        let swap = |k: usize| match k {
            0..=5 => 5 - k,
            6 => 7,
            _ => 6,
        };
        let means = (0..self.ahead_mm.len())
            .map(|i| {
                lateral
                    .iter()
                    .map(|&l| {
                        if let Some(c) =
                            find(&self.lateral_mm, l).and_then(|j| self.means[i][j].clone())
                        {
                            return Some(c);
                        }
                        let m =
                            find(&self.lateral_mm, -l).and_then(|j| self.means[i][j].as_ref())?;
                        Some(
                            (0..self.sensors.len())
                                .map(|k| m[swap(k).min(self.sensors.len() - 1)])
                                .collect(),
                        )
                    })
                    .collect()
            })
            .collect();
        LookupTable {
            lateral_mm: lateral,
            means,
            ..self.clone()
        }
    }

    /// Writes the table as pretty JSON.
    pub fn save(&self, path: &Path) -> Result<(), TableError> {
        let text = serde_json::to_string_pretty(self).expect("a table serialises");
        std::fs::write(path, text).map_err(|source| TableError::Io {
            path: path.display().to_string(),
            source,
        })
    }

    /// Every measured cell: `(ahead, lateral, means)`.
    pub fn cells(&self) -> impl Iterator<Item = (f64, f64, &[f64])> + '_ {
        self.means.iter().enumerate().flat_map(move |(i, row)| {
            row.iter().enumerate().filter_map(move |(j, c)| {
                c.as_deref()
                    .map(|m| (self.ahead_mm[i], self.lateral_mm[j], m))
            })
        })
    }

    /// The farthest cell from the robot's centre, mm.
    pub fn max_range(&self) -> f64 {
        self.cells().map(|(a, l, _)| a.hypot(l)).fold(0.0, f64::max)
    }

    /// The means at `(ahead, lateral)` interpolated bilinearly from the four surrounding cells;
    /// `None` outside the grid or when one of the four is unmeasured.
    pub fn interpolate(&self, ahead: f64, lateral: f64) -> Option<Vec<f64>> {
        let (i, fa) = bracket(&self.ahead_mm, ahead)?;
        let (j, fl) = bracket(&self.lateral_mm, lateral)?;
        let mut out = vec![0.0; self.sensors.len()];
        let corners = [
            (i, j, (1.0 - fa) * (1.0 - fl)),
            (i, j + 1, (1.0 - fa) * fl),
            (i + 1, j, fa * (1.0 - fl)),
            (i + 1, j + 1, fa * fl),
        ];
        for (ci, cj, w) in corners {
            if w <= 1e-12 {
                continue; // a corner with no weight need not be measured (points on the grid lines)
            }
            let cell = self.means[ci][cj].as_deref()?;
            for (o, v) in out.iter_mut().zip(cell) {
                *o += w * v;
            }
        }
        Some(out)
    }
}

/// The format tag of `khepera-emu calibrate`'s tables.
pub const EMU_FORMAT: &str = "khepera-emu-lookup/1";

#[derive(Deserialize)]
struct EmuCell {
    ahead_mm: f64,
    lateral_mm: f64,
    means: Option<Vec<f64>>,
}

#[derive(Deserialize)]
struct EmuTable {
    square_mm: Option<f64>,
    sensors: Vec<usize>,
    samples: Option<usize>,
    seed: Option<u64>,
    cells: Vec<EmuCell>,
}

impl EmuTable {
    fn into_table(self) -> Result<LookupTable, String> {
        if self.cells.len() > MAX_AXIS * MAX_AXIS {
            return Err(format!("{} cells is too many", self.cells.len()));
        }
        let axis = |get: fn(&EmuCell) -> f64| {
            let mut v: Vec<f64> = self
                .cells
                .iter()
                .map(get)
                .filter(|x| x.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
            v
        };
        let ahead = axis(|c| c.ahead_mm);
        let lateral = axis(|c| c.lateral_mm);
        if ahead.len() > MAX_AXIS || lateral.len() > MAX_AXIS {
            return Err("more than 1000 grid positions on an axis".into());
        }
        let mut means = vec![vec![None; lateral.len()]; ahead.len()];
        for c in self.cells {
            let i = ahead.iter().position(|a| (a - c.ahead_mm).abs() < 1e-9);
            let j = lateral.iter().position(|l| (l - c.lateral_mm).abs() < 1e-9);
            if let (Some(i), Some(j)) = (i, j) {
                means[i][j] = c.means;
            }
        }
        Ok(LookupTable {
            format: TABLE_FORMAT.into(),
            description: format!(
                "converted from {EMU_FORMAT} (khepera-emu calibrate, seed {:?})",
                self.seed
            ),
            obstacle_mm: self.square_mm.map(|s| [s, s]),
            samples: self.samples,
            sensors: self.sensors,
            ahead_mm: ahead,
            lateral_mm: lateral,
            means,
        })
    }
}

/// The index `i` with `axis[i] <= x <= axis[i+1]` and the fraction of the way from `axis[i]`.
fn bracket(axis: &[f64], x: f64) -> Option<(usize, f64)> {
    if !(x >= axis[0] && x <= axis[axis.len() - 1]) {
        return None;
    }
    let i = axis.windows(2).position(|w| x <= w[1])?;
    Some((i, (x - axis[i]) / (axis[i + 1] - axis[i])))
}

/// The report's look-up conversion.
#[derive(Debug, Clone)]
pub struct LookupModel {
    /// The calibrated table.
    pub table: LookupTable,
    /// Every front sensor must be within this of the cell's mean (the report's ±20).
    pub tolerance: f64,
    /// Matching is tried only when some front sensor reads more than this (the report's 150).
    pub activation: f64,
    /// A measurement is used only when its range exceeds this, mm (the report's 25).
    pub min_range_mm: f64,
    /// The covariance given to the filter.
    pub r: Matrix2<f64>,
}

impl LookupModel {
    /// The report's rule on `table`: ±20, activation 150, range > 25 mm, `R = diag(1, 10·π/180)`.
    pub fn report(table: LookupTable) -> LookupModel {
        LookupModel {
            table,
            tolerance: 20.0,
            activation: 150.0,
            min_range_mm: 25.0,
            r: report_covariance(),
        }
    }

    /// The cell whose six front means are each strictly within `tolerance` of the reading, with
    /// the smallest total absolute difference (the first such cell in table order on a tie).
    pub fn best_cell(&self, reading: &AveragedReading) -> Option<(f64, f64)> {
        let front = &reading.values[..FRONT_SENSORS];
        if !front.iter().any(|v| *v > self.activation) {
            return None;
        }
        let mut best: Option<(f64, f64, f64)> = None;
        for (a, l, means) in self.table.cells() {
            let diffs = front.iter().zip(means).map(|(v, m)| (v - m).abs());
            if diffs.clone().all(|d| d < self.tolerance) {
                let err: f64 = diffs.sum();
                if best.is_none_or(|(_, _, e)| err < e) {
                    best = Some((a, l, err));
                }
            }
        }
        best.map(|(a, l, _)| (a, l))
    }

    /// The measurement from the matched cell's position, or `None`.
    pub fn convert(&self, reading: &AveragedReading) -> Option<Measurement> {
        let (a, l) = self.best_cell(reading)?;
        let range = a.hypot(l);
        (range > self.min_range_mm).then(|| Measurement {
            range,
            bearing: l.atan2(a),
            cov: self.r,
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A synthetic table on the report's grid: sensor k reads `600 − 8·distance` toward a point
    /// ahead-left/right (a smooth function, enough to test the arithmetic), cells within 45 mm of
    /// the centre unmeasured.
    pub(crate) fn synthetic_table(sensors: usize) -> LookupTable {
        let (ahead, lateral) = LookupTable::report_grid();
        let dirs = [90f64, 45.0, 10.0, -10.0, -45.0, -90.0, 180.0, 180.0];
        let means = ahead
            .iter()
            .map(|a| {
                lateral
                    .iter()
                    .map(|l| {
                        (a.hypot(*l) > 45.0).then(|| {
                            (0..sensors)
                                .map(|k| {
                                    let (s, c) = dirs[k].to_radians().sin_cos();
                                    let d = (a - 30.0 * c).hypot(l - 30.0 * s);
                                    (600.0 - 8.0 * d).clamp(5.0, 1023.0)
                                })
                                .collect()
                        })
                    })
                    .collect()
            })
            .collect();
        LookupTable {
            format: TABLE_FORMAT.into(),
            description: "synthetic, for tests".into(),
            obstacle_mm: Some([21.0, 21.0]),
            samples: Some(1),
            sensors: (0..sensors).collect(),
            ahead_mm: ahead,
            lateral_mm: lateral,
            means,
        }
    }

    fn reading_at(table: &LookupTable, a: f64, l: f64, offset: f64) -> AveragedReading {
        let m = table.interpolate(a, l).unwrap();
        let mut values = [0.0; 8];
        for (v, x) in values.iter_mut().zip(&m) {
            *v = x + offset;
        }
        AveragedReading::from_values(values, 5)
    }

    #[test]
    fn json_roundtrip_and_validation() {
        let t = synthetic_table(6);
        let text = serde_json::to_string(&t).unwrap();
        let back = LookupTable::from_json(&text).unwrap();
        assert_eq!(
            (&back.ahead_mm, &back.lateral_mm, &back.sensors),
            (&t.ahead_mm, &t.lateral_mm, &t.sensors)
        );
        for ((_, _, a), (_, _, b)) in back.cells().zip(t.cells()) {
            assert!(a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-9));
        }
        assert_eq!(back.cells().count(), t.cells().count());
        type Mutation = fn(&mut LookupTable);
        let bad: [(&str, Mutation); 7] = [
            ("format", |t| t.format = "x".into()),
            ("sensors", |t| t.sensors = vec![1, 2, 3, 4, 5, 6]),
            ("strictly increasing", |t| t.ahead_mm[3] = t.ahead_mm[2]),
            ("rows", |t| {
                t.means.pop();
            }),
            ("cells", |t| {
                t.means[0].pop();
            }),
            ("values for", |t| t.means[0][0] = Some(vec![1.0])),
            ("outside 0..1023", |t| t.means[0][0] = Some(vec![2000.0; 6])),
        ];
        for (fragment, mutate) in bad {
            let mut t = synthetic_table(6);
            mutate(&mut t);
            let err = t.validate().unwrap_err();
            assert!(err.contains(fragment), "{fragment}: {err}");
        }
        assert!(LookupTable::from_json("{\"format\": 3}").is_err());
    }

    #[test]
    fn emulator_format_and_mirroring() {
        let text = r#"{"format":"khepera-emu-lookup/1","square_mm":21,"sensors":[0,1,2,3,4,5],"samples":2,"seed":1,
            "lateral_mm":[0,10],"ahead_mm":[40,50],
            "cells":[{"ahead_mm":40,"lateral_mm":0,"means":[1,2,3,4,5,6]},{"ahead_mm":40,"lateral_mm":10,"means":[10,20,30,40,50,60]},
                     {"ahead_mm":50,"lateral_mm":0,"means":[0,0,0,0,0,0]},{"ahead_mm":50,"lateral_mm":10,"means":[7,7,7,7,7,9]}]}"#;
        let t = LookupTable::from_json(text).unwrap();
        assert_eq!(
            (t.ahead_mm.clone(), t.lateral_mm.clone()),
            (vec![40.0, 50.0], vec![0.0, 10.0])
        );
        assert_eq!(
            t.means[0][1],
            Some(vec![10.0, 20.0, 30.0, 40.0, 50.0, 60.0])
        );
        let m = t.mirrored();
        assert_eq!(m.lateral_mm, vec![-10.0, 0.0, 10.0]);
        assert_eq!(
            m.means[0][0],
            Some(vec![60.0, 50.0, 40.0, 30.0, 20.0, 10.0])
        );
        assert_eq!(m.means[1][0], Some(vec![9.0, 7.0, 7.0, 7.0, 7.0, 7.0]));
        assert_eq!(m.means[0][1], t.means[0][0]);
        m.validate().unwrap();
    }

    #[test]
    fn interpolation_hits_cells_and_midpoints() {
        let t = synthetic_table(6);
        let at = |a: f64, l: f64| t.interpolate(a, l);
        assert_eq!(at(60.0, -20.0).unwrap(), t.means[9][5].clone().unwrap());
        let mid = at(65.0, -20.0).unwrap();
        let (lo, hi) = (
            t.means[9][5].clone().unwrap(),
            t.means[10][5].clone().unwrap(),
        );
        for k in 0..6 {
            assert!((mid[k] - 0.5 * (lo[k] + hi[k])).abs() < 1e-9);
        }
        assert!(at(71.0, 0.0).is_none() && at(0.0, -71.0).is_none() && at(0.0, 0.0).is_none());
    }

    #[test]
    fn lookup_matches_the_cell_and_respects_the_rules() {
        let model = LookupModel::report(synthetic_table(6));
        // (ahead, lateral, offset added to every sensor, expected cell)
        let cases = [
            (60.0, 0.0, 0.0, Some((60.0, 0.0))),
            (40.0, 50.0, 15.0, Some((40.0, 50.0))),
            (40.0, 50.0, 25.0, None), // outside ±20 everywhere
            (62.0, 31.0, 0.0, Some((60.0, 30.0))),
        ];
        for (a, l, off, want) in cases {
            let r = reading_at(&model.table, a, l, off);
            assert_eq!(model.best_cell(&r), want, "({a}, {l}) + {off}");
        }
        let m = model
            .convert(&reading_at(&model.table, 60.0, 0.0, 0.0))
            .unwrap();
        assert!((m.range - 60.0).abs() < 1e-9 && m.bearing.abs() < 1e-12);
        // nothing above 150: no match attempted
        let quiet = AveragedReading::from_values([140.0; 8], 5);
        assert!(model.best_cell(&quiet).is_none());
    }
}
