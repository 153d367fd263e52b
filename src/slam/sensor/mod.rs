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
}
