//! Estimates read off the particle set.

use nalgebra::{Matrix2, Matrix3, Vector2};

use super::filter::{FastSlam, Particle};
use super::geometry::{circular_mean, pose_error};
use super::map::Landmark;
use super::motion::MotionModel;
use super::pose::Pose;

impl<M: MotionModel> FastSlam<M> {
    /// The weighted-mean pose (heading by the circular mean).
    pub fn mean_pose(&self) -> Pose {
        let ps = self.particles();
        let (mut x, mut y) = (0.0, 0.0);
        for p in ps {
            let w = p.log_weight.exp();
            x += w * p.pose.x;
            y += w * p.pose.y;
        }
        let th = circular_mean(ps.iter().map(|p| (p.pose.theta, p.log_weight.exp())));
        Pose::new(x, y, th)
    }

    /// The pose covariance about [`mean_pose`](Self::mean_pose): the weighted spread of the
    /// particles' poses plus, with FastSLAM 2.0, their pending pose covariances (the law of total
    /// covariance, `Σ wᵢ (Pᵢ + eᵢ eᵢᵀ)`), so the NEES can be taken at any time, not only right
    /// after an update.
    pub fn pose_covariance(&self) -> Matrix3<f64> {
        let mean = self.mean_pose();
        self.particles().iter().fold(Matrix3::zeros(), |acc, p| {
            let e = pose_error(&p.pose, &mean);
            acc + (e * e.transpose() + p.pending_pose_covariance()) * p.log_weight.exp()
        })
    }

    /// The estimate of one landmark across the particles, as a Gaussian mixture collapsed to its
    /// mean and covariance (each particle's landmark covariance plus the spread of the means):
    /// in each particle the landmark `id` when given (known association), else the one nearest
    /// to `at` in its own Mahalanobis distance, within the filter's gate. `None` when no particle
    /// has one.
    pub fn landmark_estimate(
        &self,
        at: &Vector2<f64>,
        id: Option<usize>,
    ) -> Option<(Vector2<f64>, Matrix2<f64>)> {
        let gate = self.config().gate_chi2;
        let mut found: Vec<(f64, Landmark)> = Vec::new();
        for p in self.particles() {
            let lm = match id {
                Some(id) => p.map.get(id).copied(),
                None => {
                    let mut best: Option<(f64, Landmark)> = None;
                    p.map.visit_near(
                        at,
                        |max_var| gate * max_var,
                        |_, lm| {
                            let d = lm.mean - at;
                            let d2 = lm
                                .cov
                                .try_inverse()
                                .map_or(f64::INFINITY, |inv| (d.transpose() * inv * d)[(0, 0)]);
                            if d2 <= gate && best.is_none_or(|b| d2 < b.0) {
                                best = Some((d2, *lm));
                            }
                        },
                    );
                    best.map(|b| b.1)
                }
            };
            found.extend(lm.map(|l| (p.log_weight.exp(), l)));
        }
        let total: f64 = found.iter().map(|f| f.0).sum();
        if found.is_empty() || total.is_nan() || total <= 0.0 {
            return None;
        }
        let mean = found.iter().map(|(w, l)| l.mean * *w).sum::<Vector2<f64>>() / total;
        let cov = found.iter().fold(Matrix2::zeros(), |acc, (w, l)| {
            let e = l.mean - mean;
            acc + (l.cov + e * e.transpose()) * *w
        }) / total;
        Some((mean, cov))
    }

    /// Index of the particle with the largest weight (the first one on ties).
    pub fn best_index(&self) -> usize {
        let mut best = 0;
        for (i, p) in self.particles().iter().enumerate() {
            if p.log_weight > self.particles()[best].log_weight {
                best = i;
            }
        }
        best
    }

    /// The particle with the largest weight.
    pub fn best_particle(&self) -> &Particle {
        &self.particles()[self.best_index()]
    }

    /// The best particle's landmarks `(id, landmark)` with covariances and existence counts.
    pub fn best_map(&self) -> Vec<(usize, Landmark)> {
        self.best_particle()
            .map
            .iter()
            .map(|(id, l)| (id, *l))
            .collect()
    }

    /// The merged map: the best particle's landmarks that were observed at least `min_observed`
    /// times (1 keeps all). Landmark ids differ between particles under unknown association, so
    /// merging across particles would need a clustering step; the best particle's map is the
    /// estimate FastSLAM papers report.
    pub fn merged_map(&self, min_observed: u32) -> Vec<(usize, Landmark)> {
        self.best_map()
            .into_iter()
            .filter(|(_, l)| l.observed >= min_observed)
            .collect()
    }

    /// Mean number of landmarks per particle.
    pub fn mean_landmark_count(&self) -> f64 {
        let n = self.particles().len().max(1) as f64;
        self.particles()
            .iter()
            .map(|p| p.map.len() as f64)
            .sum::<f64>()
            / n
    }
}
