//! Poses, angles and the small Gaussian helpers shared by the filter.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use super::pose::Pose;

/// Wraps an angle to `(-π, π]`.
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > -PI && a <= PI {
        return a;
    }
    if !a.is_finite() {
        return a;
    }
    // One step covers the common case (a sum of two wrapped angles) without a division.
    let once = if a > PI { a - TAU } else { a + TAU };
    if once > -PI && once <= PI {
        return once;
    }
    let mut r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r += TAU;
    }
    r
}

/// Difference `a - b` of two poses with the heading difference wrapped.
pub fn pose_error(a: &Pose, b: &Pose) -> Vector3<f64> {
    Vector3::new(a.x - b.x, a.y - b.y, wrap_angle(a.theta - b.theta))
}

/// One standard normal draw.
pub fn randn<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// Log-density of a 2-D zero-mean Gaussian with covariance `s` at `v`; `None` if `s` is not
/// positive definite.
pub fn gaussian_log_pdf2(v: &Vector2<f64>, s: &Matrix2<f64>) -> Option<f64> {
    let det = s.determinant();
    if det.is_nan() || det <= 0.0 || !det.is_finite() {
        return None;
    }
    let inv = s.try_inverse()?;
    let d2 = (v.transpose() * inv * v)[(0, 0)];
    Some(-0.5 * d2 - (std::f64::consts::TAU).ln() - 0.5 * det.ln())
}

/// A draw from `N(mean, cov)` in 3-D. A covariance that is only positive semi-definite (e.g. zero
/// heading noise) is handled by a tiny diagonal jitter; a non-finite one yields the mean.
pub fn sample_gaussian3<R: Rng + ?Sized>(mean: &Pose, cov: &Matrix3<f64>, rng: &mut R) -> Pose {
    let sym = (cov + cov.transpose()) * 0.5;
    let z = Vector3::new(randn(rng), randn(rng), randn(rng));
    let scale = sym.diagonal().amax().max(1e-300);
    for jitter in [0.0, 1e-12, 1e-9, 1e-6] {
        let m = sym + Matrix3::identity() * (jitter * scale);
        if let Some(ch) = m.cholesky() {
            let mut p = *mean + ch.l() * z;
            p.theta = wrap_angle(p.theta);
            return p;
        }
    }
    *mean
}

/// `log Σ exp(xᵢ)` computed stably; `-∞` for an empty slice or all `-∞`.
pub fn log_sum_exp(xs: &[f64]) -> f64 {
    let max = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    max + xs.iter().map(|x| (x - max).exp()).sum::<f64>().ln()
}

/// Mean of angles (weighted), via the mean of unit vectors.
pub fn circular_mean(angles_weights: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (s, c) = angles_weights.fold((0.0, 0.0), |(s, c), (a, w)| {
        (s + w * a.sin(), c + w * a.cos())
    });
    s.atan2(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_table() {
        use std::f64::consts::PI;
        let cases = [
            (0.0, 0.0),
            (PI, PI),
            (-PI, PI),
            (3.0 * PI, PI),
            (1.5 * PI, -0.5 * PI),
            (-1.5 * PI, 0.5 * PI),
            (7.0, 7.0 - 2.0 * PI),
            (-3.0 * PI, PI),
            (10.0 * PI + 0.1, 0.1),
            (-10.0 * PI - 0.1, -0.1),
            (PI + 1e-12, -PI + 1e-12),
        ];
        for (input, want) in cases {
            assert!(
                (wrap_angle(input) - want).abs() < 1e-12,
                "wrap({input}) = {}",
                wrap_angle(input)
            );
        }
    }

    #[test]
    fn log_sum_exp_matches_naive() {
        let xs = [-1.0, 0.5, 2.0];
        let naive: f64 = xs.iter().map(|x: &f64| x.exp()).sum::<f64>().ln();
        assert!((log_sum_exp(&xs) - naive).abs() < 1e-12);
        assert!((log_sum_exp(&[-1000.0, -1000.0]) - (-1000.0 + 2f64.ln())).abs() < 1e-9);
        assert_eq!(log_sum_exp(&[]), f64::NEG_INFINITY);
    }

    #[test]
    fn gaussian_log_pdf_identity() {
        let v = Vector2::new(1.0, 0.0);
        let lp = gaussian_log_pdf2(&v, &Matrix2::identity()).unwrap();
        assert!((lp - (-0.5 - (2.0 * std::f64::consts::PI).ln())).abs() < 1e-12);
        assert!(gaussian_log_pdf2(&v, &Matrix2::zeros()).is_none());
    }
}
