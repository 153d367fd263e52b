//! Filter invariants over every variant: weights finite and normalised after every update, the
//! same seed gives the same result, FastSLAM 2.0 and ML association work on a simulated run.

use khepera::experiments::python_robotics::{motion, sensor, simulate};
use khepera::fastslam::{
    Algorithm, Association, Config, FastSlam, Pose, RangeBearing, ResampleMode,
};
use rand::{rngs::StdRng, SeedableRng};

const VARIANTS: [(Algorithm, Association, ResampleMode); 6] = [
    (
        Algorithm::FastSlam1,
        Association::Known,
        ResampleMode::EffectiveBelow(0.66),
    ),
    (
        Algorithm::FastSlam1,
        Association::MaximumLikelihood,
        ResampleMode::Always,
    ),
    (
        Algorithm::FastSlam1,
        Association::Known,
        ResampleMode::Never,
    ),
    (
        Algorithm::FastSlam2,
        Association::Known,
        ResampleMode::EffectiveBelow(0.66),
    ),
    (
        Algorithm::FastSlam2,
        Association::MaximumLikelihood,
        ResampleMode::EffectiveBelow(0.5),
    ),
    (
        Algorithm::FastSlam2,
        Association::Known,
        ResampleMode::Always,
    ),
];

/// Runs the first `n` steps of the PythonRobotics scenario; returns the final mean pose and the
/// best map's means, checking the weights at every step.
fn run(
    alg: Algorithm,
    assoc: Association,
    resample: ResampleMode,
    seed: u64,
    n: usize,
) -> (Pose, Vec<(usize, f64, f64)>) {
    let steps = simulate(seed);
    let config = Config {
        particles: 30,
        algorithm: alg,
        association: assoc,
        resample,
        ..Config::default()
    };
    let mut slam = FastSlam::new(motion(), sensor(), config, Pose::ORIGIN).unwrap();
    let mut rng = StdRng::seed_from_u64(seed + 1000);
    for (i, s) in steps.iter().take(n).enumerate() {
        slam.predict(&s.control, &mut rng);
        let info = slam.update(&s.observations, &mut rng);
        let w = slam.weights();
        assert!(
            w.iter().all(|w| w.is_finite() && *w >= 0.0),
            "{alg:?}/{assoc:?} step {i}: {w:?}"
        );
        let sum: f64 = w.iter().sum();
        assert!(
            (sum - 1.0).abs() < 1e-9,
            "{alg:?}/{assoc:?} step {i}: Σw = {sum}"
        );
        assert!(
            info.effective_sample_size >= 1.0 - 1e-9 && info.effective_sample_size <= 30.0 + 1e-9
        );
        assert!(slam.mean_pose().is_finite());
    }
    let map = slam
        .best_map()
        .into_iter()
        .map(|(id, l)| (id, l.mean.x, l.mean.y))
        .collect();
    (slam.mean_pose(), map)
}

#[test]
fn weights_are_finite_and_normalised_at_every_step() {
    for (alg, assoc, res) in VARIANTS {
        run(alg, assoc, res, 3, 120);
    }
}

#[test]
fn same_seed_same_result_other_seed_other_result() {
    for (alg, assoc, res) in VARIANTS {
        let (p1, m1) = run(alg, assoc, res, 5, 60);
        let (p2, m2) = run(alg, assoc, res, 5, 60);
        let (p3, _) = run(alg, assoc, res, 6, 60);
        assert!(
            (p1.to_vector() - p2.to_vector()).norm() <= 1e-12 && m1.len() == m2.len(),
            "{alg:?}/{assoc:?}"
        );
        for (a, b) in m1.iter().zip(&m2) {
            assert!(a.0 == b.0 && (a.1 - b.1).abs() <= 1e-12 && (a.2 - b.2).abs() <= 1e-12);
        }
        assert!(
            (p1.to_vector() - p3.to_vector()).norm() > 1e-9,
            "{alg:?}/{assoc:?}: seeds 5 and 6 gave the same pose"
        );
    }
}

