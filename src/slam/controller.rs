//! The controller: drives the robot through a plan and runs FastSLAM on what it senses.
//!
//! Per step: the encoders are read (H) once at the start and after every move (they are never
//! reset, so the ground truth can be matched to steps by encoder counts; a target near the
//! counters' ±2²³ limit resets them with G,0,0 first), the move is commanded as an absolute C
//! target with the report's profile (J,40,96,40,96, set once), K is polled until both wheels are
//! on target, N is read after every poll, the readings are averaged and converted by the sensor
//! model, and a FastSLAM step runs with the wheel travel the **encoders** measured (so a slipping
//! or blocked robot is handled), not the plan's. Each poll is bounded by the client's timeouts,
//! each move by time: [`super::timing::move_time_bound`] (from the move's length and the J profile, with a
//! margin) unless [`ControllerConfig::step_timeout`] fixes it; K and N are polled at a steady
//! rate, at most one poll every [`ControllerConfig::poll_interval`], whatever the link speed.
//!
//! With the grid mapper ([`MapperConfig::Grid`]) the step's reading is the mean of the N taken
//! once the move ended and [`GridSettings::rest_samples`] more at rest, and the filter weighs
//! and maps all eight sensors with it. An exploration plan ([`Plan::explore`]) decides each move
//! from that reading and the pose estimate.
//!
//! Whatever happens (the plan completes, the interrupt flag is raised, an error), the robot is
//! sent D,0,0 and the run so far is returned, so the caller can save the map.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use khepera_protocol::{Profile, RobotUnits, WheelProfile};
use rand::rngs::StdRng;
use rand::SeedableRng;
use thiserror::Error;

use crate::client::{Client, ClientError, Transport};

use super::link::read_encoders;
use super::moves::{execute_move, rest_readings};
use super::timing::DEFAULT_POLL_INTERVAL;
use crate::fastslam::grid::OccupancyGrid;
use crate::fastslam::{
    Algorithm, Association, Config, DiffDrive, FastSlam, Observation, PerceptualRange, Pose,
    RangeBearing, ResampleMode, WheelTravel,
};

use super::explore::Explorer;
use super::mapper::{grid_filter, GridSettings, Mapper, MapperConfig};
use super::motion::SlipDrive;
use super::output::{MapFile, MapLandmark, ParticleRow, PoseOut, TrajectoryRow, MAP_FORMAT};
use super::plan::{Plan, Step, StepKind};
use super::sensor::{AveragedReading, Measurement, SensorModel};

/// The counters' safe range for C targets (the protocol allows ±(2²³ − 2)).
const TARGET_LIMIT: i64 = (1 << 23) - 2;

