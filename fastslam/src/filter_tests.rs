//! Per-observation measurement covariances, against hand-computed values.
//!
//! A landmark at (10, 0) seen from the origin has `H_m = G = diag(1, 1/10)`. With the landmark's
//! covariance `Σ = G⁻¹ R G⁻ᵀ` (its initialisation from one observation with covariance `R`) and a
//! second observation with covariance `C = k·R`, the innovation covariance is `S = R + C =
//! (1 + k)·R`, the gain `K = G⁻¹ / (1 + k)` and the posterior covariance `k/(1 + k)·Σ`: a larger
//! `k` moves the landmark less and flattens the likelihood.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use rand::{rngs::StdRng, SeedableRng};

use super::*;
use crate::map::Landmark;
use crate::{randn, DiffDrive, MotionModel, PoseIncrement, WheelTravel};

const SR: f64 = 0.3;
const SB: f64 = 0.05;

fn r() -> Matrix2<f64> {
    Matrix2::new(SR * SR, 0.0, 0.0, SB * SB)
}

fn filter(particles: usize, algorithm: Algorithm, map: LandmarkMap) -> FastSlam<PoseIncrement> {
    let config = Config {
        particles,
        algorithm,
        association: Association::Known,
        resample: ResampleMode::Never,
        ..Config::default()
    };
    let still = PoseIncrement {
        std: Vector3::zeros(),
    };
    FastSlam::with_map(still, RangeBearing::new(r()), config, Pose::ORIGIN, map).unwrap()
}

/// A map with landmark 0 at (10, 0) and covariance `cov`.
fn prior(cov: Matrix2<f64>) -> LandmarkMap {
    let mut map = LandmarkMap::new();
    let id = map.insert(Landmark {
        mean: Vector2::new(10.0, 0.0),
        cov,
        count: 1,
        observed: 1,
    });
    assert_eq!(id, 0);
    map
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn larger_covariance_moves_the_landmark_less() {
    // (k in C = k·R, or None for R itself; expected shift of the mean (range, lateral))
    let cases = [
        (None, 0.2, 0.1),
        (Some(1.0), 0.2, 0.1),
        (Some(3.0), 0.1, 0.05),
        (Some(9.0), 0.04, 0.02),
    ];
    for (k, dx, dy) in cases {
        let mut f = filter(1, Algorithm::FastSlam1, LandmarkMap::new());
        let mut rng = StdRng::seed_from_u64(0);
        f.update(&[Observation::with_id(10.0, 0.0, 0)], &mut rng);
        let sigma = f.best_map()[0].1.cov;
        assert!(
            close(sigma[(0, 0)], SR * SR, 1e-12) && close(sigma[(1, 1)], 100.0 * SB * SB, 1e-12)
        );
        // Innovation (0.4, 0.02): the mean moves by G⁻¹ v / (1 + k) = (0.4, 0.2) / (1 + k).
        let second = Observation::with_id(10.4, 0.02, 0);
        let second = k.map_or(second, |k| second.with_covariance(r() * k));
        f.update(&[second], &mut rng);
        let lm = f.best_map()[0].1;
        assert!(
            close(lm.mean.x, 10.0 + dx, 1e-9) && close(lm.mean.y, dy, 1e-9),
            "k = {k:?}: mean {:?}",
            lm.mean
        );
        let kk = k.unwrap_or(1.0);
        let want = sigma * (kk / (1.0 + kk));
        assert!(
            (lm.cov - want).norm() < 1e-12,
            "k = {k:?}: cov {:?}",
            lm.cov
        );
    }
}

#[test]
fn larger_covariance_flattens_the_weights() {
    // Two particles share the landmark (10, 0) with Σ = G⁻¹ R G⁻ᵀ; particle 1 is turned by 0.05
    // rad, so its bearing innovation is 0.05 = σb. S = (1 + k)·R for both, so the weight ratio
    // w1/w0 = exp(−½ · 0.05² / ((1 + k)·σb²)) = exp(−1 / (2(1 + k))).
    let sigma = Matrix2::new(SR * SR, 0.0, 0.0, 100.0 * SB * SB);
    let cases = [
        (None, (-0.25f64).exp()),
        (Some(1.0), (-0.25f64).exp()),
        (Some(3.0), (-0.125f64).exp()),
        (Some(9.0), (-0.05f64).exp()),
    ];
    let mut last = 0.0;
    for (k, ratio) in cases {
        let mut f = filter(2, Algorithm::FastSlam1, prior(sigma));
        f.particles[1].pose.theta = 0.05;
        let o = Observation::with_id(10.0, 0.0, 0);
        let o = k.map_or(o, |k| o.with_covariance(r() * k));
        f.update(&[o], &mut StdRng::seed_from_u64(0));
        let w = f.weights();
        assert!(close(w[0], 1.0 / (1.0 + ratio), 1e-12), "k = {k:?}: {w:?}");
        assert!(close(w[1] / w[0], ratio, 1e-12), "k = {k:?}: {w:?}");
        assert!(w[1] / w[0] >= last);
        last = w[1] / w[0];
    }
}

#[test]
fn new_landmark_takes_the_observation_covariance() {
    // Σ = G⁻¹ C G⁻ᵀ with G⁻¹ = diag(1, 10) at range 10.
    let c = Matrix2::new(0.16, 0.001, 0.001, 0.0009);
    let mut f = filter(1, Algorithm::FastSlam1, LandmarkMap::new());
    f.update(
        &[Observation::with_id(10.0, 0.0, 0).with_covariance(c)],
        &mut StdRng::seed_from_u64(0),
    );
    let lm = f.best_map()[0].1;
    let want = Matrix2::new(0.16, 0.01, 0.01, 0.09);
    assert!((lm.cov - want).norm() < 1e-12, "{:?}", lm.cov);
}

#[test]
fn fastslam2_proposal_uses_the_observation_covariance() {
    // A perfectly known landmark at (10, 0), pose covariance P = diag(1, 1, 0.01), range
    // innovation 0.5 with range variance c: the proposal's x mean is −0.5/(1 + c), its variance
    // c/(1 + c), uncorrelated with (y, θ), so the sampled x = mean + sqrt(var)·z₀.
    let mut last_shift = f64::INFINITY;
    for c in [0.09, 1.0, 3.0] {
        let mut f = filter(1, Algorithm::FastSlam2, prior(Matrix2::zeros()));
        f.particles[0].pose_cov = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 0.01));
        let o = Observation::with_id(10.5, 0.0, 0).with_covariance(Matrix2::new(c, 0.0, 0.0, 0.01));
        let seed = 5;
        f.update(&[o], &mut StdRng::seed_from_u64(seed));
        let z0 = randn(&mut StdRng::seed_from_u64(seed));
        let mean = -0.5 / (1.0 + c);
        let want = mean + (c / (1.0 + c)).sqrt() * z0;
        assert!(
            close(f.particles[0].pose.x, want, 1e-6),
            "c = {c}: x {} want {want}",
            f.particles[0].pose.x
        );
        assert!(mean.abs() < last_shift);
        last_shift = mean.abs();
    }
}

