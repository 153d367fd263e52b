//! `khepera dataset csv`: the engine on any landmark data set given as CSV files (see
//! [`super::csv_files`]): unicycle odometry, range-bearing sightings, optional ground truth and
//! true landmarks, scored like the other data sets.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use nalgebra::Vector2;
use rand::SeedableRng;
use serde::Serialize;

use super::csv_files::{
    read_controls, read_landmarks, read_observations, read_truth, ControlRow, LandmarkRow, TruthRow,
};
use super::metrics::nees2;
use super::FilterRng;
use super::{ExperimentError, FilterOptions};
use crate::fastslam::{
    merge_by_time, p0_from_gate, pose_error, Association, Event, FastSlam, Landmark, MotionModel,
    Observation, Pose, RangeBearing, Unicycle, VelocityControl, ZeroOrderHold,
};

/// The files of a data set.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvFiles {
    /// `t,v,omega`.
    pub controls: PathBuf,
    /// `t,range,bearing[,id]`.
    pub observations: PathBuf,
    /// `t,x,y,theta`, optional.
    pub truth: Option<PathBuf>,
    /// `id,x,y`, optional.
    pub landmarks: Option<PathBuf>,
}

/// The models and scoring parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CsvParams {
    /// Speed noise density, m/s·√s.
    pub sigma_v: f64,
    /// Turn-rate noise density, rad/s·√s.
    pub sigma_omega: f64,
    /// Range noise std, m.
    pub sigma_range: f64,
    /// Bearing noise std, rad.
    pub sigma_bearing: f64,
    /// New-landmark gate: `p0` is the likelihood of a match at this squared Mahalanobis distance.
    pub new_landmark_d2: f64,
    /// The start pose when the truth does not cover the first control time.
    pub initial_pose: Pose,
    /// Estimated and true landmarks closer than this can be matched, m.
    pub match_radius: f64,
}

/// The loaded data.
#[derive(Debug, Clone)]
pub struct CsvData {
    /// Odometry.
    pub controls: Vec<ControlRow>,
    /// Sightings grouped by time (one update each).
    pub scans: Vec<(f64, Vec<Observation>)>,
    /// Ground truth, possibly empty.
    pub truth: Vec<TruthRow>,
    /// True landmarks, if given.
    pub landmarks: Option<Vec<LandmarkRow>>,
}

impl CsvData {
    /// Reads and checks the files; `known` (known association) requires the id column.
    pub fn load(files: &CsvFiles, known: bool) -> Result<Self, ExperimentError> {
        let controls = read_controls(&files.controls)?;
        let rows = read_observations(&files.observations, known)?;
        let scans = rows
            .chunk_by(|a, b| a.t == b.t)
            .map(|scan| {
                let obs = scan
                    .iter()
                    .map(|o| match o.id {
                        Some(id) if known => Observation::with_id(o.range, o.bearing, id),
                        _ => Observation::new(o.range, o.bearing),
                    })
                    .collect();
                (scan[0].t, obs)
            })
            .collect();
        let truth = match &files.truth {
            Some(p) => read_truth(p)?,
            None => Vec::new(),
        };
        let landmarks = files.landmarks.as_deref().map(read_landmarks).transpose()?;
        Ok(Self {
            controls,
            scans,
            truth,
            landmarks,
        })
    }
}

/// The figures of a run (key names are a contract for scripts).
#[derive(Debug, Clone, Serialize)]
pub struct CsvReport {
    /// RMSE of the weighted-mean position at the truth times inside the controls' span, m.
    pub pose_rmse_m: Option<f64>,
    /// RMSE of the wrapped heading error at the same times, rad.
    pub heading_rmse_rad: Option<f64>,
    /// The same position RMSE for noise-free integration of the controls, m.
    pub dead_reckoning_pose_rmse_m: Option<f64>,
    /// Landmarks in the best particle's map.
    pub landmarks: usize,
    /// Estimated landmarks matched one-to-one to true ones within the match radius.
    pub matched_landmarks: Option<usize>,
    /// Estimated landmarks with no true match.
    pub false_landmarks: Option<usize>,
    /// RMSE of the matched landmarks, m.
    pub landmark_rmse_m: Option<f64>,
    /// Mean 2-dof position NEES at the truth times (≈ 2 when consistent).
    pub nees_mean: Option<f64>,
    /// Wall time of the filter's predictions and updates alone, s.
    pub wall_time_s: f64,
    /// Duration of the controls divided by the wall time.
    pub real_time_factor: f64,
    /// Predictions.
    pub steps: usize,
    /// Observations processed.
    pub observations: usize,
    /// Seed.
    pub seed: u64,
}

/// A run's report and what the plot and the output files need.
#[derive(Debug, Clone)]
pub struct CsvTrace {
    /// The figures.
    pub report: CsvReport,
    /// `(t, weighted-mean pose)` at every scan and truth time.
    pub trajectory: Vec<(f64, Pose)>,
    /// Dead reckoning at the same times.
    pub dead_reckoning: Vec<Pose>,
    /// The best particle's map.
    pub map: Vec<(usize, Landmark)>,
    /// The truth rows used for scoring.
    pub truth: Vec<TruthRow>,
    /// True landmarks, if given.
    pub true_landmarks: Vec<Vector2<f64>>,
}

