//! Response curves: distance → reading, piecewise linear through documented points.

// The white-paper proximity response (spec 4.3) lives in the protocol crate, shared with the
// client side; the model rescales its lit-room residual (80 at 100 mm) to its own.
use khepera_protocol::units::proximity_signal_at;

/// Ambient response to a lamp straight ahead, (distance mm, reading): the RoadNarrows table
/// (spec 4.3, a 50 W lamp), extended linearly to 10 at 10 mm and to 500 (dark) at 1.5 m.
pub const AMBIENT_POINTS: [(f64, f64); 9] = [
    (10.0, 10.0),
    (75.0, 75.0),
    (100.0, 100.0),
    (200.0, 250.0),
    (400.0, 375.0),
    (550.0, 400.0),
    (750.0, 425.0),
    (900.0, 450.0),
    (1500.0, 500.0),
];

fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    let first = points[0];
    let last = points[points.len() - 1];
    if x <= first.0 {
        return first.1;
    }
    if x >= last.0 {
        return last.1;
    }
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if x <= x1 {
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0);
        }
    }
    last.1
}

/// The signal part of the proximity response, 0..1: 1 at ≤ 8 mm (saturated), 0 at the 100 mm
/// range and beyond. `residual + signal · (1023 − residual)` is the on-axis reading.
pub fn proximity_curve(distance_mm: f64) -> f64 {
    proximity_signal_at(distance_mm)
}

/// The ambient reading with a lamp `distance_mm` straight ahead (R0 of spec 6.6).
pub fn ambient_curve(distance_mm: f64) -> f64 {
    interpolate(&AMBIENT_POINTS, distance_mm)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn curves_pass_through_their_points_and_are_monotone() {
        let cases = [(5.0, 1.0), (10.0, 0.9756), (100.0, 0.0), (150.0, 0.0)];
        for (d, want) in cases {
            assert!((proximity_curve(d) - want).abs() < 1e-3, "{d}");
        }
        let mut last = f64::INFINITY;
        for d in 0..=120 {
            let v = proximity_curve(f64::from(d));
            assert!(v <= last + 1e-12, "not monotone at {d}");
            last = v;
        }
        assert!((ambient_curve(100.0) - 100.0).abs() < 1e-9);
        assert!((ambient_curve(5000.0) - 500.0).abs() < 1e-9);
    }
}