#[test]
fn bad_observation_covariances_are_ignored() {
    let cases = [
        Matrix2::new(f64::NAN, 0.0, 0.0, 1.0),
        Matrix2::new(1.0, 0.0, 0.0, f64::INFINITY),
        Matrix2::new(1.0, 0.0, 0.0, 0.0),
        Matrix2::new(-1.0, 0.0, 0.0, 1.0),
        Matrix2::new(1.0, 2.0, 2.0, 1.0),
        Matrix2::new(1.0, 0.5, -0.5, 1.0),
    ];
    for c in cases {
        let mut f = filter(1, Algorithm::FastSlam1, LandmarkMap::new());
        f.update(
            &[Observation::with_id(10.0, 0.0, 0).with_covariance(c)],
            &mut StdRng::seed_from_u64(0),
        );
        assert!(f.best_map().is_empty(), "{c:?} was used");
    }
}

/// The robot of the three-posts runs: a Khepera's wheel base, odometry noise `noise_per_mm`.
fn posts_robot(noise_per_mm: f64) -> DiffDrive {
    DiffDrive {
        wheel_base: 53.0,
        noise_per_mm,
        noise_floor_mm: 0.1,
    }
}

/// Drives `f` 30 steps of 8 and 8.5 mm of wheel travel past three posts; each step's scan sees
/// the posts within 80 mm and 1.4 rad, their ranges with a noise of 2 mm drawn from `rng`, and
/// `observe(step, range, bearing, post)` makes each observation, or empties the scan (`None`).
fn drive_past_posts(
    f: &mut FastSlam<DiffDrive>,
    rng: &mut StdRng,
    mut observe: impl FnMut(usize, f64, f64, usize) -> Option<Observation>,
) {
    let posts = [
        Vector2::new(60.0, 30.0),
        Vector2::new(120.0, -25.0),
        Vector2::new(200.0, 35.0),
    ];
    let motion = *f.motion();
    let mut truth = Pose::ORIGIN;
    let u = WheelTravel {
        left: 8.0,
        right: 8.5,
    };
    for step in 0..30 {
        truth = motion.predict(&truth, &u);
        let obs: Option<Vec<Observation>> = posts
            .iter()
            .enumerate()
            .filter_map(|(id, p)| {
                let d = p - truth.xy();
                let b = wrap_angle(d.y.atan2(d.x) - truth.theta);
                (d.norm() < 80.0 && b.abs() < 1.4).then(|| (id, d.norm() + 2.0 * randn(rng), b))
            })
            .map(|(id, range, b)| observe(step, range, b, id))
            .collect();
        f.step(&u, obs.as_deref().unwrap_or(&[]), rng);
    }
}

