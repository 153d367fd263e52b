//! Wheel odometry from the encoder counters: the pose in `odom`, the twist in `base_link`, and
//! their covariances.
//!
//! The pose covariance is propagated per update with the usual differential-drive Jacobians,
//! each wheel's travel having variance `k·|travel|` (`k` = [`Odometry::wheel_noise`], m per m
//! travelled, squared). The twist's covariance is the speed quantisation: the counters advance
//! in whole pulses, so over `dt` each wheel's speed is uncertain by one pulse / `dt` (uniform,
//! variance `(pulse/dt)²/12`). z, roll and pitch are not measured (a planar robot): their
//! variances are [`UNMEASURED`].

use nalgebra::{Matrix2x3, Matrix3};

use khepera_protocol::RobotUnits;

use super::msg::Covariance;

/// The variance given to what a planar robot does not measure (z, roll, pitch).
pub const UNMEASURED: f64 = 1e6;

/// A planar pose estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Planar {
    /// x in `odom`, m.
    pub x: f64,
    /// y in `odom`, m.
    pub y: f64,
    /// Heading, rad (wrapped to ±π).
    pub yaw: f64,
}

/// The integrator.
#[derive(Debug, Clone)]
pub struct Odometry {
    units: RobotUnits,
    /// Variance of a wheel's travel per metre travelled, m²/m (default 0.03² · 1 mm, as the
    /// SLAM controller's motion model: 3 % of the travel, in m).
    pub wheel_noise: f64,
    last: Option<(i32, i32, f64)>,
    pose: Planar,
    cov: Matrix3<f64>,
    /// Latest wheel speeds, m/s.
    wheel_speed: (f64, f64),
    /// Latest speed quantisation, m/s (one pulse over the last interval).
    speed_step: f64,
}

impl Odometry {
    /// Starts at the origin of `odom` with no uncertainty.
    pub fn new(units: RobotUnits) -> Odometry {
        Odometry {
            units,
            wheel_noise: 0.03 * 0.03 * 1e-3,
            last: None,
            pose: Planar {
                x: 0.0,
                y: 0.0,
                yaw: 0.0,
            },
            cov: Matrix3::zeros(),
            wheel_speed: (0.0, 0.0),
            speed_step: 0.0,
        }
    }

    /// Feeds the counters (pulses) read at `t` seconds; the first call only sets the reference.
    pub fn update(&mut self, left: i32, right: i32, t: f64) {
        let Some((l0, r0, t0)) = self.last.replace((left, right, t)) else {
            return;
        };
        let mpp = self.units.mm_per_pulse / 1000.0;
        let dl = f64::from(left.wrapping_sub(l0)) * mpp;
        let dr = f64::from(right.wrapping_sub(r0)) * mpp;
        let b = self.units.wheel_base_mm / 1000.0;
        let ds = (dl + dr) / 2.0;
        let dth = (dr - dl) / b;
        let mid = self.pose.yaw + dth / 2.0;
        let (s, c) = mid.sin_cos();
        let fx = Matrix3::new(1.0, 0.0, -ds * s, 0.0, 1.0, ds * c, 0.0, 0.0, 1.0);
        let fu = Matrix2x3::new(
            0.5 * c + ds * s / (2.0 * b),
            0.5 * s - ds * c / (2.0 * b),
            -1.0 / b,
            0.5 * c - ds * s / (2.0 * b),
            0.5 * s + ds * c / (2.0 * b),
            1.0 / b,
        )
        .transpose();
        let q = nalgebra::Matrix2::new(
            self.wheel_noise * dl.abs(),
            0.0,
            0.0,
            self.wheel_noise * dr.abs(),
        );
        self.cov = fx * self.cov * fx.transpose() + fu * q * fu.transpose();
        self.pose.x += ds * c;
        self.pose.y += ds * s;
        self.pose.yaw = (self.pose.yaw + dth + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let dt = t - t0;
        if dt > 0.0 {
            self.wheel_speed = (dl / dt, dr / dt);
            self.speed_step = mpp / dt;
        }
    }

    /// The pose in `odom`.
    pub fn pose(&self) -> Planar {
        self.pose
    }

    /// Latest wheel speeds `(left, right)`, m/s.
    pub fn wheel_speeds(&self) -> (f64, f64) {
        self.wheel_speed
    }

    /// Forward speed m/s and turn rate rad/s.
    pub fn twist(&self) -> (f64, f64) {
        let (l, r) = self.wheel_speed;
        ((l + r) / 2.0, (r - l) / (self.units.wheel_base_mm / 1000.0))
    }

    /// The pose covariance over (x, y, z, roll, pitch, yaw).
    pub fn pose_covariance(&self) -> Covariance {
        let mut c = Covariance::diagonal([0.0, 0.0, UNMEASURED, UNMEASURED, UNMEASURED, 0.0]);
        let idx = [0, 1, 5];
        for (i, a) in idx.iter().enumerate() {
            for (j, b) in idx.iter().enumerate() {
                c.0[a * 6 + b] = self.cov[(i, j)];
            }
        }
        c
    }

    /// The twist covariance over (vx, vy, vz, ωx, ωy, ωz) from the speed quantisation.
    pub fn twist_covariance(&self) -> Covariance {
        let wheel = self.speed_step * self.speed_step / 12.0;
        let b = self.units.wheel_base_mm / 1000.0;
        Covariance::diagonal([
            wheel / 2.0,
            1e-9,
            UNMEASURED,
            UNMEASURED,
            UNMEASURED,
            2.0 * wheel / (b * b),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn odo() -> Odometry {
        Odometry::new(RobotUnits::KHEPERA_II)
    }

    #[test]
    fn straight_and_turning_motion_integrate_as_a_differential_drive() {
        let mut o = odo();
        o.update(0, 0, 0.0);
        o.update(1250, 1250, 1.0); // 100 mm straight in 1 s
        let p = o.pose();
        assert!((p.x - 0.1).abs() < 1e-9 && p.y.abs() < 1e-12 && p.yaw.abs() < 1e-12);
        let (v, w) = o.twist();
        assert!((v - 0.1).abs() < 1e-9 && w.abs() < 1e-12);
        // Half a turn in place: each wheel π·b/2 = 83.25 mm.
        let quarter = (std::f64::consts::PI * 53.0 / 2.0 / 0.08).round() as i32;
        o.update(1250 - quarter, 1250 + quarter, 2.0);
        let p = o.pose();
        assert!(
            (p.yaw.abs() - std::f64::consts::PI).abs() < 2e-3,
            "{}",
            p.yaw
        );
        assert!((p.x - 0.1).abs() < 1e-6);
    }

    #[test]
    fn covariance_grows_with_travel_and_is_symmetric() {
        let mut o = odo();
        o.update(0, 0, 0.0);
        let c0 = o.pose_covariance();
        o.update(1250, 1250, 1.0);
        let c1 = o.pose_covariance();
        o.update(2500, 2600, 2.0);
        let c2 = o.pose_covariance();
        assert_eq!(c0.0[0], 0.0);
        assert!(c1.0[0] > 0.0 && c2.0[0] > c1.0[0] && c2.0[35] > c1.0[35]);
        for i in 0..6 {
            for j in 0..6 {
                assert!((c2.0[i * 6 + j] - c2.0[j * 6 + i]).abs() < 1e-15);
            }
        }
        assert_eq!(c2.0[14], UNMEASURED);
    }
}
