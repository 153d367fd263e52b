//! Filter configuration and its validation.

use nalgebra::Matrix2;

use super::resample::ResampleMode;
use super::FastSlamError;

/// FastSLAM variant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Algorithm {
    /// FastSLAM 1.0: poses sampled from the motion model, weight = measurement likelihood.
    FastSlam1,
    /// FastSLAM 2.0: poses sampled from a proposal that includes the step's measurements.
    FastSlam2,
}

/// How observations are matched to landmarks (see the `association` module's documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Association {
    /// The observation carries the landmark's id (simulators).
    Known,
    /// Per particle, the scan's joint maximum-likelihood assignment: each landmark takes at most
    /// one observation, the pairings must be jointly compatible, a new landmark costs `p0`.
    MaximumLikelihood,
    /// Per particle, the correspondences drawn from their likelihoods (data association
    /// sampling) with mutual exclusion and joint compatibility, so particles carry different
    /// hypotheses and resampling chooses between them.
    Sampled,
    /// The report's algorithm: per observation, the most likely gated landmark, or a new one
    /// when no likelihood beats `p0`; two observations of a scan may take the same landmark.
    GreedyMaximumLikelihood,
}

/// The region in which the sensor sees landmarks (a parameter of the observation model,
/// [`RangeBearing::field_of_view`](super::RangeBearing::field_of_view)): landmarks inside it that
/// a scan does not observe are missed (tentative landmarks, negative evidence).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerceptualRange {
    /// Landmarks nearer than this are not expected to be seen.
    pub min_range: f64,
    /// Landmarks farther than this are not expected to be seen.
    pub max_range: f64,
    /// Half the field of view around the heading, rad (π for all directions).
    pub half_fov: f64,
}

impl PerceptualRange {
    /// Whether a landmark with predicted `(range, bearing)` should have been observed.
    pub fn contains(&self, range: f64, bearing: f64) -> bool {
        range >= self.min_range && range <= self.max_range && bearing.abs() <= self.half_fov
    }

    /// Checks the values; the error names the problem.
    pub fn validate(&self) -> Result<(), FastSlamError> {
        let ordered = self.max_range.partial_cmp(&self.min_range);
        if !matches!(
            ordered,
            Some(std::cmp::Ordering::Greater | std::cmp::Ordering::Equal)
        ) || self.half_fov.is_nan()
            || self.half_fov < 0.0
        {
            return Err(FastSlamError::InvalidConfig(
                "field of view: need min_range <= max_range and half_fov >= 0".into(),
            ));
        }
        Ok(())
    }
}

/// Everything the filter can be tuned by.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Config {
    /// Number of particles M.
    pub particles: usize,
    /// FastSLAM 1.0 or 2.0.
    pub algorithm: Algorithm,
    /// Known or maximum-likelihood data association.
    pub association: Association,
    /// New-landmark likelihood `p0` (a density in the measurement's units): an observation whose
    /// best correspondence is less likely than this starts a new landmark.
    pub new_landmark_likelihood: f64,
    /// Candidates whose squared Mahalanobis distance exceeds this are not considered at all
    /// (a cheap gate in front of the likelihoods; 4σ ≈ 16–25).
    pub gate_chi2: f64,
    /// When to resample.
    pub resample: ResampleMode,
    /// Negative evidence: a confirmed landmark inside the sensor's field of view, not occluded
    /// and not observed by an update, loses one existence count and is removed below zero
    /// (needs [`RangeBearing::field_of_view`](super::RangeBearing::field_of_view)).
    pub negative_evidence: bool,
    /// Tentative landmarks: a new landmark is tentative until observed this many times, and a
    /// tentative landmark missed once inside the sensor's field of view is removed. 1 confirms
    /// every landmark at birth; values above 1 need a field of view.
    pub confirm_after: u32,
    /// Joint and sampled association: the most search nodes per particle and scan (the best
    /// assignment found within them is used; the first one is the greedy assignment with mutual
    /// exclusion).
    pub association_budget: usize,
    /// FastSLAM 2.0 predicts the mean and accumulates the motion's covariance for the next
    /// update's proposal; once the accumulated heading standard deviation exceeds this (rad),
    /// the motion is sampled instead, so that particles keep distinct poses (and distinct
    /// association hypotheses) through long stretches without updates. ∞ never samples.
    pub max_pending_heading_std: f64,
    /// Keep every update's particle cloud (poses and weights) for plotting.
    pub keep_clouds: bool,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            particles: 100,
            algorithm: Algorithm::FastSlam1,
            association: Association::MaximumLikelihood,
            new_landmark_likelihood: 1e-3,
            gate_chi2: 25.0,
            resample: ResampleMode::EffectiveBelow(0.75),
            negative_evidence: false,
            confirm_after: 1,
            association_budget: 256,
            max_pending_heading_std: f64::INFINITY,
            keep_clouds: false,
        }
    }
}

impl Config {
    /// Checks the values; the error names the bad field.
    pub fn validate(&self) -> Result<(), FastSlamError> {
        let bad = |what: &str| Err(FastSlamError::InvalidConfig(what.to_string()));
        if self.particles == 0 || self.particles > 1_000_000 {
            return bad("particles must be in 1..=10^6");
        }
        if self.new_landmark_likelihood.is_nan()
            || self.new_landmark_likelihood <= 0.0
            || !self.new_landmark_likelihood.is_finite()
        {
            return bad("new_landmark_likelihood (p0) must be a positive finite number");
        }
        if self.gate_chi2.is_nan() || self.gate_chi2 <= 0.0 {
            return bad("gate_chi2 must be positive");
        }
        if let ResampleMode::EffectiveBelow(f) = self.resample {
            if !(0.0..=1.0).contains(&f) {
                return bad("the effective-sample-size fraction must be in 0..=1");
            }
        }
        if self.confirm_after == 0 {
            return bad("confirm_after must be at least 1");
        }
        if self.association_budget == 0 {
            return bad("association_budget must be at least 1");
        }
        if self.max_pending_heading_std.is_nan() || self.max_pending_heading_std <= 0.0 {
            return bad("max_pending_heading_std must be positive (∞ never samples)");
        }
        Ok(())
    }
}

/// The new-landmark likelihood `p0` ([`Config::new_landmark_likelihood`]) for a gate: the density
/// of a correct match at squared Mahalanobis distance `d2` when the innovation covariance is
/// `2R` (a landmark seen once before, with the measurement covariance `r`),
/// `p0 = exp(−d2/2) / (2π·√det(2R))`. An observation farther than about `d2` from every landmark
/// then starts a new one (`d2 = 16`: 4σ).
///
/// ```
/// use khepera_fastslam::{p0_from_gate, RangeBearing};
/// let r = RangeBearing::from_std(0.5, 0.03).r;
/// let p0 = p0_from_gate(&r, 16.0);
/// assert!(p0 > 0.0 && p0 < p0_from_gate(&r, 9.0));
/// ```
pub fn p0_from_gate(r: &Matrix2<f64>, d2: f64) -> f64 {
    let det = (r * 2.0).determinant().max(1e-300);
    (-0.5 * d2).exp() / (std::f64::consts::TAU * det.sqrt())
}
