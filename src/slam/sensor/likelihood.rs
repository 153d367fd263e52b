//! Beyond the report: a likelihood sensor model.
//!
//! Every hypothesis "a landmark (the calibration obstacle's centre) at `(ahead, lateral)`" on a
//! fine grid predicts the readings of all the table's sensors (the calibrated table, interpolated
//! bilinearly, is the forward model). The averaged reading is scored against each prediction with
//! a Gaussian per sensor whose variance adds the sensor's noise (shrinking with the number of
//! averaged samples) and the forward model's error (the obstacle is not the calibration square,
//! the interpolation is not the sensor):
//!
//! `σ²(p) = (a_n·p + b_n)² / n + (a_m·p + b_m)²`
//!
//! The "nothing there" hypothesis predicts the table's background (each sensor's smallest mean).
//! When it explains the reading better than a landmark would (its posterior, with prior
//! `null_prior`, is above one half), or no front sensor exceeds `activation`, there is no
//! measurement. Otherwise the measurement is the posterior mean over the hypotheses near the best
//! one (log-likelihood within `basin` of it), its covariance the posterior covariance plus the
//! grid's quantisation, both mapped from `(ahead, lateral)` to `(range, bearing)` by the Jacobian.

use nalgebra::{Matrix2, Vector2};

use super::{AveragedReading, LookupTable, Measurement, FRONT_SENSORS};

/// The noise terms of the likelihood (counts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Sensor noise, proportional part (KiKS: ≈ 0.1 of the value).
    pub sensor_rel: f64,
    /// Sensor noise floor, counts.
    pub sensor_floor: f64,
    /// Forward-model error, proportional part.
    pub model_rel: f64,
    /// Forward-model error floor, counts.
    pub model_floor: f64,
}

impl Default for NoiseModel {
    fn default() -> Self {
        NoiseModel {
            sensor_rel: 0.1,
            sensor_floor: 5.0,
            model_rel: 0.2,
            model_floor: 15.0,
        }
    }
}

impl NoiseModel {
    /// The variance of a reading predicted as `p`, averaged over `n` samples.
    pub fn variance(&self, p: f64, n: usize) -> f64 {
        let s = self.sensor_rel * p + self.sensor_floor;
        let m = self.model_rel * p + self.model_floor;
        s * s / n.max(1) as f64 + m * m
    }
}

/// One hypothesis on the fine grid.
#[derive(Debug, Clone)]
struct Hypothesis {
    ahead: f64,
    lateral: f64,
    predicted: Vec<f64>,
}

/// The likelihood model over a calibrated table.
#[derive(Debug, Clone)]
pub struct LikelihoodModel {
    hypotheses: Vec<Hypothesis>,
    background: Vec<f64>,
    /// The fine grid's spacing, mm.
    pub resolution_mm: f64,
    /// The noise terms.
    pub noise: NoiseModel,
    /// Prior probability that nothing is in range.
    pub null_prior: f64,
    /// No measurement unless some front sensor reads more than this.
    pub activation: f64,
    /// Hypotheses within this log-likelihood of the best one form the measurement's posterior.
    pub basin: f64,
    /// Measurements whose own standard deviations exceed these `(range mm, bearing rad)` are
    /// dropped: with the filter's fixed nominal covariance one much less certain than that would
    /// be over-trusted, and even weighed with its own covariance keeping them measured worse
    /// (fig15 with drift, 10 seeds; readme-slam.md). `None` keeps all.
    pub max_std: Option<(f64, f64)>,
    max_range: f64,
}

