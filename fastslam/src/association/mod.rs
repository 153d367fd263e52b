//! Data association: which landmark, if any, each observation of a scan belongs to, per particle.
//!
//! * [`greedy`]: the report's maximum likelihood, one observation at a time (the most likely
//!   gated landmark, or a new one when nothing beats `p0`); two observations may take the same
//!   landmark. Kept as `Association::GreedyMaximumLikelihood` to reproduce the report.
//! * [`joint`]: the scan's joint assignment: each landmark takes at most one observation (mutual
//!   exclusion), the set of pairings must be jointly compatible (the sum of the sequential squared
//!   Mahalanobis distances, i.e. the joint innovation's, inside the χ² gate of its degrees of
//!   freedom, as in Neira and Tardós' JCBB), and among those the assignment of the largest joint
//!   likelihood (`p0` per new landmark) wins, found by branch and bound.
//! * [`sample`]: Montemerlo's data association sampling with mutual exclusion: each observation's
//!   correspondence is drawn in proportion to its likelihood (new landmark: `p0`), so different
//!   particles carry different hypotheses; the weight is the product of the normalisers.
//! * [`existence`]: tentative landmarks and negative evidence inside the sensor's field of view.
//!
//! With FastSLAM 2.0 the likelihoods are conditional on the pairings made before (the pose mean
//! and covariance are updated by each, as the proposal is), so the joint likelihood and the joint
//! Mahalanobis distance include the correlation through the pose.

use nalgebra::{Matrix2, Matrix2x3, Matrix3, Vector2};

use super::geometry::{
    box_dist2, inverse_sym2, quadratic_form2, sandwich2, sandwich_pose, wrap_angle,
};
use super::map::{Landmark, ParticleMap};
use super::measurement::RangeBearing;
use super::pose::Pose;
use super::trig;

pub(crate) mod existence;
pub(crate) mod joint;
pub(crate) mod sample;

/// One candidate correspondence, scored.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scored {
    /// The landmark.
    pub id: usize,
    /// Squared Mahalanobis distance of the innovation.
    pub d2: f64,
    /// Log-likelihood of the observation under this landmark.
    pub log_lik: f64,
    /// The innovation.
    pub v: Vector2<f64>,
    /// The inverse innovation covariance.
    pub s_inv: Matrix2<f64>,
    /// `H_m·Σ`: the landmark Jacobian times the landmark's covariance (its EKF update's factor).
    pub hm_cov: Matrix2<f64>,
    /// `H_s·P`: the pose Jacobian times the pose covariance (zero without one; the proposal's
    /// factor).
    pub hs_cov: Matrix2x3<f64>,
}

/// What one observation was assigned to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Decision {
    /// An existing landmark.
    Existing(usize),
    /// A new landmark.
    New,
}

/// Everything the association of one scan in one particle reads.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Context<'a> {
    /// The sensor.
    pub sensor: &'a RangeBearing,
    /// The particle's map.
    pub map: &'a ParticleMap,
    /// The pose mean.
    pub mean: Pose,
    /// The pose covariance (zero for FastSLAM 1.0).
    pub pose_cov: Matrix3<f64>,
    /// Individual gate on the squared Mahalanobis distance.
    pub gate: f64,
    /// `ln p0`.
    pub log_p0: f64,
}

impl Context<'_> {
    /// What its pairings are scored from: the sensor at the prior pose.
    fn scoring(&self) -> Scoring<'_> {
        Scoring {
            sensor: self.sensor,
            mean: &self.mean,
            pose_cov: &self.pose_cov,
        }
    }
}

/// Scores landmark `lm` as the source of `z` (covariance `r`) seen from `mean` with pose
/// covariance `pose_cov`; `None` when the prediction or the innovation covariance is degenerate.
/// The covariances are symmetric; their upper triangles are read.
#[inline(always)]
pub(crate) fn score(
    sensor: &RangeBearing,
    mean: &Pose,
    pose_cov: &Matrix3<f64>,
    r: &Matrix2<f64>,
    z: &Vector2<f64>,
    id: usize,
    lm: &Landmark,
) -> Option<Scored> {
    let at = Scoring {
        sensor,
        mean,
        pose_cov,
    };
    score_within(&at, r, z, id, lm, f64::INFINITY)
}

