//! The range-bearing measurement model `z = g(m, s) + ε`, `ε ~ N(0, R)`.

use nalgebra::{Matrix2, Matrix2x3, Vector2};

use super::config::PerceptualRange;
use super::geometry::wrap_angle;
use super::pose::Pose;
use super::trig;

/// One range-bearing observation; the bearing is relative to the robot's heading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// `(range, bearing)`, in the units of the poses and radians.
    pub z: Vector2<f64>,
    /// The landmark's identity when the data association is known (simulators), else `None`.
    pub id: Option<usize>,
    /// This observation's own measurement covariance over `(range, bearing)`, used instead of
    /// the sensor's `R` everywhere (association, EKF update, new landmark, FastSLAM 2.0 proposal,
    /// weight); `None` uses `R`. One that is not finite and positive definite makes the filter
    /// ignore the observation.
    pub cov: Option<Matrix2<f64>>,
}

impl Observation {
    /// An observation of an unknown landmark.
    pub fn new(range: f64, bearing: f64) -> Self {
        Self {
            z: Vector2::new(range, bearing),
            id: None,
            cov: None,
        }
    }

    /// An observation of landmark `id` (known data association).
    pub fn with_id(range: f64, bearing: f64, id: usize) -> Self {
        Self {
            z: Vector2::new(range, bearing),
            id: Some(id),
            cov: None,
        }
    }

    /// The same observation with its own measurement covariance `cov` over `(range, bearing)`
    /// (e.g. a sensor model's posterior), used by the filter instead of the sensor's `R`.
    pub fn with_covariance(self, cov: Matrix2<f64>) -> Self {
        Self {
            cov: Some(cov),
            ..self
        }
    }

    /// The covariance the filter uses for this observation: its own, else the sensor's `r`.
    #[inline]
    pub fn covariance_or(&self, r: &Matrix2<f64>) -> Matrix2<f64> {
        self.cov.unwrap_or(*r)
    }

    /// Whether the observation's values (and its covariance, when it has one) are usable: finite,
    /// a non-negative range, a covariance symmetric within rounding and positive definite.
    #[inline]
    pub fn is_valid(&self) -> bool {
        let values_ok = self.z.iter().all(|v| v.is_finite()) && self.z.x >= 0.0;
        values_ok
            && self.cov.is_none_or(|c| {
                c.iter().all(|v| v.is_finite())
                    && (c[(0, 1)] - c[(1, 0)]).abs() <= 1e-9 * (c[(0, 0)].abs() + c[(1, 1)].abs())
                    && c.cholesky().is_some()
            })
    }
}

/// The range-bearing sensor at the pose's position, with measurement noise covariance `r` and
/// the region in which it sees landmarks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBearing {
    /// Measurement noise covariance `R` over `(range, bearing)`.
    pub r: Matrix2<f64>,
    /// Where the sensor sees landmarks: a landmark inside it that a scan does not observe is
    /// *missed* (tentative landmarks are removed, negative evidence counts down). `None`: the
    /// filter cannot tell a miss, so tentative landmarks stay and nothing counts down.
    pub field_of_view: Option<PerceptualRange>,
    /// The radius of an observed landmark as an occluder: a landmark farther away behind it (its
    /// line of sight within this radius) is occluded, not missed. 0: nothing occludes.
    pub occlusion_radius: f64,
}

/// The prediction of one landmark's measurement with its Jacobians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// Predicted `(range, bearing)`.
    pub z: Vector2<f64>,
    /// `∂g/∂m`, with respect to the landmark position.
    pub h_m: Matrix2<f64>,
    /// `∂g/∂s`, with respect to the pose.
    pub h_s: Matrix2x3<f64>,
}

/// A [`Prediction`] before its bearing: the range and both Jacobians.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ranged {
    dx: f64,
    dy: f64,
    /// The predicted range.
    pub range: f64,
    /// `∂g/∂m`.
    pub h_m: Matrix2<f64>,
    /// `∂g/∂s`.
    pub h_s: Matrix2x3<f64>,
}

impl Ranged {
    /// The whole prediction, with the bearing from `pose` (the pose predicted from).
    #[inline]
    pub fn with_bearing(self, pose: &Pose) -> Prediction {
        Prediction {
            z: Vector2::new(
                self.range,
                wrap_angle(trig::atan2(self.dy, self.dx) - pose.theta),
            ),
            h_m: self.h_m,
            h_s: self.h_s,
        }
    }
}

impl RangeBearing {
    /// A sensor with measurement covariance `r` that sees everywhere (no field of view).
    pub fn new(r: Matrix2<f64>) -> Self {
        Self {
            r,
            field_of_view: None,
            occlusion_radius: 0.0,
        }
    }

