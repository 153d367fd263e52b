//! The Victoria Park data set (ACFR; pre-extracted tree detections): Ackermann odometry with the
//! laser offset, tree detections as range-bearing observations, GPS fixes as ground truth.
//!
//! GPS and the filter's frame differ by an unknown rigid transform (the filter starts at the
//! origin with heading 0), so the accuracy figure is taken after a least-squares rigid fit of the
//! estimated positions at the GPS times onto the GPS fixes.

use std::path::Path;
use std::time::{Duration, Instant};

use nalgebra::Vector2;
use rand::SeedableRng;
use serde::Serialize;

use super::metrics::{fit_rigid, fit_rigid_with_offset, mean_or_nan, nees2, Rigid2};
use super::FilterRng;
use super::{
    algorithm_name, association_name, parse_rows, pt, read_text, Column, ExperimentError,
    FilterOptions,
};
use crate::fastslam::{
    merge_by_time, p0_from_gate, Ackermann, Association, Event, FastSlam, Observation,
    PerceptualRange, Pose, RangeBearing, SteerControl, SteerNoise, ZeroOrderHold,
};
use crate::plot::{Color, Figure, LineChart, Marker};

/// Latest time stamp accepted in the data files, s (the recording lasts about 26 minutes).
pub const MAX_TIME_S: f64 = 1e6;
/// Fastest vehicle speed accepted in `inputs.dat`, m/s.
pub const MAX_SPEED_M_S: f64 = 50.0;
/// Largest range or GPS coordinate accepted, m.
pub const MAX_RANGE_M: f64 = 1e5;

/// The recorded data.
#[derive(Debug, Clone)]
pub struct Data {
    /// `(time, speed, steering)`.
    pub inputs: Vec<[f64; 3]>,
    /// `(time, range, bearing in the laser frame 0..π)`.
    pub detections: Vec<[f64; 3]>,
    /// `(time, x, y)`.
    pub gps: Vec<[f64; 3]>,
}

impl Data {
    /// Reads `inputs.dat`, `measurements.dat` and `gps.dat` from `dir`.
    pub fn load(dir: &Path) -> Result<Self, ExperimentError> {
        let read = |name: &str, cols: &[Column]| -> Result<Vec<[f64; 3]>, ExperimentError> {
            let p = dir.join(name);
            let rows = parse_rows(&p, &read_text(&p)?, cols)?;
            Ok(rows.into_iter().map(|r| [r[0], r[1], r[2]]).collect())
        };
        let col = |name, min, max| Column { name, min, max };
        let time = col("time s", 0.0, MAX_TIME_S);
        let pi = std::f64::consts::PI;
        let data = Self {
            inputs: read(
                "inputs.dat",
                &[
                    time,
                    col("speed m/s", -MAX_SPEED_M_S, MAX_SPEED_M_S),
                    col("steering rad", -pi, pi),
                ],
            )?,
            detections: read(
                "measurements.dat",
                &[
                    time,
                    col("range m", 0.0, MAX_RANGE_M),
                    col("bearing rad", 0.0, pi),
                    col("diameter m", 0.0, MAX_RANGE_M),
                ],
            )?,
            gps: read(
                "gps.dat",
                &[
                    time,
                    col("x m", -MAX_RANGE_M, MAX_RANGE_M),
                    col("y m", -MAX_RANGE_M, MAX_RANGE_M),
                ],
            )?,
        };
        if data.inputs.is_empty() {
            return Err(ExperimentError::Invalid(format!(
                "{}: no inputs",
                dir.display()
            )));
        }
        Ok(data)
    }
}

/// Tuning of the Victoria Park run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VpParams {
    /// Speed noise density, m/s·√s.
    pub sigma_v: f64,
    /// Steering noise density, rad·√s.
    pub sigma_steer: f64,
    /// Range noise std, m.
    pub sigma_range: f64,
    /// Bearing noise std, rad.
    pub sigma_bearing: f64,
    /// Detections outside `[min_range, max_range]` are dropped, m.
    pub min_range: f64,
    /// See `min_range`.
    pub max_range: f64,
    /// New-landmark gate: `p0` is the likelihood of a match at this squared Mahalanobis distance.
    pub new_landmark_d2: f64,
    /// Use negative evidence (existence counters) inside the laser's range and 180° view.
    pub negative_evidence: bool,
    /// Stop after this many seconds of the recording (`None`: all of it).
    pub max_time: Option<f64>,
}

