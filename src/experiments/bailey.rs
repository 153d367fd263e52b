//! Tim Bailey's FastSLAM simulator scenario (`example_webmap`, `config.ini`): a car-like vehicle
//! follows 17 waypoints twice at 3 m/s with a rate-limited steering controller; controls every
//! `DT_CONTROLS`, observations of the landmarks within `MAX_RANGE` ahead of the vehicle every
//! `DT_OBSERVE`; noises as configured.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::Vector2;
use rand::{rngs::StdRng, SeedableRng};

use super::simrun::{self, SimStep, Truth};
use super::FilterRng;
use super::{read_text, ExperimentError, FilterOptions, SimTrace};
use crate::fastslam::{
    p0_from_gate, randn, wrap_angle, Bicycle, FastSlam, MotionModel, PerceptualRange, Pose,
    RangeBearing, SteerControl, SteerNoise,
};

/// The simulator parameters read from `config.ini`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Speed, m/s.
    pub v: f64,
    /// Maximum steering angle, rad.
    pub max_g: f64,
    /// Maximum steering rate, rad/s.
    pub rate_g: f64,
    /// Wheel base, m.
    pub wheel_base: f64,
    /// Control interval, s.
    pub dt_controls: f64,
    /// Speed noise std, m/s.
    pub sigma_v: f64,
    /// Steering noise std, rad.
    pub sigma_g: f64,
    /// Observation range, m.
    pub max_range: f64,
    /// Observation interval, s.
    pub dt_observe: f64,
    /// Range noise std, m.
    pub sigma_r: f64,
    /// Bearing noise std, rad.
    pub sigma_b: f64,
    /// Waypoint switching distance, m.
    pub at_waypoint: f64,
    /// Loops through the waypoints.
    pub loops: usize,
    /// Particle count in the file.
    pub particles: usize,
    /// Resampling threshold on the effective sample size.
    pub n_effective: f64,
    /// Whether the simulator hands the particles the true heading (`SWITCH_HEADING_KNOWN`).
    pub heading_known: bool,
}

/// The scenario: landmarks, waypoints and parameters.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// True landmarks, m.
    pub landmarks: Vec<Vector2<f64>>,
    /// Waypoints, m.
    pub waypoints: Vec<Vector2<f64>>,
    /// Parameters.
    pub params: Params,
}

/// `KEY = VALUE` lines: each value with its 1-based line number.
fn parse_ini(path: &Path, text: &str) -> Result<HashMap<String, (f64, usize)>, ExperimentError> {
    let mut map = HashMap::new();
    for (i, line) in text.lines().enumerate() {
        let t = line.split('#').next().unwrap_or("").trim();
        if t.is_empty() {
            continue;
        }
        let Some((k, v)) = t.split_once('=') else {
            return Err(ExperimentError::Parse {
                path: path.into(),
                line: i + 1,
                message: format!("want KEY = VALUE: {t:?}"),
            });
        };
        let v: f64 = v.trim().parse().map_err(|e| ExperimentError::Parse {
            path: path.into(),
            line: i + 1,
            message: format!("value of {} is not a number: {e}", k.trim()),
        })?;
        if map.insert(k.trim().to_string(), (v, i + 1)).is_some() {
            return Err(ExperimentError::Parse {
                path: path.into(),
                line: i + 1,
                message: format!("{} is given twice", k.trim()),
            });
        }
    }
    Ok(map)
}

/// Largest landmark or waypoint coordinate (and `MAX_RANGE`, `AT_WAYPOINT`), m.
pub const MAX_COORDINATE_M: f64 = 1e6;

/// Landmarks and waypoints.
type MapFile = (Vec<Vector2<f64>>, Vec<Vector2<f64>>);

