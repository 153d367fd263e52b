//! Readings → standard messages: odometry, tf, joint states, the IR ranges and scan, light.
//!
//! `ls0`..`ls7` carry `sensor_msgs/Illuminance` whose `illuminance` is **not lux**: the Khepera
//! reports ambient light inverted (high = dark, ≈ 500 in darkness, spec 4.3) and uncalibrated,
//! so the field holds `max(0, 500 − raw)` (0 = dark, larger = brighter) and `variance` is 0
//! (unknown). The raw readings are on `ambient/raw`.

use super::body::{sensor_pose, wheel_angle, RangeModel, SENSORS, SENSOR_RADIUS_M, WHEEL_JOINTS};
use super::msg::{
    sensor::INFRARED, Header, Illuminance, JointState, LaserScan, Odometry as OdometryMsg, Pose,
    PoseWithCovariance, Range, TFMessage, Time, Transform, TransformStamped, Twist,
    TwistWithCovariance, Vector3,
};
use super::odometry::Odometry;

/// The frame names (REP 105).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frames {
    /// The odometry frame, `odom`.
    pub odom: String,
    /// The robot's body, `base_link`.
    pub base: String,
}

impl Default for Frames {
    fn default() -> Frames {
        Frames {
            odom: "odom".into(),
            base: "base_link".into(),
        }
    }
}

/// The dark level of the ambient readings (spec 4.3).
pub const AMBIENT_DARK: f64 = 500.0;

/// Field of view of an IR sensor: the half-power width of its cos² angular response, 90°.
pub const IR_FIELD_OF_VIEW: f32 = std::f32::consts::FRAC_PI_2;

/// Angular step of the `scan` built from the eight sensors.
pub const SCAN_STEP_DEG: f64 = 5.0;

/// `nav_msgs/Odometry` of the integrator's state.
pub fn odometry(odo: &Odometry, stamp: Time, frames: &Frames) -> OdometryMsg {
    let p = odo.pose();
    let (v, w) = odo.twist();
    OdometryMsg {
        header: Header::new(stamp, &frames.odom),
        child_frame_id: frames.base.clone(),
        pose: PoseWithCovariance {
            pose: Pose::planar(p.x, p.y, p.yaw),
            covariance: odo.pose_covariance(),
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 {
                    x: v,
                    y: 0.0,
                    z: 0.0,
                },
                angular: Vector3 {
                    x: 0.0,
                    y: 0.0,
                    z: w,
                },
            },
            covariance: odo.twist_covariance(),
        },
    }
}

/// One transform `parent` → `child` at `(x, y, yaw)`.
pub fn transform(
    stamp: Time,
    parent: &str,
    child: &str,
    x: f64,
    y: f64,
    yaw: f64,
) -> TransformStamped {
    TransformStamped {
        header: Header::new(stamp, parent),
        child_frame_id: child.to_string(),
        transform: Transform::planar(x, y, yaw),
    }
}

/// `odom` → `base_link`.
pub fn odom_tf(odo: &Odometry, stamp: Time, frames: &Frames) -> TFMessage {
    let p = odo.pose();
    TFMessage {
        transforms: vec![transform(
            stamp,
            &frames.odom,
            &frames.base,
            p.x,
            p.y,
            p.yaw,
        )],
    }
}

/// The static `base_link` → `ps0`..`ps7` transforms (for `tf_static`).
pub fn sensor_tfs(stamp: Time, frames: &Frames) -> TFMessage {
    TFMessage {
        transforms: (0..SENSORS)
            .map(|i| {
                let (x, y, yaw) = sensor_pose(i);
                transform(stamp, &frames.base, &format!("ps{i}"), x, y, yaw)
            })
            .collect(),
    }
}

/// The wheels as joints: angle rad, speed rad/s.
pub fn joint_state(
    counters: (i32, i32),
    odo: &Odometry,
    stamp: Time,
    mm_per_pulse: f64,
) -> JointState {
    let (vl, vr) = odo.wheel_speeds();
    // Wheel speed → joint speed: one revolution is 600 pulses of `mm_per_pulse`.
    let rad_per_m = wheel_angle(1000.0 / mm_per_pulse);
    JointState {
        header: Header::new(stamp, ""),
        name: WHEEL_JOINTS.iter().map(|s| s.to_string()).collect(),
        position: vec![
            wheel_angle(f64::from(counters.0)),
            wheel_angle(f64::from(counters.1)),
        ],
        velocity: vec![vl * rad_per_m, vr * rad_per_m],
        effort: Vec::new(),
    }
}

