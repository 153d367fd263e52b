//! Sensor models: averaged IR proximity readings (8 values) to one range-bearing measurement in the
//! robot frame (x forward, y to the left, bearings counter-clockwise from forward).
//!
//! * [`Weighted`]: the report's simple model, a 1/distance-weighted average over the active front
//!   sensors;
//! * [`LookupModel`]: the report's look-up table, matched within ±20 counts per sensor;
//! * [`LikelihoodModel`]: beyond the report, every sensor's reading scored against the reading each
//!   landmark position would produce (the calibrated table, interpolated, as forward model), giving
//!   a measurement with a covariance taken from that likelihood.

mod likelihood;
mod table;
mod weighted;

use nalgebra::Matrix2;

pub use likelihood::{LikelihoodModel, NoiseModel};
pub use table::{LookupModel, LookupTable, TableError, TABLE_FORMAT};
pub use weighted::Weighted;

/// Number of IR proximity sensors on a Khepera II.
pub const SENSORS: usize = 8;

/// Number of front sensors (0..5) the report's models use.
pub const FRONT_SENSORS: usize = 6;

/// The proximity readings averaged over one move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AveragedReading {
    /// Mean reading of each sensor (0..1023).
    pub values: [f64; SENSORS],
    /// How many `N` replies were averaged (0 when none arrived).
    pub samples: usize,
}

impl AveragedReading {
    /// The mean of a set of raw `N` readings; `samples == 0` and all zeros when `raw` is empty.
    pub fn mean_of(raw: &[[u16; SENSORS]]) -> AveragedReading {
        let mut values = [0.0; SENSORS];
        for r in raw {
            for (v, x) in values.iter_mut().zip(r) {
                *v += f64::from(*x);
            }
        }
        if !raw.is_empty() {
            for v in &mut values {
                *v /= raw.len() as f64;
            }
        }
        AveragedReading {
            values,
            samples: raw.len(),
        }
    }

    /// A single reading (or precomputed means) counted as `samples` samples.
    pub fn from_values(values: [f64; SENSORS], samples: usize) -> AveragedReading {
        AveragedReading { values, samples }
    }
}

/// One range-bearing measurement of a landmark, in the robot frame.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Measurement {
    /// Distance from the robot's centre, mm.
    pub range: f64,
    /// Direction, rad, counter-clockwise from the robot's heading.
    pub bearing: f64,
    /// Covariance over `(range mm, bearing rad)`.
    #[serde(serialize_with = "ser_matrix2")]
    pub cov: Matrix2<f64>,
}

fn ser_matrix2<S: serde::Serializer>(m: &Matrix2<f64>, s: S) -> Result<S::Ok, S::Error> {
    use serde::Serialize;
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]].serialize(s)
}

impl Measurement {
    /// The measurement's covariance made at least as large as `floor` in every direction: in the
    /// frame where `floor` is the identity, every eigenvalue of the covariance below 1 is raised
    /// to 1 (the smallest such change along the eigenvectors). The result is `⪰ cov` and
    /// `⪰ floor`, so the filter is never more confident than the floor. A covariance that is not
    /// finite gives `floor`; a `floor` that is not positive definite is returned unchanged (the
    /// filter rejects it).
    pub fn covariance_at_least(&self, floor: &Matrix2<f64>) -> Matrix2<f64> {
        let Some(ch) = floor.cholesky() else {
            return *floor;
        };
        let l = ch.l();
        let Some(l_inv) = l.try_inverse() else {
            return *floor;
        };
        if !self.cov.iter().all(|v| v.is_finite()) {
            return *floor;
        }
        let w = l_inv * self.cov * l_inv.transpose();
        let mut eig = nalgebra::SymmetricEigen::new((w + w.transpose()) * 0.5);
        for v in eig.eigenvalues.iter_mut() {
            *v = v.max(1.0);
        }
        let c = l * eig.recompose() * l.transpose();
        (c + c.transpose()) * 0.5
    }

    /// The landmark position in the robot frame `(ahead, lateral)`, mm.
    pub fn robot_frame(&self) -> (f64, f64) {
        (
            self.range * self.bearing.cos(),
            self.range * self.bearing.sin(),
        )
    }
}

/// The report's measurement covariance `R = diag(1 mm², 10·π/180 rad²)` (figures 11–18).
pub fn report_covariance() -> Matrix2<f64> {
    Matrix2::new(1.0, 0.0, 0.0, 10.0 * std::f64::consts::PI / 180.0)
}