fn parse_map(path: &Path, text: &str) -> Result<MapFile, ExperimentError> {
    let (mut lm, mut wp) = (Vec::new(), Vec::new());
    let mut target: Option<(bool, usize)> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let bad = |m: String| ExperimentError::Parse {
            path: path.into(),
            line: i + 1,
            message: m,
        };
        let f: Vec<&str> = t.split_whitespace().collect();
        if f[0] == "lm" || f[0] == "wp" {
            let n: usize = f
                .get(2)
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| bad(format!("bad header {t:?}")))?;
            target = Some((f[0] == "lm", n.min(100_000)));
            continue;
        }
        let Some((is_lm, left)) = target.as_mut() else {
            return Err(bad("data before a `lm`/`wp` header".into()));
        };
        if *left == 0 {
            return Err(bad("more rows than the header announced".into()));
        }
        let x: Option<Vec<f64>> = f.iter().map(|s| s.parse().ok()).collect();
        let x = x
            .filter(|x| x.len() == 2 && x.iter().all(|v| v.abs() <= MAX_COORDINATE_M))
            .ok_or_else(|| {
                bad(format!(
                    "want two finite numbers within ±{MAX_COORDINATE_M} m: {t:?}"
                ))
            })?;
        let p = Vector2::new(x[0], x[1]);
        if *is_lm {
            lm.push(p)
        } else {
            wp.push(p)
        }
        *left -= 1;
    }
    Ok((lm, wp))
}

impl Scenario {
    /// Reads `config.ini` and `example_webmap.txt` from `dir`.
    pub fn load(dir: &Path) -> Result<Self, ExperimentError> {
        let ini_path = dir.join("config.ini");
        let ini = parse_ini(&ini_path, &read_text(&ini_path)?)?;
        // Each key within its range (inclusive), else an error naming the key, value and line.
        let get = |k: &str, min: f64, max: f64| {
            let (v, line) = ini.get(k).copied().ok_or_else(|| ExperimentError::Parse {
                path: ini_path.clone(),
                line: 0,
                message: format!("missing key {k}"),
            })?;
            if (min..=max).contains(&v) {
                Ok(v)
            } else {
                Err(ExperimentError::Parse {
                    path: ini_path.clone(),
                    line,
                    message: format!("{k} = {v} is not in {min}..={max}"),
                })
            }
        };
        let count = |k: &str, max: f64| {
            let v = get(k, 1.0, max)?;
            if v.fract() == 0.0 {
                Ok(v as usize)
            } else {
                Err(ExperimentError::Parse {
                    path: ini_path.clone(),
                    line: ini.get(k).map_or(0, |e| e.1),
                    message: format!("{k} = {v} is not a whole number"),
                })
            }
        };
        let pi = std::f64::consts::PI;
        let params = Params {
            v: get("V", 1e-3, 100.0)?,
            max_g: get("MAXG", 1e-3, pi / 2.0)?,
            rate_g: get("RATEG", 1e-3, 100.0)?,
            wheel_base: get("WHEELBASE", 1e-3, 100.0)?,
            dt_controls: get("DT_CONTROLS", 1e-3, 10.0)?,
            sigma_v: get("sigmaV", 0.0, 100.0)?,
            sigma_g: get("sigmaG", 0.0, pi)?,
            max_range: get("MAX_RANGE", 1e-3, MAX_COORDINATE_M)?,
            dt_observe: get("DT_OBSERVE", 1e-3, 100.0)?,
            sigma_r: get("sigmaR", 1e-6, 100.0)?,
            sigma_b: get("sigmaB", 1e-6, pi)?,
            at_waypoint: get("AT_WAYPOINT", 1e-3, MAX_COORDINATE_M)?,
            loops: count("NUMBER_LOOPS", 100.0)?,
            particles: count("NPARTICLES", 100_000.0)?,
            n_effective: get("NEFFECTIVE", 0.0, 100_000.0)?,
            heading_known: get("SWITCH_HEADING_KNOWN", 0.0, 1.0)? != 0.0,
        };
        let map_path = dir.join("example_webmap.txt");
        let (landmarks, waypoints) = parse_map(&map_path, &read_text(&map_path)?)?;
        if waypoints.is_empty() {
            return Err(ExperimentError::Invalid(format!(
                "{}: no waypoints",
                map_path.display()
            )));
        }
        Ok(Self {
            landmarks,
            waypoints,
            params,
        })
    }
}

