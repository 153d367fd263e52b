//! Scenario runners: the report's synthetic data, the PythonRobotics example, Tim Bailey's
//! webmap simulation and the Victoria Park data set. Each returns a serialisable report whose
//! top-level key names are relied on by scripts, and can draw SVG plots.

use std::path::{Path, PathBuf};

use nalgebra::Vector2;
use serde::Serialize;

use crate::fastslam::{
    Algorithm, Association, Config, FastSlamError, Landmark, Pose, ResampleMode,
};
use crate::input::{self, InputError};
use crate::plot::{Color, Figure, LineChart, Marker};

pub mod bailey;
pub mod csv_files;
pub mod indoor;
pub mod landmark_csv;
pub mod metrics;
pub mod python_robotics;
pub mod simrun;
pub mod synthetic;
pub mod victoria_park;

/// The filters' random number generator: rand's xoshiro256++, made for simulation and several
/// times cheaper per draw than `StdRng` (ChaCha12); the scenarios' simulated data keep `StdRng`.
pub type FilterRng = rand::rngs::Xoshiro256PlusPlus;

/// Errors of the scenario runners.
#[derive(Debug, thiserror::Error)]
pub enum ExperimentError {
    /// A data file could not be opened or read.
    #[error("{0} (pass --data DIR pointing at the data set)")]
    Read(InputError),
    /// A data file is larger than [`MAX_DATA_FILE_BYTES`] or is not text.
    #[error("{0}")]
    Input(InputError),
    /// An output file could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A CSV data file is malformed or unreadable.
    #[error(transparent)]
    Csv(#[from] csv_files::CsvError),
    /// A data file is malformed.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The filter rejected its configuration.
    #[error(transparent)]
    Filter(#[from] FastSlamError),
    /// A plot could not be written.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A parameter is out of range.
    #[error("invalid parameter: {0}")]
    Invalid(String),
}

/// Filter options shared by the scenario runners.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FilterOptions {
    /// Particle count.
    pub particles: usize,
    /// FastSLAM 1.0 or 2.0.
    pub algorithm: Algorithm,
    /// Known or maximum-likelihood association.
    pub association: Association,
    /// Resampling mode.
    pub resample: ResampleMode,
    /// Seed of every random draw (simulation and filter use streams derived from it).
    pub seed: u64,
}

/// Observations that confirm a tentative landmark in the scenarios (unknown association).
pub const CONFIRM_AFTER: u32 = 2;

/// FastSLAM 2.0 samples its accumulated motion beyond this heading standard deviation, rad.
pub const PENDING_HEADING_STD: f64 = 0.1;

/// Sets what goes with `config.association` in every runner (the scenarios and the Khepera
/// controller): every association but the report's (`ml-greedy`, the old filter as it was) gets
/// FastSLAM 2.0's pose diversity ([`PENDING_HEADING_STD`]); the unknown associations (`ml`,
/// `sampled`) also get tentative landmarks ([`CONFIRM_AFTER`]), which need the sensor to have a
/// field of view.
pub fn association_rules(config: Config) -> Config {
    let unknown = matches!(
        config.association,
        Association::MaximumLikelihood | Association::Sampled
    );
    let report = config.association == Association::GreedyMaximumLikelihood;
    Config {
        confirm_after: if unknown { CONFIRM_AFTER } else { 1 },
        max_pending_heading_std: if report {
            f64::INFINITY
        } else {
            PENDING_HEADING_STD
        },
        ..config
    }
}

impl FilterOptions {
    /// The engine configuration for these options with the scenario's `p0` and the
    /// [`association_rules`].
    pub fn config(&self, p0: f64) -> Config {
        association_rules(Config {
            particles: self.particles,
            algorithm: self.algorithm,
            association: self.association,
            new_landmark_likelihood: p0,
            resample: self.resample,
            ..Config::default()
        })
    }
}

/// The standard summary keys of the simulated scenarios (Bailey, PythonRobotics).
#[derive(Debug, Clone, Serialize)]
pub struct SimReport {
    /// Scenario name.
    pub scenario: String,
    /// RMSE of the weighted-mean position against the truth over all steps, m.
    pub pose_rmse_m: f64,
    /// RMSE of the best particle's landmarks against the true ones, m (known association: by
    /// id; ML: each estimate against its nearest true landmark).
    pub landmark_rmse_m: f64,
    /// Mean position NEES (2 degrees of freedom: a consistent filter gives ≈ 2), over the scans
    /// with an invertible pose covariance (particle spread plus FastSLAM 2.0's pending motion).
    pub nees_mean: f64,
    /// Mean landmark NEES (2 dof, ≈ 2 when consistent) at the end, over the true landmarks
    /// matched by the map, each estimate the particles' mixture (covariances plus spread).
    pub landmark_nees_mean: f64,
    /// Wall time of the filter's predict and update calls alone (simulation and scoring
    /// excluded), s.
    pub wall_time_s: f64,
    /// RMSE of dead reckoning, m.
    pub dead_reckoning_rmse_m: f64,
    /// Confirmed landmarks in the best particle's map (all of them without tentative ones).
    pub landmarks: usize,
    /// True landmarks matched one to one by a confirmed landmark within half the smallest
    /// distance between two true landmarks.
    pub landmarks_found: usize,
    /// Confirmed landmarks matched to no true landmark that way (duplicates, spurious ones, and
    /// ones farther than that from where they belong).
    pub false_landmarks: usize,
    /// Tentative landmarks left in the best particle's map (not counted above).
    pub tentative_landmarks: usize,
    /// True landmarks.
    pub true_landmarks: usize,
    /// Filter steps (controls).
    pub steps: usize,
    /// Observations processed.
    pub observations: usize,
    /// Resampling count.
    pub resamples: usize,
    /// Seed.
    pub seed: u64,
    /// Particle count.
    pub particles: usize,
    /// "fastslam1" or "fastslam2".
    pub algorithm: String,
    /// The `--association` value: "known", "ml", "sampled" or "ml-greedy".
    pub association: String,
}

/// A simulated run's report and what the plots need.
#[derive(Debug, Clone)]
pub struct SimTrace {
    /// The figures.
    pub report: SimReport,
    /// True poses per step.
    pub truth: Vec<Pose>,
    /// Dead-reckoning poses per step.
    pub dead_reckoning: Vec<Pose>,
    /// Weighted-mean poses per step.
    pub estimate: Vec<Pose>,
    /// The best particle's map at the end.
    pub map: Vec<(usize, Landmark)>,
    /// True landmarks.
    pub true_landmarks: Vec<Vector2<f64>>,
    /// Waypoints (Bailey), if any.
    pub waypoints: Vec<Vector2<f64>>,
}

/// Writes `paths.svg` and `paths.png` for a simulated run ([`paths_figure`], and the waypoints).
pub fn plot_sim(trace: &SimTrace, dir: &Path) -> Result<(), ExperimentError> {
    let mut fig = paths_figure(
        &trace.report.scenario,
        [&trace.truth, &trace.dead_reckoning, &trace.estimate],
        &trace.true_landmarks,
        &trace.map,
    );
    if !trace.waypoints.is_empty() {
        fig = fig.points(
            "waypoints",
            &trace.waypoints.iter().map(pt).collect::<Vec<_>>(),
            Color::GREEN,
            3,
        );
    }
    fig.save(dir.join("paths"))?;
    Ok(())
}

/// The paths figure of a run: truth, dead reckoning and estimate (`paths` in that order) with
/// their start and end poses, true and estimated landmarks with 2σ ellipses, axes in m; beside
/// it the position error of the estimate and of dead reckoning against the step when the three
/// paths have a pose at every step.
pub fn paths_figure(
    name: &str,
    paths: [&[Pose]; 3],
    true_landmarks: &[Vector2<f64>],
    map: &[(usize, Landmark)],
) -> Figure {
    let mut fig = Figure::new(&format!(
        "{name}: truth, dead reckoning and the FastSLAM estimate"
    ))
    .axes("x (m)", "y (m)");
    for (label, path, color) in [
        ("truth", paths[0], Color::BLACK),
        ("dead reckoning", paths[1], Color::ORANGE),
        ("FastSLAM mean", paths[2], Color::BLUE),
    ] {
        fig = path_with_ends(fig, label, path, color);
    }
    fig = fig
        .points(
            "true landmarks",
            &true_landmarks.iter().map(pt).collect::<Vec<_>>(),
            Color::BLACK,
            4,
        )
        .points(
            "estimated landmarks",
            &map.iter().map(|(_, l)| pt(&l.mean)).collect::<Vec<_>>(),
            Color::RED,
            3,
        );
    for (_, l) in map {
        fig = fig.labelled_ellipse("2σ ellipse", pt(&l.mean), &l.cov, 2.0, Color::RED);
    }
    let [truth, dr, est] = paths;
    if !truth.is_empty() && truth.len() == dr.len() && truth.len() == est.len() {
        let rows = (0..truth.len()).map(|k| (k as f64, Some(truth[k]), dr[k], est[k]));
        fig = fig.panel(error_chart("step", rows));
    }
    fig
}

/// A path in `color` with its start (circle) and end (square) markers, each with an arrow along
/// the heading.
pub fn path_with_ends(fig: Figure, label: &str, path: &[Pose], color: Color) -> Figure {
    let xy: Vec<_> = path.iter().map(|q| (q.x, q.y)).collect();
    let fig = fig.path(label, &xy, color);
    match (path.first(), path.last()) {
        (Some(a), Some(b)) => fig
            .pose(
                &format!("{label}: start"),
                (a.x, a.y, a.theta),
                color,
                Marker::Start,
            )
            .pose(
                &format!("{label}: end"),
                (b.x, b.y, b.theta),
                color,
                Marker::End,
            ),
        _ => fig,
    }
}

/// The position error (m) of the estimate and of dead reckoning against the truth over
/// `rows` of `(x, truth, dead reckoning, estimate)`; rows without a truth are skipped.
pub fn error_chart(
    x_label: &str,
    rows: impl Iterator<Item = (f64, Option<Pose>, Pose, Pose)>,
) -> LineChart {
    let (mut slam, mut dead) = (Vec::new(), Vec::new());
    for (x, truth, dr, est) in rows {
        if let Some(t) = truth {
            slam.push((x, (est.xy() - t.xy()).norm()));
            dead.push((x, (dr.xy() - t.xy()).norm()));
        }
    }
    LineChart::new("position error against the truth", x_label, "error (m)")
        .series("FastSLAM mean", &slam, Color::BLUE)
        .series("dead reckoning", &dead, Color::ORANGE)
}

/// `"fastslam1"` / `"fastslam2"`.
pub fn algorithm_name(a: Algorithm) -> &'static str {
    match a {
        Algorithm::FastSlam1 => "fastslam1",
        Algorithm::FastSlam2 => "fastslam2",
    }
}

