//! The landmark data set as CSV files (`khepera dataset csv`): controls `t,v,omega`,
//! observations `t,range,bearing[,id]`, truth `t,x,y,theta`, landmarks `id,x,y`. Every error
//! names the file, the line and the column.

use std::path::{Path, PathBuf};

use crate::input::{read_text, InputError};

/// The largest CSV file read, bytes (a data set of millions of rows fits below it).
pub const MAX_FILE_BYTES: u64 = 256 << 20;
/// Most rows of one CSV file (the memory they take stays near 200 MB).
pub const MAX_ROWS: usize = 5_000_000;
/// Largest time accepted, s (a Unix timestamp fits).
pub const MAX_TIME_S: f64 = 1e10;
/// Largest speed magnitude, m/s.
pub const MAX_SPEED_M_S: f64 = 1e3;
/// Largest turn rate magnitude, rad/s.
pub const MAX_TURN_RATE_RAD_S: f64 = 1e3;
/// Largest range, m.
pub const MAX_RANGE_M: f64 = 1e6;
/// Largest angle magnitude (bearing, unwrapped heading), rad.
pub const MAX_ANGLE_RAD: f64 = 1e6;
/// Largest coordinate magnitude (truth, landmarks), m.
pub const MAX_COORDINATE_M: f64 = 1e7;

/// A malformed or unreadable CSV file.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be read, or is larger than [`MAX_FILE_BYTES`].
    #[error(transparent)]
    Read(#[from] InputError),
    /// A value or the header is wrong.
    #[error("{path}:{line}:{column}: {message}")]
    Bad {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (field number).
        column: usize,
        /// What is wrong.
        message: String,
    },
}

/// One odometry row: `(v, ω)` from `t` until the next row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlRow {
    /// Time, s.
    pub t: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
}

/// One sighting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservationRow {
    /// Time, s.
    pub t: f64,
    /// Range, m.
    pub range: f64,
    /// Bearing, rad.
    pub bearing: f64,
    /// Landmark id, if the file has the column.
    pub id: Option<usize>,
}

/// One ground-truth pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    /// Time, s.
    pub t: f64,
    /// Position x, m.
    pub x: f64,
    /// Position y, m.
    pub y: f64,
    /// Heading, rad.
    pub theta: f64,
}

/// One true landmark.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandmarkRow {
    /// Id.
    pub id: usize,
    /// Position x, m.
    pub x: f64,
    /// Position y, m.
    pub y: f64,
}

/// A cell of a parsed row: a number, or an id when the column is an id.
struct Cells<'a> {
    path: &'a Path,
    line: usize,
    fields: Vec<&'a str>,
}

impl Cells<'_> {
    fn bad(&self, column: usize, message: String) -> CsvError {
        CsvError::Bad {
            path: self.path.to_path_buf(),
            line: self.line,
            column: column + 1,
            message,
        }
    }

    /// The number in `column`, finite and within `min..=max`.
    fn number(&self, column: usize, name: &str, min: f64, max: f64) -> Result<f64, CsvError> {
        let s = self.fields[column];
        match s.parse::<f64>() {
            Ok(v) if (min..=max).contains(&v) => Ok(v),
            Ok(v) if v.is_finite() => {
                Err(self.bad(column, format!("{name} {s:?} is not in {min}..={max}")))
            }
            Ok(_) => Err(self.bad(column, format!("{name} {s:?} is not finite"))),
            Err(_) => Err(self.bad(column, format!("{name} {s:?} is not a number"))),
        }
    }

    /// The number in `column`, within ±`limit`.
    fn within(&self, column: usize, name: &str, limit: f64) -> Result<f64, CsvError> {
        self.number(column, name, -limit, limit)
    }

    fn id(&self, column: usize) -> Result<usize, CsvError> {
        let s = self.fields[column];
        s.parse::<usize>()
            .ok()
            .filter(|&id| id <= khepera_fastslam::MAX_ID)
            .ok_or_else(|| {
                self.bad(
                    column,
                    format!(
                        "id {s:?} is not an integer in 0..={}",
                        khepera_fastslam::MAX_ID
                    ),
                )
            })
    }
}