impl Default for VpParams {
    /// RFS-SLAM's odometry noise (variances 0.2 m²/s² and 0.025 rad² per prediction of 0.05 s,
    /// so densities √(0.2·0.05) = 0.1 m/s·√s and √(0.025·0.05) rad·√s) and range limits (5..70 m), with the
    /// measurement noise inflated to 0.5 m and 0.03 rad: with RFS-SLAM's own 0.025 m² and
    /// 0.000025 rad² the particles degenerate (resampling at every scan) and the run diverges.
    fn default() -> Self {
        Self {
            sigma_v: (0.2f64 * 0.05).sqrt(),
            sigma_steer: (0.025f64 * 0.05).sqrt(),
            sigma_range: 0.5,
            sigma_bearing: 0.03,
            min_range: 5.0,
            max_range: 70.0,
            new_landmark_d2: 16.0,
            negative_evidence: false,
            max_time: None,
        }
    }
}

/// The figures of a run (keys relied on by scripts: `rmse_gps_m`, `landmarks`, `wall_time_s`,
/// `real_time_factor`).
#[derive(Debug, Clone, Serialize)]
pub struct VpReport {
    /// RMSE of the estimated positions at the GPS times against the GPS fixes, after the rigid fit, m.
    pub rmse_gps_m: f64,
    /// The same RMSE when the fit also estimates a constant offset of the GPS antenna from the
    /// laser in the vehicle frame (the antenna's mounting point is not published), m.
    pub rmse_gps_antenna_fit_m: f64,
    /// That offset `(forward, left)`, m.
    pub antenna_offset_m: [f64; 2],
    /// Mean position NEES (2 dof) of the estimate against the GPS fixes after the rigid fit, the
    /// pose covariance rotated with it (GPS's own error, ~0.5 m, not added).
    pub nees_mean: f64,
    /// Landmark NEES: `null`, the data set has no landmark ground truth.
    pub landmark_nees_mean: Option<f64>,
    /// Confirmed landmarks in the best particle's map.
    pub landmarks: usize,
    /// Tentative landmarks left in the best particle's map (not counted above).
    pub tentative_landmarks: usize,
    /// Wall time of the filter's predict and update calls alone (scoring excluded), s.
    pub wall_time_s: f64,
    /// Recording duration divided by wall time.
    pub real_time_factor: f64,
    /// Recording duration processed, s.
    pub duration_s: f64,
    /// GPS fixes compared.
    pub gps_fixes: usize,
    /// Observations processed.
    pub observations: usize,
    /// Scans processed.
    pub scans: usize,
    /// Resampling count.
    pub resamples: usize,
    /// Landmarks of the best map observed at least twice.
    pub landmarks_confirmed: usize,
    /// Particles.
    pub particles: usize,
    /// "fastslam1" or "fastslam2".
    pub algorithm: String,
    /// The `--association` value ("ml", "sampled" or "ml-greedy": the data carry no ids).
    pub association: String,
    /// Seed.
    pub seed: u64,
}

/// A run's report and what the plot needs (already in the GPS frame).
#[derive(Debug, Clone)]
pub struct VpTrace {
    /// The figures.
    pub report: VpReport,
    /// Estimated path (one point per scan), aligned.
    pub path: Vec<Vector2<f64>>,
    /// GPS fixes used.
    pub gps: Vec<Vector2<f64>>,
    /// `(s since the start, m)`: the aligned estimate's distance from each GPS fix.
    pub gps_error: Vec<(f64, f64)>,
    /// The best map, aligned.
    pub map: Vec<Vector2<f64>>,
}

/// A measurement of the recording: a GPS fix (scored, not used by the filter) or a scan.
enum VpEvent {
    Gps(Vector2<f64>),
    Scan(Vec<Observation>),
}

