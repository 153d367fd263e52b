//! The particle filter: FastSLAM 1.0 and 2.0 updates, weights and resampling.

use nalgebra::{Matrix3, Vector2};
use rand::Rng;

use super::adjust::check_sensor;
use super::association::{self, existence, joint, sample, Context, ScanBuffers, Scored};
use super::config::{Algorithm, Association, Config};
use super::geometry::{sample_gaussian3, wrap_angle};
use super::map::{LandmarkMap, ParticleMap, Sharing};
use super::measurement::{Observation, RangeBearing};
use super::motion::MotionModel;
use super::pose::Pose;
use super::resample::{effective_sample_size, systematic_into, ResampleMode};
use super::FastSlamError;

mod particle_update;
mod twins;

use particle_update::Proposal;
use twins::Twins;

/// One particle: a pose hypothesis, its log-weight and its own (shared copy-on-write) map.
#[derive(Debug, Clone)]
pub struct Particle {
    /// The sampled pose.
    pub pose: Pose,
    /// Normalised log-weight (after each update `Σ exp(log_weight) = 1`).
    pub log_weight: f64,
    /// This particle's landmarks (a clone of the particle copies them).
    pub map: ParticleMap,
    /// FastSLAM 2.0: the pose uncertainty accumulated by predictions since the last sampling.
    pub(crate) pose_cov: Matrix3<f64>,
    /// The map's tentative landmarks, for the misses.
    pub(crate) tentative: existence::Tentative,
}

impl Particle {
    /// A copy whose map shares every node with this one (O(1)): resampling's copy. Only the
    /// filter calls it, on its own particles (see [`ParticleMap`]'s `Send`).
    pub(crate) fn share(&self) -> Self {
        Self {
            map: self.map.share(),
            ..*self
        }
    }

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

/// The outcome of matching one observation within one particle.
enum Match {
    Existing(Scored),
    New,
    Skip,
}

/// What a known-association observation did to its landmark (FastSLAM 1.0).
#[derive(Debug, Clone, Copy)]
enum Outcome {
    /// Not in the map: a new landmark.
    Absent,
    /// Updated; the observation's log-likelihood.
    Updated(f64),
    /// In the map, but its prediction or innovation covariance was degenerate: skipped.
    Degenerate,
}

/// Buffers every update reuses, so that once they have grown the steady-state update allocates
/// nothing per particle, whatever the association (`tests/alloc.rs`).
#[derive(Debug, Default)]
struct Scratch {
    obs: Vec<Observation>,
    observed: Vec<Vector2<f64>>,
    weights: Vec<f64>,
    index: Vec<usize>,
    particles: Vec<Particle>,
    work: Work,
    /// FastSLAM 2.0, known association: the proposals of a group of particles.
    group: Vec<Proposal>,
    /// FastSLAM 2.0: resampling's copies of one particle, which share their proposal.
    twins: Twins,
}

/// The per-particle buffers of one update.
#[derive(Debug, Default)]
struct Work {
    /// The landmarks the scan observed.
    seen: Vec<usize>,
    /// FastSLAM 1.0, known association: the pairings (landmark, observation's index).
    matched: Vec<(usize, usize)>,
    /// The pairings' landmarks, sorted.
    ids: Vec<usize>,
    /// FastSLAM 2.0: the particle's proposal.
    proposal: Proposal,
    /// The scan's misses: landmark and whether it was tentative.
    missed: Vec<(usize, bool)>,
    /// FastSLAM 1.0, known association: what each observation did.
    outcomes: Vec<Outcome>,
    /// The joint and sampled associations' buffers.
    scan: ScanBuffers,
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
    /// The joint-compatibility gates of 1, 2, … pairings.
    joint_gates: Vec<f64>,
    scratch: Scratch,
}

/// FastSLAM 2.0 with known association: the particles whose proposals are computed together,
/// interleaved (their chains of dependent operations overlap in the processor).
const PROPOSAL_GROUP: usize = 4;

/// The most pairings per scan with their own joint gate (beyond, the gate grows linearly).
const JOINT_GATES: usize = 64;

impl<M: MotionModel> FastSlam<M> {
    /// A filter with every particle at `initial_pose` and an empty map.
    pub fn new(
        motion: M,
        sensor: RangeBearing,
        config: Config,
        initial_pose: Pose,
    ) -> Result<Self, FastSlamError> {
        Self::with_prior(motion, sensor, config, initial_pose, ParticleMap::default())
    }

