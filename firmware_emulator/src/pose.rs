//! [`Pose`]: where the robot is in the world frame.

use std::f64::consts::PI;

/// A pose in the world frame (see [`crate::world`] for the frame): mm, mm, radians.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// x, mm.
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub theta: f64,
}

impl Pose {
    /// A pose.
    pub fn new(x: f64, y: f64, theta: f64) -> Pose {
        Pose { x, y, theta }
    }

    /// The heading wrapped into (−π, π].
    pub fn heading(&self) -> f64 {
        wrap_angle(self.theta)
    }

    /// A point given in the robot frame (x forward, y to the left), in the world frame.
    pub fn to_world(&self, forward: f64, left: f64) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        (
            self.x + forward * c - left * s,
            self.y + forward * s + left * c,
        )
    }
}

/// An angle wrapped into (−π, π].
pub fn wrap_angle(a: f64) -> f64 {
    let mut a = a % (2.0 * PI);
    if a <= -PI {
        a += 2.0 * PI;
    } else if a > PI {
        a -= 2.0 * PI;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_and_frames() {
        let cases = [(0.0, 0.0), (3.0 * PI, PI), (-PI, PI), (1.5 * PI, -0.5 * PI)];
        for (a, want) in cases {
            assert!((wrap_angle(a) - want).abs() < 1e-12, "{a}");
        }
        let p = Pose::new(10.0, 20.0, PI / 2.0);
        let (x, y) = p.to_world(5.0, 1.0);
        assert!((x - 9.0).abs() < 1e-12 && (y - 25.0).abs() < 1e-12);
    }
}
