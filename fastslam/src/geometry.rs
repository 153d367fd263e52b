//! Poses, angles and the small Gaussian helpers shared by the filter.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Vector2, Vector3};
use rand::{Rng, RngExt};
use rand_distr::StandardNormal;

use super::pose::Pose;

/// Wraps an angle to `(-π, π]`.
#[inline]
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

/// Squared distance from `p` to the axis-aligned box `min`..`max` (0 inside).
#[inline]
pub(crate) fn box_dist2(min: &Vector2<f64>, max: &Vector2<f64>, p: &Vector2<f64>) -> f64 {
    let dx = (min.x - p.x).max(p.x - max.x).max(0.0);
    let dy = (min.y - p.y).max(p.y - max.y).max(0.0);
    dx * dx + dy * dy
}

/// [`wrap_angle`] of each lane, branch-free while every lane is in range already.
#[inline(always)]
pub(crate) fn wrap_lanes<const N: usize>(a: [f64; N]) -> [f64; N] {
    use std::f64::consts::PI;
    if a.iter().all(|&v| v > -PI && v <= PI) {
        a
    } else {
        a.map(wrap_angle)
    }
}

/// Difference `a - b` of two poses with the heading difference wrapped.
#[inline]
pub fn pose_error(a: &Pose, b: &Pose) -> Vector3<f64> {
    Vector3::new(a.x - b.x, a.y - b.y, wrap_angle(a.theta - b.theta))
}

/// One standard normal draw.
pub fn randn<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    rng.sample(StandardNormal)
}

/// Log-density of a 2-D zero-mean Gaussian with covariance `s` at `v`; `None` if `s` is not
/// positive definite.
#[inline]
pub fn gaussian_log_pdf2(v: &Vector2<f64>, s: &Matrix2<f64>) -> Option<f64> {
    let det = s.determinant();
    if det.is_nan() || det <= 0.0 || !det.is_finite() {
        return None;
    }
    let inv = s.try_inverse()?;
    let d2 = (v.transpose() * inv * v)[(0, 0)];
    Some(-0.5 * d2 - (std::f64::consts::TAU).ln() - 0.5 * det.ln())
}

/// `H·Σ` and `H·Σ·Hᵀ` of a 2×2 `h` and a symmetric 2×2 `sigma` (its upper triangle read); the
/// second is exactly symmetric.
#[inline]
pub(crate) fn sandwich2(h: &Matrix2<f64>, sigma: &Matrix2<f64>) -> (Matrix2<f64>, Matrix2<f64>) {
    let (s00, s01, s11) = (sigma[(0, 0)], sigma[(0, 1)], sigma[(1, 1)]);
    let (h00, h01, h10, h11) = (h[(0, 0)], h[(0, 1)], h[(1, 0)], h[(1, 1)]);
    let b = Matrix2::new(
        h00 * s00 + h01 * s01,
        h00 * s01 + h01 * s11,
        h10 * s00 + h11 * s01,
        h10 * s01 + h11 * s11,
    );
    let c01 = b[(0, 0)] * h10 + b[(0, 1)] * h11;
    let c = Matrix2::new(
        b[(0, 0)] * h00 + b[(0, 1)] * h01,
        c01,
        c01,
        b[(1, 0)] * h10 + b[(1, 1)] * h11,
    );
    (b, c)
}

/// `H·P` and `H·P·Hᵀ` of a range-bearing pose Jacobian `h` (`[[a, b, 0], [c, d, −1]]`: its
/// last column is read as that) and a symmetric 3×3 `p` (its upper triangle read); the second is
/// exactly symmetric. The general product's bits, as `x + 0·y = x` and `x + (−1)·y = x − y`
/// (but for the sign of a zero sum, or a `p` that is not finite).
#[inline]
pub(crate) fn sandwich_pose(
    h: &Matrix2x3<f64>,
    p: &Matrix3<f64>,
) -> (Matrix2x3<f64>, Matrix2<f64>) {
    debug_assert!(h[(0, 2)] == 0.0 && h[(1, 2)] == -1.0);
    let sym = |i: usize, j: usize| p[(i.min(j), i.max(j))];
    let (h00, h01, h10, h11) = (h[(0, 0)], h[(0, 1)], h[(1, 0)], h[(1, 1)]);
    let row0 = |j: usize| h00 * sym(0, j) + h01 * sym(1, j);
    let row1 = |j: usize| h10 * sym(0, j) + h11 * sym(1, j) - sym(2, j);
    let hp = Matrix2x3::new(row0(0), row0(1), row0(2), row1(0), row1(1), row1(2));
    let c01 = hp[(0, 0)] * h10 + hp[(0, 1)] * h11 - hp[(0, 2)];
    let c00 = hp[(0, 0)] * h00 + hp[(0, 1)] * h01;
    let c11 = hp[(1, 0)] * h10 + hp[(1, 1)] * h11 - hp[(1, 2)];
    (hp, Matrix2::new(c00, c01, c01, c11))
}