/// [`score`] for a caller that keeps only pairings with `d2 <= gate`: also `None` for those
/// beyond it (some decided by the range alone, [`beyond_by_range`]), never for one within it.
#[inline(always)]
pub(crate) fn score_within(
    at: &Scoring<'_>,
    r: &Matrix2<f64>,
    z: &Vector2<f64>,
    id: usize,
    lm: &Landmark,
    gate: f64,
) -> Option<Scored> {
    score_parts::<true>(at, r, z, id, lm, gate).map(|(c, _)| c)
}

/// What a pairing is scored from: the sensor, the pose mean and the pose covariance.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scoring<'a> {
    /// The sensor.
    pub sensor: &'a RangeBearing,
    /// The pose mean.
    pub mean: &'a Pose,
    /// The pose covariance.
    pub pose_cov: &'a Matrix3<f64>,
}

/// [`score`] and the determinants of the innovation covariance and of that covariance without
/// the pose's term; `None` also for the pairings beyond `gate` (some decided by the range alone,
/// [`beyond_by_range`]; `∞`: none).
/// Without `LOG_LIK` the score's log-likelihood is left NaN ([`Candidate::prior_score`] takes it
/// from the determinant when it is needed).
#[inline(always)]
fn score_parts<const LOG_LIK: bool>(
    at: &Scoring<'_>,
    r: &Matrix2<f64>,
    z: &Vector2<f64>,
    id: usize,
    lm: &Landmark,
    gate: f64,
) -> Option<(Scored, Dets)> {
    let (mean, pose_cov) = (at.mean, at.pose_cov);
    let ranged = at.sensor.predict_range(mean, &lm.mean)?;
    let (hm_cov, s_map) = sandwich2(&ranged.h_m, &lm.cov);
    let mut s = s_map + r;
    let det_map = s[(0, 0)] * s[(1, 1)] - s[(0, 1)] * s[(0, 1)];
    // FastSLAM 1.0 (and a freshly sampled 2.0 pose) has no pose covariance: skip its product.
    let hs_cov = if pose_cov.iter().all(|&c| c == 0.0) {
        Matrix2x3::zeros()
    } else {
        let (hs_cov, s_pose) = sandwich_pose(&ranged.h_s, pose_cov);
        s += s_pose;
        hs_cov
    };
    if beyond_by_range(z.x - ranged.range, &s, gate) {
        return None;
    }
    let pred = ranged.with_bearing(mean);
    let v = RangeBearing::innovation(z, &pred.z);
    let (s_inv, det) = inverse_sym2(&s)?;
    let d2 = quadratic_form2(&v, &s_inv);
    if d2 > gate {
        return None;
    }
    let log_lik = if LOG_LIK {
        log_likelihood(d2, det)
    } else {
        f64::NAN
    };
    let c = Scored {
        id,
        d2,
        log_lik,
        v,
        s_inv,
        hm_cov,
        hs_cov,
    };
    Some((c, Dets { det, det_map }))
}

/// The determinants of a pairing's innovation covariance, with and without the pose's term.
#[derive(Debug, Clone, Copy)]
struct Dets {
    det: f64,
    det_map: f64,
}

/// The log-likelihood of a pairing of squared Mahalanobis distance `d2` and innovation
/// covariance determinant `det`.
#[inline(always)]
fn log_likelihood(d2: f64, det: f64) -> f64 {
    -0.5 * d2 - LN_TAU - 0.5 * det.ln()
}