/// The truth pose at `t` by linear interpolation (heading along the shorter arc), `None`
/// outside the truth's span.
fn interpolate(truth: &[TruthRow], t: f64) -> Option<Pose> {
    let i = truth.partition_point(|r| r.t < t);
    let b = truth.get(i)?;
    if b.t == t {
        return Some(Pose::new(b.x, b.y, b.theta));
    }
    let a = truth.get(i.checked_sub(1)?)?;
    let f = (t - a.t) / (b.t - a.t);
    let dth = crate::fastslam::wrap_angle(b.theta - a.theta);
    Some(Pose::new(
        a.x + f * (b.x - a.x),
        a.y + f * (b.y - a.y),
        crate::fastslam::wrap_angle(a.theta + f * dth),
    ))
}

/// What happens at a time of the merged stream besides a control.
enum Moment<'a> {
    Scan(&'a [Observation]),
    Truth(&'a TruthRow),
}

/// Runs the filter over the data and scores it. The filter's random stream is seeded like the
/// PythonRobotics runner's ([`super::python_robotics::filter_seed`]).
pub fn run(
    data: &CsvData,
    opts: &FilterOptions,
    params: &CsvParams,
) -> Result<CsvTrace, ExperimentError> {
    let motion = Unicycle::new(params.sigma_v, params.sigma_omega);
    let sensor = RangeBearing::from_std(params.sigma_range, params.sigma_bearing);
    let config = opts.config(p0_from_gate(&sensor.r, params.new_landmark_d2));
    let (t0, t_end) = (data.controls[0].t, data.controls[data.controls.len() - 1].t);
    let start = interpolate(&data.truth, t0).unwrap_or(params.initial_pose);
    let mut slam = FastSlam::new(motion, sensor, config, start)?;
    let mut rng = FilterRng::seed_from_u64(super::python_robotics::filter_seed(opts.seed));
    let control = |r: &ControlRow| VelocityControl {
        v: r.v,
        omega: r.omega,
        dt: 0.0,
    };
    let mut measurements: Vec<(f64, Moment)> = data
        .scans
        .iter()
        .map(|(t, obs)| (*t, Moment::Scan(obs)))
        .collect();
    let in_span = |r: &&TruthRow| r.t >= t0 && r.t <= t_end;
    measurements.extend(
        data.truth
            .iter()
            .filter(in_span)
            .map(|r| (r.t, Moment::Truth(r))),
    );
    measurements.sort_by(|a, b| a.0.total_cmp(&b.0));
    let controls = data.controls.iter().map(|r| (r.t, control(r)));
    let mut hold = ZeroOrderHold::new(t0, control(&data.controls[0]), 0.0, f64::INFINITY);
    let (mut dr, exact) = (start, Unicycle::default());
    let (mut filter_time, mut steps, mut observations) = (Duration::ZERO, 0usize, 0usize);
    let (mut trajectory, mut dead_reckoning, mut scored, mut nees) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (t, event) in merge_by_time(controls, measurements) {
        let clock = Instant::now();
        hold.advance_to(t, |u| {
            slam.predict(u, &mut rng);
            dr = exact.predict(&dr, u);
            steps += 1;
        });
        match event {
            Event::Control(u) => hold.set(u),
            Event::Measurement(Moment::Scan(obs)) => {
                slam.update(obs, &mut rng);
                observations += obs.len();
            }
            Event::Measurement(Moment::Truth(_)) => {}
        }
        filter_time += clock.elapsed();
        if let Event::Measurement(m) = event {
            let est = slam.mean_pose();
            trajectory.push((t, est));
            dead_reckoning.push(dr);
            if let Moment::Truth(r) = m {
                let truth = Pose::new(r.x, r.y, r.theta);
                scored.push((est, dr, truth));
                let p = slam.pose_covariance().fixed_view::<2, 2>(0, 0).into_owned();
                if let Some(v) = nees2(&(est.xy() - truth.xy()), &p) {
                    nees.push(v);
                }
            }
        }
    }
    let wall = filter_time.as_secs_f64();
    let map = slam.best_map();
    let true_landmarks: Vec<Vector2<f64>> = data
        .landmarks
        .iter()
        .flatten()
        .map(|l| Vector2::new(l.x, l.y))
        .collect();
    let matches = data
        .landmarks
        .as_ref()
        .map(|_| match_one_to_one(&map, &true_landmarks, params.match_radius));
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let rms = |v: Vec<f64>| mean(&v).map(f64::sqrt);
    let report = CsvReport {
        pose_rmse_m: rms(scored
            .iter()
            .map(|(e, _, t)| (e.xy() - t.xy()).norm_squared())
            .collect()),
        heading_rmse_rad: rms(scored
            .iter()
            .map(|(e, _, t)| pose_error(e, t).z.powi(2))
            .collect()),
        dead_reckoning_pose_rmse_m: rms(scored
            .iter()
            .map(|(_, d, t)| (d.xy() - t.xy()).norm_squared())
            .collect()),
        landmarks: map.len(),
        matched_landmarks: matches.as_ref().map(Vec::len),
        false_landmarks: matches.as_ref().map(|m| map.len() - m.len()),
        landmark_rmse_m: matches
            .as_ref()
            .and_then(|m| rms(m.iter().map(|d| d * d).collect())),
        nees_mean: mean(&nees),
        wall_time_s: wall,
        real_time_factor: if wall > 0.0 {
            (t_end - t0) / wall
        } else {
            f64::INFINITY
        },
        steps,
        observations,
        seed: opts.seed,
    };
    Ok(CsvTrace {
        report,
        trajectory,
        dead_reckoning,
        map,
        truth: data.truth.clone(),
        true_landmarks,
    })
}

/// Matches estimated landmarks to true ones one-to-one, closest pairs first, within `radius`;
/// returns the matched distances.
fn match_one_to_one(map: &[(usize, Landmark)], truth: &[Vector2<f64>], radius: f64) -> Vec<f64> {
    let mut pairs: Vec<(f64, usize, usize)> = map
        .iter()
        .enumerate()
        .flat_map(|(i, (_, l))| {
            truth
                .iter()
                .enumerate()
                .map(move |(j, t)| ((l.mean - t).norm(), i, j))
        })
        .filter(|(d, _, _)| *d <= radius)
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_est, mut used_true) = (vec![false; map.len()], vec![false; truth.len()]);
    let mut out = Vec::new();
    for (d, i, j) in pairs {
        if !used_est[i] && !used_true[j] {
            used_est[i] = true;
            used_true[j] = true;
            out.push(d);
        }
    }
    out
}