/// Parses a file whose header is one of `headers` (the index of the one found is handed to
/// `row`); blank lines are skipped, every row must have the header's number of fields, and with
/// `time` the rows must be sorted by it (column 1).
fn parse<T>(
    path: &Path,
    headers: &[&[&str]],
    time: Option<fn(&T) -> f64>,
    mut row: impl FnMut(usize, &Cells) -> Result<T, CsvError>,
) -> Result<Vec<T>, CsvError> {
    let text = read_text(path, MAX_FILE_BYTES, "CSV data files")?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let bad = |line: usize, column: usize, message: String| CsvError::Bad {
        path: path.to_path_buf(),
        line,
        column,
        message,
    };
    let want = headers
        .iter()
        .map(|h| h.join(","))
        .collect::<Vec<_>>()
        .join(" or ");
    let Some((i, head)) = lines.next() else {
        return Err(bad(1, 1, format!("empty file: want the header {want}")));
    };
    let got: Vec<&str> = head.split(',').map(str::trim).collect();
    let Some(kind) = headers.iter().position(|h| *h == got.as_slice()) else {
        let column = headers[0]
            .iter()
            .zip(&got)
            .position(|(a, b)| a != b)
            .unwrap_or(got.len().min(headers[0].len()))
            + 1;
        return Err(bad(i + 1, column, format!("header {head:?}: want {want}")));
    };
    let width = headers[kind].len();
    let mut out = Vec::new();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != width {
            return Err(bad(
                i + 1,
                fields.len().min(width) + 1,
                format!("{} fields, want {width} ({})", fields.len(), want),
            ));
        }
        let cells = Cells {
            path,
            line: i + 1,
            fields,
        };
        if out.len() == MAX_ROWS {
            return Err(bad(i + 1, 1, format!("more than {MAX_ROWS} rows")));
        }
        let value = row(kind, &cells)?;
        if let (Some(time), Some(prev)) = (time, out.last()) {
            let (t, before) = (time(&value), time(prev));
            if t < before {
                return Err(bad(
                    i + 1,
                    1,
                    format!("time {t} is before the previous row's {before}: rows must be sorted by time"),
                ));
            }
        }
        out.push(value);
    }
    Ok(out)
}

/// Reads `t,v,omega` (at least one row, sorted by time).
pub fn read_controls(path: &Path) -> Result<Vec<ControlRow>, CsvError> {
    let rows = parse(
        path,
        &[&["t", "v", "omega"]],
        Some(|r: &ControlRow| r.t),
        |_, c| {
            Ok(ControlRow {
                t: c.within(0, "t", MAX_TIME_S)?,
                v: c.within(1, "v", MAX_SPEED_M_S)?,
                omega: c.within(2, "omega", MAX_TURN_RATE_RAD_S)?,
            })
        },
    )?;
    if rows.is_empty() {
        return Err(CsvError::Bad {
            path: path.to_path_buf(),
            line: 2,
            column: 1,
            message: "no control rows".into(),
        });
    }
    Ok(rows)
}

/// Reads `t,range,bearing[,id]` (sorted by time); with `need_id` (known association) the id
/// column must be there.
pub fn read_observations(path: &Path, need_id: bool) -> Result<Vec<ObservationRow>, CsvError> {
    let headers: &[&[&str]] = &[&["t", "range", "bearing", "id"], &["t", "range", "bearing"]];
    let rows = parse(path, headers, Some(|r: &ObservationRow| r.t), |kind, c| {
        if need_id && kind == 1 {
            return Err(c.bad(
                3,
                "no id column: --association known needs t,range,bearing,id".into(),
            ));
        }
        let range = c.number(1, "range", 0.0, MAX_RANGE_M)?;
        Ok(ObservationRow {
            t: c.within(0, "t", MAX_TIME_S)?,
            range,
            bearing: c.within(2, "bearing", MAX_ANGLE_RAD)?,
            id: if kind == 0 { Some(c.id(3)?) } else { None },
        })
    })?;
    Ok(rows)
}

/// Reads `t,x,y,theta` (sorted by time).
pub fn read_truth(path: &Path) -> Result<Vec<TruthRow>, CsvError> {
    let rows = parse(
        path,
        &[&["t", "x", "y", "theta"]],
        Some(|r: &TruthRow| r.t),
        |_, c| {
            Ok(TruthRow {
                t: c.within(0, "t", MAX_TIME_S)?,
                x: c.within(1, "x", MAX_COORDINATE_M)?,
                y: c.within(2, "y", MAX_COORDINATE_M)?,
                theta: c.within(3, "theta", MAX_ANGLE_RAD)?,
            })
        },
    )?;
    Ok(rows)
}

/// Reads `id,x,y`.
pub fn read_landmarks(path: &Path) -> Result<Vec<LandmarkRow>, CsvError> {
    parse(path, &[&["id", "x", "y"]], None, |_, c| {
        Ok(LandmarkRow {
            id: c.id(0)?,
            x: c.within(1, "x", MAX_COORDINATE_M)?,
            y: c.within(2, "y", MAX_COORDINATE_M)?,
        })
    })
}
