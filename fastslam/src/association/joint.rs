//! The scan's joint maximum-likelihood assignment under mutual exclusion and joint compatibility,
//! by depth-first branch and bound (JCBB's search with the likelihood as the objective).
//!
//! Each level of the search takes one observation and tries its options in order of likelihood:
//! every gated landmark not yet taken in this branch whose pairing keeps the branch jointly
//! compatible, and a new landmark (`p0`). With FastSLAM 2.0 each pairing conditions the pose
//! before the next level, so the sum of the pairings' log-likelihoods is the joint likelihood of
//! the scan and the sum of their squared Mahalanobis distances the joint innovation's. A branch is
//! cut when its log-likelihood plus an upper bound of what the remaining observations can add
//! does not beat the best complete assignment. The first leaf reached is the greedy assignment
//! with mutual exclusion; after `budget` nodes the best assignment found so far is returned.

use nalgebra::{Matrix2, Matrix3, Vector2};

use super::super::pose::Pose;
use super::{condition, score, Candidate, Context, Decision, Plan, Scored};

/// The joint assignment of `observations` (`(z, R)` pairs) given their gated `candidates`;
/// `gates[k − 1]` is the joint gate of `k` pairings.
pub(crate) fn assign(
    cx: &Context<'_>,
    observations: &[(Vector2<f64>, Matrix2<f64>)],
    candidates: &[Vec<Candidate>],
    gates: &[f64],
    budget: usize,
) -> Plan {
    let n = observations.len();
    let conditions = cx.pose_cov.iter().any(|v| *v != 0.0);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| candidates[i].len());
    let bound: Vec<f64> = order
        .iter()
        .map(|&i| upper_bound(cx, &observations[i], &candidates[i], conditions))
        .collect();
    let mut suffix = vec![0.0; n + 1];
    for d in (0..n).rev() {
        suffix[d] = suffix[d + 1] + bound[d];
    }
    let mut search = Search {
        cx,
        observations,
        candidates,
        gates,
        order,
        suffix,
        conditions,
        used: Vec::with_capacity(n),
        current: vec![Decision::New; n],
        best: None,
        nodes: 0,
        budget,
    };
    search.dfs(0, cx.mean, cx.pose_cov, 0.0, 0.0, 0);
    let (log_weight, decisions) = search
        .best
        .unwrap_or((n as f64 * cx.log_p0, vec![Decision::New; n]));
    Plan {
        decisions,
        log_weight,
    }
}

/// The most an observation can add to the log-likelihood: `ln p0`, or a pairing's likelihood
/// with a zero innovation and no pose uncertainty (the innovation covariance only grows with
/// the pose's); without pose uncertainty (FastSLAM 1.0) the pairings' likelihoods are exact.
fn upper_bound(
    cx: &Context<'_>,
    (z, r): &(Vector2<f64>, Matrix2<f64>),
    candidates: &[Candidate],
    conditions: bool,
) -> f64 {
    let zero = Matrix3::zeros();
    candidates
        .iter()
        .filter_map(|(id, lm)| score(cx.sensor, &cx.mean, &zero, r, z, *id, lm))
        .map(|c| {
            if conditions {
                c.log_lik + 0.5 * c.d2
            } else {
                c.log_lik
            }
        })
        .fold(cx.log_p0, f64::max)
}

struct Search<'a, 'c> {
    cx: &'a Context<'c>,
    observations: &'a [(Vector2<f64>, Matrix2<f64>)],
    candidates: &'a [Vec<Candidate>],
    gates: &'a [f64],
    order: Vec<usize>,
    suffix: Vec<f64>,
    conditions: bool,
    used: Vec<usize>,
    current: Vec<Decision>,
    best: Option<(f64, Vec<Decision>)>,
    nodes: usize,
    budget: usize,
}

impl Search<'_, '_> {
    fn joint_gate(&self, pairs: usize) -> f64 {
        match self.gates.get(pairs) {
            Some(g) => *g,
            None => self.gates.last().map_or(f64::INFINITY, |g| {
                g * (pairs + 1) as f64 / self.gates.len() as f64
            }),
        }
    }

    fn dfs(
        &mut self,
        depth: usize,
        mean: Pose,
        cov: Matrix3<f64>,
        log_l: f64,
        d2_sum: f64,
        pairs: usize,
    ) {
        let best_l = self.best.as_ref().map_or(f64::NEG_INFINITY, |b| b.0);
        if depth == self.order.len() {
            if log_l > best_l {
                self.best = Some((log_l, self.current.clone()));
            }
            return;
        }
        if log_l + self.suffix[depth] <= best_l
            || (self.best.is_some() && self.nodes >= self.budget)
        {
            return;
        }
        self.nodes += 1;
        let i = self.order[depth];
        let (z, r) = &self.observations[i];
        let joint_gate = self.joint_gate(pairs);
        let mut options: Vec<(f64, Option<Scored>)> = self.candidates[i]
            .iter()
            .filter(|(id, _)| !self.used.contains(id))
            .filter_map(|(id, lm)| score(self.cx.sensor, &mean, &cov, r, z, *id, lm))
            .filter(|c| c.d2 <= self.cx.gate && d2_sum + c.d2 <= joint_gate)
            .map(|c| (c.log_lik, Some(c)))
            .collect();
        options.push((self.cx.log_p0, None));
        options.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (ll, choice) in options {
            match choice {
                Some(c) => {
                    self.used.push(c.id);
                    self.current[i] = Decision::Existing(c.id);
                    let (m, p) = if self.conditions {
                        condition(&mean, &cov, &c)
                    } else {
                        (mean, cov)
                    };
                    self.dfs(depth + 1, m, p, log_l + ll, d2_sum + c.d2, pairs + 1);
                    self.used.pop();
                }
                None => {
                    self.current[i] = Decision::New;
                    self.dfs(depth + 1, mean, cov, log_l + ll, d2_sum, pairs);
                }
            }
        }
    }
}
