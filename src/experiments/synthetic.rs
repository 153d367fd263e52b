//! The report's synthetic scenario (report §5.1, `seed-implementation.md`): 30 steps of
//! world-frame pose increments past three landmarks, Gaussian motion noise, one-sided uniform
//! measurement noise, 100 particles.
//!
//! Timing, as in the report's hard-coded data: the pose at step `t` is the initial pose plus the
//! inputs `1..t−1`, and the measurement of step `t` is taken from that pose (of the nearest
//! landmark) at the steps 4–6, 10–12, 15–19 and 26–28.

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{Matrix2, Vector2, Vector3};
use rand::{rngs::StdRng, RngExt, SeedableRng};
use serde::Serialize;

use super::FilterRng;
use super::{error_chart, path_with_ends, pt, ExperimentError, FilterOptions};
use crate::fastslam::{
    pose_error, wrap_angle, Cloud, FastSlam, MotionModel, Observation, Pose, PoseIncrement,
    RangeBearing,
};
use crate::plot::{Color, Figure};

/// The report's three landmarks.
pub const LANDMARKS: [(f64, f64); 3] = [(5.0, 15.0), (-8.0, 58.0), (23.0, 58.0)];
/// Number of time steps.
pub const STEPS: usize = 30;
/// The report's figures: position MSE filtered / dead reckoning, orientation MSE filtered /
/// dead reckoning.
pub const REPORT: [f64; 4] = [0.3558, 0.4181, 1.9627, 2.7855];

/// The 29 inputs `(dx, dy, dθ)`, world frame.
pub fn inputs() -> Vec<Vector3<f64>> {
    let mut u = vec![Vector3::zeros(); 29];
    let set =
        |u: &mut Vec<Vector3<f64>>, range: std::ops::RangeInclusive<usize>, v: (f64, f64, f64)| {
            for i in range {
                u[i - 1] = Vector3::new(v.0, v.1, v.2);
            }
        };
    set(&mut u, 2..=6, (0.0, 5.0, 0.0));
    set(&mut u, 7..=11, (0.0, 8.0, 0.0));
    set(&mut u, 12..=12, (5.0, 0.0, 1.5 * PI));
    set(&mut u, 13..=14, (5.0, 0.0, 0.0));
    set(&mut u, 15..=16, (8.0, 0.0, 0.0));
    set(&mut u, 17..=17, (0.0, -8.0, 1.5 * PI));
    set(&mut u, 18..=20, (0.0, -8.0, 0.0));
    set(&mut u, 21..=21, (-8.0, 0.0, 1.5 * PI));
    set(&mut u, 22..=22, (-8.0, 0.0, 0.0));
    set(&mut u, 23..=23, (0.0, -8.0, 0.5 * PI));
    set(&mut u, 24..=24, (0.0, -5.0, 0.0));
    set(&mut u, 25..=25, (-5.0, 0.0, 0.0));
    set(&mut u, 26..=28, (0.0, -5.0, 0.0));
    set(&mut u, 29..=29, (-5.0, 0.0, 0.5 * PI));
    u
}

/// Whether step `t` (1-based) has a measurement.
pub fn has_measurement(t: usize) -> bool {
    matches!(t, 4..=6 | 10..=12 | 15..=19 | 26..=28)
}

/// The motion model: noise std 0.05 (x, y) and 0.5° (heading) per step.
pub fn motion() -> PoseIncrement {
    PoseIncrement {
        std: Vector3::new(0.05, 0.05, 0.5f64.to_radians()),
    }
}

/// The sensor: R = diag(0.5, 5·π/180), as in the report's code.
pub fn sensor() -> RangeBearing {
    RangeBearing::new(Matrix2::new(0.5, 0.0, 0.0, 5.0 * PI / 180.0))
}

/// The report's new-landmark likelihood.
pub const P0: f64 = 0.001;

/// The generator's measurement noise: uniform on `[0, 0.5]` in range and `[0, 5°]` in bearing.
pub const NOISE_SPAN: (f64, f64) = (0.5, 5.0 * PI / 180.0);

