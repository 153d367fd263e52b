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
//!
//! A level whose pose is still the prior's (FastSLAM 1.0, or no pairing above it) takes the
//! candidates' prior scores instead of scoring them again. The search's stacks live in
//! [`Buffers`], which the filter keeps, so a steady-state scan allocates nothing.

use nalgebra::{Matrix2, Matrix3, Vector2};

use super::super::pose::Pose;
use super::{condition, score_within, Assignment, Candidate, Context, Decision, Scored, Scoring};

/// The joint search's reusable stacks.
#[derive(Debug, Default)]
pub(crate) struct Buffers {
    /// The observations in the order of the search (fewest candidates first).
    order: Vec<usize>,
    /// `suffix[d]`: the bound of what the levels from `d` on can add.
    suffix: Vec<f64>,
    /// The landmarks taken in the current branch.
    used: Vec<usize>,
    /// The current branch's decisions, per observation.
    current: Vec<Decision>,
    /// The open nodes' options: log-likelihood and index into `scored` (`None`: new landmark).
    options: Vec<(f64, Option<usize>)>,
    /// The open nodes' scored pairings.
    scored: Vec<Scored>,
}

/// Each observation's gated candidates, and the bound of their pairings' log-likelihoods
/// ([`ScanBuffers::bounds`](super::ScanBuffers::bounds)).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Gated<'a> {
    pub candidates: &'a [Vec<Candidate>],
    pub bounds: &'a [f64],
}

/// The joint assignment of `observations` (`(z, R)` pairs) given their `gated` candidates, into
/// `out` (the pose conditioned in the search's order); `gates[k − 1]` is the joint gate of `k`
/// pairings. Returns the assignment's log-likelihood.
pub(crate) fn assign(
    cx: &Context<'_>,
    observations: &[(Vector2<f64>, Matrix2<f64>)],
    gated: Gated<'_>,
    gates: &[f64],
    budget: usize,
    buffers: &mut Buffers,
    out: &mut Assignment,
) -> f64 {
    let Gated { candidates, bounds } = gated;
    let n = observations.len();
    let conditions = cx.pose_cov.iter().any(|v| *v != 0.0);
    let b = buffers;
    b.order.clear();
    b.order.extend(0..n);
    b.order.sort_by_key(|&i| candidates[i].len());
    b.suffix.clear();
    b.suffix.resize(n + 1, 0.0);
    for d in (0..n).rev() {
        b.suffix[d] = b.suffix[d + 1] + cx.log_p0.max(bounds[b.order[d]]);
    }
    b.used.clear();
    b.current.clear();
    b.current.resize(n, Decision::New);
    b.options.clear();
    b.scored.clear();
    let Assignment {
        decisions,
        posterior,
    } = out;
    decisions.clear();
    let mut search = Search {
        cx,
        observations,
        candidates,
        gates,
        conditions,
        b,
        best: decisions,
        best_pose: (cx.mean, cx.pose_cov),
        best_l: None,
        nodes: 0,
        budget,
    };
    search.dfs(0, cx.mean, cx.pose_cov, 0.0, 0.0, 0);
    *posterior = search.best_pose;
    match search.best_l {
        Some(l) => l,
        None => {
            decisions.clear();
            decisions.resize(n, Decision::New);
            n as f64 * cx.log_p0
        }
    }
}

struct Search<'a, 'c> {
    cx: &'a Context<'c>,
    observations: &'a [(Vector2<f64>, Matrix2<f64>)],
    candidates: &'a [Vec<Candidate>],
    gates: &'a [f64],
    conditions: bool,
    b: &'a mut Buffers,
    /// The best complete assignment found so far, its conditioned pose and its log-likelihood.
    best: &'a mut Vec<Decision>,
    best_pose: (Pose, Matrix3<f64>),
    best_l: Option<f64>,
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
        let best_l = self.best_l.unwrap_or(f64::NEG_INFINITY);
        if depth == self.b.order.len() {
            if log_l > best_l {
                self.best_l = Some(log_l);
                self.best_pose = (mean, cov);
                self.best.clear();
                self.best.extend_from_slice(&self.b.current);
            }
            return;
        }
        if log_l + self.b.suffix[depth] <= best_l
            || (self.best_l.is_some() && self.nodes >= self.budget)
        {
            return;
        }
        self.nodes += 1;
        let i = self.b.order[depth];
        let (z, r) = &self.observations[i];
        let joint_gate = self.joint_gate(pairs);
        // The pose is the prior's when nothing conditions it or nothing has yet.
        let at_prior = !self.conditions || pairs == 0;
        let (start, scored_start) = (self.b.options.len(), self.b.scored.len());
        for cand in &self.candidates[i] {
            if self.b.used.contains(&cand.prior.id) {
                continue;
            }
            let c = if at_prior {
                cand.prior_score()
            } else {
                let at = Scoring {
                    sensor: self.cx.sensor,
                    mean: &mean,
                    pose_cov: &cov,
                };
                match score_within(&at, r, z, cand.prior.id, &cand.lm, self.cx.gate) {
                    Some(c) => c,
                    None => continue,
                }
            };
            if c.d2 <= self.cx.gate && d2_sum + c.d2 <= joint_gate {
                self.b.options.push((c.log_lik, Some(self.b.scored.len())));
                self.b.scored.push(c);
            }
        }
        self.b.options.push((self.cx.log_p0, None));
        sort_descending(&mut self.b.options[start..]);
        let end = self.b.options.len();
        for k in start..end {
            let (ll, choice) = self.b.options[k];
            match choice {
                Some(s) => {
                    let c = self.b.scored[s];
                    self.b.used.push(c.id);
                    self.b.current[i] = Decision::Existing(c.id);
                    let (m, p) = if self.conditions {
                        condition(&mean, &cov, &c)
                    } else {
                        (mean, cov)
                    };
                    self.dfs(depth + 1, m, p, log_l + ll, d2_sum + c.d2, pairs + 1);
                    self.b.used.pop();
                }
                None => {
                    self.b.current[i] = Decision::New;
                    self.dfs(depth + 1, mean, cov, log_l + ll, d2_sum, pairs);
                }
            }
        }
        self.b.options.truncate(start);
        self.b.scored.truncate(scored_start);
    }
}

/// Sorts by decreasing log-likelihood, equal ones in their order (a stable insertion sort: the
/// options of one node are few, and it allocates nothing).
fn sort_descending(options: &mut [(f64, Option<usize>)]) {
    for i in 1..options.len() {
        let mut j = i;
        while j > 0 && options[j - 1].0.total_cmp(&options[j].0).is_lt() {
            options.swap(j - 1, j);
            j -= 1;
        }
    }
}