/// Everything the controller is tuned by.
#[derive(Debug, Clone)]
pub struct ControllerConfig {
    /// Number of particles (the report: 50).
    pub particles: usize,
    /// When to resample.
    pub resample: ResampleMode,
    /// Seed of the filter's RNG.
    pub seed: u64,
    /// The position-mode profile (the report: J,40,96,40,96).
    pub profile: WheelProfile,
    /// Longest a single move may take, wall clock (`None`: [`super::timing::move_time_bound`] of
    /// each move).
    pub step_timeout: Option<Duration>,
    /// Shortest time between two K/N polls (the IR readings refresh every 20 ms, so faster
    /// polls only repeat them). `ZERO` polls back to back: for the emulator's link clock, where
    /// time passes only with the exchanges.
    pub poll_interval: Duration,
    /// The robot's units (pulse size, wheel base).
    pub units: RobotUnits,
    /// Wheel-travel noise proportional to the travel (std per mm).
    pub noise_per_mm: f64,
    /// Wheel-travel noise floor per step, mm.
    pub noise_floor_mm: f64,
    /// New-landmark likelihood `p0` (the report: 0.001).
    pub new_landmark_likelihood: f64,
    /// Probability per step that the robot was blocked (see [`SlipDrive`]).
    pub slip: f64,
    /// FastSLAM 1.0 or 2.0.
    pub algorithm: Algorithm,
    /// Negative evidence: a landmark in front of the robot (30..55 mm, ±80°) that a step does not
    /// observe loses one existence count and is removed below zero (the report's pseudo-code has
    /// it, its code does not).
    pub negative_evidence: bool,
    /// The filter's measurement noise `(range mm, bearing rad)` standard deviations instead of
    /// the sensor model's nominal covariance (the report's, for the weighted and lookup models).
    pub measurement_std: Option<(f64, f64)>,
    /// Give the filter each likelihood-model measurement's own covariance, floored by the
    /// filter's `R` ([`Measurement::covariance_at_least`]), instead of `R` itself; the report's
    /// models always use `R`. Off by default: measured over 10 seeds it gave better maps but a
    /// slightly worse pose on fig15 with drift (see readme-slam.md).
    pub observation_covariance: bool,
    /// Data association (the measurements carry no ids): the report's greedy maximum likelihood
    /// by default; [`Association::MaximumLikelihood`] for the joint one with tentative landmarks
    /// (measured in docs/results.md).
    pub association: Association,
    /// Landmark or grid FastSLAM.
    pub mapper: MapperConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig {
            particles: 50,
            resample: ResampleMode::EffectiveBelow(0.5),
            seed: 1,
            profile: WheelProfile {
                max_speed: 40,
                acceleration: 96,
            },
            step_timeout: None,
            poll_interval: DEFAULT_POLL_INTERVAL,
            units: RobotUnits::KHEPERA_II,
            noise_per_mm: 0.03,
            noise_floor_mm: 0.05,
            new_landmark_likelihood: 1e-3,
            slip: 0.1,
            algorithm: Algorithm::FastSlam1,
            negative_evidence: false,
            measurement_std: None,
            observation_covariance: false,
            association: Association::GreedyMaximumLikelihood,
            mapper: MapperConfig::Landmarks,
        }
    }
}

/// Why a run stopped early.
#[derive(Debug, Error)]
pub enum ControllerError {
    /// The robot or the link failed.
    #[error("step {step}: {source}")]
    Robot {
        /// The step (1-based; 0 = setting up).
        step: usize,
        /// The client's error.
        #[source]
        source: ClientError,
    },
    /// A move did not finish in time.
    #[error("step {step}: the move did not reach its target within {timeout:.1?} ({polls} polls; blocked robot?)")]
    StepTimeout {
        /// The step.
        step: usize,
        /// The wall-clock bound.
        timeout: Duration,
        /// Polls made.
        polls: usize,
    },
    /// The filter refused its configuration.
    #[error("filter: {0}")]
    Filter(String),
    /// The interrupt flag was raised (Ctrl-C).
    #[error("interrupted at step {0}")]
    Interrupted(usize),
}

/// What a run produced (complete or not).
#[derive(Debug)]
pub struct RunRecord {
    /// One row per step (row 0 = the start).
    pub trajectory: Vec<TrajectoryRow>,
    /// Every particle after every step.
    pub particles: Vec<ParticleRow>,
    /// The measurement of each step (index = step − 1).
    pub measurements: Vec<Option<Measurement>>,
    /// The final map and settings.
    pub map: MapFile,
    /// All particles' landmarks at the end `(x, y)`, for plots.
    pub all_landmarks: Vec<(f64, f64)>,
    /// The grid mapper's most likely map (the best particle's grid) at the end.
    pub grid: Option<OccupancyGrid>,
    /// The most bytes the grid particles' cells took at any step (0 for landmarks).
    pub map_bytes_peak: usize,
    /// How it ended (`None` = completed).
    pub error: Option<ControllerError>,
    /// The stop (D,0,0) at the end: `Ok` or the error it got.
    pub stop: Result<(), String>,
}

/// The resampling mode's name as on the command line.
pub fn resample_name(mode: ResampleMode) -> String {
    match mode {
        ResampleMode::Always => "always".into(),
        ResampleMode::Never => "never".into(),
        ResampleMode::EffectiveBelow(f) => format!("auto (effective sample size below {f} N)"),
    }
}

/// What one step did, for its trajectory row.
struct StepData<'a> {
    step: usize,
    kind: &'a str,
    cmd: (f64, f64),
    enc: (i64, i64),
    samples: usize,
    measurement: Option<&'a Measurement>,
    ess: f64,
    resampled: bool,
}