/// The detections grouped by scan time, those outside the range limits dropped, bearings turned
/// from the laser's 0..π into the vehicle frame.
fn scans<'a>(
    data: &'a Data,
    params: &'a VpParams,
) -> impl Iterator<Item = (f64, Vec<Observation>)> + 'a {
    data.detections
        .chunk_by(|a, b| a[0] == b[0])
        .map(move |scan| {
            let obs = scan
                .iter()
                .filter(|[_, r, _]| *r >= params.min_range && *r <= params.max_range)
                .map(|[_, r, b]| Observation::new(*r, b - std::f64::consts::FRAC_PI_2))
                .collect();
            (scan[0][0], obs)
        })
}

/// Refuses known association: the detections carry no landmark ids.
pub fn check_association(association: Association) -> Result<(), ExperimentError> {
    if association == Association::Known {
        return Err(ExperimentError::Invalid(
            "Victoria Park's detections carry no landmark ids: use --association ml, sampled or \
             ml-greedy"
                .into(),
        ));
    }
    Ok(())
}

/// Runs the filter over the recording.
pub fn run(
    data: &Data,
    opts: &FilterOptions,
    params: &VpParams,
) -> Result<VpTrace, ExperimentError> {
    check_association(opts.association)?;
    let motion = Ackermann::victoria_park(SteerNoise::new(params.sigma_v, params.sigma_steer));
    let sensor = RangeBearing::from_std(params.sigma_range, params.sigma_bearing)
        .with_field_of_view(PerceptualRange {
            min_range: params.min_range,
            max_range: params.max_range,
            half_fov: std::f64::consts::FRAC_PI_2,
        });
    let mut config = opts.config(p0_from_gate(&sensor.r, params.new_landmark_d2));
    config.negative_evidence = params.negative_evidence;
    let mut slam = FastSlam::new(motion, sensor, config, Pose::ORIGIN)?;
    let mut rng = FilterRng::seed_from_u64(opts.seed);
    let t0 = data.inputs[0][0];
    let t_end = params.max_time.map_or(f64::INFINITY, |m| t0 + m);
    let controls = data.inputs.iter().map(|&[t, v, steer]| {
        let u = SteerControl { v, steer, dt: 0.0 };
        (t, u)
    });
    let mut measurements: Vec<(f64, VpEvent)> = data
        .gps
        .iter()
        .map(|&[t, x, y]| (t, VpEvent::Gps(Vector2::new(x, y))))
        .collect();
    measurements.extend(scans(data, params).map(|(t, obs)| (t, VpEvent::Scan(obs))));
    measurements.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The car stands still until the first input; a gap in the recording is bridged by at most
    // 10 s of motion, in predictions of at most 0.05 s.
    let still = SteerControl {
        v: 0.0,
        steer: 0.0,
        dt: 0.0,
    };
    let mut hold = ZeroOrderHold::new(t0, still, 0.05, 10.0);
    let (mut est_at_gps, mut gps_used, mut path) = (Vec::new(), Vec::new(), Vec::new());
    let (mut cov_at_gps, mut gps_times) = (Vec::new(), Vec::new());
    let (mut observations, mut scans) = (0usize, 0usize);
    // Only the filter's predict and update calls are timed; the scoring's mean poses and
    // covariances are not.
    let mut filter_time = Duration::ZERO;
    for (t, event) in merge_by_time(controls, measurements) {
        if t > t_end {
            break;
        }
        match event {
            Event::Measurement(VpEvent::Gps(fix)) => {
                est_at_gps.push(slam.mean_pose());
                cov_at_gps.push(slam.pose_covariance().fixed_view::<2, 2>(0, 0).into_owned());
                gps_used.push(fix);
                gps_times.push(t - t0);
            }
            Event::Control(u) => {
                let clock = Instant::now();
                hold.advance_to(t, |u| slam.predict(u, &mut rng));
                hold.set(u);
                filter_time += clock.elapsed();
            }
            Event::Measurement(VpEvent::Scan(obs)) => {
                let clock = Instant::now();
                hold.advance_to(t, |u| slam.predict(u, &mut rng));
                slam.update(&obs, &mut rng);
                filter_time += clock.elapsed();
                observations += obs.len();
                scans += 1;
                path.push(slam.mean_pose().xy());
            }
        }
    }
    let wall = filter_time.as_secs_f64();
    let est_xy: Vec<Vector2<f64>> = est_at_gps.iter().map(|p| p.xy()).collect();
    let fit: Rigid2 = fit_rigid(&est_xy, &gps_used);
    let aligned: Vec<_> = est_xy.iter().map(|p| fit.apply(p)).collect();
    let rmse = super::metrics::rmse(aligned.iter().copied().zip(gps_used.iter().copied()));
    let gps_error = gps_times
        .iter()
        .zip(aligned.iter().zip(&gps_used))
        .map(|(&t, (a, g))| (t, (a - g).norm()))
        .collect();
    let (s, c) = fit.theta.sin_cos();
    let rot = nalgebra::Matrix2::new(c, -s, s, c);
    let nees: Vec<f64> = aligned
        .iter()
        .zip(&gps_used)
        .zip(&cov_at_gps)
        .filter_map(|((a, g), p)| nees2(&(a - g), &(rot * p * rot.transpose())))
        .collect();
    let (fit_o, offset) = fit_rigid_with_offset(&est_at_gps, &gps_used);
    let rmse_offset = super::metrics::rmse(est_at_gps.iter().zip(&gps_used).map(|(p, g)| {
        let (s, c) = p.theta.sin_cos();
        (
            fit_o.apply(
                &(p.xy() + Vector2::new(c * offset.x - s * offset.y, s * offset.x + c * offset.y)),
            ),
            *g,
        )
    }));
    let duration = (hold.time() - t0).max(0.0);
    let best = slam.merged_map(slam.config().confirm_after);
    let report = VpReport {
        nees_mean: mean_or_nan(&nees),
        landmark_nees_mean: None,
        tentative_landmarks: slam.best_map().len() - best.len(),
        rmse_gps_m: rmse,
        rmse_gps_antenna_fit_m: rmse_offset,
        antenna_offset_m: [offset.x, offset.y],
        landmarks: best.len(),
        wall_time_s: wall,
        real_time_factor: if wall > 0.0 {
            duration / wall
        } else {
            f64::INFINITY
        },
        duration_s: duration,
        gps_fixes: gps_used.len(),
        observations,
        scans,
        resamples: slam.counters().1,
        landmarks_confirmed: best.iter().filter(|(_, l)| l.observed >= 2).count(),
        particles: opts.particles,
        algorithm: algorithm_name(opts.algorithm).into(),
        association: association_name(opts.association).into(),
        seed: opts.seed,
    };
    Ok(VpTrace {
        report,
        path: path.iter().map(|p| fit.apply(p)).collect(),
        gps: gps_used,
        gps_error,
        map: best.iter().map(|(_, l)| fit.apply(&l.mean)).collect(),
    })
}

