//! A simulated indoor run with a long landmark-free stretch: an 8 × 8 m room with posts along
//! its walls (2 m apart) and a door on its east side onto a corridor without landmarks. The robot
//! (a unicycle at 0.5 m/s, a scan every 0.2 s, range-bearing sensor 6 m ahead within ±90°) loops
//! the room, drives 14 m down the corridor, turns round at its end, comes back and loops the room
//! again: about 45 s without a landmark in view, then a loop closure. Its odometry has a yaw-rate
//! bias (0.008 rad/s) on top of the noise, so the heading drifts by ≈ 0.35 rad in the corridor:
//! enough that, back in the room, sightings fall a post's spacing away from where the mean pose
//! predicts them, the case in which a filter that associates at one pose duplicates the room.

use nalgebra::Vector2;
use rand::{rngs::StdRng, SeedableRng};

use super::simrun::{self, SimStep, Truth};
use super::FilterRng;
use super::{ExperimentError, FilterOptions, SimTrace};
use crate::fastslam::{
    p0_from_gate, randn, wrap_angle, FastSlam, MotionModel, PerceptualRange, Pose, RangeBearing,
    Unicycle, VelocityControl,
};

/// Time step, s.
pub const DT: f64 = 0.1;
/// A scan every this many steps.
pub const SCAN_EVERY: usize = 2;
/// Speed, m/s.
pub const SPEED: f64 = 0.5;
/// The sensor's reach, m.
pub const MAX_RANGE: f64 = 6.0;
/// True range noise std, m.
pub const SIGMA_RANGE: f64 = 0.05;
/// True bearing noise std, rad (1°).
pub const SIGMA_BEARING: f64 = 0.017_453_292_519_943_295;
/// True odometry noise: speed std m/s, turn-rate std rad/s, turn-rate bias rad/s.
pub const ODOMETRY_NOISE: (f64, f64, f64) = (0.05, 0.02, 0.008);

/// Where the corridor ends (it runs along y = 0 from the room's door at x = 4).
const CORRIDOR_END: f64 = 18.0;

/// The start pose, in the room.
pub const START: (f64, f64, f64) = (-2.0, -2.0, 0.0);

/// The posts: along the room's four walls every 2 m, with the door (no post) at (4, 0).
pub fn landmarks() -> Vec<Vector2<f64>> {
    let mut out = Vec::new();
    for k in -2i32..=2 {
        let t = 2.0 * f64::from(k);
        out.push(Vector2::new(t, -4.0));
        out.push(Vector2::new(t, 4.0));
        if k.abs() < 2 {
            out.push(Vector2::new(-4.0, t));
            if k != 0 {
                out.push(Vector2::new(4.0, t));
            }
        }
    }
    out
}

/// The route: a loop of the room, the corridor and back (a U-turn at its end), the room again.
pub fn waypoints() -> Vec<Vector2<f64>> {
    let e = CORRIDOR_END;
    [
        (2.0, -2.0),
        (2.0, 2.0),
        (-2.0, 2.0),
        (-2.0, -2.0),
        (2.0, -2.0),
        (3.0, 0.0),
        (e - 1.0, 0.0),
        (e, 0.8),
        (e - 1.0, 1.0),
        (3.0, 0.0),
        (2.0, 2.0),
        (-2.0, 2.0),
        (-2.0, -2.0),
        (2.0, -2.0),
        (2.0, 2.0),
    ]
    .iter()
    .map(|&(x, y)| Vector2::new(x, y))
    .collect()
}

/// The sensor's field of view: 6 m ahead, ±90°.
pub fn field_of_view() -> PerceptualRange {
    PerceptualRange {
        min_range: 0.0,
        max_range: MAX_RANGE,
        half_fov: std::f64::consts::FRAC_PI_2,
    }
}

/// Simulates the run with `seed`: a waypoint follower (turn rate 2·heading error, at most
/// 1 rad/s, slowing in sharp turns); a scan every [`SCAN_EVERY`] steps.
pub fn simulate(seed: u64) -> Vec<SimStep<VelocityControl>> {
    let mut rng = StdRng::seed_from_u64(seed);
    let exact = Unicycle::default();
    let lms = landmarks();
    let (sv, sw, bias) = ODOMETRY_NOISE;
    let start = Pose::new(START.0, START.1, START.2);
    let (mut truth, mut dr) = (start, start);
    let mut out = Vec::new();
    for wp in waypoints() {
        while (wp - truth.xy()).norm() > 0.3 && out.len() < 100_000 {
            let d = wp - truth.xy();
            let err = wrap_angle(d.y.atan2(d.x) - truth.theta);
            let omega = (2.0 * err).clamp(-1.0, 1.0);
            let v = SPEED * err.cos().max(0.0);
            truth = exact.predict(&truth, &VelocityControl { v, omega, dt: DT });
            let control = VelocityControl {
                v: v + sv * randn(&mut rng),
                omega: omega + sw * randn(&mut rng) + bias,
                dt: DT,
            };
            dr = exact.predict(&dr, &control);
            let observations = (out.len() % SCAN_EVERY == SCAN_EVERY - 1).then(|| {
                let fov = field_of_view();
                let noise = (SIGMA_RANGE, SIGMA_BEARING);
                simrun::observe(&truth, &lms, |r, b| fov.contains(r, b), noise, &mut rng)
            });
            out.push(SimStep {
                control,
                observations,
                truth,
                dead_reckoning: dr,
            });
        }
    }
    out
}

/// The filter's motion model: speed std 0.1 m/s and turn-rate std 0.1 rad/s on each 0.1 s
/// step's control, as densities (× √dt); the bias is not modelled, the noise covers it.
pub fn motion() -> Unicycle {
    let root_dt = DT.sqrt();
    Unicycle::new(0.1 * root_dt, 0.1 * root_dt)
}

/// The filter's sensor: twice the true noise, the true field of view (6 m, ±90°).
pub fn sensor() -> RangeBearing {
    RangeBearing::from_std(2.0 * SIGMA_RANGE, 2.0 * SIGMA_BEARING)
        .with_field_of_view(field_of_view())
}

/// Runs the filter over the simulated run and scores it.
pub fn run(opts: &FilterOptions) -> Result<SimTrace, ExperimentError> {
    let steps = simulate(opts.seed);
    let sensor = sensor();
    let p0 = p0_from_gate(&sensor.r, 16.0);
    let start = Pose::new(START.0, START.1, START.2);
    let slam = FastSlam::new(motion(), sensor, opts.config(p0), start)?;
    let mut rng = FilterRng::seed_from_u64(opts.seed ^ 0x1d00_4e55);
    let view: Vec<_> = steps.iter().map(|s| s.view(None)).collect();
    let truth = Truth {
        scenario: "indoor".into(),
        landmarks: landmarks(),
        waypoints: waypoints(),
    };
    Ok(simrun::run(slam, &view, truth, opts, &mut rng))
}
