//! Error bounds on the benchmark scenarios (modest particle counts to stay fast) and the
//! report's synthetic scenario.

use std::path::Path;

use khepera::experiments::synthetic::SensorNoise;
use khepera::experiments::{bailey, indoor, python_robotics, synthetic, FilterOptions};
use khepera::fastslam::{Algorithm, Association, ResampleMode};

fn opts(
    particles: usize,
    algorithm: Algorithm,
    association: Association,
    seed: u64,
) -> FilterOptions {
    FilterOptions {
        particles,
        algorithm,
        association,
        resample: ResampleMode::EffectiveBelow(0.75),
        seed,
    }
}

fn bailey_dir() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/bailey-webmap"))
}

#[test]
fn synthetic_finds_exactly_three_landmarks() {
    for seed in 0..20 {
        let trace = synthetic::run_once(
            &opts(
                100,
                Algorithm::FastSlam1,
                Association::MaximumLikelihood,
                seed,
            ),
            seed,
            SensorNoise::Report,
        )
        .unwrap();
        assert_eq!(trace.run.landmarks_found, 3, "seed {seed}");
        assert!(
            trace.run.position_mse_filtered < 1.0,
            "seed {seed}: {:?}",
            trace.run
        );
        assert_eq!(trace.clouds.len(), synthetic::STEPS);
    }
}

#[test]
fn bailey_error_bounds() {
    let sc = bailey::Scenario::load(bailey_dir()).unwrap();
    // (particles, algorithm, association, heading known, pose RMSE bound, landmark RMSE bound)
    let cases = [
        (20, Algorithm::FastSlam1, Association::Known, true, 1.5, 1.5),
        (10, Algorithm::FastSlam2, Association::Known, true, 1.0, 1.0),
        (
            20,
            Algorithm::FastSlam1,
            Association::MaximumLikelihood,
            true,
            2.0,
            2.0,
        ),
    ];
    for (m, alg, assoc, hk, pose_max, lm_max) in cases {
        let t = bailey::run(&sc, &opts(m, alg, assoc, 4), hk).unwrap();
        let r = &t.report;
        assert!(
            r.pose_rmse_m < pose_max && r.landmark_rmse_m < lm_max,
            "{alg:?}/{assoc:?}: {r:?}"
        );
        assert!(r.pose_rmse_m < r.dead_reckoning_rmse_m, "{r:?}");
        // 30 of the 35 landmarks come into view; ML may add some duplicates after long loops.
        let max = if assoc == Association::Known { 30 } else { 45 };
        assert!(r.landmarks >= 25 && r.landmarks <= max, "{r:?}");
    }
}

#[test]
fn python_robotics_error_bounds() {
    // (particles, algorithm, association, pose RMSE bound, landmark RMSE bound)
    let cases = [
        (30, Algorithm::FastSlam1, Association::Known, 1.0, 1.0),
        (10, Algorithm::FastSlam2, Association::Known, 1.0, 1.0),
    ];
    for (m, alg, assoc, pose_max, lm_max) in cases {
        let t = python_robotics::run(&opts(m, alg, assoc, 2)).unwrap();
        let r = &t.report;
        assert!(
            r.pose_rmse_m < pose_max && r.landmark_rmse_m < lm_max,
            "{alg:?}/{assoc:?}: {r:?}"
        );
        assert_eq!(r.landmarks, 8);
    }
}

#[test]
fn indoor_loop_closure_after_the_landmark_free_corridor() {
    // FastSLAM 2.0, 20 particles, seed 1 (measured: known 0.23 m, ml 0.24 m with no false
    // landmark, ml-greedy 3.1 m with 13 false ones, a duplicated room).
    let run = |association| {
        let opts = FilterOptions {
            resample: ResampleMode::EffectiveBelow(0.5),
            ..opts(20, Algorithm::FastSlam2, association, 1)
        };
        indoor::run(&opts).unwrap().report
    };
    let known = run(Association::Known);
    let ml = run(Association::MaximumLikelihood);
    let greedy = run(Association::GreedyMaximumLikelihood);
    assert!(
        known.pose_rmse_m < 0.5 * known.dead_reckoning_rmse_m,
        "{known:?}"
    );
    assert!(
        ml.pose_rmse_m <= 1.3 * known.pose_rmse_m,
        "{ml:?} vs {known:?}"
    );
    assert!(
        ml.false_landmarks <= 1 && ml.landmarks_found == 15,
        "{ml:?}"
    );
    // The report's filter associates at one pose per particle after the corridor: it maps the
    // room a second time.
    assert!(greedy.false_landmarks >= 5, "{greedy:?}");
    assert!(greedy.pose_rmse_m > 2.0 * ml.pose_rmse_m, "{greedy:?}");
}

#[test]
fn synthetic_matched_noise_beats_the_reports_r() {
    // Over 20 seeds the matched R and bias correction cut the heading error against dead
    // reckoning far more than the report's R (measured over 100 seeds: 0.38 against 0.91).
    let opts = opts(50, Algorithm::FastSlam1, Association::MaximumLikelihood, 1);
    let report = synthetic::run(&opts, 20, SensorNoise::Report).unwrap().0;
    let matched = synthetic::run(&opts, 20, SensorNoise::Matched).unwrap().0;
    assert!(matched.orientation_mse_ratio < 0.6, "{matched:?}");
    assert!(report.orientation_mse_ratio > 0.8, "{report:?}");
    assert!(matched.position_mse_ratio < report.position_mse_ratio);
    assert_eq!(matched.runs_with_three_landmarks, 20);
}