/// Writes `map.svg` and `map.png`: the aligned path with its start and end (heading along the
/// path), the GPS fixes and the map, axes in m; beside it the estimate's distance from each GPS
/// fix against the time (the recording has no dead reckoning to draw beside it).
pub fn plot(trace: &VpTrace, dir: &Path) -> Result<(), ExperimentError> {
    let path: Vec<_> = trace.path.iter().map(pt).collect();
    let heading = |a: &Vector2<f64>, b: &Vector2<f64>| (b.y - a.y).atan2(b.x - a.x);
    let mut fig = Figure::new("Victoria Park: the FastSLAM path, GPS and the trees")
        .axes("x (m)", "y (m)")
        .path("FastSLAM mean", &path, Color::BLUE);
    if let ([a, b, ..], [.., c, d]) = (trace.path.as_slice(), trace.path.as_slice()) {
        fig = fig
            .pose(
                "FastSLAM mean: start",
                (a.x, a.y, heading(a, b)),
                Color::BLUE,
                Marker::Start,
            )
            .pose(
                "FastSLAM mean: end",
                (d.x, d.y, heading(c, d)),
                Color::BLUE,
                Marker::End,
            );
    }
    fig.points(
        "GPS",
        &trace.gps.iter().map(pt).collect::<Vec<_>>(),
        Color::GREEN,
        1,
    )
    .points(
        "trees",
        &trace.map.iter().map(pt).collect::<Vec<_>>(),
        Color::RED,
        2,
    )
    .panel(
        LineChart::new("distance from GPS", "time (s)", "error (m)").series(
            "FastSLAM mean",
            &trace.gps_error,
            Color::BLUE,
        ),
    )
    .save(dir.join("map"))?;
    Ok(())
}
