//! The pieces a user drives a filter with: FastSLAM 2.0's pose covariance between updates, an
//! initial pose uncertainty, noise changed between steps.

use khepera_fastslam::{
    Algorithm, Config, FastSlam, MotionModel, Observation, Pose, RangeBearing, Unicycle,
    VelocityControl,
};
use nalgebra::{Matrix2, Matrix3, Vector3};
use rand::{rngs::StdRng, SeedableRng};

fn filter(algorithm: Algorithm, particles: usize) -> FastSlam<Unicycle> {
    let config = Config {
        particles,
        algorithm,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.5, 0.05);
    FastSlam::new(
        Unicycle::new(0.3, 0.1),
        sensor,
        config,
        Pose::new(1.0, 2.0, 0.4),
    )
    .unwrap()
}

const U: VelocityControl = VelocityControl {
    v: 1.5,
    omega: 0.2,
    dt: 0.1,
};

#[test]
fn fastslam2_pose_covariance_is_there_between_updates() {
    let mut f = filter(Algorithm::FastSlam2, 1);
    let mut rng = StdRng::seed_from_u64(1);
    let (mut mean, mut want) = (Pose::new(1.0, 2.0, 0.4), Matrix3::zeros());
    let m = *f.motion();
    for _ in 0..10 {
        f.predict(&U, &mut rng);
        let j = m.jacobian_pose(&mean, &U);
        want = j * want * j.transpose() + m.process_noise(&mean, &U);
        mean = m.predict(&mean, &U);
    }
    let got = f.pose_covariance();
    assert!(
        (got - want).norm() < 1e-12 * want.norm().max(1.0),
        "{got} vs {want}"
    );
    assert!(got[(0, 0)] > 0.0 && got[(2, 2)] > 0.0);
    // A scan without observations leaves the proposal to the next one (the covariance stays);
    // a scan with one samples the pose and clears it.
    f.update(&[], &mut rng);
    assert!((f.particles()[0].pending_pose_covariance() - want).norm() < 1e-12 * want.norm());
    f.update(&[Observation::new(5.0, 0.0)], &mut rng);
    assert!(f.particles()[0].pending_pose_covariance().norm() == 0.0);
}

#[test]
fn an_initial_pose_covariance_spreads_the_particles() {
    let cov = Matrix3::from_diagonal(&Vector3::new(0.04, 0.01, 0.0025));
    let mut rng = StdRng::seed_from_u64(2);
    let mut fs1 = filter(Algorithm::FastSlam1, 5000);
    fs1.add_pose_uncertainty(&cov, &mut rng).unwrap();
    let got = fs1.pose_covariance();
    for i in 0..3 {
        assert!(
            (got[(i, i)] / cov[(i, i)] - 1.0).abs() < 0.08,
            "FastSLAM 1.0: {got} vs {cov}"
        );
    }
    let mut fs2 = filter(Algorithm::FastSlam2, 10);
    fs2.add_pose_uncertainty(&cov, &mut rng).unwrap();
    assert!((fs2.pose_covariance() - cov).norm() < 1e-12);
    let bad = [
        Matrix3::from_diagonal(&Vector3::new(-1.0, 1.0, 1.0)),
        Matrix3::from_element(f64::NAN),
    ];
    for b in bad {
        assert!(fs2.add_pose_uncertainty(&b, &mut rng).is_err(), "{b}");
    }
}

#[test]
fn noise_can_change_between_steps() {
    let mut f = filter(Algorithm::FastSlam1, 200);
    let mut rng = StdRng::seed_from_u64(3);
    *f.motion_mut() = Unicycle::new(0.0, 0.0);
    f.predict(&U, &mut rng);
    assert!(f.pose_covariance().norm() < 1e-20);
    f.motion_mut().sigma_v = 0.5;
    f.predict(&U, &mut rng);
    assert!(f.pose_covariance()[(0, 0)] > 1e-4);
    let singular = RangeBearing::new(Matrix2::new(1.0, 0.0, 0.0, 0.0));
    assert!(f.set_sensor(singular).is_err());
    f.set_sensor(RangeBearing::from_std(2.0, 0.2)).unwrap();
    assert!((f.sensor().r[(0, 0)] - 4.0).abs() < 1e-12);
}