struct Run<'a> {
    cfg: &'a ControllerConfig,
    plan: &'a Plan,
    model: &'a SensorModel,
    mapper: Mapper,
    rng: StdRng,
    record_rows: Vec<TrajectoryRow>,
    particles: Vec<ParticleRow>,
    measurements: Vec<Option<Measurement>>,
    resamples: usize,
    measured: usize,
    map_bytes_peak: usize,
}

impl Run<'_> {
    /// What an observer sees after `step` (its row is the last one recorded).
    fn view(&self, step: usize, steps: usize) -> Option<StepView<'_>> {
        self.record_rows.last().map(|row| StepView {
            step,
            steps,
            row,
            mapper: &self.mapper,
        })
    }

    fn snapshot(&mut self, d: StepData<'_>) {
        let step = d.step;
        let mean = self.mapper.mean_pose();
        let cov = self.mapper.pose_covariance();
        for (i, (pose, weight)) in self.mapper.poses().into_iter().enumerate() {
            self.particles.push(ParticleRow {
                step,
                particle: i,
                x: pose.x,
                y: pose.y,
                heading: pose.theta,
                weight,
            });
        }
        self.map_bytes_peak = self.map_bytes_peak.max(self.mapper.map_bytes());
        self.record_rows.push(TrajectoryRow {
            step,
            kind: d.kind.to_string(),
            left_mm: d.cmd.0,
            right_mm: d.cmd.1,
            enc_left: d.enc.0,
            enc_right: d.enc.1,
            x: mean.x,
            y: mean.y,
            heading: mean.theta,
            std: [
                cov[(0, 0)].max(0.0).sqrt(),
                cov[(1, 1)].max(0.0).sqrt(),
                cov[(2, 2)].max(0.0).sqrt(),
            ],
            ess: d.ess,
            resampled: d.resampled,
            samples: d.samples,
            measurement: d.measurement.map(|m| {
                [
                    m.range,
                    m.bearing,
                    m.cov[(0, 0)].max(0.0).sqrt(),
                    m.cov[(1, 1)].max(0.0).sqrt(),
                ]
            }),
        });
    }

    fn finish(self, error: Option<ControllerError>, stop: Result<(), String>) -> RunRecord {
        let ended = match &error {
            None => "completed".to_string(),
            Some(ControllerError::Interrupted(_)) => "interrupted".to_string(),
            Some(e) => format!("error: {e}"),
        };
        let pose = self.mapper.mean_pose();
        let (landmarks, all_landmarks) = match &self.mapper {
            Mapper::Landmarks(slam) => landmark_maps(slam),
            Mapper::Grid(_) => (Vec::new(), Vec::new()),
        };
        let map = MapFile {
            format: MAP_FORMAT.into(),
            frame: "start: the robot's start pose is (0, 0, 0), x forward at the start, y to its left; mm, rad".into(),
            plan: self.plan.name.clone(),
            sensor_model: match self.cfg.mapper {
                MapperConfig::Landmarks => self.model.name().into(),
                MapperConfig::Grid(_) => "ir-beams".into(),
            },
            mapper: self.cfg.mapper.name().into(),
            particles: self.cfg.particles,
            resample: resample_name(self.cfg.resample),
            seed: self.cfg.seed,
            steps_planned: self.plan.steps.len(),
            steps_done: self.record_rows.len().saturating_sub(1),
            ended,
            measurements: self.measured,
            resamples: self.resamples,
            pose: PoseOut { x: pose.x, y: pose.y, heading_rad: pose.theta },
            landmarks,
            grid: None,
        };
        RunRecord {
            trajectory: self.record_rows,
            particles: self.particles,
            measurements: self.measurements,
            map,
            all_landmarks,
            grid: self.mapper.best_grid().cloned(),
            map_bytes_peak: self.map_bytes_peak,
            error,
            stop,
        }
    }
}

