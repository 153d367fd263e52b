//! The landmark EKF against hand-computed values, and the existence counters.
//!
//! A landmark first seen at range 10, bearing 0 from the origin is initialised at (10, 0) with
//! covariance `G⁻¹ R G⁻ᵀ = diag(σr², 100 σb²)` (`G = diag(1, 1/10)`). A second observation with
//! innovation `v` then has `Q = 2R`, gain `K = ½ G⁻¹ = diag(½, 5)`, so the mean becomes
//! `(10 + v_r/2, 5 v_b)` and the covariance halves.

use khepera_fastslam::{
    Association, Config, FastSlam, Observation, PerceptualRange, Pose, PoseIncrement, RangeBearing,
    ResampleMode,
};
use nalgebra::Vector3;
use rand::{rngs::StdRng, SeedableRng};

fn still() -> PoseIncrement {
    PoseIncrement {
        std: Vector3::zeros(),
    }
}

fn filter(association: Association, sr: f64, sb: f64) -> FastSlam<PoseIncrement> {
    let config = Config {
        particles: 1,
        association,
        resample: ResampleMode::Never,
        ..Config::default()
    };
    FastSlam::new(
        still(),
        RangeBearing::from_std(sr, sb),
        config,
        Pose::ORIGIN,
    )
    .unwrap()
}

#[test]
fn ekf_update_matches_hand_computation() {
    // (σr, σb, second range, second bearing)
    let cases = [
        (0.1, 0.01, 10.5, 0.01),
        (1.0, 0.1, 9.0, -0.05),
        (0.3, 0.02, 10.0, 0.0),
    ];
    for (sr, sb, r2, b2) in cases {
        let mut f = filter(Association::Known, sr, sb);
        let mut rng = StdRng::seed_from_u64(0);
        f.update(&[Observation::with_id(10.0, 0.0, 0)], &mut rng);
        let l0 = f.best_map()[0].1;
        assert!((l0.mean - nalgebra::Vector2::new(10.0, 0.0)).norm() < 1e-12);
        assert!((l0.cov[(0, 0)] - sr * sr).abs() < 1e-12);
        assert!((l0.cov[(1, 1)] - 100.0 * sb * sb).abs() < 1e-10);
        assert!(l0.cov[(0, 1)].abs() < 1e-12);
        f.update(&[Observation::with_id(r2, b2, 0)], &mut rng);
        let l1 = f.best_map()[0].1;
        let want = nalgebra::Vector2::new(10.0 + (r2 - 10.0) / 2.0, 5.0 * b2);
        assert!(
            (l1.mean - want).norm() < 1e-9,
            "σ=({sr},{sb}): mean {:?} want {want:?}",
            l1.mean
        );
        assert!((l1.cov - l0.cov / 2.0).norm() < 1e-9, "covariance halves");
        assert_eq!((l1.count, l1.observed), (2, 2));
    }
}

#[test]
fn ml_association_matches_or_creates_per_p0() {
    // (second observation, landmarks expected): close → same landmark, far → a new one.
    let cases = [((10.05, 0.001), 1), ((10.0, 0.5), 2), ((20.0, 0.0), 2)];
    for ((r, b), want) in cases {
        let mut f = filter(Association::MaximumLikelihood, 0.1, 0.01);
        let mut rng = StdRng::seed_from_u64(0);
        f.update(&[Observation::new(10.0, 0.0)], &mut rng);
        f.update(&[Observation::new(r, b)], &mut rng);
        assert_eq!(f.best_map().len(), want, "second observation ({r}, {b})");
    }
}

#[test]
fn existence_counters_remove_unseen_landmarks() {
    let config = Config {
        particles: 1,
        association: Association::MaximumLikelihood,
        resample: ResampleMode::Never,
        negative_evidence: true,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.1, 0.01).with_field_of_view(PerceptualRange {
        min_range: 0.0,
        max_range: 15.0,
        half_fov: 1.0,
    });
    let mut f = FastSlam::new(still(), sensor, config, Pose::ORIGIN).unwrap();
    let mut rng = StdRng::seed_from_u64(0);
    // Seen twice (count 2), then one landmark outside the range (20 m) is never decremented.
    f.update(
        &[Observation::new(10.0, 0.0), Observation::new(20.0, 0.0)],
        &mut rng,
    );
    f.update(&[Observation::new(10.0, 0.0)], &mut rng);
    let counts = |f: &FastSlam<PoseIncrement>| {
        f.best_map()
            .iter()
            .map(|(_, l)| l.count)
            .collect::<Vec<_>>()
    };
    assert_eq!(counts(&f), vec![2, 1]);
    // Three empty scans: 2 → 1 → 0 → −1 (removed); the far one stays.
    for want in [vec![1, 1], vec![0, 1], vec![1]] {
        f.update(&[], &mut rng);
        assert_eq!(counts(&f), want);
    }
}

#[test]
fn bad_configurations_are_rejected() {
    let r = RangeBearing::from_std(0.1, 0.01);
    let cases = [
        Config {
            particles: 0,
            ..Config::default()
        },
        Config {
            new_landmark_likelihood: 0.0,
            ..Config::default()
        },
        Config {
            new_landmark_likelihood: f64::NAN,
            ..Config::default()
        },
        Config {
            resample: ResampleMode::EffectiveBelow(1.5),
            ..Config::default()
        },
        Config {
            gate_chi2: -1.0,
            ..Config::default()
        },
    ];
    for c in cases {
        assert!(FastSlam::new(still(), r, c, Pose::ORIGIN).is_err(), "{c:?}");
    }
    let singular = RangeBearing::new(nalgebra::Matrix2::zeros());
    assert!(FastSlam::new(still(), singular, Config::default(), Pose::ORIGIN).is_err());
}