/// The `--association` value of `a`: `"known"`, `"ml"`, `"sampled"`, `"ml-greedy"`.
pub fn association_name(a: Association) -> &'static str {
    match a {
        Association::Known => "known",
        Association::MaximumLikelihood => "ml",
        Association::Sampled => "sampled",
        Association::GreedyMaximumLikelihood => "ml-greedy",
    }
}

/// Largest data-set file read, bytes (Victoria Park's largest file is 2.3 MB).
pub const MAX_DATA_FILE_BYTES: u64 = 64 << 20;

/// Reads a data-set file of at most [`MAX_DATA_FILE_BYTES`].
pub fn read_text(path: &Path) -> Result<String, ExperimentError> {
    input::read_text(path, MAX_DATA_FILE_BYTES, "data-set files").map_err(|e| match e {
        InputError::Io { .. } => ExperimentError::Read(e),
        other => ExperimentError::Input(other),
    })
}

/// Most data rows read from one data-set file (Victoria Park's largest has 61,945).
pub const MAX_DATA_ROWS: usize = 1_000_000;

/// One column of a data file: its name and its range (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Column {
    /// The column's name, for errors.
    pub name: &'static str,
    /// Smallest value accepted.
    pub min: f64,
    /// Largest value accepted.
    pub max: f64,
}