/// Which measurement model the filter is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensorNoise {
    /// The report's R = diag(0.5, 5·π/180), no bias correction (24× the range variance and
    /// ≈ 140× the bearing variance of the generator's noise).
    Report,
    /// Matched to the generator: R = the uniform noise's variances (span²/12) and its mean
    /// (span/2) subtracted from every measurement.
    Matched,
}

impl SensorNoise {
    /// `"report"` / `"matched"`.
    pub fn name(self) -> &'static str {
        match self {
            SensorNoise::Report => "report",
            SensorNoise::Matched => "matched",
        }
    }

    /// The filter's sensor model.
    pub fn sensor(self) -> RangeBearing {
        match self {
            SensorNoise::Report => sensor(),
            SensorNoise::Matched => {
                let (r, b) = NOISE_SPAN;
                RangeBearing::new(Matrix2::new(r * r / 12.0, 0.0, 0.0, b * b / 12.0))
            }
        }
    }

    /// The bias subtracted from each measurement `(range, bearing)`.
    pub fn bias(self) -> (f64, f64) {
        match self {
            SensorNoise::Report => (0.0, 0.0),
            SensorNoise::Matched => (0.5 * NOISE_SPAN.0, 0.5 * NOISE_SPAN.1),
        }
    }
}

/// One run's figures.
#[derive(Debug, Clone, Serialize)]
pub struct SyntheticRun {
    /// Seed of this run.
    pub seed: u64,
    /// Mean squared position error of the weighted-mean pose.
    pub position_mse_filtered: f64,
    /// Mean squared position error of dead reckoning.
    pub position_mse_dead_reckoning: f64,
    /// Mean squared heading error of the weighted-mean pose, degrees².
    pub orientation_mse_filtered: f64,
    /// Mean squared heading error of dead reckoning, degrees².
    pub orientation_mse_dead_reckoning: f64,
    /// Landmarks in the best particle's map at the end.
    pub landmarks_found: usize,
}

/// Means over the runs (the keys scripts read) and the runs themselves.
#[derive(Debug, Clone, Serialize)]
pub struct SyntheticReport {
    /// Mean over runs of [`SyntheticRun::position_mse_filtered`].
    pub position_mse_filtered: f64,
    /// Mean over runs of [`SyntheticRun::position_mse_dead_reckoning`].
    pub position_mse_dead_reckoning: f64,
    /// Mean over runs of [`SyntheticRun::orientation_mse_filtered`] (degrees²).
    pub orientation_mse_filtered: f64,
    /// Mean over runs of [`SyntheticRun::orientation_mse_dead_reckoning`] (degrees²).
    pub orientation_mse_dead_reckoning: f64,
    /// Mean landmark count.
    pub landmarks_found: f64,
    /// `position_mse_filtered / position_mse_dead_reckoning` (ratio of the means).
    pub position_mse_ratio: f64,
    /// `orientation_mse_filtered / orientation_mse_dead_reckoning` (ratio of the means).
    pub orientation_mse_ratio: f64,
    /// The filter's measurement model: "report" or "matched".
    pub sensor_noise: String,
    /// Runs in which exactly three landmarks were found.
    pub runs_with_three_landmarks: usize,
    /// Number of runs.
    pub runs: usize,
    /// Base seed (run `i` uses `seed + i`).
    pub seed: u64,
    /// Particles.
    pub particles: usize,
    /// The report's four figures in the same order.
    pub report: [f64; 4],
    /// Per-run figures.
    pub per_run: Vec<SyntheticRun>,
}

/// Everything one run produced, for plots.
#[derive(Debug, Clone)]
pub struct SyntheticTrace {
    /// The figures.
    pub run: SyntheticRun,
    /// True poses per step.
    pub truth: Vec<Pose>,
    /// Dead-reckoning poses per step.
    pub dead_reckoning: Vec<Pose>,
    /// Weighted-mean poses per step.
    pub filtered: Vec<Pose>,
    /// The best particle's landmarks (mean, covariance).
    pub map: Vec<(Vector2<f64>, Matrix2<f64>)>,
    /// Particle clouds per step.
    pub clouds: Vec<Cloud>,
}

