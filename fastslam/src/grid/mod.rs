//! # Grid FastSLAM
//!
//! A Rao-Blackwellised particle filter whose particles carry an occupancy grid each instead of
//! landmarks (Hähnel, Burgard, Fox and Thrun 2003; Grisetti, Stachniss and Burgard's GMapping):
//! a particle's pose is drawn from the [`MotionModel`](super::MotionModel), its weight multiplied
//! by the likelihood of the reading in its own map, and the reading is then added to that map in
//! log-odds. The sensor enters through the [`GridSensor`] trait (likelihood and inverse model);
//! [`Rangefinder`] is a beam model for range sensors.
//!
//! Maps are tiled and copy-on-write ([`OccupancyGrid`]): resampling copies a pointer per tile,
//! a write copies the one tile it touches, so memory grows with what particles change.
//!
//! ```
//! use khepera_fastslam::grid::{Beam, GridConfig, GridGeometry, GridSlam, LogOdds, Rangefinder};
//! use khepera_fastslam::{DiffDrive, Pose, ResampleMode, WheelTravel};
//! use rand::{rngs::StdRng, SeedableRng};
//!
//! let motion = DiffDrive { wheel_base: 53.0, noise_per_mm: 0.03, noise_floor_mm: 0.1 };
//! let sensor = Rangefinder { max_range: 100.0, sigma: 3.0, random: 0.05, log_odds: LogOdds::default() };
//! let config = GridConfig {
//!     particles: 20,
//!     resample: ResampleMode::EffectiveBelow(0.5),
//!     geometry: GridGeometry::centred(0.0, 0.0, 500.0, 10.0),
//!     likelihood_exponent: 1.0,
//!     gain_spread: 0.0,
//!     gain_walk: 0.0,
//! };
//! let mut slam = GridSlam::new(motion, sensor, config, Pose::new(0.0, 0.0, 0.0)).unwrap();
//! let mut rng = StdRng::seed_from_u64(7);
//! for k in 0..10 {
//!     // A wall 80 mm ahead of the start, seen straight ahead.
//!     let beam = Beam { x: 0.0, y: 0.0, angle: 0.0, range: Some(75.0 - 5.0 * k as f64) };
//!     slam.step(&WheelTravel { left: 5.0, right: 5.0 }, Some(&[beam][..]), &mut rng);
//! }
//! let best = &slam.best_particle().map;
//! assert!(best.log_odds_at(85.0, 0.0) > 0.0 && best.log_odds_at(40.0, 0.0) < 0.0);
//! ```

mod filter;
mod occupancy;
mod sensor;

pub use filter::{GainError, GridConfig, GridParticle, GridSlam};
pub use occupancy::{tile_bytes, Cast, GridGeometry, LogOdds, OccupancyGrid, MAX_CELLS, TILE};
pub use sensor::{to_world, update_ray, Beam, GridSensor, Rangefinder};