/// Whether the range innovation `v_r` alone puts a pairing of innovation covariance `s` beyond
/// `gate`, so that its bearing need not be predicted: for a positive definite `S` and any
/// bearing innovation, `vᵀS⁻¹v ≥ v_r²/S_rr`. Decided only when `v_r²` exceeds `gate·S_rr` by a
/// factor `1 + 10⁻⁶` and `S` is well conditioned (`trace² ≤ 10⁶·det`, which bounds its condition
/// number by 10⁶): the rounding of the exact test, `d2` from the closed-form inverse, is then a
/// relative 10⁻⁹ at most, so the exact test would reject the pairing too.
#[inline(always)]
fn beyond_by_range(v_r: f64, s: &Matrix2<f64>, gate: f64) -> bool {
    let (a, b, d) = (s[(0, 0)], s[(0, 1)], s[(1, 1)]);
    let det = a * d - b * b;
    v_r * v_r > gate * a * (1.0 + 1e-6) && a > 0.0 && det > 0.0 && (a + d) * (a + d) <= 1e6 * det
}

/// `ln 2π`.
const LN_TAU: f64 = 1.837_877_066_409_345_3;

/// Where the landmarks that may explain one observation lie: the observation's position seen
/// from the pose mean, and the traces of its covariance and of the pose's there. The Cartesian
/// Mahalanobis distance is at least |m − ẑ_xy|² / λmax(total covariance), and λmax ≤ trace ≤
/// 2·(landmark + observation + pose traces), the factor 2 covering the pose's cross terms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Reach {
    at: Vector2<f64>,
    obs_tr: f64,
    pose_tr: f64,
}

impl Reach {
    fn new(cx: &Context<'_>, r: &Matrix2<f64>, z: &Vector2<f64>) -> Self {
        Self::along(cx, r, z, trig::sin_cos(cx.mean.theta + z.y))
    }

    /// [`new`](Self::new) given the sine and cosine of the observation's direction, the pose's
    /// heading plus its bearing.
    fn along(cx: &Context<'_>, r: &Matrix2<f64>, z: &Vector2<f64>, (s, c): (f64, f64)) -> Self {
        let (mean, pose_cov) = (&cx.mean, &cx.pose_cov);
        // `RangeBearing::inverse` with the engine's own sine and cosine: the reach is only a
        // prefilter, so its bits need not be libm's, which a new landmark's position keeps.
        Self {
            at: Vector2::new(mean.x + z.x * c, mean.y + z.x * s),
            // The trace of `J·R·Jᵀ`, `J` the Jacobian of the position by (range, bearing): its
            // cross terms cancel.
            obs_tr: r[(0, 0)] + z.x * z.x * r[(1, 1)],
            pose_tr: pose_cov[(0, 0)] + pose_cov[(1, 1)] + z.x * z.x * pose_cov[(2, 2)],
        }
    }

    /// The squared Euclidean reach for landmarks of covariance trace up to `max_var`, given
    /// twice the gate (`(…)·(2·gate)` has the bits of `2·(…)·gate`: doubling is exact).
    fn reach2(&self, max_var: f64, two_gate: f64) -> f64 {
        (max_var + self.obs_tr + self.pose_tr) * two_gate
    }

    /// Whether a landmark at `m` with covariance trace `var` may be in the gate (`two_gate`:
    /// twice the gate).
    fn near(&self, m: &Vector2<f64>, var: f64, two_gate: f64) -> bool {
        (m - self.at).norm_squared() <= self.reach2(var, two_gate)
    }

    /// Whether no landmark in the box `min`..`max` with covariance traces up to `max_var` can be
    /// in the gate (`two_gate`: twice the gate).
    fn beyond(&self, min: &Vector2<f64>, max: &Vector2<f64>, max_var: f64, two_gate: f64) -> bool {
        box_dist2(min, max, &self.at) > self.reach2(max_var, two_gate)
    }
}

/// The union of a scan's reaches: the box around their positions and their largest traces. A
/// landmark it [`excludes`](Self::excludes) is near none of them, so the scan's candidates skip
/// its per-observation tests.
#[derive(Debug, Clone, Copy)]
struct Hull {
    min: Vector2<f64>,
    max: Vector2<f64>,
    obs_tr: f64,
    pose_tr: f64,
}

