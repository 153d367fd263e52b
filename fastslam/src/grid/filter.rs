//! The grid filter: particles with a pose and an occupancy grid each.

use nalgebra::Matrix3;
use rand::Rng;

use super::super::{
    circular_mean, effective_sample_size, log_sum_exp, pose_error, randn, systematic,
    FastSlamError, MotionModel, Pose, ResampleMode, StepInfo, WheelTravel,
};
use super::occupancy::{tile_bytes, GridGeometry, OccupancyGrid};
use super::sensor::GridSensor;

/// One hypothesis: a pose, its weight and the map built along its path.
#[derive(Debug, Clone)]
pub struct GridParticle {
    /// The pose.
    pub pose: Pose,
    /// Normalised log weight.
    pub log_weight: f64,
    /// The odometry's systematic error this particle assumes ([`GainError`]): its controls are
    /// corrected by it before the motion model's draw.
    pub gain_error: f64,
    /// This particle's map (its tiles shared with the particles it was copied from).
    pub map: OccupancyGrid,
}

/// What the grid filter is tuned by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridConfig {
    /// Number of particles.
    pub particles: usize,
    /// When to resample.
    pub resample: ResampleMode,
    /// Where the maps lie and their cell size.
    pub geometry: GridGeometry,
    /// Exponent applied to the sensor's likelihood (1 = as the model says; below 1 softens
    /// overconfident models whose readings are not independent, e.g. overlapping beams).
    pub likelihood_exponent: f64,
    /// The particles' assumed systematic odometry errors ([`GridParticle::gain_error`]) are
    /// spread evenly over ±this (0: every particle trusts the odometry's calibration). A
    /// constant error (one wheel a little larger than the other) bends every path the same way,
    /// which a particle's own map cannot reveal; on a return to mapped ground the particles
    /// whose correction matches the robot's explain the map, and the filter keeps them.
    pub gain_spread: f64,
    /// Each particle's [`GridParticle::gain_error`] takes a random walk of this standard
    /// deviation per √mm of travel ([`GainError::travel`]); 0 keeps it constant. Resampling
    /// copies particles, so without it the gain errors thin out to a few values long before a
    /// return to mapped ground could tell them apart; the walk keeps neighbours of the
    /// survivors alive (the artificial dynamics of parameter-estimating particle filters).
    pub gain_walk: f64,
}

/// A control whose systematic error a particle can carry ([`GridConfig::gain_spread`]).
pub trait GainError {
    /// The control as a robot with relative error `e` would have moved.
    fn with_gain_error(&self, e: f64) -> Self;
    /// How far the control moves the robot, for the random walk of [`GridConfig::gain_walk`].
    fn travel(&self) -> f64;
}

impl GainError for WheelTravel {
    /// The left wheel `1 + e` times, the right `1 − e` times the travel counted (the emulator's
    /// and a worn robot's differential error; a common scale error is along-track only).
    fn with_gain_error(&self, e: f64) -> WheelTravel {
        WheelTravel {
            left: self.left * (1.0 + e),
            right: self.right * (1.0 - e),
        }
    }

    /// The mean of the wheels' absolute travels, mm.
    fn travel(&self) -> f64 {
        0.5 * (self.left.abs() + self.right.abs())
    }
}

impl GridConfig {
    fn validate(&self) -> Result<(), FastSlamError> {
        let bad = |m: String| Err(FastSlamError::InvalidConfig(m));
        if self.particles == 0 {
            return bad("particles must be at least 1".into());
        }
        if let ResampleMode::EffectiveBelow(f) = self.resample {
            if !(0.0..=1.0).contains(&f) {
                return bad(format!(
                    "effective-sample-size fraction {f} is not in 0..=1"
                ));
            }
        }
        if !(0.0..0.5).contains(&self.gain_spread) {
            return bad(format!(
                "gain error spread {} is not in 0..0.5",
                self.gain_spread
            ));
        }
        if !(0.0..0.01).contains(&self.gain_walk) {
            return bad(format!(
                "gain error walk {} is not in 0..0.01",
                self.gain_walk
            ));
        }
        if !(self.likelihood_exponent > 0.0 && self.likelihood_exponent <= 1.0) {
            return bad(format!(
                "likelihood exponent {} is not in (0, 1]",
                self.likelihood_exponent
            ));
        }
        self.geometry.validate().or_else(bad)
    }
}

