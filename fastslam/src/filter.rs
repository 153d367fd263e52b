//! The particle filter: FastSLAM 1.0 and 2.0 updates, weights and resampling.

use nalgebra::{Matrix2, Matrix3, Vector2};
use rand::Rng;

use super::adjust::check_sensor;
use super::config::{Algorithm, Association, Config};
use super::geometry::{log_sum_exp, sample_gaussian3, wrap_angle};
use super::map::{Landmark, LandmarkMap};
use super::measurement::{Observation, Prediction, RangeBearing};
use super::motion::MotionModel;
use super::pose::Pose;
use super::resample::{effective_sample_size, systematic, ResampleMode};
use super::FastSlamError;

/// One particle: a pose hypothesis, its log-weight and its own (shared copy-on-write) map.
#[derive(Debug, Clone)]
pub struct Particle {
    /// The sampled pose.
    pub pose: Pose,
    /// Normalised log-weight (after each update `Σ exp(log_weight) = 1`).
    pub log_weight: f64,
    /// This particle's landmarks.
    pub map: LandmarkMap,
    /// FastSLAM 2.0: the pose uncertainty accumulated by predictions since the last sampling.
    pub(crate) pose_cov: Matrix3<f64>,
}

impl Particle {
    /// FastSLAM 2.0: the pose covariance accumulated by the predictions since the particle's
    /// pose was last sampled (zero right after an update, and always with FastSLAM 1.0, whose
    /// predictions sample the pose).
    pub fn pending_pose_covariance(&self) -> &Matrix3<f64> {
        &self.pose_cov
    }
}

/// A snapshot of the particle set after one update (before resampling).
#[derive(Debug, Clone, PartialEq)]
pub struct Cloud {
    /// The particles' poses.
    pub poses: Vec<Pose>,
    /// Their normalised weights.
    pub weights: Vec<f64>,
}

/// What one update did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Effective sample size `1/Σw²` after the update, before resampling.
    pub effective_sample_size: f64,
    /// Whether the particles were resampled.
    pub resampled: bool,
    /// True when every particle's likelihood underflowed and the weights were reset to uniform.
    pub degenerate: bool,
}

/// One candidate correspondence, scored.
struct Scored {
    id: usize,
    d2: f64,
    log_lik: f64,
    pred: Prediction,
    v: Vector2<f64>,
    s_inv: Matrix2<f64>,
}

/// The outcome of matching one observation within one particle.
enum Match {
    Existing(Scored),
    New,
    Skip,
}

/// A FastSLAM filter over a motion model `M` and a range-bearing sensor.
#[derive(Debug)]
pub struct FastSlam<M: MotionModel> {
    pub(crate) motion: M,
    pub(crate) sensor: RangeBearing,
    pub(crate) config: Config,
    pub(crate) particles: Vec<Particle>,
    clouds: Vec<Cloud>,
    updates: usize,
    resamples: usize,
}

impl<M: MotionModel> FastSlam<M> {
    /// A filter with every particle at `initial_pose` and an empty map.
    pub fn new(
        motion: M,
        sensor: RangeBearing,
        config: Config,
        initial_pose: Pose,
    ) -> Result<Self, FastSlamError> {
        config.validate()?;
        check_sensor(&sensor)?;
        if !initial_pose.is_finite() {
            return Err(FastSlamError::InvalidConfig(format!(
                "initial pose {initial_pose:?} is not finite"
            )));
        }
        let log_w = -(config.particles as f64).ln();
        let particle = Particle {
            pose: initial_pose,
            log_weight: log_w,
            map: LandmarkMap::new(),
            pose_cov: Matrix3::zeros(),
        };
        Ok(Self {
            motion,
            sensor,
            config,
            particles: vec![particle; config.particles],
            clouds: Vec::new(),
            updates: 0,
            resamples: 0,
        })
    }