impl Hull {
    fn new(reach: &[Reach]) -> Self {
        let inf = f64::INFINITY;
        let start = Self {
            min: Vector2::new(inf, inf),
            max: Vector2::new(-inf, -inf),
            obs_tr: -inf,
            pose_tr: -inf,
        };
        // `f64::min` and `max` skip a NaN, whose reach is near nothing.
        reach.iter().fold(start, |h, q| Self {
            min: Vector2::new(h.min.x.min(q.at.x), h.min.y.min(q.at.y)),
            max: Vector2::new(h.max.x.max(q.at.x), h.max.y.max(q.at.y)),
            obs_tr: h.obs_tr.max(q.obs_tr),
            pose_tr: h.pose_tr.max(q.pose_tr),
        })
    }

    /// Whether [`Reach::near`] is false for every reach of the hull. Each rounded operation is
    /// monotonic, so the distance to the box is at most each position's distance and the reach
    /// with the largest traces at least each one's: the same outcome as the tests one by one.
    #[inline]
    fn excludes(&self, m: &Vector2<f64>, var: f64, two_gate: f64) -> bool {
        box_dist2(&self.min, &self.max, m) > (var + self.obs_tr + self.pose_tr) * two_gate
    }

    /// Whether [`Reach::beyond`] holds for every reach of the hull (the box's distance to the
    /// hull's box is at most its distance to each position).
    #[inline]
    fn beyond(&self, min: &Vector2<f64>, max: &Vector2<f64>, max_var: f64, two_gate: f64) -> bool {
        let dx = (min.x - self.max.x).max(self.min.x - max.x).max(0.0);
        let dy = (min.y - self.max.y).max(self.min.y - max.y).max(0.0);
        dx * dx + dy * dy > (max_var + self.obs_tr + self.pose_tr) * two_gate
    }
}

/// Calls `f` for every landmark of the map within the gate of `z` (covariance `r`): a spatial
/// query with a conservative Euclidean bound ([`Reach`]), then the exact Mahalanobis gate.
pub(crate) fn visit_gated(
    cx: &Context<'_>,
    r: &Matrix2<f64>,
    z: &Vector2<f64>,
    mut f: impl FnMut(Scored, &Landmark),
) {
    let reach = Reach::new(cx, r, z);
    let (gate, two_gate) = (cx.gate, 2.0 * cx.gate);
    let at = cx.scoring();
    cx.map.visit_boxes(
        |min, max, max_var| reach.beyond(min, max, max_var, two_gate),
        |id, lm| {
            if !reach.near(&lm.mean, lm.cov.trace(), two_gate) {
                return;
            }
            if let Some(c) = score_within(&at, r, z, id, lm, gate) {
                if c.d2 <= gate {
                    f(c, lm);
                }
            }
        },
    );
}

/// The report's maximum likelihood for one observation: the most likely gated landmark if its
/// likelihood reaches `p0`, else `None` (a new landmark).
pub(crate) fn greedy(cx: &Context<'_>, r: &Matrix2<f64>, z: &Vector2<f64>) -> Option<Scored> {
    let mut best: Option<Scored> = None;
    visit_gated(cx, r, z, |c, _| {
        if best.as_ref().is_none_or(|b| c.log_lik > b.log_lik) {
            best = Some(c);
        }
    });
    best.filter(|c| c.log_lik >= cx.log_p0)
}

/// The Kalman step of the pose by one pairing (FastSLAM 2.0's proposal): the new mean and
/// covariance, `c` scored at `mean` and `cov`. With `A = H_s·P` the gain is `K = Aᵀ·S⁻¹` and the
/// covariance `P − K·A`, exactly symmetric. A zero covariance (FastSLAM 1.0) is returned
/// unchanged.
#[inline(always)]
pub(crate) fn condition(mean: &Pose, cov: &Matrix3<f64>, c: &Scored) -> (Pose, Matrix3<f64>) {
    let (a, si) = (&c.hs_cov, &c.s_inv);
    let gain = |i: usize| {
        (
            a[(0, i)] * si[(0, 0)] + a[(1, i)] * si[(0, 1)],
            a[(0, i)] * si[(0, 1)] + a[(1, i)] * si[(1, 1)],
        )
    };
    let k = [gain(0), gain(1), gain(2)];
    let step = |i: usize| k[i].0 * c.v.x + k[i].1 * c.v.y;
    let mut m = Pose::new(mean.x + step(0), mean.y + step(1), mean.theta + step(2));
    m.theta = wrap_angle(m.theta);
    let mut p = Matrix3::zeros();
    for i in 0..3 {
        for j in i..3 {
            let x = cov[(i, j)] - (k[i].0 * a[(0, j)] + k[i].1 * a[(1, j)]);
            p[(i, j)] = x;
            p[(j, i)] = x;
        }
    }
    (m, p)
}