/// The best particle's landmarks for `map.json`, and every particle's landmarks for plots.
fn landmark_maps(slam: &FastSlam<SlipDrive>) -> (Vec<MapLandmark>, Vec<(f64, f64)>) {
    let landmarks = slam
        .merged_map(slam.config().confirm_after)
        .into_iter()
        .map(|(id, l)| MapLandmark {
            id,
            x: l.mean.x,
            y: l.mean.y,
            cov: [
                [l.cov[(0, 0)], l.cov[(0, 1)]],
                [l.cov[(1, 0)], l.cov[(1, 1)]],
            ],
            count: l.count,
            observed: l.observed,
        })
        .collect();
    let all = slam
        .particles()
        .iter()
        .flat_map(|p| p.map.iter().map(|(_, l)| (l.mean.x, l.mean.y)))
        .collect();
    (landmarks, all)
}

/// The motion model for `cfg`: its wheel noise and slip.
fn motion(cfg: &ControllerConfig) -> Result<SlipDrive, ControllerError> {
    let drive = DiffDrive {
        wheel_base: cfg.units.wheel_base_mm,
        noise_per_mm: cfg.noise_per_mm,
        noise_floor_mm: cfg.noise_floor_mm,
    };
    if !(0.0..=1.0).contains(&cfg.slip) {
        return Err(ControllerError::Filter(format!(
            "slip probability {} is not in 0..=1",
            cfg.slip
        )));
    }
    Ok(SlipDrive {
        drive,
        slip: cfg.slip,
    })
}

/// The landmark FastSLAM filter the controller runs for `model` and `cfg`.
pub fn make_filter(
    model: &SensorModel,
    cfg: &ControllerConfig,
) -> Result<FastSlam<SlipDrive>, ControllerError> {
    let motion = motion(cfg)?;
    let r = match cfg.measurement_std {
        Some((sr, sb)) if sr > 0.0 && sb > 0.0 && sr.is_finite() && sb.is_finite() => {
            RangeBearing::from_std(sr, sb).r
        }
        Some(bad) => {
            return Err(ControllerError::Filter(format!(
                "measurement standard deviations {bad:?} must be positive"
            )))
        }
        None => model.nominal_covariance(),
    };
    let sensor = RangeBearing::new(r).with_field_of_view(PerceptualRange {
        min_range: 30.0,
        max_range: 55.0,
        half_fov: 80f64.to_radians(),
    });
    if cfg.association == Association::Known {
        return Err(ControllerError::Filter(
            "the controller's measurements carry no landmark ids: use ml, sampled or ml-greedy"
                .into(),
        ));
    }
    let config = crate::experiments::association_rules(Config {
        particles: cfg.particles,
        algorithm: cfg.algorithm,
        association: cfg.association,
        negative_evidence: cfg.negative_evidence,
        new_landmark_likelihood: cfg.new_landmark_likelihood,
        resample: cfg.resample,
        ..Config::default()
    });
    FastSlam::new(motion, sensor, config, Pose::new(0.0, 0.0, 0.0))
        .map_err(|e| ControllerError::Filter(e.to_string()))
}

/// What an observer of [`run_observed`] sees after each step.
#[derive(Debug)]
pub struct StepView<'a> {
    /// The step just done (0 = the start, before any move).
    pub step: usize,
    /// Steps in the plan (an exploration's: an estimate, at least `step`).
    pub steps: usize,
    /// Its trajectory row (encoders, mean pose, measurement).
    pub row: &'a TrajectoryRow,
    /// The filter after the step (particles, maps).
    pub mapper: &'a Mapper,
}

/// The filter `cfg.mapper` asks for.
pub fn make_mapper(model: &SensorModel, cfg: &ControllerConfig) -> Result<Mapper, ControllerError> {
    Ok(match &cfg.mapper {
        MapperConfig::Landmarks => Mapper::Landmarks(Box::new(make_filter(model, cfg)?)),
        MapperConfig::Grid(g) => Mapper::Grid(Box::new(
            grid_filter(motion(cfg)?, g, cfg.particles, cfg.resample)
                .map_err(ControllerError::Filter)?,
        )),
    })
}

