//! Resampling: when and how particles are redrawn by weight.

use rand::{Rng, RngExt};

/// When the filter resamples after an update.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ResampleMode {
    /// After every update (the report's behaviour, with a low-variance draw instead of multinomial).
    Always,
    /// Never (weights accumulate; for comparisons).
    Never,
    /// When the effective sample size `1/Σw²` falls below this fraction of the particle count
    /// (e.g. 0.75 as in Bailey's simulator, 1/1.5 as in PythonRobotics).
    EffectiveBelow(f64),
}

/// Effective sample size `1 / Σ wᵢ²` of normalised weights.
pub fn effective_sample_size(weights: &[f64]) -> f64 {
    let s: f64 = weights.iter().map(|w| w * w).sum();
    if s > 0.0 {
        1.0 / s
    } else {
        0.0
    }
}

/// Low-variance (systematic) resampling: one uniform offset, `n` evenly spaced pointers into the
/// cumulative weights. Returns the chosen indices (sorted). `weights` need not be normalised;
/// non-finite or negative weights count as zero; all-zero weights give the identity.
pub fn systematic<R: Rng + ?Sized>(weights: &[f64], n: usize, rng: &mut R) -> Vec<usize> {
    let mut out = Vec::with_capacity(n);
    systematic_into(weights, n, rng, &mut out);
    out
}

/// [`systematic`] into a caller's buffer (cleared first), which keeps its capacity.
pub fn systematic_into<R: Rng + ?Sized>(
    weights: &[f64],
    n: usize,
    rng: &mut R,
    out: &mut Vec<usize>,
) {
    out.clear();
    let clean = |w: f64| if w.is_finite() && w > 0.0 { w } else { 0.0 };
    let total: f64 = weights.iter().map(|&w| clean(w)).sum();
    if weights.is_empty() || total.is_nan() || total <= 0.0 {
        out.extend((0..n).map(|i| i % weights.len().max(1)));
        return;
    }
    let step = total / n as f64;
    let mut u = rng.random::<f64>() * step;
    let mut i = 0;
    let mut cum = clean(weights[0]);
    for _ in 0..n {
        while u > cum && i + 1 < weights.len() {
            i += 1;
            cum += clean(weights[i]);
        }
        out.push(i);
        u += step;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::StdRng, SeedableRng};

    #[test]
    fn systematic_table() {
        let mut rng = StdRng::seed_from_u64(1);
        // (weights, n, expected count per index (exact for systematic up to ±1))
        let cases: [(&[f64], usize, &[usize]); 4] = [
            (&[0.25, 0.25, 0.25, 0.25], 4, &[1, 1, 1, 1]),
            (&[1.0, 0.0, 0.0], 3, &[3, 0, 0]),
            (&[0.0, 0.0, 2.0], 5, &[0, 0, 5]),
            (&[0.5, 0.5], 10, &[5, 5]),
        ];
        for (w, n, want) in cases {
            let idx = systematic(w, n, &mut rng);
            assert_eq!(idx.len(), n);
            for (k, &c) in want.iter().enumerate() {
                let got = idx.iter().filter(|&&i| i == k).count();
                assert!(
                    got.abs_diff(c) <= 1,
                    "{w:?}: index {k} drawn {got} times, want {c}"
                );
            }
        }
        assert_eq!(systematic(&[0.0, f64::NAN], 2, &mut rng), vec![0, 1]);
    }

    #[test]
    fn ess_table() {
        let cases: [(&[f64], f64); 3] = [(&[0.5, 0.5], 2.0), (&[1.0, 0.0], 1.0), (&[0.25; 4], 4.0)];
        for (w, want) in cases {
            assert!((effective_sample_size(w) - want).abs() < 1e-12);
        }
    }
}
