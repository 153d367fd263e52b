//! How long a move takes and how long the controller waits for it.
//!
//! A C move follows J's trapezoid (spec 2.1); the controller waits [`MOVE_TIME_FACTOR`] times
//! that, plus [`MOVE_TIME_MARGIN`], before calling the robot blocked. A bound by time, not by a
//! number of polls, holds whatever the link speed: 2,000 polls last 0.15 s on an unpaced
//! emulator and about 10 s at 115200 baud, less than one long move.

use std::time::Duration;

use khepera_protocol::WheelProfile;

/// Default shortest time between two K/N polls: the IR refresh period.
pub const DEFAULT_POLL_INTERVAL: Duration = Duration::from_millis(20);

/// The factor on a move's profile time in [`move_time_bound`].
pub const MOVE_TIME_FACTOR: f64 = 1.5;

/// The margin added in [`move_time_bound`]: the link's round trips and the robot's settling.
pub const MOVE_TIME_MARGIN: Duration = Duration::from_secs(2);

/// The time a wheel needs to travel `pulses` with a trapezoid profile (spec 2.1: J's speed in
/// pulses per 10 ms, its acceleration in 1/256 pulse per 10 ms², deceleration = acceleration).
pub fn profile_time(pulses: i64, profile: WheelProfile) -> Duration {
    let d = pulses.unsigned_abs() as f64;
    let v = f64::from(profile.max_speed.max(1));
    let a = f64::from(profile.acceleration.max(1)) / 256.0;
    // Ticks of 10 ms: a triangle when the wheel never reaches v, else a trapezoid.
    let ticks = if d < v * v / a {
        2.0 * (d / a).sqrt()
    } else {
        d / v + v / a
    };
    Duration::from_secs_f64(ticks / 100.0)
}

/// How long the controller waits for a move of `(left, right)` pulses before calling it blocked:
/// [`MOVE_TIME_FACTOR`] × the slower wheel's [`profile_time`] + [`MOVE_TIME_MARGIN`].
pub fn move_time_bound(left: i64, right: i64, profile: WheelProfile) -> Duration {
    let slower = profile_time(left, profile).max(profile_time(right, profile));
    slower.mul_f64(MOVE_TIME_FACTOR) + MOVE_TIME_MARGIN
}

#[cfg(test)]
mod tests {
    use super::*;

    fn profile(max_speed: i32, acceleration: i32) -> WheelProfile {
        WheelProfile {
            max_speed,
            acceleration,
        }
    }

    #[test]
    fn profile_times_by_hand() {
        // (pulses, J speed, J acceleration, seconds). 125 pulses at J,40,96: a triangle,
        // 2·√(125 / 0.375) = 36.5 ticks; 1000 at the reset J,20,64: 2·√(1000 / 0.25) ticks;
        // 12500 pulses: a trapezoid, 12500/40 + 40/0.375 ticks.
        let cases = [
            (0, 40, 96, 0.0),
            (125, 40, 96, 0.365_148),
            (-125, 40, 96, 0.365_148),
            (12_500, 40, 96, 4.191_667),
            (1000, 20, 64, 1.264_911),
        ];
        for (pulses, v, a, want) in cases {
            let got = profile_time(pulses, profile(v, a)).as_secs_f64();
            assert!(
                (got - want).abs() < 1e-3,
                "{pulses} at J {v},{a}: {got} s, want {want} s"
            );
        }
    }

    #[test]
    fn the_bound_follows_the_slower_wheel_with_its_margin() {
        let j = profile(40, 96);
        let bound = move_time_bound(125, 12_500, j);
        let want = 4.191_667 * MOVE_TIME_FACTOR + MOVE_TIME_MARGIN.as_secs_f64();
        assert!((bound.as_secs_f64() - want).abs() < 1e-3, "{bound:?}");
        assert_eq!(move_time_bound(0, 0, j), MOVE_TIME_MARGIN);
    }
}
