//! # FastSLAM 1.0 and 2.0, generic over the robot
//!
//! A Rao-Blackwellised particle filter for landmark SLAM (Montemerlo et al. 2002, 2003): each
//! particle holds a pose and its own map of 2×2 landmark EKFs. The robot enters through a
//! [`MotionModel`] (differential drive for the Khepera, Ackermann for Victoria Park, a bicycle
//! for Bailey's simulator, a unicycle for PythonRobotics, world-frame pose increments for the
//! report's synthetic data); measurements are range and bearing ([`RangeBearing`]).
//!
//! * data association known (the observation carries an id) or maximum likelihood with a
//!   new-landmark likelihood `p0` ([`Association`]);
//! * existence counters with negative evidence inside a [`PerceptualRange`];
//! * importance weights in the log domain, normalised by log-sum-exp;
//! * systematic resampling always, never, or below an effective sample size ([`ResampleMode`]);
//! * maps are persistent trees ([`LandmarkMap`]; a particle's is a [`ParticleMap`], whose nodes
//!   the filter's particles share without atomic counts): resampling copies a particle in O(1)
//!   and an update copies O(log K) nodes per touched landmark.
//!
//! Cost per observation and particle: O(log K) with known association. Maximum-likelihood
//! association asks the particle's map for the landmarks near the observation: every tree node
//! keeps the bounding box of its subtree's landmarks (and their largest covariance), so subtrees
//! beyond a conservative bound of the Mahalanobis gate are skipped; the survivors get a cheap
//! Euclidean bound, then the exact gate and likelihood. Because ids follow creation order along
//! the trajectory, subtrees are spatially coherent and a query costs about O(log K + nearby
//! landmarks); the worst case (landmarks created in spatially random order) is still O(K).
//! Negative evidence uses the same query with the perceptual range.
//!
//! Every random draw comes from the `rand::Rng` the caller passes, so a seed replays a run. Any
//! generator works; a fast one made for simulation pays on long runs: `khepera`'s data-set
//! experiments pass rand's `Xoshiro256PlusPlus`, whose draws cost about half of `StdRng`'s
//! (ChaCha12), the two normal draws of each prediction being a large part of a FastSLAM 1.0 step.
//!
//! ```
//! use khepera_fastslam::{
//!     Config, DiffDrive, FastSlam, Observation, Pose, RangeBearing, ResampleMode, WheelTravel,
//! };
//! use rand::{rngs::StdRng, SeedableRng};
//!
//! let motion = DiffDrive { wheel_base: 53.0, noise_per_mm: 0.05, noise_floor_mm: 0.1 };
//! let sensor = RangeBearing::from_std(3.0, 5f64.to_radians()); // mm, rad
//! let config = Config { particles: 50, resample: ResampleMode::EffectiveBelow(0.5), ..Config::default() };
//! let mut slam = FastSlam::new(motion, sensor, config, Pose::new(0.0, 0.0, 0.0)).unwrap();
//! let mut rng = StdRng::seed_from_u64(7);
//! for _ in 0..10 {
//!     let u = WheelTravel { left: 10.0, right: 10.0 };
//!     slam.step(&u, &[Observation::new(40.0, 0.3)], &mut rng);
//! }
//! let pose = slam.mean_pose();
//! assert!((pose.x - 100.0).abs() < 20.0);
//! assert!(!slam.best_map().is_empty());
//! ```

/// The linear algebra crate the API takes and returns (poses, means, covariances).
pub use nalgebra;
/// The random number crate the API samples with (`R: Rng + ?Sized`).
pub use rand;

mod adjust;
mod association;
mod config;
mod error;
mod estimate;
mod filter;
mod geometry;
pub mod grid;
mod map;
mod measurement;
mod motion;
mod pose;
mod resample;
mod stream;
mod trig;
mod vehicle;

pub use config::{p0_from_gate, Algorithm, Association, Config, PerceptualRange};
pub use error::FastSlamError;
pub use filter::{Cloud, FastSlam, Particle, StepInfo};
pub use geometry::{
    circular_mean, gaussian_log_pdf2, log_sum_exp, pose_error, randn, sample_gaussian3, wrap_angle,
};
pub use map::{Atomic, Iter, Landmark, LandmarkMap, Local, ParticleMap, Sharing, MAX_ID};
pub use measurement::{Observation, Prediction, RangeBearing};
pub use motion::{DiffDrive, MotionModel, PoseIncrement, WheelTravel};
pub use pose::Pose;
pub use resample::{effective_sample_size, systematic, systematic_into, ResampleMode};
pub use stream::{merge_by_time, Event, MergeByTime, ZeroOrderHold};
pub use vehicle::{
    Ackermann, Bicycle, SteerControl, SteerNoise, TimedControl, Unicycle, VelocityControl,
};
