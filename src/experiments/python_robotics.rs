//! The PythonRobotics FastSLAM example (`SLAM/FastSLAM1/fast_slam1.py`, commit b38c510e), as
//! specified in `data/python-robotics/README.md`: 500 steps of 0.1 s, 8 landmarks
//! observed within 20 m with their ids, noisy odometry with a yaw-rate bias.

use nalgebra::Vector2;
use rand::{rngs::StdRng, SeedableRng};

use super::simrun::{self, Step, Truth};
use super::FilterRng;
use super::{ExperimentError, FilterOptions, SimTrace};
use crate::fastslam::{
    randn, wrap_angle, FastSlam, MotionModel, Observation, PerceptualRange, Pose, RangeBearing,
    Unicycle, VelocityControl,
};

/// The example's landmarks, m.
pub const LANDMARKS: [(f64, f64); 8] = [
    (10.0, -2.0),
    (15.0, 10.0),
    (15.0, 15.0),
    (10.0, 20.0),
    (3.0, 15.0),
    (-5.0, 20.0),
    (-5.0, 5.0),
    (-10.0, 15.0),
];
/// Time step, s.
pub const DT: f64 = 0.1;
/// Simulated time, s.
pub const SIM_TIME: f64 = 50.0;
/// Observation radius, m.
pub const MAX_RANGE: f64 = 20.0;

/// One simulated step: the odometry given to the filter and the observations.
#[derive(Debug, Clone)]
pub struct SimStep {
    /// Noisy odometry.
    pub control: VelocityControl,
    /// Observations with ids.
    pub observations: Vec<Observation>,
    /// True pose after the step.
    pub truth: Pose,
    /// Dead-reckoning pose after the step.
    pub dead_reckoning: Pose,
}

/// Simulates the scenario with `seed` (the simulation's own random stream).
pub fn simulate(seed: u64) -> Vec<SimStep> {
    let mut rng = StdRng::seed_from_u64(seed);
    let exact = Unicycle::default();
    let (mut truth, mut dr) = (Pose::ORIGIN, Pose::ORIGIN);
    let mut time = 0.0;
    let mut out = Vec::new();
    while time <= SIM_TIME {
        time += DT;
        let (v, w) = if time <= 3.0 { (0.0, 0.0) } else { (1.0, 0.1) };
        truth = exact.predict(
            &truth,
            &VelocityControl {
                v,
                omega: w,
                dt: DT,
            },
        );
        let mut observations = Vec::new();
        for (id, &(lx, ly)) in LANDMARKS.iter().enumerate() {
            let d = Vector2::new(lx - truth.x, ly - truth.y);
            if d.norm() <= MAX_RANGE {
                let r = d.norm() + 0.3 * randn(&mut rng);
                let b =
                    wrap_angle(d.y.atan2(d.x) - truth.theta) + 2f64.to_radians() * randn(&mut rng);
                observations.push(Observation::with_id(r, b, id));
            }
        }
        let control = VelocityControl {
            v: v + 0.5 * randn(&mut rng),
            omega: w + 10f64.to_radians() * randn(&mut rng) + 0.01,
            dt: DT,
        };
        dr = exact.predict(&dr, &control);
        out.push(SimStep {
            control,
            observations,
            truth,
            dead_reckoning: dr,
        });
    }
    out
}

/// √[`DT`]: a per-step std `s` of the example is the noise density `s·√DT`.
const ROOT_DT: f64 = 0.316_227_766_016_837_94;
/// The example filter's speed noise density, m/s·√s: its std of 1.0 m/s added to each 0.1 s
/// step's control.
pub const FILTER_SIGMA_V: f64 = 1.0 * ROOT_DT;
/// The example filter's yaw-rate noise density, rad/s·√s: its std of 20°/s added to each 0.1 s
/// step's control.
pub const FILTER_SIGMA_OMEGA: f64 = 20.0 * std::f64::consts::PI / 180.0 * ROOT_DT;
/// The example filter's range noise, standard deviation, m.
pub const FILTER_SIGMA_RANGE: f64 = 3.0;
/// The example filter's bearing noise, standard deviation, rad (10°).
pub const FILTER_SIGMA_BEARING: f64 = 10.0 * std::f64::consts::PI / 180.0;

/// The filter's motion model: the example's noise as densities ([`FILTER_SIGMA_V`],
/// [`FILTER_SIGMA_OMEGA`]).
pub fn motion() -> Unicycle {
    Unicycle::new(FILTER_SIGMA_V, FILTER_SIGMA_OMEGA)
}

