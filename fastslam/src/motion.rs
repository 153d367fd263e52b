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

    /// Jacobian of [`predict`](Self::predict) with respect to the pose, `∂h/∂s`.
    fn jacobian_pose(&self, pose: &Pose, u: &Self::Control) -> Matrix3<f64>;

    /// The process noise as a covariance in pose space (for control-space noise, `V M Vᵀ` with
    /// `V = ∂h/∂u`).
    fn process_noise(&self, pose: &Pose, u: &Self::Control) -> Matrix3<f64>;
}

fn map_control_noise(v: &Matrix3x2<f64>, m: &Matrix2<f64>) -> Matrix3<f64> {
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

/// A speed and turn-rate control held for `dt` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityControl {
    /// Forward speed, m/s.
    pub v: f64,
    /// Turn rate, rad/s.
    pub omega: f64,
    /// Duration, s.
    pub dt: f64,
}

/// The unicycle of the PythonRobotics example: `x += dt·v·cos θ`, `y += dt·v·sin θ`,
/// `θ += dt·ω` (the old heading moves the position), noise on `(v, ω)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unicycle {
    /// Speed noise std, m/s.
    pub sigma_v: f64,
    /// Turn-rate noise std, rad/s.
    pub sigma_omega: f64,
}

impl Unicycle {
    fn jacobian_control(&self, pose: &Pose, u: &VelocityControl) -> Matrix3x2<f64> {
        let (s, c) = pose.theta.sin_cos();
        Matrix3x2::new(u.dt * c, 0.0, u.dt * s, 0.0, 0.0, u.dt)
    }
}

impl MotionModel for Unicycle {
    type Control = VelocityControl;

    fn predict(&self, pose: &Pose, u: &VelocityControl) -> Pose {
        Pose::new(
            pose.x + u.dt * pose.theta.cos() * u.v,
            pose.y + u.dt * pose.theta.sin() * u.v,
            wrap_angle(pose.theta + u.dt * u.omega),
        )
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &VelocityControl, rng: &mut R) -> Pose {
        let noisy = VelocityControl {
            v: u.v + self.sigma_v * randn(rng),
            omega: u.omega + self.sigma_omega * randn(rng),
            dt: u.dt,
        };
        self.predict(pose, &noisy)
    }

    fn jacobian_pose(&self, pose: &Pose, u: &VelocityControl) -> Matrix3<f64> {
        let (s, c) = pose.theta.sin_cos();
        Matrix3::new(
            1.0,
            0.0,
            -u.dt * u.v * s,
            0.0,
            1.0,
            u.dt * u.v * c,
            0.0,
            0.0,
            1.0,
        )
    }

    fn process_noise(&self, pose: &Pose, u: &VelocityControl) -> Matrix3<f64> {
        let m = Matrix2::new(self.sigma_v.powi(2), 0.0, 0.0, self.sigma_omega.powi(2));
        map_control_noise(&self.jacobian_control(pose, u), &m)
    }
}

/// A speed and steering-angle control held for `dt` seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SteerControl {
    /// Speed, m/s.
    pub v: f64,
    /// Steering angle, rad.
    pub steer: f64,
    /// Duration, s.
    pub dt: f64,
}

/// The bicycle model of Tim Bailey's simulator: `x += v·dt·cos(g + θ)`, `y += v·dt·sin(g + θ)`,
/// `θ += v·dt·sin(g)/WB`, noise on `(v, g)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bicycle {
    /// Wheel base, m.
    pub wheel_base: f64,
    /// Speed noise std, m/s.
    pub sigma_v: f64,
    /// Steering noise std, rad.
    pub sigma_steer: f64,
}

impl Bicycle {
    fn jacobian_control(&self, pose: &Pose, u: &SteerControl) -> Matrix3x2<f64> {
        let (s, c) = (u.steer + pose.theta).sin_cos();
        let (sg, cg) = u.steer.sin_cos();
        Matrix3x2::new(
            u.dt * c,
            -u.v * u.dt * s,
            u.dt * s,
            u.v * u.dt * c,
            u.dt * sg / self.wheel_base,
            u.v * u.dt * cg / self.wheel_base,
        )
    }
}

impl MotionModel for Bicycle {
    type Control = SteerControl;

    fn predict(&self, pose: &Pose, u: &SteerControl) -> Pose {
        let a = u.steer + pose.theta;
        Pose::new(
            pose.x + u.v * u.dt * a.cos(),
            pose.y + u.v * u.dt * a.sin(),
            wrap_angle(pose.theta + u.v * u.dt * u.steer.sin() / self.wheel_base),
        )
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &SteerControl, rng: &mut R) -> Pose {
        let noisy = SteerControl {
            v: u.v + self.sigma_v * randn(rng),
            steer: u.steer + self.sigma_steer * randn(rng),
            dt: u.dt,
        };
        self.predict(pose, &noisy)
    }