/// The inverse and the determinant of a symmetric 2×2 `s` (its upper triangle read) in closed
/// form; `None` unless the determinant is positive and finite.
#[inline]
pub(crate) fn inverse_sym2(s: &Matrix2<f64>) -> Option<(Matrix2<f64>, f64)> {
    let (a, b, d) = (s[(0, 0)], s[(0, 1)], s[(1, 1)]);
    let det = a * d - b * b;
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let inv = 1.0 / det;
    let off = -b * inv;
    Some((Matrix2::new(d * inv, off, off, a * inv), det))
}

/// `vᵀ·S·v` of a symmetric 2×2 `s` (its upper triangle read).
#[inline]
pub(crate) fn quadratic_form2(v: &Vector2<f64>, s: &Matrix2<f64>) -> f64 {
    let (a, b, d) = (s[(0, 0)], s[(0, 1)], s[(1, 1)]);
    v.x * (a * v.x + b * v.y) + v.y * (b * v.x + d * v.y)
}

/// A draw from `N(mean, cov)` in 3-D. A covariance that is only positive semi-definite (e.g. zero
/// heading noise) is handled by a tiny diagonal jitter; a non-finite one yields the mean.
pub fn sample_gaussian3<R: Rng + ?Sized>(mean: &Pose, cov: &Matrix3<f64>, rng: &mut R) -> Pose {
    let sym = (cov + cov.transpose()) * 0.5;
    let z = [randn(rng), randn(rng), randn(rng)];
    let scale = sym.diagonal().amax().max(1e-300);
    for jitter in [0.0, 1e-12, 1e-9, 1e-6] {
        let m = sym + Matrix3::identity() * (jitter * scale);
        if let Some(l) = cholesky3(&m) {
            let [dx, dy, dt] = lower_times(&l, &z);
            let mut p = *mean + Vector3::new(dx, dy, dt);
            p.theta = wrap_angle(p.theta);
            return p;
        }
    }
    *mean
}

/// The lower Cholesky factor `[l00, l10, l11, l20, l21, l22]` of a symmetric 3×3 `m` (its lower
/// triangle read) by nalgebra's `Cholesky` algorithm unrolled: the same operations in the same
/// order, so the same bits; `None` when a pivot is not positive (or not a number).
#[inline]
fn cholesky3(m: &Matrix3<f64>) -> Option<[f64; 6]> {
    let pivot = |v: f64| (v > 0.0).then(|| v.sqrt());
    let l00 = pivot(m[(0, 0)])?;
    let (l10, l20) = (m[(1, 0)] / l00, m[(2, 0)] / l00);
    let l11 = pivot(m[(1, 1)] - l10 * l10)?;
    let l21 = (m[(2, 1)] - l10 * l20) / l11;
    let l22 = pivot((m[(2, 2)] - l20 * l20) - l21 * l21)?;
    Some([l00, l10, l11, l20, l21, l22])
}