impl LikelihoodModel {
    /// The model on `table` with a `resolution_mm` fine grid and default noise.
    pub fn new(table: &LookupTable, resolution_mm: f64) -> LikelihoodModel {
        let res = if resolution_mm.is_finite() && resolution_mm >= 0.5 {
            resolution_mm
        } else {
            2.0
        };
        let k = table.sensors.len();
        let mut background = vec![f64::INFINITY; k];
        for (_, _, m) in table.cells() {
            for (b, v) in background.iter_mut().zip(m) {
                *b = b.min(*v);
            }
        }
        let (a0, a1) = (table.ahead_mm[0], table.ahead_mm[table.ahead_mm.len() - 1]);
        let (l0, l1) = (
            table.lateral_mm[0],
            table.lateral_mm[table.lateral_mm.len() - 1],
        );
        let mut hypotheses = Vec::new();
        let na = ((a1 - a0) / res).floor() as usize;
        let nl = ((l1 - l0) / res).floor() as usize;
        for i in 0..=na {
            for j in 0..=nl {
                let (a, l) = (a0 + i as f64 * res, l0 + j as f64 * res);
                if let Some(predicted) = table.interpolate(a, l) {
                    hypotheses.push(Hypothesis {
                        ahead: a,
                        lateral: l,
                        predicted,
                    });
                }
            }
        }
        let max_range = hypotheses
            .iter()
            .map(|h| h.ahead.hypot(h.lateral))
            .fold(0.0, f64::max);
        LikelihoodModel {
            hypotheses,
            background,
            resolution_mm: res,
            noise: NoiseModel::default(),
            null_prior: 0.5,
            activation: 100.0,
            basin: 4.6,
            max_std: Some((15.0, 30f64.to_radians())),
            max_range,
        }
    }

    /// Number of hypotheses on the fine grid.
    pub fn hypotheses(&self) -> usize {
        self.hypotheses.len()
    }

    /// The farthest hypothesis from the robot's centre, mm.
    pub fn max_range(&self) -> f64 {
        self.max_range
    }

    /// A typical covariance for the filter's nominal `R`: 5 mm in range, 10° in bearing.
    pub fn nominal_covariance(&self) -> Matrix2<f64> {
        Matrix2::new(25.0, 0.0, 0.0, 10f64.to_radians().powi(2))
    }

    fn log_likelihood(&self, predicted: &[f64], reading: &AveragedReading) -> f64 {
        predicted
            .iter()
            .zip(&reading.values)
            .map(|(p, y)| {
                let var = self.noise.variance(*p, reading.samples);
                -0.5 * (y - p).powi(2) / var - 0.5 * var.ln()
            })
            .sum()
    }