/// Grid FastSLAM (a Rao-Blackwellised particle filter with one occupancy grid per particle, as
/// in Hähnel et al. 2003 and GMapping): poses from the motion model, weights from the sensor's
/// likelihood in each particle's own map, then the reading mapped from each particle's pose.
#[derive(Debug, Clone)]
pub struct GridSlam<M: MotionModel, S: GridSensor> {
    motion: M,
    sensor: S,
    config: GridConfig,
    particles: Vec<GridParticle>,
}

impl<M: MotionModel, S: GridSensor> GridSlam<M, S>
where
    M::Control: GainError,
{
    /// A filter with every particle at `start` on an empty map.
    pub fn new(
        motion: M,
        sensor: S,
        config: GridConfig,
        start: Pose,
    ) -> Result<Self, FastSlamError> {
        config.validate()?;
        let n = config.particles;
        let lw = -(n as f64).ln();
        let map = OccupancyGrid::new(config.geometry);
        let particles = (0..n)
            .map(|i| GridParticle {
                pose: start,
                log_weight: lw,
                gain_error: config.gain_spread * (2.0 * (i as f64 + 0.5) / n as f64 - 1.0),
                map: map.clone(),
            })
            .collect();
        Ok(GridSlam {
            motion,
            sensor,
            config,
            particles,
        })
    }

    /// The particles.
    pub fn particles(&self) -> &[GridParticle] {
        &self.particles
    }

    /// The sensor model.
    pub fn sensor(&self) -> &S {
        &self.sensor
    }

    /// The configuration.
    pub fn config(&self) -> &GridConfig {
        &self.config
    }

    /// The normalised weights.
    pub fn weights(&self) -> Vec<f64> {
        self.particles.iter().map(|p| p.log_weight.exp()).collect()
    }

    /// Moves every particle by a draw from the motion model, its control corrected by the
    /// particle's [`GridParticle::gain_error`] (which first takes its random walk,
    /// [`GridConfig::gain_walk`]).
    pub fn predict<R: Rng + ?Sized>(&mut self, u: &M::Control, rng: &mut R) {
        let walk = self.config.gain_walk * u.travel().sqrt();
        for p in &mut self.particles {
            if walk > 0.0 {
                p.gain_error += walk * randn(rng);
            }
            let u = u.with_gain_error(p.gain_error);
            p.pose = self.motion.sample(&p.pose, &u, rng);
        }
    }

    /// The weighted mean of the particles' [`GridParticle::gain_error`].
    pub fn mean_gain_error(&self) -> f64 {
        self.particles
            .iter()
            .map(|p| p.log_weight.exp() * p.gain_error)
            .sum()
    }

    /// One step: predict with `u`; with a reading, weigh every particle by the reading's
    /// likelihood in its map, map the reading, and resample as configured.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        u: &M::Control,
        reading: Option<&S::Reading>,
        rng: &mut R,
    ) -> StepInfo {
        self.predict(u, rng);
        let Some(z) = reading else {
            return StepInfo {
                effective_sample_size: effective_sample_size(&self.weights()),
                resampled: false,
                degenerate: false,
            };
        };
        let k = self.config.likelihood_exponent;
        let mut lws: Vec<f64> = self
            .particles
            .iter()
            .map(|p| p.log_weight + k * self.sensor.log_likelihood(&p.map, &p.pose, z))
            .collect();
        let total = log_sum_exp(&lws);
        let degenerate = !total.is_finite();
        if !degenerate {
            for lw in &mut lws {
                *lw -= total;
            }
        } else {
            let uniform = -(lws.len() as f64).ln();
            lws.iter_mut().for_each(|lw| *lw = uniform);
        }
        for (p, lw) in self.particles.iter_mut().zip(lws) {
            p.log_weight = lw;
            self.sensor.integrate(&mut p.map, &p.pose, z);
        }
        let weights = self.weights();
        let ess = effective_sample_size(&weights);
        let n = self.particles.len();
        let resample = match self.config.resample {
            ResampleMode::Always => true,
            ResampleMode::Never => false,
            ResampleMode::EffectiveBelow(f) => ess < f * n as f64,
        };
        if resample {
            let lw = -(n as f64).ln();
            let chosen = systematic(&weights, n, rng);
            self.particles = chosen
                .into_iter()
                .map(|i| GridParticle {
                    log_weight: lw,
                    ..self.particles[i].clone()
                })
                .collect();
        }
        StepInfo {
            effective_sample_size: ess,
            resampled: resample,
            degenerate,
        }
    }

    /// The weighted-mean pose (heading by the circular mean).
    pub fn mean_pose(&self) -> Pose {
        let (mut x, mut y) = (0.0, 0.0);
        for p in &self.particles {
            let w = p.log_weight.exp();
            x += w * p.pose.x;
            y += w * p.pose.y;
        }
        let th = circular_mean(
            self.particles
                .iter()
                .map(|p| (p.pose.theta, p.log_weight.exp())),
        );
        Pose::new(x, y, th)
    }

    /// The weighted covariance of the poses about [`mean_pose`](Self::mean_pose).
    pub fn pose_covariance(&self) -> Matrix3<f64> {
        let mean = self.mean_pose();
        self.particles.iter().fold(Matrix3::zeros(), |acc, p| {
            let e = pose_error(&p.pose, &mean);
            acc + e * e.transpose() * p.log_weight.exp()
        })
    }

    /// The particle with the largest weight (the first on ties): its map is the most likely map.
    pub fn best_particle(&self) -> &GridParticle {
        let mut best = &self.particles[0];
        for p in &self.particles[1..] {
            if p.log_weight > best.log_weight {
                best = p;
            }
        }
        best
    }

    /// Bytes the particles' cells take: distinct tiles (shared ones once) plus every particle's
    /// tile pointers.
    pub fn map_bytes(&self) -> usize {
        let tiles = OccupancyGrid::distinct_tiles(self.particles.iter().map(|p| &p.map));
        let g = &self.config.geometry;
        let pointers = g.width.div_ceil(super::TILE) * g.height.div_ceil(super::TILE);
        tiles * tile_bytes() + self.particles.len() * pointers * std::mem::size_of::<usize>()
    }
}