/// `L·z` for the lower factor `l` of [`cholesky3`], summed as nalgebra's product sums it
/// (column by column, the upper zeros included), so the same bits.
#[inline]
fn lower_times(&[l00, l10, l11, l20, l21, l22]: &[f64; 6], z: &[f64; 3]) -> [f64; 3] {
    let zero = 0.0;
    [
        (l00 * z[0] + zero * z[1]) + zero * z[2],
        (l10 * z[0] + l11 * z[1]) + zero * z[2],
        (l20 * z[0] + l21 * z[1]) + l22 * z[2],
    ]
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
    fn closed_forms_match_the_general_products() {
        let h = Matrix2::new(0.6, 0.8, -0.032, 0.024);
        let sigma = Matrix2::new(0.5, 0.1, 0.1, 0.3);
        let (b, c) = sandwich2(&h, &sigma);
        assert!((b - h * sigma).norm() < 1e-12);
        assert!((c - h * sigma * h.transpose()).norm() < 1e-12);
        assert_eq!(c[(0, 1)], c[(1, 0)]);
        let hs = Matrix2x3::new(-0.6, -0.8, 0.0, 0.032, -0.024, -1.0);
        let p = Matrix3::new(0.2, 0.01, 0.02, 0.01, 0.3, -0.03, 0.02, -0.03, 0.1);
        let (a, d) = sandwich_pose(&hs, &p);
        assert!((a - hs * p).norm() < 1e-12);
        assert!((d - hs * p * hs.transpose()).norm() < 1e-12);
        assert_eq!(d[(0, 1)], d[(1, 0)]);
        let (inv, det) = inverse_sym2(&sigma).unwrap();
        assert!((inv - sigma.try_inverse().unwrap()).norm() < 1e-12);
        assert!((det - sigma.determinant()).abs() < 1e-15);
        let v = Vector2::new(0.7, -0.2);
        assert!((quadratic_form2(&v, &inv) - (v.transpose() * inv * v)[(0, 0)]).abs() < 1e-12);
        assert!(inverse_sym2(&Matrix2::new(1.0, 2.0, 2.0, 1.0)).is_none());
        assert!(inverse_sym2(&Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)).is_none());
    }

    /// Uniform numbers in [−1, 1) from an xorshift generator started at `state` (no crate
    /// needed, and the same stream everywhere).
    fn uniform_stream(mut state: u64) -> impl FnMut() -> f64 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    #[test]
    fn the_pose_sandwich_gives_the_general_products_bits() {
        // The three-term sums of `H·P` and `H·P·Hᵀ` with `H`'s last column (0, −1), as a
        // general 2×3 product takes them, on random Jacobians and covariances.
        let general = |h: &Matrix2x3<f64>, p: &Matrix3<f64>| {
            let hp = Matrix2x3::from_fn(|i, j| {
                h[(i, 0)] * p[(0, j)] + h[(i, 1)] * p[(1, j)] + h[(i, 2)] * p[(2, j)]
            });
            let dot = |i: usize, j: usize| {
                hp[(i, 0)] * h[(j, 0)] + hp[(i, 1)] * h[(j, 1)] + hp[(i, 2)] * h[(j, 2)]
            };
            (hp, Matrix2::new(dot(0, 0), dot(0, 1), dot(0, 1), dot(1, 1)))
        };
        let mut next = uniform_stream(0x9e37_79b9_7f4a_7c15);
        for i in 0..100_000 {
            let scale = 10f64.powi(i % 9 - 4);
            let h = Matrix2x3::new(next(), next(), 0.0, next() * scale, next() * scale, -1.0);
            let a = Matrix3::from_fn(|_, _| next() * scale);
            let p = a * a.transpose();
            let (want, got) = (general(&h, &p), sandwich_pose(&h, &p));
            let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(got.0.as_slice()),
                bits(want.0.as_slice()),
                "{h:?} {p:?}"
            );
            assert_eq!(
                bits(got.1.as_slice()),
                bits(want.1.as_slice()),
                "{h:?} {p:?}"
            );
        }
    }

    #[test]
    fn cholesky3_gives_nalgebras_bits() {
        // Random symmetric matrices: positive definite, semi-definite, indefinite, with zeros
        // and signed zeros; the factor where nalgebra finds one, `None` where it does not.
        let mut next = uniform_stream(0x2545_f491_4f6c_dd1d);
        for i in 0..200_000 {
            let a = Matrix3::from_fn(|_, _| next() * 10f64.powi((i % 7) - 3));
            let mut m = match i % 4 {
                0 => a * a.transpose(),
                1 => a + a.transpose(),
                2 => {
                    let v = a.column(0);
                    v * v.transpose()
                }
                _ => a * a.transpose() + Matrix3::identity() * 1e-12,
            };
            if i % 11 == 0 {
                m[(1, 0)] = -0.0;
                m[(0, 1)] = -0.0;
            }
            let ours = cholesky3(&m);
            let theirs = m.cholesky().map(|c| {
                let l = c.l();
                [
                    l[(0, 0)],
                    l[(1, 0)],
                    l[(1, 1)],
                    l[(2, 0)],
                    l[(2, 1)],
                    l[(2, 2)],
                ]
            });
            let bits = |f: Option<[f64; 6]>| f.map(|v| v.map(f64::to_bits));
            assert_eq!(bits(ours), bits(theirs), "{m}");
            let z = Vector3::new(next(), next(), next());
            if let (Some(c), Some(l)) = (m.cholesky(), ours) {
                let d = c.l() * z;
                let mine = lower_times(&l, &[z.x, z.y, z.z]);
                assert_eq!(mine.map(f64::to_bits), [d.x, d.y, d.z].map(f64::to_bits));
            }
        }
        for bad in [f64::NAN, f64::INFINITY, 0.0, -1.0] {
            let m = Matrix3::from_diagonal(&Vector3::new(1.0, bad, 1.0));
            assert_eq!(cholesky3(&m).is_some(), m.cholesky().is_some(), "{bad}");
        }
    }

    #[test]
    fn gaussian_log_pdf_identity() {
        let v = Vector2::new(1.0, 0.0);
        let lp = gaussian_log_pdf2(&v, &Matrix2::identity()).unwrap();
        assert!((lp - (-0.5 - (2.0 * std::f64::consts::PI).ln())).abs() < 1e-12);
        assert!(gaussian_log_pdf2(&v, &Matrix2::zeros()).is_none());
    }
}