/// Simulates the vehicle along the waypoints (Bailey's `compute_steering`, `vehicle_model`,
/// `get_observations`, `add_control_noise`, `add_observation_noise`).
pub fn simulate(sc: &Scenario, seed: u64) -> Vec<SimStep<SteerControl>> {
    let p = &sc.params;
    let mut rng = StdRng::seed_from_u64(seed);
    let exact = Bicycle {
        wheel_base: p.wheel_base,
        noise: SteerNoise::default(),
    };
    let (mut truth, mut dr) = (Pose::ORIGIN, Pose::ORIGIN);
    let (mut g, mut iwp, mut loops_left, mut dtsum) = (0.0f64, 0usize, p.loops, 0.0);
    let mut out = Vec::new();
    let max_steps = 2_000_000;
    while out.len() < max_steps {
        let mut cwp = sc.waypoints[iwp];
        if (cwp - truth.xy()).norm_squared() < p.at_waypoint * p.at_waypoint {
            iwp += 1;
            if iwp >= sc.waypoints.len() {
                if loops_left <= 1 {
                    break;
                }
                loops_left -= 1;
                iwp = 0;
            }
            cwp = sc.waypoints[iwp];
        }
        let d = cwp - truth.xy();
        let max_delta = p.rate_g * p.dt_controls;
        let delta = wrap_angle(d.y.atan2(d.x) - truth.theta - g).clamp(-max_delta, max_delta);
        g = (g + delta).clamp(-p.max_g, p.max_g);
        truth = exact.predict(
            &truth,
            &SteerControl {
                v: p.v,
                steer: g,
                dt: p.dt_controls,
            },
        );
        let control = SteerControl {
            v: p.v + p.sigma_v * randn(&mut rng),
            steer: g + p.sigma_g * randn(&mut rng),
            dt: p.dt_controls,
        };
        dr = exact.predict(&dr, &control);
        dtsum += p.dt_controls;
        let observations = (dtsum >= p.dt_observe).then(|| {
            dtsum = 0.0;
            let visible = |r: f64, b: f64| r < p.max_range && b.abs() < std::f64::consts::FRAC_PI_2;
            simrun::observe(
                &truth,
                &sc.landmarks,
                visible,
                (p.sigma_r, p.sigma_b),
                &mut rng,
            )
        });
        out.push(SimStep {
            control,
            observations,
            truth,
            dead_reckoning: dr,
        });
    }
    out
}

/// Runs the filter on the simulated scenario. `heading_known` overrides the file's switch.
pub fn run(
    sc: &Scenario,
    opts: &FilterOptions,
    heading_known: bool,
) -> Result<SimTrace, ExperimentError> {
    let p = sc.params;
    let steps = simulate(sc, opts.seed);
    // config.ini's noises are per control step: densities σ·√DT_CONTROLS.
    let root_dt = p.dt_controls.sqrt();
    let motion = Bicycle {
        wheel_base: p.wheel_base,
        noise: SteerNoise::new(p.sigma_v * root_dt, p.sigma_g * root_dt),
    };
    let sensor = RangeBearing::from_std(p.sigma_r, p.sigma_b);
    let p0 = p0_from_gate(&sensor.r, 16.0);
    // Bailey's get_observations: within MAX_RANGE and in front (|bearing| < 90°).
    let sensor = sensor.with_field_of_view(PerceptualRange {
        min_range: 0.0,
        max_range: p.max_range,
        half_fov: std::f64::consts::FRAC_PI_2,
    });
    let slam = FastSlam::new(motion, sensor, opts.config(p0), Pose::ORIGIN)?;
    let mut rng = FilterRng::seed_from_u64(opts.seed ^ 0x2545_f491_4f6c_dd1d);
    let view: Vec<_> = steps
        .iter()
        .map(|s| s.view(heading_known.then_some(s.truth.theta)))
        .collect();
    let truth = Truth {
        scenario: "bailey-webmap".into(),
        landmarks: sc.landmarks.clone(),
        waypoints: sc.waypoints.clone(),
    };
    Ok(simrun::run(slam, &view, truth, opts, &mut rng))
}