    /// A filter whose particles all start at `initial_pose` sharing one prior `map` (O(1) per
    /// particle: the map is persistent). Landmark ids of the prior are kept, so known-association
    /// observations can refer to them.
    pub fn with_map(
        motion: M,
        sensor: RangeBearing,
        config: Config,
        initial_pose: Pose,
        map: LandmarkMap,
    ) -> Result<Self, FastSlamError> {
        let mut f = Self::new(motion, sensor, config, initial_pose)?;
        for p in &mut f.particles {
            p.map = map.clone();
        }
        Ok(f)
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// The motion model.
    pub fn motion(&self) -> &M {
        &self.motion
    }

    /// The sensor model.
    pub fn sensor(&self) -> &RangeBearing {
        &self.sensor
    }

    /// The particles.
    pub fn particles(&self) -> &[Particle] {
        &self.particles
    }

    /// The particle clouds kept so far (empty unless `keep_clouds`).
    pub fn clouds(&self) -> &[Cloud] {
        &self.clouds
    }

    /// Hands over the clouds kept so far and forgets them (for long runs that write them out
    /// as they go instead of holding them all).
    pub fn take_clouds(&mut self) -> Vec<Cloud> {
        std::mem::take(&mut self.clouds)
    }

    /// Number of updates run and how many of them resampled.
    pub fn counters(&self) -> (usize, usize) {
        (self.updates, self.resamples)
    }

    /// Moves every particle by the control `u`: FastSLAM 1.0 samples the motion model; 2.0
    /// predicts the mean and accumulates the pose covariance for its proposal.
    pub fn predict<R: Rng + ?Sized>(&mut self, u: &M::Control, rng: &mut R) {
        match self.config.algorithm {
            Algorithm::FastSlam1 => {
                for p in &mut self.particles {
                    p.pose = self.motion.sample(&p.pose, u, rng);
                }
            }
            Algorithm::FastSlam2 => {
                for p in &mut self.particles {
                    let f = self.motion.jacobian_pose(&p.pose, u);
                    let q = self.motion.process_noise(&p.pose, u);
                    p.pose_cov = f * p.pose_cov * f.transpose() + q;
                    p.pose = self.motion.predict(&p.pose, u);
                }
            }
        }
    }

    /// Sets every particle's heading (for simulations that hand the filter the true heading,
    /// such as Bailey's `SWITCH_HEADING_KNOWN`); FastSLAM 2.0's pending heading variance is
    /// cleared with it.
    pub fn override_heading(&mut self, heading: f64) {
        for p in &mut self.particles {
            p.pose.theta = wrap_angle(heading);
            for i in 0..3 {
                p.pose_cov[(2, i)] = 0.0;
                p.pose_cov[(i, 2)] = 0.0;
            }
        }
    }

    /// One prediction then one update.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        u: &M::Control,
        observations: &[Observation],
        rng: &mut R,
    ) -> StepInfo {
        self.predict(u, rng);
        self.update(observations, rng)
    }

    /// Incorporates one scan's observations (possibly none: a scan that saw nothing still gives
    /// negative evidence), normalises the weights and resamples per the configured mode.
    /// Observations with a non-finite value, a negative range or an own covariance that is not
    /// positive definite are ignored; with known association, observations without an id are
    /// ignored. An observation's own covariance replaces `R` for it throughout.
    pub fn update<R: Rng + ?Sized>(
        &mut self,
        observations: &[Observation],
        rng: &mut R,
    ) -> StepInfo {
        let obs: Vec<Observation> = observations
            .iter()
            .copied()
            .filter(Observation::is_valid)
            .collect();
        let mut particles = std::mem::take(&mut self.particles);
        for p in &mut particles {
            let seen = match self.config.algorithm {
                Algorithm::FastSlam1 => self.update_fs1(p, &obs),
                Algorithm::FastSlam2 => self.update_fs2(p, &obs, rng),
            };
            self.negative_evidence(p, &seen);
        }
        self.particles = particles;
        self.updates += 1;
        let degenerate = self.normalise();
        let weights = self.weights();
        let ess = effective_sample_size(&weights);
        if self.config.keep_clouds {
            self.clouds.push(Cloud {
                poses: self.particles.iter().map(|p| p.pose).collect(),
                weights: weights.clone(),
            });
        }
        let m = self.particles.len() as f64;
        let resample = match self.config.resample {
            ResampleMode::Always => true,
            ResampleMode::Never => false,
            ResampleMode::EffectiveBelow(f) => ess < f * m,
        };
        if resample {
            let idx = systematic(&weights, self.particles.len(), rng);
            let log_w = -m.ln();
            self.particles = idx
                .into_iter()
                .map(|i| Particle {
                    log_weight: log_w,
                    ..self.particles[i].clone()
                })
                .collect();
            self.resamples += 1;
        }
        StepInfo {
            effective_sample_size: ess,
            resampled: resample,
            degenerate,
        }
    }

    /// The normalised weights.
    pub fn weights(&self) -> Vec<f64> {
        self.particles.iter().map(|p| p.log_weight.exp()).collect()
    }

    /// Normalises the log-weights (log-sum-exp); returns true if they had all underflowed.
    fn normalise(&mut self) -> bool {
        for p in &mut self.particles {
            if p.log_weight.is_nan() || p.log_weight == f64::INFINITY {
                p.log_weight = f64::NEG_INFINITY;
            }
        }
        let lw: Vec<f64> = self.particles.iter().map(|p| p.log_weight).collect();
        let lse = log_sum_exp(&lw);
        if lse.is_finite() {
            for p in &mut self.particles {
                p.log_weight -= lse;
            }
            false
        } else {
            let u = -(self.particles.len() as f64).ln();
            for p in &mut self.particles {
                p.log_weight = u;
            }
            true
        }
    }