/// Writes `trajectory.csv`, `map.csv`, `paths.svg` and `paths.png` into `dir`, all or nothing: the files are
/// written into a fresh sibling directory first and moved into `dir` only when all are complete.
pub fn write_outputs(trace: &CsvTrace, dir: &Path) -> Result<(), ExperimentError> {
    use std::fmt::Write as _;
    let werr = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ExperimentError::Write { path, source }
    };
    let name = dir
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy().into_owned());
    let staging = dir.with_file_name(format!(".{name}.partial-{}", std::process::id()));
    std::fs::create_dir_all(&staging).map_err(werr(&staging))?;
    let result = (|| {
        let mut traj = String::from("t,x,y,theta\n");
        for (t, p) in &trace.trajectory {
            writeln!(traj, "{t},{},{},{}", p.x, p.y, p.theta).ok();
        }
        let mut map = String::from("id,x,y,var_x,cov_xy,var_y,observed\n");
        for (id, l) in &trace.map {
            let c = &l.cov;
            writeln!(
                map,
                "{id},{},{},{},{},{},{}",
                l.mean.x,
                l.mean.y,
                c[(0, 0)],
                c[(0, 1)],
                c[(1, 1)],
                l.observed
            )
            .ok();
        }
        for (file, text) in [("trajectory.csv", traj), ("map.csv", map)] {
            let p = staging.join(file);
            std::fs::write(&p, text).map_err(werr(&p))?;
        }
        plot(trace, &staging.join("paths"))?;
        std::fs::create_dir_all(dir).map_err(werr(dir))?;
        for file in ["trajectory.csv", "map.csv", "paths.svg", "paths.png"] {
            std::fs::rename(staging.join(file), dir.join(file)).map_err(werr(&dir.join(file)))?;
        }
        Ok(())
    })();
    std::fs::remove_dir_all(&staging).ok();
    result
}

/// Writes `STEM.svg` and `STEM.png`: [`super::paths_figure`] and, with a truth, the position
/// error against the time beside it (the truth interpolated at each estimate's time).
fn plot(trace: &CsvTrace, stem: &Path) -> Result<(), ExperimentError> {
    let truth: Vec<Pose> = trace
        .truth
        .iter()
        .map(|r| Pose::new(r.x, r.y, r.theta))
        .collect();
    let estimate: Vec<Pose> = trace.trajectory.iter().map(|(_, p)| *p).collect();
    let mut fig = super::paths_figure(
        "dataset csv",
        [&truth, &trace.dead_reckoning, &estimate],
        &trace.true_landmarks,
        &trace.map,
    );
    if !trace.truth.is_empty() {
        let rows = trace
            .trajectory
            .iter()
            .zip(&trace.dead_reckoning)
            .map(|(&(t, est), &dr)| (t, interpolate(&trace.truth, t), dr, est));
        fig = fig.panel(super::error_chart("time (s)", rows));
    }
    fig.save(stem)?;
    Ok(())
}

/// Whether `association` needs the observations' ids.
pub fn needs_ids(association: Association) -> bool {
    association == Association::Known
}
