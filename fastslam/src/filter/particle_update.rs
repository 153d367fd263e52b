//! The per-particle updates of [`FastSlam`]: FastSLAM 1.0 (known and unknown association) and
//! 2.0, new landmarks, and the landmarks' EKF update.

use nalgebra::{Matrix2, Matrix3, Vector2};
use rand::Rng;

use super::{FastSlam, Match, Outcome, Particle, Twins, Work};
use crate::association::{self, Decision, Scored};
use crate::config::Association;
use crate::geometry::{inverse_sym2, sample_gaussian3, sandwich2};
use crate::map::{Landmark, ParticleMap};
use crate::measurement::{Observation, RangeBearing};
use crate::motion::MotionModel;
use crate::pose::Pose;

impl<M: MotionModel> FastSlam<M> {
    pub(super) fn new_landmark(&self, pose: &Pose, o: &Observation) -> Option<Landmark> {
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

    pub(super) fn insert_new(
        &self,
        map: &mut ParticleMap,
        pose: &Pose,
        o: &Observation,
    ) -> Option<usize> {
        let lm = self.new_landmark(pose, o)?;
        match (self.config.association, o.id) {
            (Association::Known, Some(id)) => map.set(id, lm).then_some(id),
            _ => Some(map.insert(lm)),
        }
    }

    /// Standard EKF update of one landmark seen from a known pose.
    pub(super) fn ekf_update(
        &self,
        map: &mut ParticleMap,
        id: usize,
        pose: &Pose,
        o: &Observation,
    ) {
        map.update(id, |lm| ekf_from(&self.sensor, lm, pose, o));
    }

    pub(super) fn log_p0(&self) -> f64 {
        match self.config.association {
            Association::Known => 0.0,
            _ => self.config.new_landmark_likelihood.ln(),
        }
    }

    pub(super) fn update_fs1<R: Rng + ?Sized>(
        &self,
        p: &mut Particle,
        obs: &[Observation],
        rng: &mut R,
        work: &mut Work,
    ) {
        let seen = &mut work.seen;
        let zero = Matrix3::zeros();
        if let Some(log_weight) = self.scan_plan(&p.map, &p.pose, &zero, obs, rng, &mut work.scan) {
            p.log_weight += log_weight;
            let scan = &work.scan;
            for (i, (o, &d)) in obs.iter().zip(&scan.assignment.decisions).enumerate() {
                let id = match d {
                    Decision::Existing(id) => {
                        // Each landmark is paired once, so it is unchanged since the candidates
                        // were scored at this pose: the EKF update's prediction is the prior's.
                        match scan.candidate(i, id) {
                            Some(k) => {
                                let c = &k.prior;
                                p.map
                                    .update(id, |lm| ekf_apply(lm, &c.hm_cov, &c.v, &c.s_inv));
                            }
                            None => self.ekf_update(&mut p.map, id, &p.pose, o),
                        }
                        Some(id)
                    }
                    Decision::New => self.insert_new(&mut p.map, &p.pose, o),
                };
                seen.extend(id);
            }
            return;
        }
        if self.config.association == Association::Known {
            self.update_known_fs1_scan(p, obs, work);
            return;
        }
        for o in obs {
            match self.associate(&p.map, &p.pose, &zero, o) {
                Match::Existing(c) => {
                    // FastSLAM 1.0: the pose is fixed, so the association's prediction and
                    // inverse innovation covariance are the EKF's.
                    p.map
                        .update(c.id, |lm| ekf_apply(lm, &c.hm_cov, &c.v, &c.s_inv));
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
    }

    /// FastSLAM 1.0 with known association, the whole scan: scores and updates the observed
    /// landmarks in one walk of the map ([`LandmarkMap::update_sorted`]), then adds the new
    /// ones and sums the weight in the scan's order, as [`update_known_fs1`](Self::update_known_fs1)
    /// one observation after another would. A scan that observes one landmark twice takes that
    /// path (its second update depends on the first, even when the first adds it).
    fn update_known_fs1_scan(&self, p: &mut Particle, obs: &[Observation], work: &mut Work) {
        let Work {
            seen,
            matched,
            ids,
            outcomes,
            ..
        } = work;
        matched.clear();
        matched.extend(
            obs.iter()
                .enumerate()
                .filter_map(|(i, o)| o.id.map(|id| (id, i))),
        );
        matched.sort_by_key(|&(id, _)| id);
        if matched.windows(2).any(|w| w[0].0 == w[1].0) {
            for o in obs {
                self.update_known_fs1(p, o, seen);
            }
            return;
        }
        ids.clear();
        ids.extend(matched.iter().map(|&(id, _)| id));
        outcomes.clear();
        outcomes.resize(obs.len(), Outcome::Absent);
        let (sensor, pose, zero) = (&self.sensor, p.pose, Matrix3::zeros());
        p.map.update_sorted(ids, |k, lm| {
            let (id, i) = matched[k];
            let o = &obs[i];
            let r = o.covariance_or(&sensor.r);
            outcomes[i] = match association::score(sensor, &pose, &zero, &r, &o.z, id, lm) {
                Some(c) => {
                    ekf_apply(lm, &c.hm_cov, &c.v, &c.s_inv);
                    Outcome::Updated(c.log_lik)
                }
                None => Outcome::Degenerate,
            };
        });
        for (o, outcome) in obs.iter().zip(outcomes.iter()) {
            let Some(id) = o.id else { continue };
            match outcome {
                Outcome::Updated(l) => {
                    p.log_weight += l;
                    seen.push(id);
                }
                Outcome::Absent => {
                    if let Some(id) = self.insert_new(&mut p.map, &p.pose, o) {
                        p.log_weight += self.log_p0();
                        seen.push(id);
                    }
                }
                Outcome::Degenerate => {}
            }
        }
    }

    /// FastSLAM 1.0 with known association, one observation: scores and updates the landmark
    /// in one walk of the map (what [`associate`](Self::associate) and an EKF update after it
    /// do in two), or adds it when new.
    pub(super) fn update_known_fs1(
        &self,
        p: &mut Particle,
        o: &Observation,
        seen: &mut Vec<usize>,
    ) {
        let Some(id) = o.id else { return };
        let (sensor, pose, r) = (&self.sensor, p.pose, o.covariance_or(&self.sensor.r));
        let mut log_lik = None;
        let present = p.map.update(id, |lm| {
            let zero = Matrix3::zeros();
            if let Some(c) = association::score(sensor, &pose, &zero, &r, &o.z, id, lm) {
                ekf_apply(lm, &c.hm_cov, &c.v, &c.s_inv);
                log_lik = Some(c.log_lik);
            }
        });
        if !present {
            if let Some(id) = self.insert_new(&mut p.map, &p.pose, o) {
                p.log_weight += self.log_p0();
                seen.push(id);
            }
        } else if let Some(l) = log_lik {
            p.log_weight += l;
            seen.push(id);
        }
    }

    /// FastSLAM 2.0 with the joint, sampled or greedy association: the scan's association and
    /// the proposal it gives into `work.proposal`, and its likelihood into the weight.
    pub(super) fn propose_fs2<R: Rng + ?Sized>(
        &self,
        p: &mut Particle,
        obs: &[Observation],
        rng: &mut R,
        work: &mut Work,
    ) {
        let Work { scan, proposal, .. } = work;
        proposal.start(p);
        if let Some(log_weight) = self.scan_plan(&p.map, &p.pose, &p.pose_cov, obs, rng, scan) {
            // The search conditioned the pose on its pairings already: its posterior is the
            // proposal.
            p.log_weight += log_weight;
            (proposal.mean, proposal.cov) = scan.assignment.posterior;
            for (i, &d) in scan.assignment.decisions.iter().enumerate() {
                match d {
                    Decision::Existing(id) => proposal.matched.push((id, i)),
                    Decision::New => proposal.new.push(i),
                }
            }
        } else {
            for (i, o) in obs.iter().enumerate() {
                self.propose_one(p, proposal, o, i);
            }
        }
    }

    /// FastSLAM 2.0 with one observation at a time (known or greedy association): conditions
    /// `proposal` on observation `i` of particle `p`, or marks it new, and adds its likelihood.
    #[inline(always)]
    fn propose_one(&self, p: &mut Particle, proposal: &mut Proposal, o: &Observation, i: usize) {
        match self.associate(&p.map, &proposal.mean, &proposal.cov, o) {
            Match::Existing(c) => {
                p.log_weight += c.log_lik;
                proposal.condition(&c, i);
            }
            Match::New => {
                p.log_weight += self.log_p0();
                proposal.new.push(i);
            }
            Match::Skip => {}
        }
    }

    /// FastSLAM 2.0 with known association, the proposals of a group of particles (one
    /// [`Proposal`] each): observation by observation, each particle in turn, so that the
    /// particles' chains of dependent operations (each pairing conditions the next one's pose)
    /// interleave. The same operations per particle as [`propose_fs2`](Self::propose_fs2).
    /// The group's first particle is particle `first`; a twin takes its proposal from the
    /// particle before it.
    pub(super) fn propose_known_group(
        &self,
        group: &mut [Particle],
        obs: &[Observation],
        proposals: &mut [Proposal],
        twins: &mut Twins,
        first: usize,
    ) {
        let computed = |j: usize| !twins.is_twin(first + j);
        for (j, (p, proposal)) in group.iter().zip(proposals.iter_mut()).enumerate() {
            if computed(j) {
                proposal.start(p);
            }
        }
        for (i, o) in obs.iter().enumerate() {
            for (j, (p, proposal)) in group.iter_mut().zip(proposals.iter_mut()).enumerate() {
                if computed(j) {
                    self.propose_one(p, proposal, o, i);
                }
            }
        }
        for (j, (p, proposal)) in group.iter_mut().zip(proposals.iter_mut()).enumerate() {
            twins.settle(first + j, p, proposal);
        }
    }

    /// FastSLAM 2.0 after the proposal: samples the pose from it, updates the paired landmarks
    /// at the sampled pose and adds the new ones. An empty scan samples nothing: the proposal is
    /// the prior, so its sampling waits, and the next scan associates with the accumulated
    /// uncertainty.
    pub(super) fn finish_fs2<R: Rng + ?Sized>(
        &self,
        p: &mut Particle,
        obs: &[Observation],
        proposal: &mut Proposal,
        rng: &mut R,
        seen: &mut Vec<usize>,
        ids: &mut Vec<usize>,
    ) {
        if obs.is_empty() {
            return;
        }
        proposal.matched.sort_by_key(|&(id, _)| id);
        let matched = &proposal.matched;
        p.pose = sample_gaussian3(&proposal.mean, &proposal.cov, rng);
        p.pose_cov = Matrix3::zeros();
        // The landmarks' updates, in one walk of the map (by id: updates of different landmarks
        // commute, and a stable sort keeps one landmark's in the scan's order).
        ids.clear();
        ids.extend(matched.iter().map(|&(id, _)| id));
        let (sensor, pose) = (&self.sensor, p.pose);
        p.map
            .update_sorted(ids, |k, lm| ekf_from(sensor, lm, &pose, &obs[matched[k].1]));
        seen.extend_from_slice(ids);
        for &i in proposal.new.iter() {
            if let Some(id) = self.insert_new(&mut p.map, &p.pose, &obs[i]) {
                seen.push(id);
            }
        }
    }
}

/// One particle's FastSLAM 2.0 proposal during a scan: the pose mean and covariance conditioned
/// on the pairings so far, the pairings (landmark, observation's index) and the observations of
/// new landmarks.
#[derive(Debug, Default)]
pub(super) struct Proposal {
    mean: Pose,
    cov: Matrix3<f64>,
    matched: Vec<(usize, usize)>,
    new: Vec<usize>,
}

impl Clone for Proposal {
    fn clone(&self) -> Self {
        let mut copy = Self::default();
        copy.clone_from(self);
        copy
    }

    /// Reuses `self`'s buffers (the derived `clone_from` would allocate new ones).
    fn clone_from(&mut self, source: &Self) {
        (self.mean, self.cov) = (source.mean, source.cov);
        self.matched.clone_from(&source.matched);
        self.new.clone_from(&source.new);
    }
}

impl Proposal {
    /// The prior: the particle's pose and pending covariance, nothing paired.
    fn start(&mut self, p: &Particle) {
        self.mean = p.pose;
        self.cov = p.pose_cov;
        self.matched.clear();
        self.new.clear();
    }

    /// The Kalman step by pairing `c` of observation `i`.
    #[inline(always)]
    fn condition(&mut self, c: &Scored, i: usize) {
        (self.mean, self.cov) = association::condition(&self.mean, &self.cov, c);
        self.matched.push((c.id, i));
    }
}

/// The EKF update of `lm` by `o` seen from `pose` (nothing when the prediction or the
/// innovation covariance is degenerate).
fn ekf_from(sensor: &RangeBearing, lm: &mut Landmark, pose: &Pose, o: &Observation) {
    let Some(pred) = sensor.predict(pose, &lm.mean) else {
        return;
    };
    let v = RangeBearing::innovation(&o.z, &pred.z);
    let (hm_cov, s_map) = sandwich2(&pred.h_m, &lm.cov);
    if let Some((q_inv, _)) = inverse_sym2(&(s_map + o.covariance_or(&sensor.r))) {
        ekf_apply(lm, &hm_cov, &v, &q_inv);
    }
}

/// The EKF update of one landmark given `B = H_m·Σ` (the measurement Jacobian times the
/// landmark's covariance), the innovation and the inverse innovation covariance: gain
/// `K = Bᵀ·Q⁻¹`, covariance `Σ − K·B`, exactly symmetric.
#[inline(always)]
pub(super) fn ekf_apply(
    lm: &mut Landmark,
    hm_cov: &Matrix2<f64>,
    v: &Vector2<f64>,
    q_inv: &Matrix2<f64>,
) {
    let (b, q) = (hm_cov, q_inv);
    let gain = |i: usize| {
        (
            b[(0, i)] * q[(0, 0)] + b[(1, i)] * q[(0, 1)],
            b[(0, i)] * q[(0, 1)] + b[(1, i)] * q[(1, 1)],
        )
    };
    let k = [gain(0), gain(1)];
    lm.mean.x += k[0].0 * v.x + k[0].1 * v.y;
    lm.mean.y += k[1].0 * v.x + k[1].1 * v.y;
    let entry = |i: usize, j: usize| lm.cov[(i, j)] - (k[i].0 * b[(0, j)] + k[i].1 * b[(1, j)]);
    let (c00, c01, c11) = (entry(0, 0), entry(0, 1), entry(1, 1));
    lm.cov = Matrix2::new(c00, c01, c01, c11);
    lm.count = lm.count.saturating_add(1);
    lm.observed = lm.observed.saturating_add(1);
}

#[inline]
pub(super) fn symmetric(m: &Matrix2<f64>) -> Matrix2<f64> {
    (m + m.transpose()) * 0.5
}