#[test]
fn a_single_particle_fastslam2_tracks() {
    // With the simulator's true sensor noise (0.3 m, 2°) one FastSLAM 2.0 particle suffices.
    let steps = simulate(9);
    let config = Config {
        particles: 1,
        algorithm: Algorithm::FastSlam2,
        association: Association::Known,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.3, 2f64.to_radians());
    let mut slam = FastSlam::new(motion(), sensor, config, Pose::ORIGIN).unwrap();
    let mut rng = StdRng::seed_from_u64(9);
    let mut sq = 0.0;
    for s in &steps {
        slam.step(&s.control, &s.observations, &mut rng);
        sq += (slam.mean_pose().xy() - s.truth.xy()).norm_squared();
    }
    let rmse = (sq / steps.len() as f64).sqrt();
    assert!(rmse < 1.0, "position RMSE {rmse} m");
    assert_eq!(slam.best_map().len(), 8);
}

#[test]
fn fastslam2_proposal_moves_the_pose_onto_the_measurements() {
    use khepera::fastslam::{Landmark, LandmarkMap, Observation, PoseIncrement};
    use nalgebra::{Matrix2, Vector2, Vector3};
    // A prior map of three precisely known landmarks; the truth is offset from the prior mean
    // by ~1σ of the pose prior. One FastSLAM 2.0 particle must land on the truth; FastSLAM 1.0
    // (sampling the motion model only) cannot.
    let truth = Pose::new(0.5, -0.3, 0.05);
    let mut map = LandmarkMap::new();
    let lms = [
        Vector2::new(10.0, 0.0),
        Vector2::new(0.0, 10.0),
        Vector2::new(-10.0, 3.0),
    ];
    for m in lms {
        map.insert(Landmark {
            mean: m,
            cov: Matrix2::identity() * 1e-8,
            count: 1,
            observed: 1,
        });
    }
    let obs: Vec<Observation> = lms
        .iter()
        .enumerate()
        .map(|(id, m)| {
            let d = m - truth.xy();
            Observation::with_id(
                d.norm(),
                khepera::fastslam::wrap_angle(d.y.atan2(d.x) - truth.theta),
                id,
            )
        })
        .collect();
    let motion = PoseIncrement {
        std: Vector3::new(1.0, 1.0, 0.1),
    };
    let sensor = RangeBearing::from_std(0.01, 0.001);
    // (algorithm, expected to reach the truth within 5 cm)
    for (alg, converges) in [(Algorithm::FastSlam2, true), (Algorithm::FastSlam1, false)] {
        let config = Config {
            particles: 1,
            algorithm: alg,
            association: Association::Known,
            ..Config::default()
        };
        let mut slam =
            FastSlam::with_map(motion, sensor, config, Pose::ORIGIN, map.clone()).unwrap();
        let mut rng = StdRng::seed_from_u64(21);
        slam.step(&Vector3::zeros(), &obs, &mut rng);
        let err = (slam.mean_pose().to_vector() - truth.to_vector()).norm();
        assert_eq!(err < 0.05, converges, "{alg:?}: error {err}");
    }
}

#[test]
fn bad_observations_are_ignored_and_clouds_can_be_drained() {
    use khepera::fastslam::Observation;
    let steps = simulate(1);
    let config = Config {
        particles: 5,
        keep_clouds: true,
        association: Association::MaximumLikelihood,
        ..Config::default()
    };
    let mut slam = FastSlam::new(motion(), sensor(), config, Pose::ORIGIN).unwrap();
    let mut rng = StdRng::seed_from_u64(1);
    let junk = [
        Observation::new(f64::NAN, 0.0),
        Observation::new(-1.0, 0.0),
        Observation::new(3.0, f64::INFINITY),
    ];
    slam.step(&steps[0].control, &junk, &mut rng);
    assert!(slam.best_map().is_empty());
    assert!(slam.weights().iter().all(|w| (w - 0.2).abs() < 1e-12));
    slam.step(&steps[1].control, &[], &mut rng);
    assert_eq!(slam.take_clouds().len(), 2);
    assert!(slam.clouds().is_empty());
}

