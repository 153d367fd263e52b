//! Motion models: `jacobian_pose` against finite differences of `predict`, and
//! `process_noise` against the sample covariance of `sample` (seeded, so deterministic).

use khepera_fastslam::{
    pose_error, wrap_angle, Ackermann, Bicycle, DiffDrive, MotionModel, Pose, PoseIncrement,
    SteerControl, SteerNoise, Unicycle, VelocityControl, WheelTravel,
};
use nalgebra::{Matrix3, Vector3};
use rand::{rngs::StdRng, SeedableRng};

fn check<M: MotionModel>(name: &str, model: &M, pose: Pose, u: &M::Control) {
    let j = model.jacobian_pose(&pose, u);
    let e = 1e-6;
    for i in 0..3 {
        let mut d = Vector3::zeros();
        d[i] = e;
        let num = pose_error(
            &model.predict(&(pose + d), u),
            &model.predict(&(pose - d), u),
        ) / (2.0 * e);
        assert!(
            (num - j.column(i)).norm() < 1e-5,
            "{name}: ∂h/∂s column {i}: {num:?} vs {:?}",
            j.column(i)
        );
    }
    let q = model.process_noise(&pose, u);
    let mean = model.predict(&pose, u);
    let mut rng = StdRng::seed_from_u64(42);
    let n = 20_000;
    let mut cov = Matrix3::zeros();
    for _ in 0..n {
        let err = pose_error(&model.sample(&pose, u, &mut rng), &mean);
        cov += err * err.transpose();
    }
    cov /= n as f64;
    let scale = q.norm().max(1e-12);
    assert!(
        (cov - q).norm() / scale < 0.08,
        "{name}: sample covariance {cov:?} vs process noise {q:?}"
    );
    // `sample_each` (a model's batch over many poses, in lanes of four) draws exactly what
    // `sample` draws pose by pose from the same seed; the headings go once round the circle, so
    // some successors cross ±π.
    let starts: Vec<Pose> = (0..50)
        .map(|i| {
            let p = pose + Vector3::new(0.1 * i as f64, -0.05 * i as f64, 0.13 * i as f64);
            Pose::new(p.x, p.y, wrap_angle(p.theta))
        })
        .collect();
    let mut rng = StdRng::seed_from_u64(7);
    let one_by_one: Vec<Pose> = starts
        .iter()
        .map(|p| model.sample(p, u, &mut rng))
        .collect();
    let mut batch = starts.clone();
    model.sample_each(batch.iter_mut(), u, &mut StdRng::seed_from_u64(7));
    assert_eq!(batch, one_by_one, "{name}: sample_each against sample");
    // `propagate_each` gives what predict, jacobian_pose and process_noise give pose by pose:
    // the pose to the bit, the covariance up to the rounding of a model's own arrangement of
    // `F·P·Fᵀ + Q` (the Ackermann model's takes the structure of its `F`).
    let cov0 = Matrix3::new(
        0.01, 0.002, -0.001, 0.002, 0.02, 0.003, -0.001, 0.003, 0.005,
    );
    let mut items: Vec<(Pose, Matrix3<f64>)> = starts.iter().map(|p| (*p, cov0)).collect();
    model.propagate_each(items.iter_mut().map(|(p, c)| (p, c)), u);
    for (s, (p, c)) in starts.iter().zip(&items) {
        assert_eq!(*p, model.predict(s, u), "{name}: propagate_each's pose");
        let f = model.jacobian_pose(s, u);
        let want = f * cov0 * f.transpose() + model.process_noise(s, u);
        assert!(
            (c - want).norm() <= 1e-14 * want.norm(),
            "{name}: propagate_each's covariance {c:?} against {want:?}"
        );
    }
}

