//! The filter loop and the scoring shared by the simulated scenarios (PythonRobotics, Bailey's
//! webmap, the indoor run): pose RMSE and position NEES over the scans, and the map against the
//! true landmarks (RMSE, landmark NEES, landmarks found, false landmarks).

use std::time::{Duration, Instant};

use nalgebra::Vector2;
use rand::Rng;

use super::metrics::{landmark_rmse, match_landmarks, mean_or_nan, nees2, rmse};
use super::FilterRng;
use super::{algorithm_name, association_name, FilterOptions, SimReport, SimTrace};
use crate::fastslam::{randn, wrap_angle, Association, FastSlam, MotionModel, Observation, Pose};

/// What the filter loop reads of one simulated step.
#[derive(Debug, Clone, Copy)]
pub struct Step<'a, C> {
    /// The noisy control.
    pub control: &'a C,
    /// The scan, when this step has one (possibly empty: a scan that saw nothing).
    pub observations: Option<&'a [Observation]>,
    /// The true pose after the step.
    pub truth: Pose,
    /// Dead reckoning after the step.
    pub dead_reckoning: Pose,
    /// A heading handed to the particles after the prediction (Bailey's
    /// `SWITCH_HEADING_KNOWN`), if any.
    pub heading: Option<f64>,
}

/// One simulated step as the simulators record it.
#[derive(Debug, Clone)]
pub struct SimStep<C> {
    /// The noisy control given to the filter.
    pub control: C,
    /// The scan with the landmarks' ids, when this step has one.
    pub observations: Option<Vec<Observation>>,
    /// True pose after the step.
    pub truth: Pose,
    /// Dead reckoning after the step.
    pub dead_reckoning: Pose,
}

impl<C> SimStep<C> {
    /// The filter loop's view of it, with the heading handed to the particles, if any.
    pub fn view(&self, heading: Option<f64>) -> Step<'_, C> {
        Step {
            control: &self.control,
            observations: self.observations.as_deref(),
            truth: self.truth,
            dead_reckoning: self.dead_reckoning,
            heading,
        }
    }
}

/// The simulated scan from `truth`: every landmark for which `visible(range, bearing)` holds,
/// with Gaussian noise of standard deviations `sigma_range`, `sigma_bearing` and its id.
pub fn observe<R: Rng + ?Sized>(
    truth: &Pose,
    landmarks: &[Vector2<f64>],
    visible: impl Fn(f64, f64) -> bool,
    (sigma_range, sigma_bearing): (f64, f64),
    rng: &mut R,
) -> Vec<Observation> {
    landmarks
        .iter()
        .enumerate()
        .filter_map(|(id, lm)| {
            let d = lm - truth.xy();
            let b = wrap_angle(d.y.atan2(d.x) - truth.theta);
            visible(d.norm(), b).then(|| {
                Observation::with_id(
                    d.norm() + sigma_range * randn(rng),
                    wrap_angle(b + sigma_bearing * randn(rng)),
                    id,
                )
            })
        })
        .collect()
}

/// The scenario's name and true landmarks.
#[derive(Debug, Clone)]
pub struct Truth {
    /// Scenario name for the report.
    pub scenario: String,
    /// True landmarks.
    pub landmarks: Vec<Vector2<f64>>,
    /// Waypoints (for the plot), if any.
    pub waypoints: Vec<Vector2<f64>>,
}

impl Truth {
    /// Half the smallest distance between two true landmarks: an estimate within it of a true
    /// landmark is nearer to it than to any other, so it can only be that one (∞ for fewer than
    /// two landmarks).
    pub fn match_radius(&self) -> f64 {
        let mut min = f64::INFINITY;
        for (i, a) in self.landmarks.iter().enumerate() {
            for b in &self.landmarks[i + 1..] {
                min = min.min((a - b).norm());
            }
        }
        0.5 * min
    }
}