/// Runs the scenario once with `seed` and the filter's measurement model `noise`.
pub fn run_once(
    opts: &FilterOptions,
    seed: u64,
    noise: SensorNoise,
) -> Result<SyntheticTrace, ExperimentError> {
    let mut sim = StdRng::seed_from_u64(seed);
    let mut frng = FilterRng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let model = motion();
    let start = Pose::new(0.0, 0.0, PI / 2.0);
    let mut config = opts.config(P0);
    config.keep_clouds = true;
    // The generator shows only the nearest landmark: no field of view says which are missed.
    config.confirm_after = 1;
    let mut slam = FastSlam::new(model, noise.sensor(), config, start)?;
    let bias = noise.bias();
    let lms: Vec<Vector2<f64>> = LANDMARKS.iter().map(|&(x, y)| Vector2::new(x, y)).collect();
    let u = inputs();
    let (mut truth, mut dr) = (start, start);
    let (mut t_path, mut dr_path, mut f_path) = (Vec::new(), Vec::new(), Vec::new());
    for t in 1..=STEPS {
        if t >= 2 {
            let ut = u[t - 2];
            truth = model.predict(&truth, &ut);
            let noisy = ut
                + Vector3::new(
                    0.05 * crate::fastslam::randn(&mut sim),
                    0.05 * crate::fastslam::randn(&mut sim),
                    0.5f64.to_radians() * crate::fastslam::randn(&mut sim),
                );
            dr = model.predict(&dr, &noisy);
            slam.predict(&noisy, &mut frng);
        }
        let mut obs = Vec::new();
        if has_measurement(t) {
            let (id, lm) = lms
                .iter()
                .enumerate()
                .min_by(|a, b| {
                    (a.1 - truth.xy())
                        .norm()
                        .total_cmp(&(b.1 - truth.xy()).norm())
                })
                .map(|(i, l)| (i, *l))
                .unwrap_or((0, lms[0]));
            let d = lm - truth.xy();
            let range = d.norm() + NOISE_SPAN.0 * sim.random::<f64>();
            let bearing =
                wrap_angle(d.y.atan2(d.x) - truth.theta + NOISE_SPAN.1 * sim.random::<f64>());
            obs.push(Observation::with_id(
                range - bias.0,
                wrap_angle(bearing - bias.1),
                id,
            ));
        }
        slam.update(&obs, &mut frng);
        t_path.push(truth);
        dr_path.push(dr);
        f_path.push(slam.mean_pose());
    }
    let mse = |est: &[Pose]| {
        let n = est.len() as f64;
        let pos = est
            .iter()
            .zip(&t_path)
            .map(|(e, t)| (e.xy() - t.xy()).norm_squared())
            .sum::<f64>()
            / n;
        let ori = est
            .iter()
            .zip(&t_path)
            .map(|(e, t)| pose_error(e, t).z.to_degrees().powi(2))
            .sum::<f64>()
            / n;
        (pos, ori)
    };
    let (pf, of) = mse(&f_path);
    let (pd, od) = mse(&dr_path);
    let map: Vec<_> = slam
        .merged_map(1)
        .into_iter()
        .map(|(_, l)| (l.mean, l.cov))
        .collect();
    Ok(SyntheticTrace {
        run: SyntheticRun {
            seed,
            position_mse_filtered: pf,
            position_mse_dead_reckoning: pd,
            orientation_mse_filtered: of,
            orientation_mse_dead_reckoning: od,
            landmarks_found: map.len(),
        },
        truth: t_path,
        dead_reckoning: dr_path,
        filtered: f_path,
        clouds: slam.clouds().to_vec(),
        map,
    })
}

