//! Time-correct noise: the spread of the integrated speed and of the heading after T seconds does
//! not depend on how T is cut into steps (1 step of 1 s against 100 steps of 0.01 s), both for
//! the sampled poses (FastSLAM 1.0) and for the linearised covariance (FastSLAM 2.0).

use khepera_fastslam::{
    pose_error, Ackermann, Bicycle, MotionModel, Pose, SteerControl, SteerNoise, TimedControl,
    Unicycle, VelocityControl,
};
use nalgebra::{Matrix3, Vector3};
use rand::{rngs::StdRng, SeedableRng};

/// The sample covariance of the pose after `steps` steps of `total / steps` seconds, and the
/// linearised covariance `P ← F P Fᵀ + Q` over the same steps.
fn spreads<M: MotionModel>(
    model: &M,
    u: &M::Control,
    total: f64,
    steps: usize,
) -> (Matrix3<f64>, Matrix3<f64>)
where
    M::Control: TimedControl,
{
    let step = u.with_dt(total / steps as f64);
    let mut mean = Pose::ORIGIN;
    let mut lin = Matrix3::zeros();
    for _ in 0..steps {
        let f = model.jacobian_pose(&mean, &step);
        lin = f * lin * f.transpose() + model.process_noise(&mean, &step);
        mean = model.predict(&mean, &step);
    }
    let mut rng = StdRng::seed_from_u64(9);
    let n = 20_000;
    let errors: Vec<Vector3<f64>> = (0..n)
        .map(|_| {
            let mut p = Pose::ORIGIN;
            for _ in 0..steps {
                p = model.sample(&p, &step, &mut rng);
            }
            pose_error(&p, &mean)
        })
        .collect();
    // About the sample mean: steering noise shortens the mean path (E[cos g] < 1).
    let bias = errors.iter().sum::<Vector3<f64>>() / n as f64;
    let cov = errors.iter().fold(Matrix3::zeros(), |acc, e| {
        acc + (e - bias) * (e - bias).transpose()
    });
    (cov / n as f64, lin)
}

fn same_spread<M: MotionModel>(name: &str, model: &M, u: &M::Control)
where
    M::Control: TimedControl,
{
    let (sample_1, lin_1) = spreads(model, u, 1.0, 1);
    let (sample_100, lin_100) = spreads(model, u, 1.0, 100);
    // Along the track (x, the vehicle starts facing +x) and the heading; the spread across the
    // track comes from heading noise accumulated during the motion and converges as steps shrink.
    for i in [0, 2] {
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1e-12);
        assert!(
            rel(sample_100[(i, i)], sample_1[(i, i)]) < 0.06,
            "{name}: sampled variance {i}: 100 × 0.01 s {} vs 1 × 1 s {}",
            sample_100[(i, i)],
            sample_1[(i, i)]
        );
        assert!(
            rel(lin_100[(i, i)], lin_1[(i, i)]) < 0.02,
            "{name}: linearised variance {i}: 100 × 0.01 s {} vs 1 × 1 s {}",
            lin_100[(i, i)],
            lin_1[(i, i)]
        );
    }
}

#[test]
fn one_step_of_one_second_spreads_like_a_hundred_of_ten_ms() {
    let unicycle = Unicycle {
        sigma_v: 0.2,
        sigma_omega: 0.05,
        sigma_v_per_speed: 0.1,
        sigma_omega_per_speed: 0.02,
    };
    // The bicycle's heading rate is v·sin(g)/L, a product of two noisy controls: its spread
    // grows with finer cuts by E[v²]/v² (white speed noise has per-step variance σ_v²/dt), here
    // (4 + 0.08)/4 at 0.01 s, so the speed noise is kept small beside the speed; the steering
    // noise too, as the Ackermann car's rate is nonlinear in it (tan α).
    let noise = SteerNoise {
        sigma_v: 0.02,
        sigma_steer: 0.005,
        sigma_v_per_speed: 0.01,
        sigma_steer_per_speed: 0.002,
    };
    let v = VelocityControl {
        v: 2.0,
        omega: 0.0,
        dt: 0.0,
    };
    let s = SteerControl {
        v: 2.0,
        steer: 0.0,
        dt: 0.0,
    };
    same_spread("unicycle", &unicycle, &v);
    same_spread(
        "bicycle",
        &Bicycle {
            wheel_base: 4.0,
            noise,
        },
        &s,
    );
    same_spread("ackermann", &Ackermann::victoria_park(noise), &s);
}

#[test]
fn the_speed_terms_add_in_quadrature_and_zero_dt_adds_nothing() {
    let m = Unicycle {
        sigma_v: 0.3,
        sigma_omega: 0.1,
        sigma_v_per_speed: 0.4,
        sigma_omega_per_speed: 0.05,
    };
    // (v, dt, expected per-step stds of v and ω)
    let cases = [
        (0.0, 0.25, (0.6, 0.2)),
        (1.0, 0.25, (1.0, (0.01f64 + 0.0025).sqrt() * 2.0)),
        (2.0, 0.0, (0.0, 0.0)),
    ];
    for (speed, dt, (want_v, want_w)) in cases {
        let (sv, sw) = m.control_std(&VelocityControl {
            v: speed,
            omega: 0.3,
            dt,
        });
        assert!(
            (sv - want_v).abs() < 1e-12 && (sw - want_w).abs() < 1e-12,
            "v = {speed}, dt = {dt}: {sv}, {sw}"
        );
    }
}
