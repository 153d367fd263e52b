//! Motion models: how a pose moves under a control, with the noise the filter samples from.
//!
//! Every model gives a deterministic [`MotionModel::predict`], a noisy
//! [`MotionModel::sample`] (randomness from the caller's RNG), and the linearisation FastSLAM 2.0
//! needs: the Jacobian with respect to the pose and the process noise mapped into pose space.

use nalgebra::{Matrix2, Matrix3, Matrix3x2, Vector3};
use rand::Rng;

use super::geometry::{randn, wrap_angle};
use super::pose::Pose;

/// A robot's probabilistic motion model `p(s_t | u_t, s_{t-1})`.
pub trait MotionModel {
    /// The control (odometry) the model consumes per step.
    type Control: Clone + std::fmt::Debug;

    /// The noise-free successor pose `h(u, s)`.
    fn predict(&self, pose: &Pose, u: &Self::Control) -> Pose;

    /// A successor pose drawn from the model's noise, all randomness from `rng`.
    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &Self::Control, rng: &mut R) -> Pose;

    /// Replaces every pose of `poses` by a successor drawn under the same control `u`: the same
    /// draws, in order, as [`sample`](Self::sample) pose by pose. Models override it to compute
    /// what depends on the control alone (such as the noise's standard deviations) once.
    fn sample_each<'a, R: Rng + ?Sized>(
        &self,
        poses: impl Iterator<Item = &'a mut Pose>,
        u: &Self::Control,
        rng: &mut R,
    ) {
        for p in poses {
            *p = self.sample(p, u, rng);
        }
    }

    /// FastSLAM 2.0's prediction of many poses under the same control `u`: each pose moved to
    /// its noise-free successor and its covariance `P` to `F P Fᵀ + Q` (`F` the
    /// [`jacobian_pose`](Self::jacobian_pose) and `Q` the [`process_noise`](Self::process_noise)
    /// at the pose before the move). Models override it to compute what depends on the control
    /// alone once; the results are those of the three calls.
    fn propagate_each<'a>(
        &self,
        items: impl Iterator<Item = (&'a mut Pose, &'a mut Matrix3<f64>)>,
        u: &Self::Control,
    ) {
        for (pose, cov) in items {
            let f = self.jacobian_pose(pose, u);
            let q = self.process_noise(pose, u);
            *cov = f * *cov * f.transpose() + q;
            *pose = self.predict(pose, u);
        }
    }

    /// Jacobian of [`predict`](Self::predict) with respect to the pose, `∂h/∂s`.
    fn jacobian_pose(&self, pose: &Pose, u: &Self::Control) -> Matrix3<f64>;

    /// The process noise as a covariance in pose space (for control-space noise, `V M Vᵀ` with
    /// `V = ∂h/∂u`).
    fn process_noise(&self, pose: &Pose, u: &Self::Control) -> Matrix3<f64>;
}

pub(crate) fn map_control_noise(v: &Matrix3x2<f64>, m: &Matrix2<f64>) -> Matrix3<f64> {
    v * m * v.transpose()
}

/// Wheel odometry of a differential-drive robot (the Khepera): the control is the travel of the
/// left and right wheels in mm since the last step (encoder increments times mm per pulse).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiffDrive {
    /// Distance between the wheels' contact points, mm (53 mm on a Khepera II).
    pub wheel_base: f64,
    /// Wheel-travel noise proportional to the travel: std = `per_mm · |d|` (e.g. 0.05).
    pub noise_per_mm: f64,
    /// Wheel-travel noise floor, std in mm, added in quadrature (keeps a stationary robot uncertain).
    pub noise_floor_mm: f64,
}

/// Wheel travel since the last step, in mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelTravel {
    /// Left wheel travel, mm (positive forward).
    pub left: f64,
    /// Right wheel travel, mm (positive forward).
    pub right: f64,
}

impl DiffDrive {
    fn wheel_cov(&self, u: &WheelTravel) -> Matrix2<f64> {
        let var = |d: f64| (self.noise_per_mm * d).powi(2) + self.noise_floor_mm.powi(2);
        Matrix2::new(var(u.left), 0.0, 0.0, var(u.right))
    }

    fn jacobian_control(&self, pose: &Pose, u: &WheelTravel) -> Matrix3x2<f64> {
        let b = self.wheel_base;
        let d = 0.5 * (u.left + u.right);
        let phi = pose.theta + 0.5 * (u.right - u.left) / b;
        let (s, c) = phi.sin_cos();
        Matrix3x2::new(
            0.5 * c + d * s / (2.0 * b),
            0.5 * c - d * s / (2.0 * b),
            0.5 * s - d * c / (2.0 * b),
            0.5 * s + d * c / (2.0 * b),
            -1.0 / b,
            1.0 / b,
        )
    }
}

impl MotionModel for DiffDrive {
    type Control = WheelTravel;

    fn predict(&self, pose: &Pose, u: &WheelTravel) -> Pose {
        let d = 0.5 * (u.left + u.right);
        let dth = (u.right - u.left) / self.wheel_base;
        let phi = pose.theta + 0.5 * dth;
        Pose::new(
            pose.x + d * phi.cos(),
            pose.y + d * phi.sin(),
            wrap_angle(pose.theta + dth),
        )
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &WheelTravel, rng: &mut R) -> Pose {
        let cov = self.wheel_cov(u);
        let noisy = WheelTravel {
            left: u.left + cov[(0, 0)].sqrt() * randn(rng),
            right: u.right + cov[(1, 1)].sqrt() * randn(rng),
        };
        self.predict(pose, &noisy)
    }

    fn jacobian_pose(&self, pose: &Pose, u: &WheelTravel) -> Matrix3<f64> {
        let d = 0.5 * (u.left + u.right);
        let phi = pose.theta + 0.5 * (u.right - u.left) / self.wheel_base;
        Matrix3::new(
            1.0,
            0.0,
            -d * phi.sin(),
            0.0,
            1.0,
            d * phi.cos(),
            0.0,
            0.0,
            1.0,
        )
    }

    fn process_noise(&self, pose: &Pose, u: &WheelTravel) -> Matrix3<f64> {
        map_control_noise(&self.jacobian_control(pose, u), &self.wheel_cov(u))
    }
}

/// Pose increments in the world frame with additive Gaussian noise (the report's synthetic data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseIncrement {
    /// Noise standard deviations `(x, y, heading)` per step.
    pub std: Vector3<f64>,
}

impl MotionModel for PoseIncrement {
    type Control = Vector3<f64>;

    fn predict(&self, pose: &Pose, u: &Vector3<f64>) -> Pose {
        Pose::new(pose.x + u.x, pose.y + u.y, wrap_angle(pose.theta + u.z))
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &Vector3<f64>, rng: &mut R) -> Pose {
        let n = Vector3::new(randn(rng), randn(rng), randn(rng)).component_mul(&self.std);
        self.predict(pose, &(u + n))
    }

    fn jacobian_pose(&self, _pose: &Pose, _u: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::identity()
    }

    fn process_noise(&self, _pose: &Pose, _u: &Vector3<f64>) -> Matrix3<f64> {
        Matrix3::from_diagonal(&self.std.component_mul(&self.std))
    }
}