#[test]
fn khepera_like_run_maps_its_landmarks() {
    use khepera::fastslam::{
        wrap_angle, DiffDrive, MotionModel, Observation, PerceptualRange, WheelTravel,
    };
    use rand::RngExt;
    // A Khepera-sized run in mm: a 53 mm wheel base, 10 mm steps along a square with 90° turns
    // in place, four posts observed within 80 mm and ±80° (unknown association, existence
    // counters on); the map must end with exactly the four posts near their true places.
    let posts = [(150.0, 20.0), (280.0, 150.0), (150.0, 280.0), (20.0, 150.0)];
    let truth_model = DiffDrive {
        wheel_base: 53.0,
        noise_per_mm: 0.0,
        noise_floor_mm: 0.0,
    };
    let motion = DiffDrive {
        wheel_base: 53.0,
        noise_per_mm: 0.03,
        noise_floor_mm: 0.05,
    };
    let sensor =
        RangeBearing::from_std(2.0, 3f64.to_radians()).with_field_of_view(PerceptualRange {
            min_range: 10.0,
            max_range: 70.0,
            half_fov: 1.2,
        });
    let half_fov = 80f64.to_radians();
    let config = Config {
        particles: 50,
        association: Association::MaximumLikelihood,
        new_landmark_likelihood: 1e-4,
        negative_evidence: true,
        keep_clouds: true,
        ..Config::default()
    };
    let start = Pose::new(60.0, 60.0, 0.0);
    let mut slam = FastSlam::new(motion, sensor, config, start).unwrap();
    let mut rng = StdRng::seed_from_u64(17);
    let mut truth = start;
    let quarter = 53.0 * std::f64::consts::FRAC_PI_4;
    let mut plan = Vec::new();
    for _ in 0..4 {
        plan.extend(std::iter::repeat_n(
            WheelTravel {
                left: 10.0,
                right: 10.0,
            },
            18,
        ));
        plan.extend(std::iter::repeat_n(
            WheelTravel {
                left: -quarter / 5.0,
                right: quarter / 5.0,
            },
            5,
        ));
    }
    for u in &plan {
        truth = truth_model.predict(&truth, u);
        let odo = WheelTravel {
            left: u.left * (1.0 + 0.02 * (rng.random::<f64>() - 0.5)),
            right: u.right * (1.0 + 0.02 * (rng.random::<f64>() - 0.5)),
        };
        let obs: Vec<Observation> = posts
            .iter()
            .filter_map(|&(x, y)| {
                let (dx, dy) = (x - truth.x, y - truth.y);
                let (r, b) = (
                    (dx * dx + dy * dy).sqrt(),
                    wrap_angle(dy.atan2(dx) - truth.theta),
                );
                (r <= 80.0 && b.abs() <= half_fov)
                    .then(|| Observation::new(r + rng.random_range(-1.0..1.0), b))
            })
            .collect();
        slam.step(&odo, &obs, &mut rng);
    }
    let map = slam.merged_map(3);
    assert_eq!(map.len(), 4, "{map:?}");
    for (_, l) in &map {
        let near = posts
            .iter()
            .map(|&(x, y)| ((l.mean.x - x).powi(2) + (l.mean.y - y).powi(2)).sqrt())
            .fold(f64::MAX, f64::min);
        assert!(
            near < 15.0,
            "landmark {:?} is {near} mm from every post",
            l.mean
        );
    }
    assert!((slam.mean_pose().xy() - truth.xy()).norm() < 15.0);
    assert_eq!(slam.clouds().len(), plan.len());
}