/// The seed of the filter's random stream for a run with `seed` (the simulation draws from `seed`
/// itself); `dataset csv` uses the same, so a scenario exported with [`export`] gives the same
/// figures there.
pub fn filter_seed(seed: u64) -> u64 {
    seed ^ 0x5bd1_e995
}

/// Writes the scenario simulated with `seed` as `khepera dataset csv` files into `dir`:
/// `controls.csv` (each step's noisy odometry from its start time, and a last row marking the
/// end), `observations.csv` (with ids, at the end of their step), `truth.csv` (the pose after
/// each step) and `landmarks.csv`.
pub fn export(dir: &std::path::Path, seed: u64) -> Result<(), ExperimentError> {
    use std::fmt::Write as _;
    let steps = simulate(seed);
    let (mut controls, mut obs, mut truth) = (
        String::from("t,v,omega\n"),
        String::from("t,range,bearing,id\n"),
        String::from("t,x,y,theta\n"),
    );
    for (k, s) in steps.iter().enumerate() {
        let (t0, t1) = (k as f64 * DT, (k + 1) as f64 * DT);
        writeln!(controls, "{t0:?},{:?},{:?}", s.control.v, s.control.omega).ok();
        for o in &s.observations {
            writeln!(obs, "{t1:?},{:?},{:?},{}", o.z.x, o.z.y, o.id.unwrap_or(0)).ok();
        }
        writeln!(
            truth,
            "{t1:?},{:?},{:?},{:?}",
            s.truth.x, s.truth.y, s.truth.theta
        )
        .ok();
    }
    writeln!(controls, "{:?},0.0,0.0", steps.len() as f64 * DT).ok();
    let mut landmarks = String::from("id,x,y\n");
    for (id, (x, y)) in LANDMARKS.iter().enumerate() {
        writeln!(landmarks, "{id},{x:?},{y:?}").ok();
    }
    let write = |name: &str, text: &str| {
        std::fs::write(dir.join(name), text).map_err(|source| ExperimentError::Write {
            path: dir.join(name),
            source,
        })
    };
    std::fs::create_dir_all(dir).map_err(|source| ExperimentError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    write("controls.csv", &controls)?;
    write("observations.csv", &obs)?;
    write("truth.csv", &truth)?;
    write("landmarks.csv", &landmarks)
}

/// The filter's sensor: std 3.0 m and 10°.
pub fn sensor() -> RangeBearing {
    RangeBearing::from_std(FILTER_SIGMA_RANGE, FILTER_SIGMA_BEARING)
}

/// The sensor's field of view: 20 m all around.
pub fn field_of_view() -> PerceptualRange {
    PerceptualRange {
        min_range: 0.0,
        max_range: MAX_RANGE,
        half_fov: std::f64::consts::PI,
    }
}

/// Runs the filter, with the example's motion and sensor models, over a simulated scenario and
/// scores it.
pub fn run(opts: &FilterOptions) -> Result<SimTrace, ExperimentError> {
    run_with(opts, motion(), sensor())
}

/// [`run`] with other filter models (e.g. the simulator's true sensor noise, 0.3 m and 2°).
pub fn run_with(
    opts: &FilterOptions,
    motion: Unicycle,
    sensor: RangeBearing,
) -> Result<SimTrace, ExperimentError> {
    let steps = simulate(opts.seed);
    let p0 = crate::fastslam::p0_from_gate(&sensor.r, 16.0);
    let sensor = sensor.with_field_of_view(field_of_view());
    let slam = FastSlam::new(motion, sensor, opts.config(p0), Pose::ORIGIN)?;
    let mut rng = FilterRng::seed_from_u64(filter_seed(opts.seed));
    let view: Vec<Step<'_, VelocityControl>> = steps
        .iter()
        .map(|s| Step {
            control: &s.control,
            observations: Some(&s.observations),
            truth: s.truth,
            dead_reckoning: s.dead_reckoning,
            heading: None,
        })
        .collect();
    let truth = Truth {
        scenario: "python-robotics".into(),
        landmarks: LANDMARKS.iter().map(|&(x, y)| Vector2::new(x, y)).collect(),
        waypoints: Vec::new(),
    };
    Ok(simrun::run(slam, &view, truth, opts, &mut rng))
}
