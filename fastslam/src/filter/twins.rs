//! Resampling's copies of one particle, *twins*: until something samples them apart they have
//! the same pose, pose covariance, log-weight and map, and FastSLAM 2.0's predictions move them
//! alike. A scan's association and proposal are a function of those alone (with any
//! association but the sampled one, which draws), so an update computes them once for each run
//! of twins and hands the result on; the pose each twin samples from it is its own.

use super::particle_update::Proposal;
use super::Particle;

/// Which particles of an update are twins, and the proposal they take.
#[derive(Debug, Default)]
pub(super) struct Twins {
    /// Per particle, whether it is the twin of the one before it (empty: none is).
    of_previous: Vec<bool>,
    /// The proposal of the last particle computed whose next particle is its twin, and that
    /// particle's log-weight after its proposal.
    proposal: Proposal,
    log_weight: f64,
    /// Proposals handed on so far.
    #[cfg(test)]
    reused: usize,
    /// Never hands a proposal on (for tests comparing both).
    #[cfg(test)]
    pub disabled: bool,
}

impl Twins {
    /// Finds the twins among `particles` before an update, or none when `deterministic` is
    /// false (an association that draws).
    pub fn mark(&mut self, particles: &[Particle], deterministic: bool) {
        self.of_previous.clear();
        #[cfg(test)]
        if self.disabled {
            return;
        }
        if deterministic {
            self.of_previous.push(false);
            self.of_previous
                .extend(particles.windows(2).map(|w| w[1].is_twin_of(&w[0])));
        }
    }

    /// Whether particle `i` is the twin of particle `i − 1`.
    #[inline]
    pub fn is_twin(&self, i: usize) -> bool {
        self.of_previous.get(i).copied().unwrap_or(false)
    }

    /// After particle `i`'s proposal was computed, or skipped for a twin: a twin `p` takes the
    /// proposal kept from the particle before it, and its log-weight after that proposal (the
    /// same sums from the same start); a computed one is kept when the next particle is its
    /// twin.
    #[inline]
    pub fn settle(&mut self, i: usize, p: &mut Particle, proposal: &mut Proposal) {
        if self.is_twin(i) {
            proposal.clone_from(&self.proposal);
            p.log_weight = self.log_weight;
            #[cfg(test)]
            {
                self.reused += 1;
            }
        } else if self.is_twin(i + 1) {
            self.proposal.clone_from(proposal);
            self.log_weight = p.log_weight;
        }
    }

    /// How many proposals were handed on so far.
    #[cfg(test)]
    pub fn reused(&self) -> usize {
        self.reused
    }
}

impl Particle {
    /// Whether `self` is in `other`'s state as far as a scan's association and proposal go:
    /// the same pose, pose covariance and log-weight to the bit, and the same map tree.
    fn is_twin_of(&self, other: &Particle) -> bool {
        fn bits(a: &Particle) -> impl Iterator<Item = u64> + '_ {
            [a.pose.x, a.pose.y, a.pose.theta, a.log_weight]
                .into_iter()
                .chain(a.pose_cov.iter().copied())
                .map(f64::to_bits)
        }
        self.map.is_same(&other.map) && bits(self).eq(bits(other))
    }
}
