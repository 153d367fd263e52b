//! The Khepera II's body in ROS terms (REP 103: metres, radians, x forward, y left): the IR
//! sensors' frames and the proximity reading → range model.
//!
//! Sensor poses are KiKS's (spec 4.2): on the body circle at radius 36 mm (body radius + 1 mm)
//! at placement angles +68, +43, +13, −13, −43, −68, −158, +158°, pointing +90, +45, +10, −10,
//! −45, −90, 180, 180°. The range model inverts the white-paper response curve (spec 4.3, the
//! one the emulator simulates), rescaled to the robot's residual reading.

use khepera_protocol::units::{ir_mount, proximity_distance_for, IR_OUTSIDE_BODY_MM, IR_SENSORS};
use khepera_protocol::RobotUnits;

/// Number of IR sensors.
pub const SENSORS: usize = IR_SENSORS;

/// Radius of the circle the sensors sit on, m.
pub const SENSOR_RADIUS_M: f64 =
    (RobotUnits::KHEPERA_II.body_diameter_mm / 2.0 + IR_OUTSIDE_BODY_MM) / 1000.0;

/// Encoder pulses per wheel revolution (24 per motor turn × 25:1 gearbox, spec 3).
pub const PULSES_PER_REVOLUTION: f64 = 600.0;

/// Joint names in `joint_states` (as epuck_ros2 names them).
pub const WHEEL_JOINTS: [&str; 2] = ["left_wheel_joint", "right_wheel_joint"];

/// Where sensor `i` sits in `base_link`: `(x, y, yaw)`, m and rad.
pub fn sensor_pose(i: usize) -> (f64, f64, f64) {
    let mount = ir_mount(i % SENSORS, RobotUnits::KHEPERA_II.body_diameter_mm);
    (mount.x / 1000.0, mount.y / 1000.0, mount.direction)
}

/// Wheel angle, rad, from encoder pulses.
pub fn wheel_angle(pulses: f64) -> f64 {
    pulses * std::f64::consts::TAU / PULSES_PER_REVOLUTION
}

/// Proximity reading → range along the sensor's axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeModel {
    /// The reading with nothing in range (the emulator's default 30; "below 100" on a robot).
    pub residual: f64,
    /// Readings at or below this mean nothing is seen (`max_range` is reported).
    pub threshold: f64,
}

impl Default for RangeModel {
    fn default() -> RangeModel {
        RangeModel {
            residual: 30.0,
            threshold: 100.0,
        }
    }
}

impl RangeModel {
    /// The shortest range the model gives (saturation), m.
    pub fn min_range(&self) -> f64 {
        proximity_distance_for(1.0) / 1000.0
    }

    /// The range at the threshold: the farthest the model reports, m.
    pub fn max_range(&self) -> f64 {
        self.distance_mm(self.threshold.max(self.residual + 1.0)) / 1000.0
    }

    /// Distance, mm, at which the white-paper curve, rescaled from its residual of 80 to
    /// `residual`, gives `reading`.
    fn distance_mm(&self, reading: f64) -> f64 {
        proximity_distance_for((reading - self.residual) / (1023.0 - self.residual))
    }

    /// The range of one reading, m, or `None` when nothing is seen (at or below the threshold).
    pub fn range(&self, reading: u16) -> Option<f64> {
        let v = f64::from(reading);
        (v > self.threshold).then(|| (self.distance_mm(v) / 1000.0).max(self.min_range()))
    }
}

/// Twist → wheel speed commands, clamped to the firmware's range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveModel {
    /// The robot's units (wheel base 53 mm, 8 mm/s per speed unit).
    pub units: RobotUnits,
    /// The largest |speed| the firmware takes, units of 8 mm/s (D accepts ±127).
    pub max_speed: i32,
}

impl Default for DriveModel {
    fn default() -> DriveModel {
        DriveModel {
            units: RobotUnits::KHEPERA_II,
            max_speed: 127,
        }
    }
}