#[test]
fn motion_models_are_consistent() {
    let pose = Pose::new(1.0, -2.0, 0.7);
    check(
        "diff drive",
        &DiffDrive {
            wheel_base: 53.0,
            noise_per_mm: 0.05,
            noise_floor_mm: 0.2,
        },
        pose,
        &WheelTravel {
            left: 9.0,
            right: 11.0,
        },
    );
    check(
        "diff drive turning",
        &DiffDrive {
            wheel_base: 53.0,
            noise_per_mm: 0.05,
            noise_floor_mm: 0.2,
        },
        pose,
        &WheelTravel {
            left: -4.0,
            right: 4.0,
        },
    );
    check(
        "pose increment",
        &PoseIncrement {
            std: Vector3::new(0.05, 0.05, 0.01),
        },
        pose,
        &Vector3::new(1.0, 2.0, 0.3),
    );
    check(
        "unicycle",
        &Unicycle {
            sigma_v: 0.5,
            sigma_omega: 0.1,
            sigma_v_per_speed: 0.2,
            sigma_omega_per_speed: 0.05,
        },
        pose,
        &VelocityControl {
            v: 1.0,
            omega: 0.1,
            dt: 0.1,
        },
    );
    check(
        "bicycle",
        &Bicycle {
            wheel_base: 4.0,
            // Per step of 0.025 s: speed std ≈ 0.4 m/s, steering std ≈ 0.05 rad.
            noise: SteerNoise {
                sigma_v: 0.05,
                sigma_steer: 0.007,
                sigma_v_per_speed: 0.01,
                sigma_steer_per_speed: 0.001,
            },
        },
        pose,
        &SteerControl {
            v: 3.0,
            steer: 0.2,
            dt: 0.025,
        },
    );
    check(
        "bicycle steering hard",
        &Bicycle {
            wheel_base: 4.0,
            noise: SteerNoise::new(0.05, 0.01),
        },
        pose,
        // Steering std ≈ 0.06 rad around 0.76: the batch's sines take both paths (below and
        // above the 0.78 rad where the reduction starts to be needed).
        &SteerControl {
            v: 3.0,
            steer: 0.76,
            dt: 0.025,
        },
    );
    check(
        "ackermann",
        &Ackermann::victoria_park(SteerNoise::new(0.05, 0.008)),
        pose,
        &SteerControl {
            v: 3.0,
            steer: 0.1,
            dt: 0.025,
        },
    );
}

#[test]
fn diff_drive_kinematics_table() {
    let m = DiffDrive {
        wheel_base: 53.0,
        noise_per_mm: 0.0,
        noise_floor_mm: 0.0,
    };
    // (left, right, expected pose from the origin facing +x)
    let quarter = 53.0 * std::f64::consts::FRAC_PI_4;
    let cases = [
        (10.0, 10.0, Pose::new(10.0, 0.0, 0.0)),
        (
            -quarter,
            quarter,
            Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
        ),
        (
            quarter,
            -quarter,
            Pose::new(0.0, 0.0, -std::f64::consts::FRAC_PI_2),
        ),
    ];
    for (l, r, want) in cases {
        let got = m.predict(&Pose::ORIGIN, &WheelTravel { left: l, right: r });
        assert!(pose_error(&got, &want).norm() < 1e-9, "({l}, {r}): {got:?}");
    }
}

#[test]
fn ackermann_straight_line_moves_the_laser_forward() {
    let m = Ackermann::victoria_park(SteerNoise::default());
    let p = m.predict(
        &Pose::ORIGIN,
        &SteerControl {
            v: 2.0,
            steer: 0.0,
            dt: 0.5,
        },
    );
    assert!(pose_error(&p, &Pose::new(1.0, 0.0, 0.0)).norm() < 1e-12);
}

/// The Ackermann model's process noise (its analytic control Jacobian) against `V·M·Vᵀ` with `V`
/// by central differences of `predict` in speed and steering, at several poses and controls.
#[test]
fn ackermann_process_noise_matches_the_control_jacobian_by_differences() {
    let noise = SteerNoise::new(0.05, 0.008);
    let m = Ackermann::victoria_park(noise);
    for (k, (v, steer)) in [(3.0, 0.1), (0.5, -0.4), (8.0, 0.5), (0.0, 0.2)]
        .into_iter()
        .enumerate()
    {
        let u = SteerControl {
            v,
            steer,
            dt: 0.025,
        };
        let pose = Pose::new(40.0 * k as f64, -3.0, wrap_angle(1.9 * k as f64 - 2.5));
        let column = |dv: f64, ds: f64, e: f64| {
            let at = |sign: f64| {
                let w = SteerControl {
                    v: v + sign * dv,
                    steer: steer + sign * ds,
                    dt: u.dt,
                };
                m.predict(&pose, &w)
            };
            pose_error(&at(1.0), &at(-1.0)) / (2.0 * e)
        };
        let (ev, es) = (1e-5, 1e-6);
        let jac = nalgebra::Matrix3x2::from_columns(&[column(ev, 0.0, ev), column(0.0, es, es)]);
        let (sv, sg) = noise.control_std(&u);
        let cov = nalgebra::Matrix2::new(sv * sv, 0.0, 0.0, sg * sg);
        let want = jac * cov * jac.transpose();
        let q = m.process_noise(&pose, &u);
        assert!(
            (q - want).norm() <= 1e-6 * want.norm(),
            "v {v}, steer {steer}: {q:?} against {want:?}"
        );
    }
}