/// Which sensor model turns readings into measurements.
#[derive(Debug, Clone)]
pub enum SensorModel {
    /// The report's weighted average of active front sensors.
    Weighted(Weighted),
    /// The report's look-up table.
    Lookup(LookupModel),
    /// All sensors scored against a forward model.
    Likelihood(Box<LikelihoodModel>),
}

impl SensorModel {
    /// The model's name as on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            SensorModel::Weighted(_) => "weighted",
            SensorModel::Lookup(_) => "lookup",
            SensorModel::Likelihood(_) => "likelihood",
        }
    }

    /// The measurement for one averaged reading, or `None` when it holds no usable landmark.
    pub fn convert(&self, reading: &AveragedReading) -> Option<Measurement> {
        if reading.samples == 0 || !reading.values.iter().all(|v| v.is_finite()) {
            return None;
        }
        match self {
            SensorModel::Weighted(m) => m.convert(reading),
            SensorModel::Lookup(m) => m.convert(reading),
            SensorModel::Likelihood(m) => m.convert(reading),
        }
    }

    /// The covariance the filter is configured with (its nominal `R`).
    pub fn nominal_covariance(&self) -> Matrix2<f64> {
        match self {
            SensorModel::Weighted(m) => m.r,
            SensorModel::Lookup(m) => m.r,
            SensorModel::Likelihood(m) => m.nominal_covariance(),
        }
    }

    /// Whether the model's measurements carry their own covariance for the filter (the
    /// likelihood model); the report's models are weighed with the fixed `R`.
    pub fn has_own_covariance(&self) -> bool {
        matches!(self, SensorModel::Likelihood(_))
    }

    /// The farthest landmark this model reports, mm from the robot's centre (for negative evidence).
    pub fn max_range(&self) -> f64 {
        match self {
            SensorModel::Weighted(_) => Weighted::MAX_RANGE_MM,
            SensorModel::Lookup(m) => m.table.max_range(),
            SensorModel::Likelihood(m) => m.max_range(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_of_readings() {
        let mut a = [0u16; SENSORS];
        let mut b = [0u16; SENSORS];
        a[2] = 100;
        b[2] = 300;
        b[7] = 1023;
        let m = AveragedReading::mean_of(&[a, b]);
        assert_eq!(m.samples, 2);
        assert!((m.values[2] - 200.0).abs() < 1e-12 && (m.values[7] - 511.5).abs() < 1e-12);
        let empty = AveragedReading::mean_of(&[]);
        assert_eq!(empty.samples, 0);
        assert!(SensorModel::Weighted(Weighted::report())
            .convert(&empty)
            .is_none());
    }

    fn measurement(cov: Matrix2<f64>) -> Measurement {
        Measurement {
            range: 40.0,
            bearing: 0.1,
            cov,
        }
    }

    #[test]
    fn covariance_floor_table() {
        let floor = Matrix2::new(25.0, 0.0, 0.0, 0.03);
        // (the measurement's covariance, the expected floored one)
        let cases = [
            (Matrix2::new(4.0, 0.0, 0.0, 0.001), floor),
            (
                Matrix2::new(100.0, 0.0, 0.0, 0.5),
                Matrix2::new(100.0, 0.0, 0.0, 0.5),
            ),
            (
                Matrix2::new(100.0, 0.0, 0.0, 0.001),
                Matrix2::new(100.0, 0.0, 0.0, 0.03),
            ),
            (Matrix2::new(f64::NAN, 0.0, 0.0, 1.0), floor),
        ];
        for (cov, want) in cases {
            let got = measurement(cov).covariance_at_least(&floor);
            assert!((got - want).norm() < 1e-9, "{cov:?} -> {got:?}");
        }
    }

    #[test]
    fn covariance_floor_dominates_both() {
        let floor = Matrix2::new(25.0, 0.0, 0.0, 0.03);
        let covs = [
            Matrix2::new(50.0, 0.9, 0.9, 0.02),
            Matrix2::new(10.0, -0.4, -0.4, 0.05),
            Matrix2::new(400.0, 3.0, 3.0, 0.2),
        ];
        for cov in covs {
            let got = measurement(cov).covariance_at_least(&floor);
            for other in [cov, floor] {
                let d = nalgebra::SymmetricEigen::new(got - other).eigenvalues;
                assert!(d.min() > -1e-9, "{cov:?} -> {got:?} not ⪰ {other:?}");
            }
            assert!(got.cholesky().is_some());
        }
    }
}
