//! The robot pose.

use std::ops::{Add, Sub};

use nalgebra::{Vector2, Vector3};

/// A robot pose in the world frame: position `(x, y)` and heading `theta` in radians,
/// counter-clockwise from +x.
///
/// ```
/// use khepera_fastslam::Pose;
/// let p = Pose::new(1.0, 2.0, 0.5);
/// assert_eq!(p.xy().x, 1.0);
/// assert_eq!(Pose::from_vector(&p.to_vector()), p);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Position along the world's x axis.
    pub x: f64,
    /// Position along the world's y axis.
    pub y: f64,
    /// Heading, rad, counter-clockwise from +x (the filter keeps it in `(-π, π]`).
    pub theta: f64,
}

impl Pose {
    /// The origin with heading 0.
    pub const ORIGIN: Pose = Pose::new(0.0, 0.0, 0.0);

    /// A pose from its position and heading.
    #[inline]
    pub const fn new(x: f64, y: f64, theta: f64) -> Self {
        Self { x, y, theta }
    }

    /// The position.
    #[inline]
    pub fn xy(&self) -> Vector2<f64> {
        Vector2::new(self.x, self.y)
    }

    /// The heading, rad (the same as the field `theta`).
    pub fn heading(&self) -> f64 {
        self.theta
    }

    /// `(x, y, θ)` as a column vector, the order of every pose Jacobian and covariance.
    #[inline]
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(self.x, self.y, self.theta)
    }

    /// The pose `(v[0], v[1], v[2])`.
    #[inline]
    pub fn from_vector(v: &Vector3<f64>) -> Self {
        Self::new(v.x, v.y, v.z)
    }

    /// Whether all three values are finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// Adds `(dx, dy, dθ)` component-wise; the heading is not wrapped.
impl Add<Vector3<f64>> for Pose {
    type Output = Pose;

    fn add(self, d: Vector3<f64>) -> Pose {
        Pose::new(self.x + d.x, self.y + d.y, self.theta + d.z)
    }
}

/// Subtracts `(dx, dy, dθ)` component-wise; the heading is not wrapped.
impl Sub<Vector3<f64>> for Pose {
    type Output = Pose;

    fn sub(self, d: Vector3<f64>) -> Pose {
        Pose::new(self.x - d.x, self.y - d.y, self.theta - d.z)
    }
}

impl From<Vector3<f64>> for Pose {
    fn from(v: Vector3<f64>) -> Self {
        Self::from_vector(&v)
    }
}

impl From<Pose> for Vector3<f64> {
    fn from(p: Pose) -> Self {
        p.to_vector()
    }
}