/// Where the moves come from: the plan's list or the exploration behaviour.
enum StepSource<'a> {
    Fixed(std::slice::Iter<'a, Step>),
    Explore(Box<Explorer>),
}

impl StepSource<'_> {
    fn next(&mut self, reading: Option<&AveragedReading>, estimate: &Pose) -> Option<Step> {
        match self {
            StepSource::Fixed(steps) => steps.next().copied(),
            StepSource::Explore(e) => e.next(reading, estimate),
        }
    }
}

/// The steps of `plan` for progress reports (an exploration's: an estimate).
pub fn planned_steps(plan: &Plan, cfg: &ControllerConfig) -> usize {
    plan.explore.map_or(plan.steps.len(), |e| {
        e.expected_steps(&cfg.profile, cfg.units.mm_per_pulse)
    })
}

/// Drives the robot through `plan`; `progress(step, steps)` is called after every step. Returns
/// the record whatever happened on the way (its `error` says how the run ended), after sending
/// D,0,0; an `Err` only when the filter cannot be configured, before anything is sent.
pub fn run<T: Transport>(
    robot: &mut Client<T>,
    plan: &Plan,
    model: &SensorModel,
    cfg: &ControllerConfig,
    interrupt: &AtomicBool,
    mut progress: impl FnMut(usize, usize),
) -> Result<RunRecord, ControllerError> {
    run_observed(robot, plan, model, cfg, interrupt, |v| {
        progress(v.step, v.steps)
    })
}