    /// A sensor with independent range and bearing noise of the given standard deviations.
    pub fn from_std(sigma_range: f64, sigma_bearing: f64) -> Self {
        Self::new(Matrix2::new(
            sigma_range.powi(2),
            0.0,
            0.0,
            sigma_bearing.powi(2),
        ))
    }

    /// The same sensor seeing landmarks only inside `fov`.
    pub fn with_field_of_view(self, fov: PerceptualRange) -> Self {
        Self {
            field_of_view: Some(fov),
            ..self
        }
    }

    /// The same sensor with observed landmarks occluding those behind them within `radius`.
    pub fn with_occlusion_radius(self, radius: f64) -> Self {
        Self {
            occlusion_radius: radius,
            ..self
        }
    }

    /// `g(m, s)` and its Jacobians; `None` when the landmark sits on the sensor (range 0).
    #[inline]
    pub fn predict(&self, pose: &Pose, landmark: &Vector2<f64>) -> Option<Prediction> {
        self.predict_range(pose, landmark)
            .map(|p| p.with_bearing(pose))
    }

    /// [`predict`](Self::predict) but for the bearing (whose `atan2` is its costly part).
    #[inline]
    pub(crate) fn predict_range(&self, pose: &Pose, landmark: &Vector2<f64>) -> Option<Ranged> {
        let dx = landmark.x - pose.x;
        let dy = landmark.y - pose.y;
        let q = dx * dx + dy * dy;
        if q.is_nan() || q <= 1e-18 || !q.is_finite() {
            return None;
        }
        let d = q.sqrt();
        // One division: 1/d = d/q.
        let inv_q = 1.0 / q;
        let inv_d = d * inv_q;
        let (ux, uy, vx, vy) = (dx * inv_d, dy * inv_d, dx * inv_q, dy * inv_q);
        let h_m = Matrix2::new(ux, uy, -vy, vx);
        let h_s = Matrix2x3::new(-ux, -uy, 0.0, vy, -vx, -1.0);
        Some(Ranged {
            dx,
            dy,
            range: d,
            h_m,
            h_s,
        })
    }

    /// The innovation `z − ẑ` with the bearing wrapped to `(-π, π]`.
    #[inline]
    pub fn innovation(z: &Vector2<f64>, z_hat: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(z.x - z_hat.x, wrap_angle(z.y - z_hat.y))
    }

    /// `g⁻¹(z, s)`: the landmark position that would produce `z` from `pose`.
    #[inline]
    pub fn inverse(&self, pose: &Pose, z: &Vector2<f64>) -> Vector2<f64> {
        let a = pose.theta + z.y;
        Vector2::new(pose.x + z.x * a.cos(), pose.y + z.x * a.sin())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn predict_and_inverse_roundtrip() {
        let s = RangeBearing::from_std(0.1, 0.01);
        let cases = [
            (Pose::new(0.0, 0.0, 0.0), Vector2::new(3.0, 4.0)),
            (Pose::new(1.0, -2.0, 3.0), Vector2::new(-5.0, 0.5)),
            (Pose::new(-1.0, 1.0, -3.1), Vector2::new(-1.0, 0.99)),
        ];
        for (pose, lm) in cases {
            let p = s.predict(&pose, &lm).unwrap();
            let back = s.inverse(&pose, &p.z);
            assert!((back - lm).norm() < 1e-9, "{pose:?} {lm:?}");
        }
    }

    #[test]
    fn jacobians_match_finite_differences() {
        let s = RangeBearing::from_std(0.1, 0.01);
        let pose = Pose::new(0.3, -0.2, 0.7);
        let lm = Vector2::new(2.0, 1.5);
        let p = s.predict(&pose, &lm).unwrap();
        let e = 1e-6;
        for i in 0..2 {
            let mut d = Vector2::zeros();
            d[i] = e;
            let num = RangeBearing::innovation(
                &s.predict(&pose, &(lm + d)).unwrap().z,
                &s.predict(&pose, &(lm - d)).unwrap().z,
            ) / (2.0 * e);
            assert!((num - p.h_m.column(i)).norm() < 1e-6);
        }
        for i in 0..3 {
            let mut d = Vector3::zeros();
            d[i] = e;
            let num = RangeBearing::innovation(
                &s.predict(&(pose + d), &lm).unwrap().z,
                &s.predict(&(pose - d), &lm).unwrap().z,
            ) / (2.0 * e);
            assert!((num - p.h_s.column(i)).norm() < 1e-6);
        }
        assert!(s.predict(&pose, &Vector2::new(pose.x, pose.y)).is_none());
    }

    #[test]
    fn innovation_wraps_bearing() {
        let v = RangeBearing::innovation(&Vector2::new(1.0, 3.1), &Vector2::new(1.0, -3.1));
        assert!((v.y - (6.2 - std::f64::consts::TAU)).abs() < 1e-12);
    }
}