/// A noisy diff-drive run past three posts with ML association; `cov` maps R to each
/// observation's own covariance (`None`: none given).
fn run(
    algorithm: Algorithm,
    cov: Option<Matrix2<f64>>,
) -> (Vec<Pose>, Vec<f64>, Vec<(usize, Landmark)>) {
    let sensor = RangeBearing::from_std(3.0, 5f64.to_radians());
    let config = Config {
        particles: 20,
        algorithm,
        ..Config::default()
    };
    let mut f = FastSlam::new(posts_robot(0.05), sensor, config, Pose::ORIGIN).unwrap();
    drive_past_posts(&mut f, &mut StdRng::seed_from_u64(11), |_, range, b, _| {
        let o = Observation::new(range, b);
        Some(cov.map_or(o, |c| o.with_covariance(c)))
    });
    let poses = f.particles().iter().map(|p| p.pose).collect();
    (poses, f.weights(), f.best_map())
}

#[test]
fn absent_covariance_is_the_fixed_r_path() {
    let r = RangeBearing::from_std(3.0, 5f64.to_radians()).r;
    for algorithm in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
        let fixed = run(algorithm, None);
        assert!(!fixed.2.is_empty());
        // R given explicitly on every observation: bit for bit the same run.
        assert_eq!(run(algorithm, Some(r)), fixed, "{algorithm:?}");
        // A different covariance must change it (the comparison can fail).
        assert_ne!(run(algorithm, Some(r * 4.0)), fixed, "{algorithm:?}");
    }
}

/// A particle's pose, pose covariance, log-weight and landmarks.
type ParticleState = (Pose, Matrix3<f64>, f64, Vec<(usize, Landmark)>);

/// The three-posts run of [`run`] with FastSLAM 2.0, more motion noise and a finer sensor (so
/// that the weights differ and resampling at every step makes twins), the predictions sampled
/// after two steps without one (a pending heading deviation above 0.08 rad, which samples
/// twins apart), the twins' proposals handed on or not: each particle's state at the end, and
/// how many proposals were handed on.
fn twins_run(association: Association, hand_on: bool) -> (Vec<ParticleState>, usize) {
    let sensor = RangeBearing::from_std(1.0, 5f64.to_radians());
    let config = Config {
        particles: 100,
        algorithm: Algorithm::FastSlam2,
        association,
        resample: ResampleMode::Always,
        max_pending_heading_std: 0.08,
        ..Config::default()
    };
    let mut f = FastSlam::new(posts_robot(0.3), sensor, config, Pose::ORIGIN).unwrap();
    f.scratch.twins.disabled = !hand_on;
    // Every third scan sees nothing: its update leaves the twins twins.
    drive_past_posts(
        &mut f,
        &mut StdRng::seed_from_u64(5),
        |step, range, b, id| (step % 3 != 2).then(|| Observation::with_id(range, b, id)),
    );
    let states = f
        .particles()
        .iter()
        .map(|p| {
            let map = p.map.iter().map(|(id, lm)| (id, *lm)).collect();
            (p.pose, p.pose_cov, p.log_weight, map)
        })
        .collect();
    (states, f.scratch.twins.reused())
}

#[test]
fn twins_handed_their_proposal_end_as_if_each_computed_it() {
    for association in [
        Association::Known,
        Association::MaximumLikelihood,
        Association::GreedyMaximumLikelihood,
    ] {
        let (handed_on, reused) = twins_run(association, true);
        let (computed, none) = twins_run(association, false);
        assert!(
            reused > 300,
            "{association:?}: {reused} proposals handed on"
        );
        assert_eq!(none, 0);
        assert!(handed_on.iter().all(|s| !s.3.is_empty()));
        assert_eq!(handed_on, computed, "{association:?}");
    }
}
