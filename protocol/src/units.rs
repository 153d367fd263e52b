//! Physical units of the protocol, as a robot-model parameter set (spec 3 and 4.1).

/// The conversion constants between protocol units and SI-like units, for one robot.
///
/// The protocol speaks pulses (position), pulses per 10 ms (speed) and (1/256 pulse) per
/// 10 ms² (acceleration). [`RobotUnits::KHEPERA_II`] holds the values this project uses (spec 7);
/// another robot, or a calibrated one, is a different value of this struct, never a literal
/// scattered in code.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotUnits {
    /// Wheel travel per encoder pulse, mm (0.08; the manual also says 1/12).
    pub mm_per_pulse: f64,
    /// The motor controller's period, s (10 ms: speed is counted in pulses per period).
    pub control_period_s: f64,
    /// Distance between the wheels' contact points, mm (53, the KiKS value).
    pub wheel_base_mm: f64,
    /// Body diameter, mm (70 for a Khepera II).
    pub body_diameter_mm: f64,
}

impl RobotUnits {
    /// The Khepera II as this project models it (spec 3, 4.1 and 7).
    pub const KHEPERA_II: RobotUnits = RobotUnits {
        mm_per_pulse: 0.08,
        control_period_s: 0.01,
        wheel_base_mm: 53.0,
        body_diameter_mm: 70.0,
    };

    /// Pulses to millimetres.
    pub fn pulses_to_mm(&self, pulses: f64) -> f64 {
        pulses * self.mm_per_pulse
    }

    /// Millimetres to pulses (not rounded).
    pub fn mm_to_pulses(&self, mm: f64) -> f64 {
        mm / self.mm_per_pulse
    }

    /// One speed unit (pulse per control period) in mm/s: 8 mm/s for a Khepera II.
    pub fn speed_unit_mm_s(&self) -> f64 {
        self.mm_per_pulse / self.control_period_s
    }

    /// Speed units (pulses per 10 ms) to mm/s.
    pub fn speed_to_mm_s(&self, units: f64) -> f64 {
        units * self.speed_unit_mm_s()
    }

    /// mm/s to speed units (not rounded).
    pub fn mm_s_to_speed(&self, mm_s: f64) -> f64 {
        mm_s / self.speed_unit_mm_s()
    }

    /// One acceleration unit ((1/256 pulse) per period²) in mm/s²: 3.125 mm/s² for a Khepera II.
    pub fn acceleration_unit_mm_s2(&self) -> f64 {
        self.mm_per_pulse / 256.0 / (self.control_period_s * self.control_period_s)
    }

    /// Acceleration units to mm/s².
    pub fn acceleration_to_mm_s2(&self, units: f64) -> f64 {
        units * self.acceleration_unit_mm_s2()
    }

    /// mm/s² to acceleration units (not rounded).
    pub fn mm_s2_to_acceleration(&self, mm_s2: f64) -> f64 {
        mm_s2 / self.acceleration_unit_mm_s2()
    }

    /// The wheel travel of a spin in place by `radians` (right wheel forward for positive,
    /// counter-clockwise angles), mm: a 90° turn is 41.63 mm with a 53 mm wheel base.
    pub fn spin_travel_mm(&self, radians: f64) -> f64 {
        radians * self.wheel_base_mm / 2.0
    }
}

impl Default for RobotUnits {
    fn default() -> Self {
        RobotUnits::KHEPERA_II
    }
}

/// What an `N` proximity reading means physically: the white-paper response, (distance mm,
/// reading), the RoadNarrows table taken from the manual's figures (spec 4.3), saturating at 1023
/// below 8 mm. Its far end (80 at 100 mm) is the residual of a lit room. The emulator simulates
/// it; the ROS 2 node inverts it into ranges.
pub const PROXIMITY_RESPONSE: [(f64, f64); 12] = [
    (0.0, 1023.0),
    (8.0, 1023.0),
    (10.0, 1000.0),
    (20.0, 450.0),
    (30.0, 275.0),
    (40.0, 190.0),
    (50.0, 150.0),
    (60.0, 125.0),
    (70.0, 110.0),
    (80.0, 100.0),
    (90.0, 90.0),
    (100.0, 80.0),
];

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-9
    }

    #[test]
    fn khepera_ii_units_match_the_spec() {
        let u = RobotUnits::KHEPERA_II;
        // Spec 2.1: C,1000,1000 moves 80 mm; speed unit ≈ 8 mm/s; acceleration unit ≈ 3.125 mm/s².
        assert!(close(u.pulses_to_mm(1000.0), 80.0));
        assert!(close(u.mm_to_pulses(80.0), 1000.0));
        assert!(close(u.speed_to_mm_s(1.0), 8.0));
        assert!(close(u.mm_s_to_speed(1016.0), 127.0));
        assert!(close(u.acceleration_to_mm_s2(1.0), 3.125));
        assert!(close(u.mm_s2_to_acceleration(200.0), 64.0));
        assert!((u.spin_travel_mm(std::f64::consts::FRAC_PI_2) - 41.626).abs() < 1e-3);
    }
}