/// Runs the scenario `runs` times (seeds `seed`, `seed + 1`, …); returns the report and the
/// first run's trace.
pub fn run(
    opts: &FilterOptions,
    runs: usize,
    noise: SensorNoise,
) -> Result<(SyntheticReport, SyntheticTrace), ExperimentError> {
    if runs == 0 || runs > 1_000_000 {
        return Err(ExperimentError::Invalid(format!(
            "--runs must be in 1..=10^6, got {runs}"
        )));
    }
    let mut per_run = Vec::with_capacity(runs);
    let mut first = None;
    for i in 0..runs {
        let trace = run_once(opts, opts.seed.wrapping_add(i as u64), noise)?;
        per_run.push(trace.run.clone());
        if first.is_none() {
            first = Some(trace);
        }
    }
    let n = runs as f64;
    let mean = |f: fn(&SyntheticRun) -> f64| per_run.iter().map(f).sum::<f64>() / n;
    let (pf, pd) = (
        mean(|r| r.position_mse_filtered),
        mean(|r| r.position_mse_dead_reckoning),
    );
    let (of, od) = (
        mean(|r| r.orientation_mse_filtered),
        mean(|r| r.orientation_mse_dead_reckoning),
    );
    let report = SyntheticReport {
        position_mse_filtered: pf,
        position_mse_dead_reckoning: pd,
        orientation_mse_filtered: of,
        orientation_mse_dead_reckoning: od,
        landmarks_found: mean(|r| r.landmarks_found as f64),
        position_mse_ratio: pf / pd,
        orientation_mse_ratio: of / od,
        sensor_noise: noise.name().into(),
        runs_with_three_landmarks: per_run.iter().filter(|r| r.landmarks_found == 3).count(),
        runs,
        seed: opts.seed,
        particles: opts.particles,
        report: REPORT,
        per_run,
    };
    let trace = first.ok_or_else(|| ExperimentError::Invalid("no run".into()))?;
    Ok((report, trace))
}

/// Writes `paths` (truth, dead reckoning, filter with start and end poses, landmarks with 2σ
/// ellipses, the position error against the step beside) and `particles` (every step's particle
/// cloud coloured by the step, the same error beside) into `dir`, each as SVG and PNG.
pub fn plot(trace: &SyntheticTrace, dir: &Path) -> Result<(), ExperimentError> {
    let truth_lm: Vec<_> = LANDMARKS.to_vec();
    let mut fig = Figure::new("synthetic: truth, dead reckoning and the FastSLAM estimate")
        .axes("x (m)", "y (m)");
    for (label, path, color) in [
        ("truth", &trace.truth, Color::BLACK),
        ("dead reckoning", &trace.dead_reckoning, Color::ORANGE),
        ("FastSLAM mean", &trace.filtered, Color::BLUE),
    ] {
        fig = path_with_ends(fig, label, path, color);
    }
    fig = fig
        .points("true landmarks", &truth_lm, Color::BLACK, 4)
        .points(
            "estimated landmarks",
            &trace.map.iter().map(|(m, _)| pt(m)).collect::<Vec<_>>(),
            Color::RED,
            3,
        );
    for (m, c) in &trace.map {
        fig = fig.labelled_ellipse("2σ ellipse", pt(m), c, 2.0, Color::RED);
    }
    let rows = trace
        .truth
        .iter()
        .zip(&trace.dead_reckoning)
        .zip(&trace.filtered)
        .enumerate()
        .map(|(k, ((t, d), f))| (k as f64, Some(*t), *d, *f));
    let errors = error_chart("step", rows);
    fig = fig.panel(errors.clone());
    fig.save(dir.join("paths"))?;
    let last = trace.clouds.len().saturating_sub(1).max(1) as f64;
    let cloud: Vec<_> = trace
        .clouds
        .iter()
        .enumerate()
        .flat_map(|(k, c)| {
            let colour = Color::ramp(k as f64 / last);
            c.poses.iter().map(move |p| ((p.x, p.y), colour))
        })
        .collect();
    let xy: Vec<_> = trace.truth.iter().map(|q| (q.x, q.y)).collect();
    Figure::new("synthetic: the particles at every step")
        .axes("x (m)", "y (m)")
        .cloud("particles, by step (pale: first, dark: last)", &cloud, 1)
        .path("truth", &xy, Color::BLACK)
        .points("true landmarks", &truth_lm, Color::BLACK, 4)
        .panel(errors)
        .save(dir.join("particles"))?;
    Ok(())
}