/// Parses whitespace-separated numeric rows with exactly one value per column, each within its
/// column's range (blank and `#` lines skipped), at most [`MAX_DATA_ROWS`] rows.
pub fn parse_rows(
    path: &Path,
    text: &str,
    columns: &[Column],
) -> Result<Vec<Vec<f64>>, ExperimentError> {
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let bad = |message: String| ExperimentError::Parse {
            path: path.to_path_buf(),
            line: i + 1,
            message,
        };
        if rows.len() == MAX_DATA_ROWS {
            return Err(bad(format!("more than {MAX_DATA_ROWS} rows")));
        }
        let vals: Result<Vec<f64>, _> = t.split_whitespace().map(str::parse::<f64>).collect();
        let vals = vals.map_err(|e| bad(format!("not a number ({e}): {t:?}")))?;
        if vals.len() != columns.len() {
            return Err(bad(format!(
                "want {} numbers, got {}: {t:?}",
                columns.len(),
                vals.len()
            )));
        }
        for (v, c) in vals.iter().zip(columns) {
            if !(c.min..=c.max).contains(v) {
                return Err(bad(format!(
                    "{} = {v} is not in {}..={}",
                    c.name, c.min, c.max
                )));
            }
        }
        rows.push(vals);
    }
    Ok(rows)
}

/// Converts a vector to a plot point.
pub fn pt(v: &Vector2<f64>) -> (f64, f64) {
    (v.x, v.y)
}