#[cfg(test)]
mod tests {
    use super::super::sensor::{Beam, Rangefinder};
    use super::super::LogOdds;
    use super::*;
    use crate::{DiffDrive, WheelTravel};
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    /// Ranges in a 400 × 300 box (walls at x = 0, 400, y = 0, 300) from `pose`, 12 beams.
    fn scan(pose: &Pose) -> Vec<Beam> {
        (0..12)
            .map(|i| {
                let a = i as f64 * std::f64::consts::TAU / 12.0;
                let t = pose.theta + a;
                let (s, c) = t.sin_cos();
                let tx = if c > 1e-9 {
                    (400.0 - pose.x) / c
                } else if c < -1e-9 {
                    -pose.x / c
                } else {
                    f64::INFINITY
                };
                let ty = if s > 1e-9 {
                    (300.0 - pose.y) / s
                } else if s < -1e-9 {
                    -pose.y / s
                } else {
                    f64::INFINITY
                };
                let r = tx.min(ty);
                Beam {
                    x: 0.0,
                    y: 0.0,
                    angle: a,
                    range: (r < 150.0).then_some(r),
                }
            })
            .collect()
    }

    /// The rangefinder of the filter tests: 150 mm, σ 4 mm, 5 % random readings.
    fn test_rangefinder() -> Rangefinder {
        Rangefinder {
            max_range: 150.0,
            sigma: 4.0,
            random: 0.05,
            log_odds: LogOdds::default(),
        }
    }