    /// A filter whose particles all start at `initial_pose` sharing one prior `map` (copied
    /// once into a [`ParticleMap`], then O(1) per particle: the map is persistent). Landmark ids
    /// of the prior are kept, so known-association observations can refer to them.
    pub fn with_map<S: Sharing>(
        motion: M,
        sensor: RangeBearing,
        config: Config,
        initial_pose: Pose,
        map: LandmarkMap<S>,
    ) -> Result<Self, FastSlamError> {
        Self::with_prior(motion, sensor, config, initial_pose, map.deep_copy())
    }

    /// [`with_map`](Self::with_map) of a map already copied for the filter: every particle
    /// shares `prior`, its node pool and one walk of it for the tentative list.
    fn with_prior(
        motion: M,
        sensor: RangeBearing,
        config: Config,
        initial_pose: Pose,
        prior: ParticleMap,
    ) -> Result<Self, FastSlamError> {
        config.validate()?;
        check_sensor(&sensor)?;
        if (config.confirm_after > 1 || config.negative_evidence) && sensor.field_of_view.is_none()
        {
            return Err(FastSlamError::InvalidConfig(
                "tentative landmarks (confirm_after > 1) and negative evidence need the sensor's \
                 field of view (RangeBearing::with_field_of_view)"
                    .into(),
            ));
        }
        if !initial_pose.is_finite() {
            return Err(FastSlamError::InvalidConfig(format!(
                "initial pose {initial_pose:?} is not finite"
            )));
        }
        let mut map = prior.pooled();
        if !spatial_queries(&config) {
            map.drop_spatial_index();
        }
        let particle = Particle {
            pose: initial_pose,
            log_weight: -(config.particles as f64).ln(),
            tentative: existence::Tentative::of(&map, config.confirm_after),
            map,
            pose_cov: Matrix3::zeros(),
        };
        Ok(Self {
            motion,
            sensor,
            config,
            particles: (0..config.particles).map(|_| particle.share()).collect(),
            clouds: Vec::new(),
            updates: 0,
            resamples: 0,
            joint_gates: association::joint_gates(config.gate_chi2, JOINT_GATES),
            scratch: Scratch::default(),
        })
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
    /// predicts the mean and accumulates the pose covariance for its proposal, and samples it
    /// once its heading standard deviation exceeds [`Config::max_pending_heading_std`].
    pub fn predict<R: Rng + ?Sized>(&mut self, u: &M::Control, rng: &mut R) {
        match self.config.algorithm {
            Algorithm::FastSlam1 => {
                let poses = self.particles.iter_mut().map(|p| &mut p.pose);
                self.motion.sample_each(poses, u, rng);
            }
            Algorithm::FastSlam2 => {
                let limit2 = self.config.max_pending_heading_std.powi(2);
                let items = self
                    .particles
                    .iter_mut()
                    .map(|p| (&mut p.pose, &mut p.pose_cov));
                self.motion.propagate_each(items, u);
                for p in &mut self.particles {
                    if p.pose_cov[(2, 2)] > limit2 {
                        p.pose = sample_gaussian3(&p.pose, &p.pose_cov, rng);
                        p.pose_cov = Matrix3::zeros();
                    }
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
        let mut s = std::mem::take(&mut self.scratch);
        s.obs.clear();
        s.obs
            .extend(observations.iter().copied().filter(Observation::is_valid));
        let rules = existence::Rules {
            confirm_after: self.config.confirm_after,
            negative_evidence: self.config.negative_evidence,
            occlusion_radius: self.sensor.occlusion_radius,
        };
        let fov = self.sensor.field_of_view.filter(|_| rules.active());
        s.observed.clear();
        s.observed.extend(s.obs.iter().map(|o| o.z));
        let mut particles = std::mem::take(&mut self.particles);
        let grouped = self.config.algorithm == Algorithm::FastSlam2
            && self.config.association == Association::Known;
        let group_size = if grouped { PROPOSAL_GROUP } else { 1 };
        s.group.resize_with(group_size, Proposal::default);
        let deterministic = self.config.algorithm == Algorithm::FastSlam2
            && self.config.association != Association::Sampled;
        s.twins.mark(&particles, deterministic);
        for (k, group) in particles.chunks_mut(group_size).enumerate() {
            let first = k * group_size;
            if grouped {
                self.propose_known_group(group, &s.obs, &mut s.group, &mut s.twins, first);
            }
            for (j, (p, proposal)) in group.iter_mut().zip(s.group.iter_mut()).enumerate() {
                let w = &mut s.work;
                w.seen.clear();
                match self.config.algorithm {
                    Algorithm::FastSlam1 => self.update_fs1(p, &s.obs, rng, w),
                    Algorithm::FastSlam2 if grouped => {
                        self.finish_fs2(p, &s.obs, proposal, rng, &mut w.seen, &mut w.ids)
                    }
                    Algorithm::FastSlam2 => {
                        let i = first + j;
                        if !s.twins.is_twin(i) {
                            self.propose_fs2(p, &s.obs, rng, w);
                        }
                        s.twins.settle(i, p, &mut w.proposal);
                        let Work {
                            seen,
                            ids,
                            proposal,
                            ..
                        } = w;
                        self.finish_fs2(p, &s.obs, proposal, rng, seen, ids)
                    }
                }
                if let Some(fov) = &fov {
                    existence::apply_misses(p, &w.seen, &s.observed, fov, &rules, &mut w.missed);
                } else if rules.active() {
                    existence::note_tentative(p, &w.seen, &rules);
                }
            }
        }
        self.particles = particles;
        self.updates += 1;
        let degenerate = self.normalise(&mut s.weights);
        let ess = effective_sample_size(&s.weights);
        if self.config.keep_clouds {
            self.clouds.push(Cloud {
                poses: self.particles.iter().map(|p| p.pose).collect(),
                weights: s.weights.clone(),
            });
        }
        let m = self.particles.len() as f64;
        let resample = match self.config.resample {
            ResampleMode::Always => true,
            ResampleMode::Never => false,
            ResampleMode::EffectiveBelow(f) => ess < f * m,
        };
        if resample {
            systematic_into(&s.weights, self.particles.len(), rng, &mut s.index);
            let log_w = -m.ln();
            s.particles.clear();
            s.particles.extend(s.index.iter().map(|&i| Particle {
                log_weight: log_w,
                ..self.particles[i].share()
            }));
            std::mem::swap(&mut self.particles, &mut s.particles);
            // Drop the old set now, so that maps no survivor shares are unique again.
            s.particles.clear();
            self.resamples += 1;
        }
        self.scratch = s;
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

    /// Normalises the log-weights (log-sum-exp) and puts the weights into `weights`; returns
    /// true if they had all underflowed (the weights are then uniform). The weights are the
    /// log-sum-exp's own terms `exp(lw − max)` over their sum, so one `exp` per particle.
    fn normalise(&mut self, weights: &mut Vec<f64>) -> bool {
        for p in &mut self.particles {
            if p.log_weight.is_nan() || p.log_weight == f64::INFINITY {
                p.log_weight = f64::NEG_INFINITY;
            }
        }
        let max = self
            .particles
            .iter()
            .map(|p| p.log_weight)
            .fold(f64::NEG_INFINITY, f64::max);
        weights.clear();
        let lse = if max.is_finite() {
            weights.extend(self.particles.iter().map(|p| (p.log_weight - max).exp()));
            let sum: f64 = weights.iter().sum();
            weights.iter_mut().for_each(|w| *w /= sum);
            max + sum.ln()
        } else {
            max
        };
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
            weights.clear();
            weights.resize(self.particles.len(), u.exp());
            true
        }
    }

    /// Finds the correspondence of `o` in `p`'s map with the pose at `mean` and pose covariance
    /// `pose_cov` (zero for FastSLAM 1.0), one observation at a time: known, or the report's
    /// greedy maximum likelihood.
    #[inline(always)]
    fn associate(
        &self,
        map: &ParticleMap,
        mean: &Pose,
        pose_cov: &Matrix3<f64>,
        o: &Observation,
    ) -> Match {
        let r = o.covariance_or(&self.sensor.r);
        if self.config.association == Association::Known {
            let Some(id) = o.id else { return Match::Skip };
            return match map.get(id) {
                None => Match::New,
                Some(lm) => association::score(&self.sensor, mean, pose_cov, &r, &o.z, id, lm)
                    .map_or(Match::Skip, Match::Existing),
            };
        }
        let cx = self.context(map, mean, pose_cov);
        association::greedy(&cx, &r, &o.z).map_or(Match::New, Match::Existing)
    }

    fn context<'a>(
        &'a self,
        map: &'a ParticleMap,
        mean: &Pose,
        pose_cov: &Matrix3<f64>,
    ) -> Context<'a> {
        Context {
            sensor: &self.sensor,
            map,
            mean: *mean,
            pose_cov: *pose_cov,
            gate: self.config.gate_chi2,
            log_p0: self.config.new_landmark_likelihood.ln(),
        }
    }

    /// The scan's assignment for the joint and sampled associations into `scan.assignment`
    /// (one per observation), returning the log-weight it contributes; `None` for the
    /// per-observation ones (known, greedy), which the updates run observation by observation.
    fn scan_plan<R: Rng + ?Sized>(
        &self,
        map: &ParticleMap,
        mean: &Pose,
        pose_cov: &Matrix3<f64>,
        obs: &[Observation],
        rng: &mut R,
        scan: &mut ScanBuffers,
    ) -> Option<f64> {
        if matches!(
            self.config.association,
            Association::Known | Association::GreedyMaximumLikelihood
        ) {
            return None;
        }
        let cx = self.context(map, mean, pose_cov);
        scan.observations.clear();
        scan.observations
            .extend(obs.iter().map(|o| (o.z, o.covariance_or(&self.sensor.r))));
        scan.collect_candidates(&cx);
        let ScanBuffers {
            observations,
            candidates,
            bounds,
            joint,
            sample,
            assignment,
            ..
        } = scan;
        let candidates = &candidates[..observations.len()];
        match self.config.association {
            Association::Known | Association::GreedyMaximumLikelihood => None,
            Association::MaximumLikelihood => {
                let budget = self.config.association_budget;
                Some(joint::assign(
                    &cx,
                    observations,
                    joint::Gated { candidates, bounds },
                    &self.joint_gates,
                    budget,
                    joint,
                    assignment,
                ))
            }
            Association::Sampled => Some(sample::assign(
                &cx,
                observations,
                candidates,
                &self.joint_gates,
                rng,
                sample,
                assignment,
            )),
        }
    }
}

/// Whether the filter queries its maps by position: any association but the known one, and the
/// existence rules' misses.
fn spatial_queries(config: &Config) -> bool {
    config.association != Association::Known || config.confirm_after > 1 || config.negative_evidence
}

#[cfg(test)]
#[path = "filter_tests.rs"]
mod tests;