/// [`run`] with the whole state shown to `observe` after every step (for live views such as
/// `khepera slam --ros2`).
pub fn run_observed<T: Transport>(
    robot: &mut Client<T>,
    plan: &Plan,
    model: &SensorModel,
    cfg: &ControllerConfig,
    interrupt: &AtomicBool,
    mut observe: impl FnMut(&StepView<'_>),
) -> Result<RunRecord, ControllerError> {
    let mapper = make_mapper(model, cfg)?;
    let mut run = Run {
        cfg,
        plan,
        model,
        mapper,
        rng: StdRng::seed_from_u64(cfg.seed),
        record_rows: Vec::new(),
        particles: Vec::new(),
        measurements: Vec::new(),
        resamples: 0,
        measured: 0,
        map_bytes_peak: 0,
    };
    let result = drive(robot, &mut run, interrupt, &mut observe);
    let stop = robot.stop().map_err(|e| e.to_string());
    Ok(run.finish(result.err(), stop))
}

fn drive<T: Transport>(
    robot: &mut Client<T>,
    run: &mut Run<'_>,
    interrupt: &AtomicBool,
    observe: &mut impl FnMut(&StepView<'_>),
) -> Result<(), ControllerError> {
    let cfg = run.cfg;
    let mpp = cfg.units.mm_per_pulse;
    let at = |step: usize| move |source: ClientError| ControllerError::Robot { step, source };
    robot
        .set_profile(Profile::PerWheel {
            left: cfg.profile,
            right: cfg.profile,
        })
        .map_err(at(0))?;
    let mut enc = read_encoders(robot, None).map_err(at(0))?;
    run.snapshot(StepData {
        step: 0,
        kind: "start",
        cmd: (0.0, 0.0),
        enc,
        samples: 0,
        measurement: None,
        ess: cfg.particles as f64,
        resampled: false,
    });
    let total = planned_steps(run.plan, cfg);
    let mut source = match run.plan.explore {
        Some(e) => StepSource::Explore(Box::new(Explorer::new(e, cfg.profile, mpp))),
        None => StepSource::Fixed(run.plan.steps.iter()),
    };
    let rest_samples = match cfg.mapper {
        MapperConfig::Grid(GridSettings { rest_samples, .. }) => Some(rest_samples),
        MapperConfig::Landmarks => None,
    };
    if let Some(v) = run.view(0, total) {
        observe(&v);
    }
    // Planned travel still owed to each wheel, mm (carries the rounding to pulses forward).
    let mut owed = (0.0f64, 0.0f64);
    let mut last: Option<AveragedReading> = None;
    let mut n = 0;
    while let Some(step) = source.next(last.as_ref(), &run.mapper.mean_pose()) {
        n += 1;
        if interrupt.load(Ordering::SeqCst) {
            return Err(ControllerError::Interrupted(n));
        }
        owed = (owed.0 + step.left_mm, owed.1 + step.right_mm);
        let dl = (owed.0 / mpp).round() as i64;
        let dr = (owed.1 / mpp).round() as i64;
        owed = (owed.0 - dl as f64 * mpp, owed.1 - dr as f64 * mpp);
        if (enc.0 + dl).abs() > TARGET_LIMIT || (enc.1 + dr).abs() > TARGET_LIMIT {
            robot.set_position_counters(0, 0).map_err(at(n))?;
            enc = read_encoders(robot, Some((0, 0))).map_err(at(n))?;
        }
        let target = (enc.0 + dl, enc.1 + dr);
        let readings = execute_move(robot, cfg, n, (dl, dr), target, interrupt)?;
        let after = read_encoders(robot, Some(target)).map_err(at(n))?;
        let travel = WheelTravel {
            left: (after.0 - enc.0) as f64 * mpp,
            right: (after.1 - enc.1) as f64 * mpp,
        };
        enc = after;
        let (measurement, info, samples) = match rest_samples {
            Some(extra) => {
                let mut at_rest = rest_readings(robot, n, extra)?;
                at_rest.extend(readings.last());
                let reading = AveragedReading::mean_of(&at_rest);
                let s = run.mapper.grid_step(&travel, &reading, &mut run.rng);
                let s = s.expect("a grid mapper takes grid steps");
                run.measured += usize::from(reading.samples > 0);
                run.resamples += usize::from(s.resampled);
                last = Some(reading);
                (None, (s.effective_sample_size, s.resampled), at_rest.len())
            }
            None => {
                let reading = AveragedReading::mean_of(&readings);
                last = Some(reading);
                let (m, info) = landmark_step(run, &travel, &reading);
                (m, info, readings.len())
            }
        };
        run.measurements.push(measurement);
        let kind = match step.kind {
            StepKind::Straight => "straight",
            StepKind::Turn => "turn",
            StepKind::Wheels => "wheels",
        };
        run.snapshot(StepData {
            step: n,
            kind,
            cmd: (step.left_mm, step.right_mm),
            enc,
            samples,
            measurement: measurement.as_ref(),
            ess: info.0,
            resampled: info.1,
        });
        if let Some(v) = run.view(n, total.max(n)) {
            observe(&v);
        }
    }
    Ok(())
}

/// A landmark FastSLAM step on the reading averaged over the move: `(measurement, (ESS,
/// resampled))`.
fn landmark_step(
    run: &mut Run<'_>,
    travel: &WheelTravel,
    reading: &AveragedReading,
) -> (Option<Measurement>, (f64, bool)) {
    let cfg = run.cfg;
    let Mapper::Landmarks(slam) = &mut run.mapper else {
        unreachable!("landmark steps run on the landmark mapper");
    };
    let measurement = run.model.convert(reading);
    let info = match measurement {
        Some(m) => {
            // Optionally the likelihood model's own covariance, floored by the filter's R
            // (never more confident than that); the report's models use R itself.
            let obs = Observation::new(m.range, m.bearing);
            let obs = if cfg.observation_covariance && run.model.has_own_covariance() {
                obs.with_covariance(m.covariance_at_least(&slam.sensor().r))
            } else {
                obs
            };
            let s = slam.step(travel, &[obs], &mut run.rng);
            run.resamples += usize::from(s.resampled);
            (s.effective_sample_size, s.resampled)
        }
        None if cfg.negative_evidence || slam.config().confirm_after > 1 => {
            // No observation: the update only applies negative evidence and removes the
            // tentative landmarks that should have been seen.
            let s = slam.step(travel, &[], &mut run.rng);
            run.resamples += usize::from(s.resampled);
            (s.effective_sample_size, s.resampled)
        }
        None => {
            slam.predict(travel, &mut run.rng);
            (
                crate::fastslam::effective_sample_size(&slam.weights()),
                false,
            )
        }
    };
    run.measured += usize::from(measurement.is_some());
    (measurement, info)
}