    #[test]
    fn a_biased_odometry_is_corrected_by_the_map() {
        let motion = DiffDrive {
            wheel_base: 53.0,
            noise_per_mm: 0.05,
            noise_floor_mm: 0.2,
        };
        let sensor = test_rangefinder();
        let config = GridConfig {
            particles: 60,
            resample: ResampleMode::EffectiveBelow(0.5),
            geometry: GridGeometry::centred(200.0, 150.0, 250.0, 5.0),
            likelihood_exponent: 0.5,
            gain_spread: 0.0,
            gain_walk: 0.0,
        };
        let start = Pose::new(120.0, 100.0, 0.0);
        let mut slam = GridSlam::new(motion, sensor, config, start).unwrap();
        let mut rng = StdRng::seed_from_u64(3);
        // The robot drives 10 mm a step; its left wheel really travels 4 % more than counted.
        let mut truth = start;
        let mut odometry = start;
        let exact = DiffDrive {
            noise_per_mm: 0.0,
            noise_floor_mm: 0.0,
            ..motion
        };
        for k in 0..120 {
            let u = if k % 20 < 15 {
                WheelTravel {
                    left: 10.0,
                    right: 10.0,
                }
            } else {
                WheelTravel {
                    left: -8.0,
                    right: 8.0,
                }
            };
            truth = exact.predict(
                &truth,
                &WheelTravel {
                    left: u.left * 1.04,
                    right: u.right,
                },
            );
            odometry = exact.predict(&odometry, &u);
            slam.step(&u, Some(&scan(&truth)), &mut rng);
        }
        let est = slam.mean_pose();
        let err = (est.x - truth.x).hypot(est.y - truth.y);
        let odo = (odometry.x - truth.x).hypot(odometry.y - truth.y);
        assert!(err < 0.5 * odo, "SLAM {err:.1} mm, odometry {odo:.1} mm");
        assert!(slam.map_bytes() > 0);
        for bad in [
            GridConfig {
                particles: 0,
                ..config
            },
            GridConfig {
                gain_spread: 0.6,
                ..config
            },
        ] {
            assert!(GridSlam::new(motion, sensor, bad, start).is_err());
        }
        let spread = GridSlam::new(
            motion,
            sensor,
            GridConfig {
                gain_spread: 0.02,
                ..config
            },
            start,
        )
        .unwrap();
        let errors: Vec<f64> = spread.particles().iter().map(|p| p.gain_error).collect();
        assert!((errors[0] + 0.02 * 59.0 / 60.0).abs() < 1e-12, "{errors:?}");
        assert!(spread.mean_gain_error().abs() < 1e-12);
    }

    #[test]
    fn the_gain_walk_keeps_the_gain_errors_apart_through_resampling() {
        let motion = DiffDrive {
            wheel_base: 53.0,
            noise_per_mm: 0.03,
            noise_floor_mm: 0.1,
        };
        let sensor = test_rangefinder();
        let distinct = |walk: f64| {
            let config = GridConfig {
                particles: 40,
                resample: ResampleMode::Always,
                geometry: GridGeometry::centred(200.0, 150.0, 250.0, 5.0),
                likelihood_exponent: 1.0,
                gain_spread: 0.02,
                gain_walk: walk,
            };
            let start = Pose::new(120.0, 100.0, 0.0);
            let mut slam = GridSlam::new(motion, sensor, config, start).unwrap();
            let mut rng = StdRng::seed_from_u64(5);
            let u = WheelTravel {
                left: 2.0,
                right: 2.0,
            };
            let mut pose = start;
            for _ in 0..60 {
                pose = motion.predict(&pose, &u);
                slam.step(&u, Some(&scan(&pose)), &mut rng);
            }
            let mut g: Vec<f64> = slam.particles().iter().map(|p| p.gain_error).collect();
            g.sort_by(f64::total_cmp);
            g.dedup();
            g.len()
        };
        // Resampled every step, constant gain errors thin out to a few copies (measured: 1);
        // with the walk only the last resampling's copies share one (measured: 34 of 40).
        let (constant, walking) = (distinct(0.0), distinct(1e-4));
        assert!(constant < 5 && walking > 25, "{constant} {walking}");
        let bad = GridConfig {
            particles: 10,
            resample: ResampleMode::Always,
            geometry: GridGeometry::centred(0.0, 0.0, 250.0, 5.0),
            likelihood_exponent: 1.0,
            gain_spread: 0.0,
            gain_walk: 0.5,
        };
        assert!(GridSlam::new(motion, sensor, bad, Pose::new(0.0, 0.0, 0.0)).is_err());
    }
}
