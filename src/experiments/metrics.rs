//! Error measures: RMSE, landmark errors, NEES and the rigid alignment used against GPS.

use nalgebra::{Matrix2, Vector2};

/// Root mean square of the Euclidean distances between paired points (0 for no pairs).
pub fn rmse(pairs: impl Iterator<Item = (Vector2<f64>, Vector2<f64>)>) -> f64 {
    let (sum, n) = pairs.fold((0.0, 0usize), |(s, n), (a, b)| {
        (s + (a - b).norm_squared(), n + 1)
    });
    if n == 0 {
        0.0
    } else {
        (sum / n as f64).sqrt()
    }
}

/// RMSE of estimated landmarks: with ids, each estimate against the true landmark of that id;
/// without, each estimate against its nearest true landmark.
pub fn landmark_rmse(
    estimates: &[(usize, Vector2<f64>)],
    truth: &[Vector2<f64>],
    by_id: bool,
) -> f64 {
    rmse(estimates.iter().filter_map(|(id, e)| {
        if by_id {
            truth.get(*id).map(|t| (*e, *t))
        } else {
            truth
                .iter()
                .min_by(|a, b| (*a - e).norm_squared().total_cmp(&(*b - e).norm_squared()))
                .map(|t| (*e, *t))
        }
    }))
}

/// One-to-one matching of `estimates` to `truth` within `radius`: pairs `(estimate, truth)`
/// taken greedily by increasing distance, each side used once.
pub fn match_landmarks(
    estimates: &[Vector2<f64>],
    truth: &[Vector2<f64>],
    radius: f64,
) -> Vec<(usize, usize)> {
    let mut cand: Vec<(f64, usize, usize)> = Vec::new();
    for (i, e) in estimates.iter().enumerate() {
        for (j, t) in truth.iter().enumerate() {
            let d = (e - t).norm();
            if d <= radius {
                cand.push((d, i, j));
            }
        }
    }
    cand.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut used_e, mut used_t) = (vec![false; estimates.len()], vec![false; truth.len()]);
    let mut pairs = Vec::new();
    for (_, i, j) in cand {
        if !used_e[i] && !used_t[j] {
            used_e[i] = true;
            used_t[j] = true;
            pairs.push((i, j));
        }
    }
    pairs
}

/// The mean of `xs`, NaN when empty.
pub fn mean_or_nan(xs: &[f64]) -> f64 {
    if xs.is_empty() {
        f64::NAN
    } else {
        xs.iter().sum::<f64>() / xs.len() as f64
    }
}

/// Position NEES `eᵀ P⁻¹ e` of a 2-D error; `None` when `P` is not safely positive definite
/// (e.g. all particles at one pose, or a condition number beyond 10¹²).
pub fn nees2(e: &Vector2<f64>, p: &Matrix2<f64>) -> Option<f64> {
    let sym = (p + p.transpose()) * 0.5;
    let eig = sym.symmetric_eigen().eigenvalues;
    let (lo, hi) = (eig.min(), eig.max());
    if lo.is_nan() || hi.is_nan() || lo <= 1e-12 * hi.max(1e-300) || lo <= 1e-300 {
        return None;
    }
    let v = (e.transpose() * sym.try_inverse()? * e)[(0, 0)];
    v.is_finite().then_some(v)
}

/// A 2-D rigid transform `x ↦ R(θ)·x + t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid2 {
    /// Rotation angle, rad.
    pub theta: f64,
    /// Translation.
    pub t: Vector2<f64>,
}

impl Rigid2 {
    /// Applies the transform.
    pub fn apply(&self, x: &Vector2<f64>) -> Vector2<f64> {
        let (s, c) = self.theta.sin_cos();
        Vector2::new(c * x.x - s * x.y, s * x.x + c * x.y) + self.t
    }
}

/// The least-squares rigid transform (no scale) taking `from[i]` onto `to[i]` (2-D Kabsch).
/// Identity for fewer than two pairs.
pub fn fit_rigid(from: &[Vector2<f64>], to: &[Vector2<f64>]) -> Rigid2 {
    let n = from.len().min(to.len());
    if n < 2 {
        return Rigid2 {
            theta: 0.0,
            t: Vector2::zeros(),
        };
    }
    let ca = from[..n].iter().sum::<Vector2<f64>>() / n as f64;
    let cb = to[..n].iter().sum::<Vector2<f64>>() / n as f64;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (a, b) in from[..n].iter().zip(&to[..n]) {
        let (a, b) = (a - ca, b - cb);
        sxx += a.x * b.x + a.y * b.y;
        sxy += a.x * b.y - a.y * b.x;
    }
    let theta = sxy.atan2(sxx);
    let r = Rigid2 {
        theta,
        t: Vector2::zeros(),
    };
    Rigid2 {
        theta,
        t: cb - r.apply(&ca),
    }
}