    fn jacobian_pose(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        let (s, c) = (u.steer + pose.theta).sin_cos();
        Matrix3::new(
            1.0,
            0.0,
            -u.v * u.dt * s,
            0.0,
            1.0,
            u.v * u.dt * c,
            0.0,
            0.0,
            1.0,
        )
    }

    fn process_noise(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        let m = Matrix2::new(self.sigma_v.powi(2), 0.0, 0.0, self.sigma_steer.powi(2));
        map_control_noise(&self.jacobian_control(pose, u), &m)
    }
}

/// Guivant and Nebot's Ackermann model of the Victoria Park car. The pose is the *laser's*
/// position and the vehicle heading; the control is the rear-left wheel's encoder speed and the
/// steering angle. With `v_c = v_e / (1 − tan(α)·H/L)`:
/// `x += dt·(v_c cos φ − v_c/L·tan α·(a sin φ + b cos φ))`,
/// `y += dt·(v_c sin φ + v_c/L·tan α·(a cos φ − b sin φ))`, `φ += dt·v_c/L·tan α`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ackermann {
    /// Rear-to-front axle distance L, m.
    pub l: f64,
    /// Encoder wheel offset from the centre line H, m.
    pub h: f64,
    /// Laser ahead of the rear axle a, m.
    pub a: f64,
    /// Laser to the side b, m.
    pub b: f64,
    /// Speed noise std, m/s.
    pub sigma_v: f64,
    /// Steering noise std, rad.
    pub sigma_steer: f64,
}

impl Ackermann {
    /// The Victoria Park car (L = 2.83, H = 0.76, a = 3.78, b = 0.50) with the given noise.
    pub fn victoria_park(sigma_v: f64, sigma_steer: f64) -> Self {
        Self {
            l: 2.83,
            h: 0.76,
            a: 3.78,
            b: 0.50,
            sigma_v,
            sigma_steer,
        }
    }

    fn jacobian_control(&self, pose: &Pose, u: &SteerControl) -> Matrix3x2<f64> {
        let (ev, es) = (1e-6 * (1.0 + u.v.abs()), 1e-7);
        let at = |v: f64, steer: f64| {
            self.raw_predict(pose, &SteerControl { v, steer, dt: u.dt })
                .to_vector()
        };
        let dv = (at(u.v + ev, u.steer) - at(u.v - ev, u.steer)) / (2.0 * ev);
        let ds = (at(u.v, u.steer + es) - at(u.v, u.steer - es)) / (2.0 * es);
        Matrix3x2::from_columns(&[dv, ds])
    }
}

impl Ackermann {
    /// The successor without heading wrapping (smooth for finite differences).
    fn raw_predict(&self, pose: &Pose, u: &SteerControl) -> Pose {
        let tan_a = u.steer.tan();
        let vc = u.v / (1.0 - tan_a * self.h / self.l);
        let (s, c) = pose.theta.sin_cos();
        let k = vc / self.l * tan_a;
        Pose::new(
            pose.x + u.dt * (vc * c - k * (self.a * s + self.b * c)),
            pose.y + u.dt * (vc * s + k * (self.a * c - self.b * s)),
            pose.theta + u.dt * k,
        )
    }
}

impl MotionModel for Ackermann {
    type Control = SteerControl;

    fn predict(&self, pose: &Pose, u: &SteerControl) -> Pose {
        let mut p = self.raw_predict(pose, u);
        p.theta = wrap_angle(p.theta);
        p
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &SteerControl, rng: &mut R) -> Pose {
        let noisy = SteerControl {
            v: u.v + self.sigma_v * randn(rng),
            steer: u.steer + self.sigma_steer * randn(rng),
            dt: u.dt,
        };
        self.predict(pose, &noisy)
    }

    fn jacobian_pose(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        let tan_a = u.steer.tan();
        let vc = u.v / (1.0 - tan_a * self.h / self.l);
        let (s, c) = pose.theta.sin_cos();
        let k = vc / self.l * tan_a;
        Matrix3::new(
            1.0,
            0.0,
            u.dt * (-vc * s - k * (self.a * c - self.b * s)),
            0.0,
            1.0,
            u.dt * (vc * c + k * (-self.a * s - self.b * c)),
            0.0,
            0.0,
            1.0,
        )
    }

    fn process_noise(&self, pose: &Pose, u: &SteerControl) -> Matrix3<f64> {
        let m = Matrix2::new(self.sigma_v.powi(2), 0.0, 0.0, self.sigma_steer.powi(2));
        map_control_noise(&self.jacobian_control(pose, u), &m)
    }
}
