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

/// The median of `values`.
fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    (values[(n - 1) / 2] + values[n / 2]) / 2.0
}

#[test]
fn python_robotics_error_bounds() {
    // The seed drives the simulation too, so each seed is another run of the scenario. Measured
    // over seeds 1..10: FastSLAM 1.0 with 30 particles 0.27–2.36 m (7 of 10 under 1 m),
    // FastSLAM 2.0 with 10 particles 0.25–2.29 m (8 of 10), dead reckoning 0.98–7.40 m. Bounds
    // on the median of seeds 1..10 (each seed alone is one draw).
    // (particles, algorithm, pose RMSE bound, landmark RMSE bound)
    let cases = [
        (30, Algorithm::FastSlam1, 1.0, 1.0),
        (10, Algorithm::FastSlam2, 1.0, 1.0),
    ];
    for (m, alg, pose_max, lm_max) in cases {
        let reports: Vec<_> = (1..=10)
            .map(|seed| {
                python_robotics::run(&opts(m, alg, Association::Known, seed))
                    .unwrap()
                    .report
            })
            .collect();
        let pose = median(reports.iter().map(|r| r.pose_rmse_m).collect());
        let lm = median(reports.iter().map(|r| r.landmark_rmse_m).collect());
        let ratio = median(
            reports
                .iter()
                .map(|r| r.pose_rmse_m / r.dead_reckoning_rmse_m)
                .collect(),
        );
        assert!(
            pose < pose_max && lm < lm_max && ratio < 0.5,
            "{alg:?}: median pose {pose} m, landmarks {lm} m, ratio {ratio}: {reports:?}"
        );
        assert!(reports.iter().all(|r| r.landmarks == 8), "{reports:?}");
    }
}

#[test]
fn indoor_loop_closure_after_the_landmark_free_corridor() {
    // FastSLAM 2.0, 20 particles. Measured over seeds 1..40 with two generators (ChaCha12 /
    // xoshiro256++): known under half of dead reckoning and ml finding all 15 posts at every
    // seed; ml within 1.3× of known with at most one false landmark at 25 / 28 of 40 (a lost
    // loop otherwise); ml-greedy mapping the room twice (≥ 5 false landmarks) at 37 / 38 of 40.
    // The counts below are over 16 seeds, with bounds that such rates miss in 3–10 % (ml, ≥ 8)
    // and under 1 % (ml-greedy, ≥ 12) of other seed sets.
    let run = |association, seed| {
        let opts = FilterOptions {
            resample: ResampleMode::EffectiveBelow(0.5),
            ..opts(20, Algorithm::FastSlam2, association, seed)
        };
        indoor::run(&opts).unwrap().report
    };
    let (mut ml_close, mut greedy_duplicates) = (0, 0);
    let (mut ml_rmse, mut greedy_rmse) = (Vec::new(), Vec::new());
    for seed in 1..=16 {
        let known = run(Association::Known, seed);
        let ml = run(Association::MaximumLikelihood, seed);
        let greedy = run(Association::GreedyMaximumLikelihood, seed);
        assert!(
            known.pose_rmse_m < 0.5 * known.dead_reckoning_rmse_m,
            "seed {seed}: {known:?}"
        );
        assert_eq!(ml.landmarks_found, 15, "seed {seed}: {ml:?}");
        if ml.pose_rmse_m <= 1.3 * known.pose_rmse_m && ml.false_landmarks <= 1 {
            ml_close += 1;
        }
        // The report's filter associates at one pose per particle after the corridor: it maps
        // the room a second time.
        if greedy.false_landmarks >= 5 {
            greedy_duplicates += 1;
        }
        ml_rmse.push(ml.pose_rmse_m);
        greedy_rmse.push(greedy.pose_rmse_m);
    }
    assert!(ml_close >= 8, "ml near known on {ml_close} of 16 seeds");
    assert!(
        greedy_duplicates >= 12,
        "ml-greedy duplicated the room on {greedy_duplicates} of 16 seeds"
    );
    let (ml, greedy) = (median(ml_rmse), median(greedy_rmse));
    assert!(greedy > 2.0 * ml, "median ml-greedy {greedy} m, ml {ml} m");
}

#[test]
fn synthetic_matched_noise_beats_the_reports_r() {
    // Over 20 seeds the matched R and bias correction cut the heading error against dead
    // reckoning far more than the report's R (measured over 100 seeds: 0.38 against 0.91). The
    // position error hardly moves with either (over 100 runs 0.96 against 0.99 of dead
    // reckoning's; 20-run sets give 1.00–1.14 against 1.02–1.11 with two generators), so only
    // a bound on it is checked, not which R is ahead.
    let opts = opts(50, Algorithm::FastSlam1, Association::MaximumLikelihood, 1);
    let report = synthetic::run(&opts, 20, SensorNoise::Report).unwrap().0;
    let matched = synthetic::run(&opts, 20, SensorNoise::Matched).unwrap().0;
    assert!(matched.orientation_mse_ratio < 0.6, "{matched:?}");
    assert!(report.orientation_mse_ratio > 0.8, "{report:?}");
    assert!(matched.position_mse_ratio < 1.25, "{matched:?}");
    assert_eq!(matched.runs_with_three_landmarks, 20);
}