    /// The measurement with its covariance, or `None` when nothing is in range.
    pub fn convert(&self, reading: &AveragedReading) -> Option<Measurement> {
        if self.hypotheses.is_empty()
            || !reading.values[..FRONT_SENSORS]
                .iter()
                .any(|v| *v > self.activation)
        {
            return None;
        }
        let logs: Vec<f64> = self
            .hypotheses
            .iter()
            .map(|h| self.log_likelihood(&h.predicted, reading))
            .collect();
        let best = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if !best.is_finite() {
            return None;
        }
        // Posterior of "nothing there" against the landmark hypotheses (uniform prior over them).
        let n = self.hypotheses.len() as f64;
        let landmark_log = best + logs.iter().map(|l| (l - best).exp()).sum::<f64>().ln() - n.ln();
        let null_log = self.log_likelihood(&self.background, reading);
        let (p_null, p_lm) = (self.null_prior, 1.0 - self.null_prior);
        if null_log + p_null.ln() >= landmark_log + p_lm.ln() {
            return None;
        }
        let mut wsum = 0.0;
        let mut mean = Vector2::zeros();
        let mut second = Matrix2::zeros();
        for (h, l) in self.hypotheses.iter().zip(&logs) {
            if best - l <= self.basin {
                let w = (l - best).exp();
                let x = Vector2::new(h.ahead, h.lateral);
                wsum += w;
                mean += w * x;
                second += w * x * x.transpose();
            }
        }
        mean /= wsum;
        let quantisation = self.resolution_mm.powi(2) / 12.0;
        let cov_xy = second / wsum - mean * mean.transpose() + Matrix2::identity() * quantisation;
        let range = mean.norm();
        if range < 1.0 {
            return None;
        }
        let (a, l) = (mean.x, mean.y);
        let q = range * range;
        let jac = Matrix2::new(a / range, l / range, -l / q, a / q);
        let cov = jac * cov_xy * jac.transpose();
        if let Some((sr, sb)) = self.max_std {
            if cov[(0, 0)].sqrt() > sr || cov[(1, 1)].sqrt() > sb {
                return None;
            }
        }
        Some(Measurement {
            range,
            bearing: l.atan2(a),
            cov: (cov + cov.transpose()) * 0.5,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::super::table::tests::synthetic_table;
    use super::*;

    fn reading_at(table: &LookupTable, a: f64, l: f64, samples: usize) -> AveragedReading {
        let m = table.interpolate(a, l).unwrap();
        let mut values = [0.0; 8];
        for (v, x) in values.iter_mut().zip(&m) {
            *v = *x;
        }
        AveragedReading::from_values(values, samples)
    }

    #[test]
    fn recovers_positions_between_cells() {
        for sensors in [6, 8] {
            let table = synthetic_table(sensors);
            let mut model = LikelihoodModel::new(&table, 1.0);
            model.max_std = None;
            assert!(model.hypotheses() > 1000);
            // (ahead, lateral, seen by several sensors: the position is pinned down to 5 mm)
            for (a, l, pinned) in [
                (55.0, 3.0, true),
                (37.0, 44.0, true),
                (-20.0, 63.0, false),
                (48.0, -33.0, true),
            ] {
                let m = model
                    .convert(&reading_at(&table, a, l, 5))
                    .unwrap_or_else(|| panic!("({a}, {l})"));
                let (ma, ml) = m.robot_frame();
                if pinned {
                    assert!(
                        (ma - a).abs() < 5.0 && (ml - l).abs() < 5.0,
                        "({a}, {l}) -> ({ma:.1}, {ml:.1})"
                    );
                }
                // Whatever the error, the covariance accounts for it (3σ in two dimensions).
                let v = Vector2::new(
                    a.hypot(l) - m.range,
                    crate::fastslam::wrap_angle(l.atan2(a) - m.bearing),
                );
                let d2 = (v.transpose() * m.cov.try_inverse().unwrap() * v)[(0, 0)];
                assert!(
                    d2 < 11.8,
                    "({a}, {l}) -> ({ma:.1}, {ml:.1}), d² = {d2:.1}, cov {:?}",
                    m.cov
                );
                assert!(
                    m.cov[(0, 0)].sqrt() < 20.0,
                    "range std {}",
                    m.cov[(0, 0)].sqrt()
                );
            }
        }
    }

    #[test]
    fn uncertain_measurements_are_dropped() {
        let table = synthetic_table(6);
        let mut model = LikelihoodModel::new(&table, 1.0);
        let r = reading_at(&table, 37.0, 44.0, 5);
        let m = model.convert(&r).unwrap();
        let (sr, sb) = (m.cov[(0, 0)].sqrt(), m.cov[(1, 1)].sqrt());
        // A gate just below the measurement's own spread drops it; just above keeps it.
        model.max_std = Some((sr * 0.99, 1.0));
        assert!(model.convert(&r).is_none());
        model.max_std = Some((sr * 1.01, sb * 1.01));
        assert!(model.convert(&r).is_some());
    }

    #[test]
    fn background_and_weak_readings_give_nothing() {
        let table = synthetic_table(6);
        let model = LikelihoodModel::new(&table, 2.0);
        assert!(model
            .convert(&AveragedReading::from_values([5.0; 8], 5))
            .is_none());
        assert!(model
            .convert(&AveragedReading::from_values([90.0; 8], 5))
            .is_none());
    }

    #[test]
    fn more_samples_shrink_the_covariance() {
        let table = synthetic_table(6);
        let mut model = LikelihoodModel::new(&table, 1.0);
        model.noise.model_rel = 0.0;
        model.noise.model_floor = 0.5;
        let few = model.convert(&reading_at(&table, 50.0, 10.0, 1)).unwrap();
        let many = model.convert(&reading_at(&table, 50.0, 10.0, 100)).unwrap();
        assert!(
            many.cov.determinant() < few.cov.determinant(),
            "{:?} vs {:?}",
            many.cov,
            few.cov
        );
    }
}
