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

/// Number of IR sensors (proximity and ambient), in the `N`/`O` reply order.
pub const IR_SENSORS: usize = 8;

/// Where each IR sensor sits on the body circle, degrees counter-clockwise from forward, in the
/// `N`/`O` order (KiKS `KIKS_PROXIMITY_POSITIONS`, spec 4.2 and 6.4).
pub const IR_PLACEMENT_DEG: [f64; IR_SENSORS] =
    [68.0, 43.0, 13.0, -13.0, -43.0, -68.0, -158.0, 158.0];

/// Where each IR sensor points, degrees counter-clockwise from forward (KiKS
/// `KIKS_PROXIMITY_DIRECTIONS`, spec 4.2).
pub const IR_DIRECTION_DEG: [f64; IR_SENSORS] =
    [90.0, 45.0, 10.0, -10.0, -45.0, -90.0, 180.0, 180.0];

/// How far outside the body's circle the IR sensors sit, mm (KiKS).
pub const IR_OUTSIDE_BODY_MM: f64 = 1.0;

/// One IR sensor's mounting in the robot frame (x forward, y left).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IrMount {
    /// Forward of the wheel axle's centre, mm.
    pub x: f64,
    /// Left of it, mm.
    pub y: f64,
    /// Pointing direction, rad, counter-clockwise from forward.
    pub direction: f64,
}

/// IR sensor `i`'s mount on a round body of `body_diameter_mm`.
pub fn ir_mount(i: usize, body_diameter_mm: f64) -> IrMount {
    let radius = body_diameter_mm / 2.0 + IR_OUTSIDE_BODY_MM;
    let placement = IR_PLACEMENT_DEG[i].to_radians();
    IrMount {
        x: radius * placement.cos(),
        y: radius * placement.sin(),
        direction: IR_DIRECTION_DEG[i].to_radians(),
    }
}

/// The eight IR sensors' mounts on a round body of `body_diameter_mm`, in the `N`/`O` order.
pub fn ir_mounts(body_diameter_mm: f64) -> [IrMount; IR_SENSORS] {
    std::array::from_fn(|i| ir_mount(i, body_diameter_mm))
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

/// [`PROXIMITY_RESPONSE`] from its saturation point (8 mm, 1023) on.
const RESPONSE_FROM_SATURATION: &[(f64, f64)] = PROXIMITY_RESPONSE.split_at(1).1;

/// The white-paper response at `mm` from the sensor as a share of its span: 1 at saturation
/// (8 mm or closer), 0 at the residual's distance (100 mm) or farther, linear between the
/// table's points.
pub fn proximity_signal_at(mm: f64) -> f64 {
    let table = RESPONSE_FROM_SATURATION;
    let (top, floor) = (table[0].1, table[table.len() - 1].1);
    let reading = if mm <= table[0].0 {
        top
    } else {
        table.windows(2).find(|w| mm <= w[1].0).map_or(floor, |w| {
            let ((d0, v0), (d1, v1)) = (w[0], w[1]);
            v0 + (v1 - v0) * (mm - d0) / (d1 - d0)
        })
    };
    ((reading - floor) / (top - floor)).clamp(0.0, 1.0)
}

/// The distance, mm, at which [`proximity_signal_at`] gives `signal` (clamped to 0..1): 8 mm at
/// 1, 100 mm at 0.
pub fn proximity_distance_for(signal: f64) -> f64 {
    let table = RESPONSE_FROM_SATURATION;
    let (top, floor) = (table[0].1, table[table.len() - 1].1);
    let reading = floor + signal.clamp(0.0, 1.0) * (top - floor);
    table
        .windows(2)
        .find(|w| reading >= w[1].1)
        .map_or(table[table.len() - 1].0, |w| {
            let ((d0, v0), (d1, v1)) = (w[0], w[1]);
            d0 + (d1 - d0) * (v0 - reading) / (v0 - v1)
        })
}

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

    #[test]
    fn the_response_and_its_inverse_agree_with_the_table() {
        assert!(close(proximity_signal_at(0.0), 1.0));
        assert!(close(proximity_signal_at(100.0), 0.0));
        assert!(close(proximity_signal_at(250.0), 0.0));
        assert!(close(
            proximity_signal_at(20.0),
            (450.0 - 80.0) / (1023.0 - 80.0)
        ));
        assert!(close(proximity_distance_for(1.5), 8.0));
        assert!(close(proximity_distance_for(-1.0), 100.0));
        for mm in (8..=100).map(f64::from) {
            let back = proximity_distance_for(proximity_signal_at(mm));
            assert!((back - mm).abs() < 1e-9, "{mm} mm came back as {back}");
        }
    }

    #[test]
    fn ir_mounts_sit_one_mm_outside_the_body() {
        for (i, (mount, degrees)) in ir_mounts(70.0).iter().zip(IR_DIRECTION_DEG).enumerate() {
            assert!(close(mount.x.hypot(mount.y), 36.0), "sensor {i}");
            assert!(close(mount.direction, degrees.to_radians()));
        }
        let front_left = ir_mount(2, 70.0);
        assert!(
            front_left.x > 0.0 && front_left.y > 0.0,
            "sensor 2 is front left"
        );
    }
}