/// Wheel speeds for `D`, and whether they had to be clamped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WheelCommand {
    /// Left wheel, pulses per 10 ms.
    pub left: i32,
    /// Right wheel, pulses per 10 ms.
    pub right: i32,
    /// The twist asked for more than the firmware allows (or was not finite).
    pub clamped: bool,
}

impl DriveModel {
    /// The wheel speeds for `linear` m/s forward and `angular` rad/s counter-clockwise:
    /// `v ∓ ω·b/2` per wheel, scaled down together (keeping the curvature) when one exceeds
    /// the firmware's limit.
    pub fn wheels(&self, linear: f64, angular: f64) -> WheelCommand {
        if !(linear.is_finite() && angular.is_finite()) {
            return WheelCommand {
                left: 0,
                right: 0,
                clamped: true,
            };
        }
        let half_base = self.units.wheel_base_mm / 2000.0;
        let unit = self.units.speed_unit_mm_s() / 1000.0;
        let left = (linear - angular * half_base) / unit;
        let right = (linear + angular * half_base) / unit;
        let max = f64::from(self.max_speed);
        let peak = left.abs().max(right.abs());
        let scale = if peak > max { max / peak } else { 1.0 };
        WheelCommand {
            left: (left * scale).round() as i32,
            right: (right * scale).round() as i32,
            clamped: scale < 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sensor_frames_sit_on_the_body_circle_facing_out() {
        let cases = [
            (0, 0.0134, 0.0334, 90.0),
            (2, 0.0351, 0.0081, 10.0),
            (6, -0.0334, -0.0135, 180.0),
        ];
        for (i, x, y, yaw) in cases {
            let (px, py, pyaw) = sensor_pose(i);
            assert!(
                (px - x).abs() < 2e-4 && (py - y).abs() < 2e-4,
                "sensor {i}: {px} {py}"
            );
            assert!((pyaw - f64::to_radians(yaw)).abs() < 1e-9);
        }
    }

    #[test]
    fn range_model_inverts_the_response_curve() {
        let m = RangeModel {
            residual: 80.0,
            threshold: 85.0,
        };
        let cases = [(1023, 0.008), (450, 0.020), (190, 0.040), (100, 0.080)];
        for (reading, metres) in cases {
            let r = m.range(reading).unwrap();
            assert!((r - metres).abs() < 1e-3, "{reading}: {r}");
        }
        assert_eq!(m.range(85), None);
        assert_eq!(RangeModel::default().range(60), None);
        let d = RangeModel::default();
        assert!(
            d.max_range() > 0.04 && d.max_range() < 0.06,
            "{}",
            d.max_range()
        );
        assert!(d.range(101).unwrap() <= d.max_range() + 1e-9);
    }

    #[test]
    fn twist_to_wheels_with_the_53_mm_base_and_clamping() {
        let d = DriveModel::default();
        // 0.08 m/s straight: 10 units each.
        assert_eq!(
            d.wheels(0.08, 0.0),
            WheelCommand {
                left: 10,
                right: 10,
                clamped: false
            }
        );
        // 1 rad/s in place: ±26.5 mm/s = ±3.3 units.
        assert_eq!(
            d.wheels(0.0, 1.0),
            WheelCommand {
                left: -3,
                right: 3,
                clamped: false
            }
        );
        // 2 m/s: clamped to 127 (1.016 m/s).
        let c = d.wheels(2.0, 0.0);
        assert_eq!((c.left, c.right, c.clamped), (127, 127, true));
        // Clamping keeps the ratio of the wheels.
        let c = d.wheels(2.0, 10.0);
        assert!(c.clamped && c.right == 127 && c.left > 0 && c.left < 127);
        assert_eq!(
            d.wheels(f64::NAN, 0.0),
            WheelCommand {
                left: 0,
                right: 0,
                clamped: true
            }
        );
    }
}