/// A gated candidate of one observation: a copy of the landmark's estimate, its score at the
/// scan's prior pose, and the most its pairing can add to the log-likelihood of the scan.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Candidate {
    /// The landmark's estimate.
    pub lm: Landmark,
    /// The pairing scored at the prior pose mean and covariance; with FastSLAM 2.0 its
    /// log-likelihood is NaN until needed (the search scores most pairings again at a
    /// conditioned pose first), see [`prior_score`](Self::prior_score).
    pub prior: Scored,
    /// The determinant of the prior pairing's innovation covariance.
    det: f64,
}

impl Candidate {
    /// The pairing scored at the prior pose, its log-likelihood included.
    #[inline]
    pub fn prior_score(&self) -> Scored {
        let mut c = self.prior;
        if c.log_lik.is_nan() {
            c.log_lik = log_likelihood(c.d2, self.det);
        }
        c
    }
}

/// The buffers of one scan's association, kept by the filter so that a steady-state scan
/// allocates nothing.
#[derive(Debug, Default)]
pub(crate) struct ScanBuffers {
    /// The scan's `(z, R)` pairs.
    pub observations: Vec<(Vector2<f64>, Matrix2<f64>)>,
    /// Per observation, its reach (the first `observations.len()` are the scan's).
    reach: Vec<Reach>,
    /// Per observation, its bearing's bits and their sine and cosine, kept while the particles
    /// of one scan follow each other.
    bearings: Vec<(u64, (f64, f64))>,
    /// Per observation, its gated candidates (the first `observations.len()` are the scan's).
    pub candidates: Vec<Vec<Candidate>>,
    /// Per observation, an upper bound of the log-likelihood of any of its pairings at any pose
    /// reached by conditioning on other pairings (`−∞` without candidates): with a zero
    /// innovation and no pose uncertainty (the innovation covariance only shrinks to its
    /// landmark and measurement terms), so from the candidates' smallest determinant of those;
    /// or the largest prior log-likelihood without pose uncertainty (FastSLAM 1.0, where
    /// nothing conditions the pose).
    pub bounds: Vec<f64>,
    /// The joint search's stacks.
    pub joint: joint::Buffers,
    /// The sampled association's buffers.
    pub sample: sample::Buffers,
    /// The scan's assignment.
    pub assignment: Assignment,
}

/// A scan's assignment and the pose it leads to.
#[derive(Debug, Default)]
pub(crate) struct Assignment {
    /// One decision per observation, in the scan's order.
    pub decisions: Vec<Decision>,
    /// The pose mean and covariance conditioned on the pairings, in the order the assignment
    /// made them (FastSLAM 2.0's proposal; the prior when nothing conditions the pose).
    pub posterior: (Pose, Matrix3<f64>),
}

impl ScanBuffers {
    /// The candidate of observation `i` for landmark `id`, if any.
    pub fn candidate(&self, i: usize, id: usize) -> Option<&Candidate> {
        self.candidates.get(i)?.iter().find(|c| c.prior.id == id)
    }

