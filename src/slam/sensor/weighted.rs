//! The report's simple sensor model (figures 11–14): each active front sensor's reading is
//! quantised to a distance, the range is the mean distance plus the robot's radius, and the
//! bearing is the sensors' directions averaged with weights 1/distance.

use nalgebra::Matrix2;

use super::{report_covariance, AveragedReading, Measurement, FRONT_SENSORS};

/// The weighted-average model with the report's constants.
#[derive(Debug, Clone, PartialEq)]
pub struct Weighted {
    /// Directions of sensors 0..5, degrees counter-clockwise from forward (+80, +45, +5, −5,
    /// −45, −80 in the report).
    pub directions_deg: [f64; FRONT_SENSORS],
    /// Added to the mean quantised distance, mm (25 mm, the report's robot radius).
    pub radius_mm: f64,
    /// A measurement is used only when its range exceeds this, mm (the report's 0.2).
    pub min_range_mm: f64,
    /// The covariance given to the filter.
    pub r: Matrix2<f64>,
}

impl Weighted {
    /// The largest range this model can report: 40 mm (the farthest quantisation step) + 25 mm.
    pub const MAX_RANGE_MM: f64 = 65.0;

    /// The report's model: directions ±80, ±45, ±5 degrees, +25 mm, `R = diag(1, 10·π/180)`.
    pub fn report() -> Weighted {
        Weighted {
            directions_deg: [80.0, 45.0, 5.0, -5.0, -45.0, -80.0],
            radius_mm: 25.0,
            min_range_mm: 0.2,
            r: report_covariance(),
        }
    }

    /// The report's quantisation of one reading to a distance, mm; `None` when the sensor is
    /// inactive (≤ 200). Bands: > 800 → 5, > 600 → 10, > 400 → 20, > 300 → 30, > 200 → 40.
    pub fn quantise(reading: f64) -> Option<f64> {
        const BANDS: [(f64, f64); 5] = [
            (800.0, 5.0),
            (600.0, 10.0),
            (400.0, 20.0),
            (300.0, 30.0),
            (200.0, 40.0),
        ];
        BANDS
            .iter()
            .find(|(above, _)| reading > *above)
            .map(|(_, mm)| *mm)
    }

    /// The measurement, or `None` when no front sensor is active.
    pub fn convert(&self, reading: &AveragedReading) -> Option<Measurement> {
        let active: Vec<(f64, f64)> = reading.values[..FRONT_SENSORS]
            .iter()
            .zip(self.directions_deg)
            .filter_map(|(v, dir)| Weighted::quantise(*v).map(|d| (d, dir.to_radians())))
            .collect();
        if active.is_empty() {
            return None;
        }
        let n = active.len() as f64;
        let range = active.iter().map(|(d, _)| d).sum::<f64>() / n + self.radius_mm;
        let wsum: f64 = active.iter().map(|(d, _)| 1.0 / d).sum();
        let bearing = active.iter().map(|(d, dir)| dir / d).sum::<f64>() / wsum;
        (range > self.min_range_mm).then_some(Measurement {
            range,
            bearing,
            cov: self.r,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_bands() {
        let cases = [
            (1023.0, Some(5.0)),
            (801.0, Some(5.0)),
            (800.0, Some(10.0)),
            (600.5, Some(10.0)),
            (600.0, Some(20.0)),
            (401.0, Some(20.0)),
            (400.0, Some(30.0)),
            (300.0, Some(40.0)),
            (200.1, Some(40.0)),
            (200.0, None),
            (0.0, None),
        ];
        for (v, want) in cases {
            assert_eq!(Weighted::quantise(v), want, "{v}");
        }
    }

    #[test]
    fn weighted_average_table() {
        let m = Weighted::report();
        // (front readings, range, bearing in degrees)
        type Case = ([f64; 6], Option<(f64, f64)>);
        let cases: [Case; 5] = [
            ([0.0; 6], None),
            ([0.0, 0.0, 900.0, 0.0, 0.0, 0.0], Some((30.0, 5.0))),
            // sensors 2 (5 mm) and 3 (10 mm): range 7.5 + 25, bearing (5/5 − 5/10)/(1/5 + 1/10)
            (
                [0.0, 0.0, 900.0, 700.0, 0.0, 0.0],
                Some((32.5, (1.0 - 0.5) / 0.3)),
            ),
            // sensors 0 (40 mm) and 1 (20 mm): range 30 + 25, bearing (80/40 + 45/20)/(1/40 + 1/20)
            (
                [250.0, 500.0, 100.0, 0.0, 0.0, 0.0],
                Some((55.0, (2.0 + 2.25) / 0.075)),
            ),
            ([0.0, 0.0, 0.0, 0.0, 0.0, 350.0], Some((55.0, -80.0))),
        ];
        for (front, want) in cases {
            let mut values = [0.0; 8];
            values[..6].copy_from_slice(&front);
            values[6] = 1000.0; // the back sensors are ignored
            let got = m.convert(&AveragedReading::from_values(values, 5));
            match (got, want) {
                (None, None) => {}
                (Some(g), Some((r, b))) => {
                    assert!((g.range - r).abs() < 1e-9, "{front:?}: range {}", g.range);
                    assert!(
                        (g.bearing.to_degrees() - b).abs() < 1e-9,
                        "{front:?}: bearing {}",
                        g.bearing.to_degrees()
                    );
                    assert_eq!(g.cov, report_covariance());
                }
                (g, w) => panic!("{front:?}: got {g:?}, want {w:?}"),
            }
        }
    }
}