    /// Finds the correspondence of `o` in `p`'s map with the pose at `mean` and pose covariance
    /// `pose_cov` (zero for FastSLAM 1.0).
    fn associate(
        &self,
        map: &LandmarkMap,
        mean: &Pose,
        pose_cov: &Matrix3<f64>,
        o: &Observation,
    ) -> Match {
        let r = o.covariance_or(&self.sensor.r);
        let score = |id: usize, lm: &Landmark| -> Option<Scored> {
            let pred = self.sensor.predict(mean, &lm.mean)?;
            let v = RangeBearing::innovation(&o.z, &pred.z);
            let s = pred.h_s * pose_cov * pred.h_s.transpose()
                + pred.h_m * lm.cov * pred.h_m.transpose()
                + r;
            let det = s.determinant();
            if det.is_nan() || det <= 0.0 || !det.is_finite() {
                return None;
            }
            let s_inv = s.try_inverse()?;
            let d2 = (v.transpose() * s_inv * v)[(0, 0)];
            let log_lik = -0.5 * d2 - std::f64::consts::TAU.ln() - 0.5 * det.ln();
            Some(Scored {
                id,
                d2,
                log_lik,
                pred,
                v,
                s_inv,
            })
        };
        match self.config.association {
            Association::Known => {
                let Some(id) = o.id else { return Match::Skip };
                match map.get(id) {
                    None => Match::New,
                    Some(lm) => score(id, lm).map_or(Match::Skip, Match::Existing),
                }
            }
            Association::MaximumLikelihood => {
                // Cheap Euclidean pre-gate: the Cartesian Mahalanobis distance is at least
                // |m − ẑ_xy|² / λmax(total covariance), and λmax ≤ trace ≤ 2·(landmark +
                // observation + pose traces), the factor 2 covering the pose's cross terms.
                let zp = self.sensor.inverse(mean, &o.z);
                let (sa, ca) = (mean.theta + o.z.y).sin_cos();
                let jr = Matrix2::new(ca, -o.z.x * sa, sa, o.z.x * ca);
                let obs_tr = (jr * r * jr.transpose()).trace();
                let pose_tr =
                    pose_cov[(0, 0)] + pose_cov[(1, 1)] + o.z.x * o.z.x * pose_cov[(2, 2)];
                let gate = self.config.gate_chi2;
                let mut best: Option<Scored> = None;
                let reach2 = |max_var: f64| 2.0 * (max_var + obs_tr + pose_tr) * gate;
                map.visit_near(&zp, reach2, |id, lm| {
                    if (lm.mean - zp).norm_squared() > reach2(lm.cov.trace()) {
                        return;
                    }
                    if let Some(c) = score(id, lm) {
                        if c.d2 <= gate && best.as_ref().is_none_or(|b| c.log_lik > b.log_lik) {
                            best = Some(c);
                        }
                    }
                });
                match best {
                    Some(c) if c.log_lik >= self.config.new_landmark_likelihood.ln() => {
                        Match::Existing(c)
                    }
                    _ => Match::New,
                }
            }
        }
    }

    fn new_landmark(&self, pose: &Pose, o: &Observation) -> Option<Landmark> {
        let mean = self.sensor.inverse(pose, &o.z);
        let pred = self.sensor.predict(pose, &mean)?;
        let g_inv = pred.h_m.try_inverse()?;
        let cov = g_inv * o.covariance_or(&self.sensor.r) * g_inv.transpose();
        Some(Landmark {
            mean,
            cov: symmetric(&cov),
            count: 1,
            observed: 1,
        })
    }

    fn insert_new(&self, map: &mut LandmarkMap, pose: &Pose, o: &Observation) -> Option<usize> {
        let lm = self.new_landmark(pose, o)?;
        match (self.config.association, o.id) {
            (Association::Known, Some(id)) => map.set(id, lm).then_some(id),
            _ => Some(map.insert(lm)),
        }
    }

    /// Standard EKF update of one landmark seen from a known pose.
    fn ekf_update(&self, map: &mut LandmarkMap, id: usize, pose: &Pose, o: &Observation) {
        let r = o.covariance_or(&self.sensor.r);
        let sensor = self.sensor;
        map.update(id, |lm| {
            let Some(pred) = sensor.predict(pose, &lm.mean) else {
                return;
            };
            let v = RangeBearing::innovation(&o.z, &pred.z);
            let q = pred.h_m * lm.cov * pred.h_m.transpose() + r;
            if let Some(q_inv) = q.try_inverse() {
                ekf_apply(lm, &pred.h_m, &v, &q_inv);
            }
        });
    }