/// `ps<i>`'s `sensor_msgs/Range`: the model's range, `max_range` when nothing is seen.
pub fn range(i: usize, reading: u16, model: &RangeModel, stamp: Time) -> Range {
    let max = model.max_range();
    Range {
        header: Header::new(stamp, &format!("ps{i}")),
        radiation_type: INFRARED,
        field_of_view: IR_FIELD_OF_VIEW,
        min_range: model.min_range() as f32,
        max_range: max as f32,
        range: model.range(reading).unwrap_or(max) as f32,
    }
}

/// A 360° `LaserScan` in `base_link` from the eight readings: each sensor's hit point lands in
/// the 5° bin of its direction from the centre, its range from the centre (the nearest wins a
/// shared bin); a sensor that sees nothing puts `+inf` in its bin (REP 117), bins no sensor
/// covers are NaN.
pub fn scan(
    readings: &[u16; SENSORS],
    model: &RangeModel,
    stamp: Time,
    frames: &Frames,
    scan_time: f32,
) -> LaserScan {
    let step = SCAN_STEP_DEG.to_radians();
    let bins = (360.0 / SCAN_STEP_DEG).round() as usize;
    let angle_min = -std::f64::consts::PI;
    let mut ranges = vec![f32::NAN; bins];
    let bin = |angle: f64| ((angle - angle_min) / step).round() as usize % bins;
    for (i, reading) in readings.iter().enumerate() {
        let (sx, sy, dir) = sensor_pose(i);
        match model.range(*reading) {
            Some(d) => {
                let (x, y) = (sx + d * dir.cos(), sy + d * dir.sin());
                let r = x.hypot(y) as f32;
                let b = bin(y.atan2(x));
                if ranges[b].is_nan() || ranges[b] > r {
                    ranges[b] = r;
                }
            }
            None => {
                let b = bin(dir.sin().atan2(dir.cos()));
                if ranges[b].is_nan() {
                    ranges[b] = f32::INFINITY;
                }
            }
        }
    }
    LaserScan {
        header: Header::new(stamp, &frames.base),
        angle_min: angle_min as f32,
        angle_max: (angle_min + step * (bins - 1) as f64) as f32,
        angle_increment: step as f32,
        time_increment: 0.0,
        scan_time,
        range_min: SENSOR_RADIUS_M as f32,
        range_max: (SENSOR_RADIUS_M + model.max_range()) as f32,
        ranges,
        intensities: Vec::new(),
    }
}

/// `ls<i>`'s `sensor_msgs/Illuminance` (see the module docs: not lux).
pub fn illuminance(i: usize, raw: u16, stamp: Time) -> Illuminance {
    Illuminance {
        header: Header::new(stamp, &format!("ps{i}")),
        illuminance: (AMBIENT_DARK - f64::from(raw)).max(0.0),
        variance: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_report_max_range_when_nothing_is_seen() {
        let m = RangeModel::default();
        let r = range(3, 40, &m, Time::default());
        assert_eq!(r.range, r.max_range);
        assert_eq!(r.radiation_type, INFRARED);
        assert_eq!(r.header.frame_id, "ps3");
        let near = range(3, 1000, &m, Time::default());
        assert!(near.range < 0.012 && near.range >= near.min_range);
    }

    #[test]
    fn scan_puts_each_sensor_in_its_direction() {
        let m = RangeModel::default();
        let mut readings = [0u16; SENSORS];
        readings[2] = 1000; // front left, close
        let s = scan(&readings, &m, Time::default(), &Frames::default(), 0.05);
        assert_eq!(s.ranges.len(), 72);
        let finite: Vec<(usize, f32)> = s
            .ranges
            .iter()
            .copied()
            .enumerate()
            .filter(|(_, r)| r.is_finite())
            .collect();
        assert_eq!(finite.len(), 1, "{:?}", s.ranges);
        let (b, r) = finite[0];
        let angle = s.angle_min + s.angle_increment * b as f32;
        assert!((angle.to_degrees() - 10.0).abs() <= 5.0, "{angle}");
        assert!(r > 0.036 && r < 0.05, "{r}");
        assert_eq!(
            s.ranges.iter().filter(|r| r.is_infinite()).count(),
            6,
            "{:?}",
            s.ranges
        );
    }
}
