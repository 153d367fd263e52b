//! Data association sampling (Montemerlo 2003, §5.2) with mutual exclusion.
//!
//! The observations are taken in the scan's order; each draws its correspondence from the
//! landmarks still free in this scan whose pairing keeps the scan jointly compatible, with
//! probability proportional to the pairing's likelihood, or a new landmark with probability
//! proportional to `p0`. The particle's weight is multiplied by each draw's normaliser (the sum of
//! the options' likelihoods): the importance weight of sampling the correspondences from their
//! posterior. With FastSLAM 2.0 each pairing conditions the pose before the next draw; before the
//! first pairing the candidates' prior scores serve.

use nalgebra::{Matrix2, Vector2};
use rand::{Rng, RngExt};

use super::super::geometry::log_sum_exp;
use super::{condition, score_within, Assignment, Candidate, Context, Decision, Scored, Scoring};

/// The draws' reusable buffers.
#[derive(Debug, Default)]
pub(crate) struct Buffers {
    /// The landmarks taken so far in the scan.
    used: Vec<usize>,
    /// One observation's options.
    options: Vec<Scored>,
    /// Their log-likelihoods and, last, `ln p0`.
    lls: Vec<f64>,
}

/// Draws the assignment of `observations` (`(z, R)` pairs) from their gated `candidates` into
/// `out`; `gates[k − 1]` is the joint gate of `k` pairings. Returns the log-weight the draws
/// contribute.
pub(crate) fn assign<R: Rng + ?Sized>(
    cx: &Context<'_>,
    observations: &[(Vector2<f64>, Matrix2<f64>)],
    candidates: &[Vec<Candidate>],
    gates: &[f64],
    rng: &mut R,
    buffers: &mut Buffers,
    out: &mut Assignment,
) -> f64 {
    let conditions = cx.pose_cov.iter().any(|v| *v != 0.0);
    let (mut mean, mut cov) = (cx.mean, cx.pose_cov);
    let Buffers { used, options, lls } = buffers;
    let Assignment {
        decisions,
        posterior,
    } = out;
    used.clear();
    let (mut d2_sum, mut log_weight) = (0.0, 0.0);
    decisions.clear();
    for ((z, r), cands) in observations.iter().zip(candidates) {
        let joint_gate = gates.get(used.len()).copied().unwrap_or(f64::INFINITY);
        let at_prior = !conditions || used.is_empty();
        options.clear();
        options.extend(
            cands
                .iter()
                .filter(|cand| !used.contains(&cand.prior.id))
                .filter_map(|cand| {
                    if at_prior {
                        Some(cand.prior_score())
                    } else {
                        let at = Scoring {
                            sensor: cx.sensor,
                            mean: &mean,
                            pose_cov: &cov,
                        };
                        score_within(&at, r, z, cand.prior.id, &cand.lm, cx.gate)
                    }
                })
                .filter(|c| c.d2 <= cx.gate && d2_sum + c.d2 <= joint_gate),
        );
        lls.clear();
        lls.extend(options.iter().map(|c| c.log_lik));
        lls.push(cx.log_p0);
        let lse = log_sum_exp(lls);
        log_weight += lse;
        let u: f64 = rng.random();
        let mut acc = 0.0;
        let mut pick = options.len();
        for (k, ll) in lls.iter().enumerate() {
            acc += (ll - lse).exp();
            if u < acc {
                pick = k;
                break;
            }
        }
        match options.get(pick) {
            Some(c) => {
                used.push(c.id);
                d2_sum += c.d2;
                if conditions {
                    (mean, cov) = condition(&mean, &cov, c);
                }
                decisions.push(Decision::Existing(c.id));
            }
            None => decisions.push(Decision::New),
        }
    }
    *posterior = (mean, cov);
    log_weight
}