/// The map's scores against the truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapScore {
    /// RMSE of the estimates (by id for known association, else against the nearest true one).
    pub rmse: f64,
    /// Mean landmark NEES (2 dof) of the matched landmarks, each the particles' mixture.
    pub nees: f64,
    /// True landmarks matched one to one within [`Truth::match_radius`].
    pub found: usize,
    /// Estimates matched to no true landmark (duplicates, spurious or far-off ones).
    pub false_landmarks: usize,
}

/// Scores the best particle's confirmed landmarks `map` against `truth`.
pub fn score_map<M: MotionModel>(
    slam: &FastSlam<M>,
    map: &[(usize, Vector2<f64>)],
    truth: &Truth,
    by_id: bool,
) -> MapScore {
    let means: Vec<Vector2<f64>> = map.iter().map(|(_, m)| *m).collect();
    let pairs = match_landmarks(&means, &truth.landmarks, truth.match_radius());
    let nees: Vec<f64> = pairs
        .iter()
        .filter_map(|&(e, t)| {
            let id = by_id.then_some(map[e].0);
            let (m, c) = slam.landmark_estimate(&means[e], id)?;
            nees2(&(m - truth.landmarks[t]), &c)
        })
        .collect();
    MapScore {
        rmse: landmark_rmse(map, &truth.landmarks, by_id),
        nees: mean_or_nan(&nees),
        found: pairs.len(),
        false_landmarks: means.len() - pairs.len(),
    }
}

/// Runs `slam` over `steps` and scores it.
pub fn run<M: MotionModel>(
    mut slam: FastSlam<M>,
    steps: &[Step<'_, M::Control>],
    truth: Truth,
    opts: &FilterOptions,
    rng: &mut FilterRng,
) -> SimTrace {
    let mut filter_time = Duration::ZERO;
    let mut est = Vec::with_capacity(steps.len());
    let mut nees = Vec::new();
    let mut observations = 0;
    for s in steps {
        let t = Instant::now();
        slam.predict(s.control, rng);
        if let Some(h) = s.heading {
            slam.override_heading(h);
        }
        if let Some(obs) = s.observations {
            slam.update(obs, rng);
        }
        filter_time += t.elapsed();
        let m = slam.mean_pose();
        if let Some(obs) = s.observations {
            observations += obs.len();
            let p = slam.pose_covariance().fixed_view::<2, 2>(0, 0).into_owned();
            nees.extend(nees2(&(m.xy() - s.truth.xy()), &p));
        }
        est.push(m);
    }
    let by_id = opts.association == Association::Known;
    let confirmed = slam.merged_map(slam.config().confirm_after);
    let map: Vec<(usize, Vector2<f64>)> = confirmed.iter().map(|(id, l)| (*id, l.mean)).collect();
    let score = score_map(&slam, &map, &truth, by_id);
    let report = SimReport {
        scenario: truth.scenario.clone(),
        pose_rmse_m: rmse(est.iter().zip(steps).map(|(e, s)| (e.xy(), s.truth.xy()))),
        landmark_rmse_m: score.rmse,
        nees_mean: mean_or_nan(&nees),
        landmark_nees_mean: score.nees,
        wall_time_s: filter_time.as_secs_f64(),
        dead_reckoning_rmse_m: rmse(steps.iter().map(|s| (s.dead_reckoning.xy(), s.truth.xy()))),
        landmarks: map.len(),
        landmarks_found: score.found,
        false_landmarks: score.false_landmarks,
        tentative_landmarks: slam.best_map().len() - map.len(),
        true_landmarks: truth.landmarks.len(),
        steps: steps.len(),
        observations,
        resamples: slam.counters().1,
        seed: opts.seed,
        particles: opts.particles,
        algorithm: algorithm_name(opts.algorithm).into(),
        association: association_name(opts.association).into(),
    };
    SimTrace {
        report,
        truth: steps.iter().map(|s| s.truth).collect(),
        dead_reckoning: steps.iter().map(|s| s.dead_reckoning).collect(),
        estimate: est,
        map: confirmed,
        true_landmarks: truth.landmarks,
        waypoints: truth.waypoints,
    }
}