/// The rigid transform and a constant offset `o` in the vehicle frame (an antenna not at the
/// tracked point) minimising `Σ |T(pᵢ + R(θᵢ)·o) − gᵢ|²`, by alternating the two linear
/// least-squares problems (20 rounds, starting from `o = 0`).
pub fn fit_rigid_with_offset(
    poses: &[crate::fastslam::Pose],
    to: &[Vector2<f64>],
) -> (Rigid2, Vector2<f64>) {
    let n = poses.len().min(to.len());
    let rot = |th: f64, v: &Vector2<f64>| {
        let (s, c) = th.sin_cos();
        Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
    };
    let mut o = Vector2::zeros();
    let mut fit = Rigid2 {
        theta: 0.0,
        t: Vector2::zeros(),
    };
    if n < 3 {
        return (fit, o);
    }
    for _ in 0..20 {
        let pts: Vec<Vector2<f64>> = poses[..n]
            .iter()
            .map(|p| p.xy() + rot(p.theta, &o))
            .collect();
        fit = fit_rigid(&pts, &to[..n]);
        let sum = poses[..n]
            .iter()
            .zip(&to[..n])
            .fold(Vector2::zeros(), |acc, (p, g)| {
                let y = rot(-fit.theta, &(g - fit.t)) - p.xy();
                acc + rot(-p.theta, &y)
            });
        o = sum / n as f64;
    }
    (fit, o)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_rigid_recovers_transform() {
        let truth = Rigid2 {
            theta: 0.7,
            t: Vector2::new(3.0, -2.0),
        };
        let from: Vec<_> = [(0.0, 0.0), (1.0, 0.0), (0.0, 2.0), (5.0, 5.0)]
            .iter()
            .map(|&(x, y)| Vector2::new(x, y))
            .collect();
        let to: Vec<_> = from.iter().map(|p| truth.apply(p)).collect();
        let fit = fit_rigid(&from, &to);
        assert!((fit.theta - 0.7).abs() < 1e-9 && (fit.t - truth.t).norm() < 1e-9);
    }

    #[test]
    fn fit_with_offset_recovers_the_antenna() {
        let truth = Rigid2 {
            theta: -0.4,
            t: Vector2::new(1.0, 2.0),
        };
        let o = Vector2::new(-2.5, 0.4);
        let poses: Vec<crate::fastslam::Pose> = (0..50)
            .map(|i| {
                crate::fastslam::Pose::new(i as f64, (i as f64 * 0.3).sin() * 5.0, i as f64 * 0.2)
            })
            .collect();
        let gps: Vec<Vector2<f64>> = poses
            .iter()
            .map(|p| {
                let (s, c) = p.theta.sin_cos();
                truth.apply(&(p.xy() + Vector2::new(c * o.x - s * o.y, s * o.x + c * o.y)))
            })
            .collect();
        let (fit, got) = fit_rigid_with_offset(&poses, &gps);
        assert!(
            (got - o).norm() < 1e-6 && (fit.theta - truth.theta).abs() < 1e-6,
            "{got:?} {fit:?}"
        );
    }

    #[test]
    fn landmark_rmse_table() {
        let truth = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
        let est = [(1, Vector2::new(1.0, 0.0)), (0, Vector2::new(9.0, 0.0))];
        assert!((landmark_rmse(&est, &truth, false) - 1.0).abs() < 1e-12);
        assert!((landmark_rmse(&est, &truth, true) - 9.0).abs() < 1e-12);
        assert_eq!(rmse(std::iter::empty()), 0.0);
    }

    #[test]
    fn match_landmarks_is_one_to_one() {
        let truth = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
        // Two estimates near landmark 0 (one is a duplicate), one near 1, one far from both.
        let est = [
            Vector2::new(0.3, 0.0),
            Vector2::new(0.1, 0.0),
            Vector2::new(9.5, 0.0),
            Vector2::new(5.0, 0.0),
        ];
        assert_eq!(match_landmarks(&est, &truth, 1.0), vec![(1, 0), (2, 1)]);
        assert!(match_landmarks(&est, &truth, 0.05).is_empty());
        assert!(mean_or_nan(&[]).is_nan());
    }
}
