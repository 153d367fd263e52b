//! Scenario benchmarks (criterion, kept short): Bailey's webmap and the PythonRobotics example,
//! 100 particles, known association, FastSLAM 1.0 and 2.0; an iteration includes the scenario's
//! simulation, which is cheap beside the filter (the subcommands' `wall_time_s` excludes it).
//! The engine's own micro-benchmarks live in `fastslam/benches/`.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use khepera::experiments::{bailey, python_robotics, FilterOptions};
use khepera::fastslam::{Algorithm, Association, ResampleMode};

fn scenarios(c: &mut Criterion) {
    let mut g = c.benchmark_group("scenario");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_secs(3))
        .warm_up_time(std::time::Duration::from_millis(300));
    let opts = |algorithm| FilterOptions {
        particles: 100,
        algorithm,
        association: Association::Known,
        resample: ResampleMode::EffectiveBelow(0.75),
        seed: 1,
    };
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data/bailey-webmap"));
    if let Ok(sc) = bailey::Scenario::load(dir) {
        for (name, alg) in [
            ("bailey_fastslam1_M100_known", Algorithm::FastSlam1),
            ("bailey_fastslam2_M100_known", Algorithm::FastSlam2),
        ] {
            g.bench_function(name, |b| {
                b.iter(|| {
                    black_box(
                        bailey::run(&sc, &opts(alg), true)
                            .unwrap()
                            .report
                            .pose_rmse_m,
                    )
                })
            });
        }
    }
    for (name, alg) in [
        ("python_robotics_fastslam1_M100_known", Algorithm::FastSlam1),
        ("python_robotics_fastslam2_M100_known", Algorithm::FastSlam2),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| black_box(python_robotics::run(&opts(alg)).unwrap().report.pose_rmse_m))
        });
    }
    g.finish();
}

criterion_group!(benches, scenarios);
criterion_main!(benches);
