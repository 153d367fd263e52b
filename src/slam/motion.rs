//! The controller's motion model: the differential drive of [`crate::fastslam::DiffDrive`] with
//! a chance of being blocked.
//!
//! A Khepera that pushes against an obstacle keeps turning its wheels (and counting pulses) while
//! its body stays put, so the encoders overstate the travel. With probability `slip` per step a
//! particle's translation is scaled by 0 (half the time: fully blocked) or by a uniform factor in
//! `[0, 1)` (the rotation is kept: a
//! blocked robot still turns if its wheels differ). Particles that "were blocked" then explain a
//! landmark seen at a constant relative position, and the measurement update selects them; with
//! `slip = 0` this is exactly `DiffDrive`.

use nalgebra::Matrix3;
use rand::{Rng, RngExt};

use crate::fastslam::{wrap_angle, DiffDrive, MotionModel, Pose, WheelTravel};

/// Differential drive that is sometimes blocked.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipDrive {
    /// The wheel odometry and its noise.
    pub drive: DiffDrive,
    /// Probability per step that the body moved less than the wheels (0 = never).
    pub slip: f64,
}

impl MotionModel for SlipDrive {
    type Control = WheelTravel;

    fn predict(&self, pose: &Pose, u: &WheelTravel) -> Pose {
        self.drive.predict(pose, u)
    }

    fn sample<R: Rng + ?Sized>(&self, pose: &Pose, u: &WheelTravel, rng: &mut R) -> Pose {
        let moved = self.drive.sample(pose, u, rng);
        if self.slip > 0.0 && rng.random::<f64>() < self.slip {
            // Half the blocked moves are fully stopped, half partly done.
            let f: f64 = if rng.random::<bool>() {
                0.0
            } else {
                rng.random()
            };
            // Keep the sampled rotation, shrink the translation.
            let (dx, dy) = (moved.x - pose.x, moved.y - pose.y);
            return Pose::new(pose.x + f * dx, pose.y + f * dy, wrap_angle(moved.theta));
        }
        moved
    }

    fn jacobian_pose(&self, pose: &Pose, u: &WheelTravel) -> Matrix3<f64> {
        self.drive.jacobian_pose(pose, u)
    }

    /// The wheel noise plus the blocked hypothesis as along-track variance (for FastSLAM 2.0's
    /// Gaussian proposal): the translation `d` is cut by `1 − f`, `f` = 0 or uniform, so
    /// `E[(d − f d)²] = (1/2 + 1/6) d²` with probability `slip`.
    fn process_noise(&self, pose: &Pose, u: &WheelTravel) -> Matrix3<f64> {
        let d = 0.5 * (u.left + u.right);
        let phi = pose.theta + 0.5 * (u.right - u.left) / self.drive.wheel_base;
        let v = nalgebra::Vector3::new(phi.cos(), phi.sin(), 0.0);
        self.drive.process_noise(pose, u) + v * v.transpose() * (self.slip * (2.0 / 3.0) * d * d)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    #[test]
    fn slip_shortens_some_moves_and_zero_slip_is_diff_drive() {
        let drive = DiffDrive {
            wheel_base: 53.0,
            noise_per_mm: 0.0,
            noise_floor_mm: 0.0,
        };
        let u = WheelTravel {
            left: 10.0,
            right: 10.0,
        };
        let start = Pose::new(0.0, 0.0, 0.0);
        // (slip, expected fraction of shortened moves)
        for (slip, want) in [(0.0, 0.0), (0.2, 0.2), (1.0, 1.0)] {
            let m = SlipDrive { drive, slip };
            let mut rng = StdRng::seed_from_u64(4);
            let n = 4000;
            let short = (0..n)
                .filter(|_| m.sample(&start, &u, &mut rng).x < 10.0 - 1e-9)
                .count();
            let frac = short as f64 / n as f64;
            assert!((frac - want).abs() < 0.03, "slip {slip}: {frac}");
            assert!((m.predict(&start, &u).x - 10.0).abs() < 1e-12);
        }
        // The proposal's along-track variance grows with the slip probability.
        let blocked = SlipDrive { drive, slip: 0.3 }.process_noise(&start, &u);
        assert!(
            (blocked[(0, 0)] - 0.3 * 2.0 / 3.0 * 100.0).abs() < 1e-9
                && blocked[(1, 1)].abs() < 1e-9
        );
        // A turn keeps its rotation when blocked.
        let m = SlipDrive { drive, slip: 1.0 };
        let turn = WheelTravel {
            left: 41.65,
            right: -41.65,
        };
        let p = m.sample(&start, &turn, &mut StdRng::seed_from_u64(1));
        assert!((p.theta + 2.0 * 41.65 / 53.0).abs() < 1e-9 && p.x.abs() < 1e-9);
    }
}