    /// The gated candidates of each of `self.observations` at the prior pose, in id order, into
    /// `self.candidates`: one walk of the map for the whole scan (a subtree is skipped when it
    /// is beyond the reach of every observation), each landmark met tested against each
    /// observation's reach, then scored and gated.
    pub fn collect_candidates(&mut self, cx: &Context<'_>) {
        let n = self.observations.len();
        let observations = &self.observations;
        self.bearings
            .resize(n, (f64::NAN.to_bits(), (f64::NAN, f64::NAN)));
        for ((z, _), (bits, sc)) in observations.iter().zip(self.bearings.iter_mut()) {
            if *bits != z.y.to_bits() {
                (*bits, *sc) = (z.y.to_bits(), trig::sin_cos(z.y));
            }
        }
        // The directions by the sum of the heading's and the bearings' angles: one sine and
        // cosine per particle instead of one per observation.
        let heading = trig::sin_cos(cx.mean.theta);
        self.reach.clear();
        self.reach
            .extend(
                observations
                    .iter()
                    .zip(&self.bearings)
                    .map(|((z, r), &(_, bearing))| {
                        Reach::along(cx, r, z, trig::sin_cos_of_sum(heading, bearing))
                    }),
            );
        if self.candidates.len() < n {
            self.candidates.resize_with(n, Vec::new);
        }
        let (reach, candidates) = (&self.reach, &mut self.candidates[..n]);
        candidates.iter_mut().for_each(Vec::clear);
        let conditions = cx.pose_cov.iter().any(|v| *v != 0.0);
        // Per observation, the smallest determinant without the pose's term (conditions) or
        // the largest prior log-likelihood (no pose uncertainty).
        let bounds = &mut self.bounds;
        bounds.clear();
        bounds.resize(
            n,
            if conditions {
                f64::INFINITY
            } else {
                f64::NEG_INFINITY
            },
        );
        let (gate, two_gate) = (cx.gate, 2.0 * cx.gate);
        let hull = Hull::new(reach);
        let at = cx.scoring();
        cx.map.visit_boxes(
            |min, max, max_var| {
                hull.beyond(min, max, max_var, two_gate)
                    || reach.iter().all(|q| q.beyond(min, max, max_var, two_gate))
            },
            |id, lm| {
                let var = lm.cov.trace();
                if hull.excludes(&lm.mean, var, two_gate) {
                    return;
                }
                for (i, q) in reach.iter().enumerate() {
                    if !q.near(&lm.mean, var, two_gate) {
                        continue;
                    }
                    let (z, r) = &observations[i];
                    let scored = if conditions {
                        score_parts::<false>(&at, r, z, id, lm, gate)
                    } else {
                        score_parts::<true>(&at, r, z, id, lm, gate)
                    };
                    let Some((c, Dets { det, det_map })) = scored else {
                        continue;
                    };
                    if c.d2 <= gate {
                        let b = &mut bounds[i];
                        if !conditions {
                            *b = b.max(c.log_lik);
                        } else if det_map >= 0.0 {
                            // A determinant that is negative or not a number bounds nothing.
                            *b = b.min(det_map);
                        }
                        candidates[i].push(Candidate {
                            lm: *lm,
                            prior: c,
                            det,
                        });
                    }
                }
            },
        );
        if conditions {
            // The likelihood with a zero innovation; `ln` is monotonic, so the bound of the
            // smallest determinant is the largest bound.
            for b in bounds.iter_mut() {
                *b = log_likelihood(0.0, *b);
            }
        }
    }
}

/// The squared-Mahalanobis threshold of a χ² variable with `2k` degrees of freedom at the tail
/// probability of `gate` for 2 degrees of freedom (`α = e^{−gate/2}`), for `k = 1..=n`: the joint
/// gate of `k` pairings. Solved by bisection on the closed-form survival function of an even
/// number of degrees of freedom, `Q(x) = e^{−x/2} Σ_{j<k} (x/2)^j / j!`.
pub(crate) fn joint_gates(gate: f64, n: usize) -> Vec<f64> {
    let log_alpha = -0.5 * gate;
    let log_q = |x: f64, k: usize| {
        let h = 0.5 * x;
        let (mut term, mut sum) = (1.0f64, 1.0f64);
        for j in 1..k {
            term *= h / j as f64;
            sum += term;
        }
        -h + sum.ln()
    };
    (1..=n)
        .map(|k| {
            let (mut lo, mut hi) = (gate, 2.0 * gate);
            while log_q(hi, k) > log_alpha {
                hi *= 2.0;
            }
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if log_q(mid, k) > log_alpha {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        })
        .collect()
}

#[cfg(test)]
#[path = "tests.rs"]
mod tests;