    fn log_p0(&self) -> f64 {
        match self.config.association {
            Association::MaximumLikelihood => self.config.new_landmark_likelihood.ln(),
            Association::Known => 0.0,
        }
    }

    fn update_fs1(&self, p: &mut Particle, obs: &[Observation]) -> Vec<usize> {
        let mut seen = Vec::with_capacity(obs.len());
        let zero = Matrix3::zeros();
        for o in obs {
            match self.associate(&p.map, &p.pose, &zero, o) {
                Match::Existing(c) => {
                    // FastSLAM 1.0: the pose is fixed, so the association's prediction and
                    // inverse innovation covariance are the EKF's.
                    p.map
                        .update(c.id, |lm| ekf_apply(lm, &c.pred.h_m, &c.v, &c.s_inv));
                    p.log_weight += c.log_lik;
                    seen.push(c.id);
                }
                Match::New => {
                    if let Some(id) = self.insert_new(&mut p.map, &p.pose, o) {
                        p.log_weight += self.log_p0();
                        seen.push(id);
                    }
                }
                Match::Skip => {}
            }
        }
        seen
    }

    fn update_fs2<R: Rng + ?Sized>(
        &self,
        p: &mut Particle,
        obs: &[Observation],
        rng: &mut R,
    ) -> Vec<usize> {
        let mut mean = p.pose;
        let mut cov = p.pose_cov;
        let mut matched = Vec::with_capacity(obs.len());
        let mut new = Vec::new();
        for o in obs {
            match self.associate(&p.map, &mean, &cov, o) {
                Match::Existing(c) => {
                    p.log_weight += c.log_lik;
                    let k = cov * c.pred.h_s.transpose() * c.s_inv;
                    mean = mean + k * c.v;
                    mean.theta = wrap_angle(mean.theta);
                    cov = symmetric3(&((Matrix3::identity() - k * c.pred.h_s) * cov));
                    matched.push((c.id, *o));
                }
                Match::New => {
                    p.log_weight += self.log_p0();
                    new.push(*o);
                }
                Match::Skip => {}
            }
        }
        p.pose = sample_gaussian3(&mean, &cov, rng);
        p.pose_cov = Matrix3::zeros();
        let mut seen = Vec::with_capacity(obs.len());
        for (id, o) in matched {
            self.ekf_update(&mut p.map, id, &p.pose, &o);
            seen.push(id);
        }
        for o in new {
            if let Some(id) = self.insert_new(&mut p.map, &p.pose, &o) {
                seen.push(id);
            }
        }
        seen
    }

    /// Decrements the counters of landmarks that should have been seen but were not; removes
    /// those that fall below zero. A spatial query of the map (subtrees out of range skipped).
    fn negative_evidence(&self, p: &mut Particle, seen: &[usize]) {
        let Some(range) = self.config.perceptual_range else {
            return;
        };
        let mut missed = Vec::new();
        let pos = p.pose.xy();
        let reach2 = range.max_range * range.max_range;
        p.map.visit_near(
            &pos,
            |_| reach2,
            |id, lm| {
                let d = lm.mean - pos;
                if !seen.contains(&id)
                    && range.contains(d.norm(), wrap_angle(d.y.atan2(d.x) - p.pose.theta))
                {
                    missed.push(id);
                }
            },
        );
        for id in missed {
            let mut dead = false;
            p.map.update(id, |lm| {
                lm.count -= 1;
                dead = lm.count < 0;
            });
            if dead {
                p.map.remove(id);
            }
        }
    }
}

/// The EKF update of one landmark given the measurement Jacobian, innovation and inverse
/// innovation covariance.
fn ekf_apply(lm: &mut Landmark, h_m: &Matrix2<f64>, v: &Vector2<f64>, q_inv: &Matrix2<f64>) {
    let k = lm.cov * h_m.transpose() * q_inv;
    lm.mean += k * v;
    lm.cov = symmetric(&((Matrix2::identity() - k * h_m) * lm.cov));
    lm.count = lm.count.saturating_add(1);
    lm.observed = lm.observed.saturating_add(1);
}

fn symmetric(m: &Matrix2<f64>) -> Matrix2<f64> {
    (m + m.transpose()) * 0.5
}

fn symmetric3(m: &Matrix3<f64>) -> Matrix3<f64> {
    (m + m.transpose()) * 0.5
}

#[cfg(test)]
#[path = "filter_tests.rs"]
mod tests;
