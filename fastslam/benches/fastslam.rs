//! Engine benchmarks (criterion, kept short).
//!
//! * `particle_update/M{m}/K{k}`: one FastSLAM 1.0 step (predict + 5 known-association
//!   observations + low-variance resampling every step) with M particles and a prior map of K
//!   landmarks shared by all particles; throughput in particle updates.
//! * `stage/{predict,update,resample}/M{m}/K{k}`: each stage alone, M = 10 … 10,000 and
//!   K = 100 … 10,000.
//! * `map_update_resample/{persistent,naive_vec}/K{k}`: the map work of one step for 100
//!   particles, persistent tree (O(log K) per touched landmark, O(1) copy) against the naive
//!   deep copy of a `Vec` per particle on resampling (O(K)), measured in the same run.
//! * `map_update_one/shared_path_copy/K{k}`: one landmark update in a map shared with another
//!   (so the root-to-leaf path is copied): the pure O(log K) cost, K up to 100,000.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use khepera_fastslam::{
    Association, Config, FastSlam, Landmark, LandmarkMap, Observation, Pose, RangeBearing,
    ResampleMode, Unicycle, VelocityControl,
};
use nalgebra::{Matrix2, Vector2};
use rand::{rngs::StdRng, RngExt, SeedableRng};

fn grid_map(k: usize) -> (LandmarkMap, Vec<Vector2<f64>>) {
    let side = (k as f64).sqrt().ceil() as usize;
    let mut map = LandmarkMap::new();
    let mut pts = Vec::with_capacity(k);
    for i in 0..k {
        let p = Vector2::new((i % side) as f64 * 5.0, (i / side) as f64 * 5.0);
        map.insert(Landmark {
            mean: p,
            cov: Matrix2::identity() * 0.01,
            count: 1,
            observed: 1,
        });
        pts.push(p);
    }
    (map, pts)
}

fn particle_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("particle_update");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_millis(1500))
        .warm_up_time(std::time::Duration::from_millis(300));
    for &k in &[100usize, 1000, 10_000] {
        let (map, pts) = grid_map(k);
        for &m in &[10usize, 100, 1000] {
            let config = Config {
                particles: m,
                association: Association::Known,
                resample: ResampleMode::Always,
                ..Config::default()
            };
            let motion = Unicycle::new(0.05, 0.01);
            let sensor = RangeBearing::from_std(0.1, 0.01);
            let mut slam = FastSlam::with_map(
                motion,
                sensor,
                config,
                Pose::new(1.0, 1.0, 0.3),
                map.clone(),
            )
            .unwrap();
            let mut rng = StdRng::seed_from_u64(1);
            let u = VelocityControl {
                v: 0.0,
                omega: 0.0,
                dt: 0.1,
            };
            g.throughput(Throughput::Elements(m as u64));
            g.bench_with_input(
                BenchmarkId::new(format!("M{m}"), format!("K{k}")),
                &k,
                |b, _| {
                    b.iter(|| {
                        let obs: Vec<Observation> = (0..5)
                            .map(|_| {
                                let id = rng.random_range(0..k);
                                let d = pts[id] - Vector2::new(1.0, 1.0);
                                Observation::with_id(d.norm().max(0.5), d.y.atan2(d.x) - 0.3, id)
                            })
                            .collect();
                        black_box(slam.step(&u, &obs, &mut rng))
                    })
                },
            );
        }
    }
    g.finish();
}

fn map_update_resample(c: &mut Criterion) {
    let mut g = c.benchmark_group("map_update_resample");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_millis(1500))
        .warm_up_time(std::time::Duration::from_millis(300));
    const M: usize = 100;
    for &k in &[100usize, 1000, 10_000] {
        let (map, _) = grid_map(k);
        let naive: Vec<Landmark> = map.iter().map(|(_, l)| *l).collect();
        let mut rng = StdRng::seed_from_u64(2);
        let mut maps = vec![map.clone(); M];
        g.throughput(Throughput::Elements(M as u64));
        g.bench_with_input(
            BenchmarkId::new("persistent", format!("K{k}")),
            &k,
            |b, _| {
                b.iter(|| {
                    for m in &mut maps {
                        for _ in 0..5 {
                            m.update(rng.random_range(0..k), |l| l.mean.x += 1e-6);
                        }
                    }
                    let picks: Vec<usize> = (0..M).map(|_| rng.random_range(0..M)).collect();
                    maps = picks.iter().map(|&i| maps[i].clone()).collect();
                    black_box(maps.len())
                })
            },
        );
        let mut vecs = vec![naive.clone(); M];
        g.bench_with_input(
            BenchmarkId::new("naive_vec", format!("K{k}")),
            &k,
            |b, _| {
                b.iter(|| {
                    for v in &mut vecs {
                        for _ in 0..5 {
                            v[rng.random_range(0..k)].mean.x += 1e-6;
                        }
                    }
                    let picks: Vec<usize> = (0..M).map(|_| rng.random_range(0..M)).collect();
                    vecs = picks.iter().map(|&i| vecs[i].clone()).collect();
                    black_box(vecs.len())
                })
            },
        );
    }
    g.finish();
}

fn map_update_one(c: &mut Criterion) {
    let mut g = c.benchmark_group("map_update_one");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_millis(1000))
        .warm_up_time(std::time::Duration::from_millis(200));
    for &k in &[100usize, 1000, 10_000, 100_000] {
        let (mut map, _) = grid_map(k);
        let mut rng = StdRng::seed_from_u64(3);
        let keep = map.clone();
        g.bench_with_input(
            BenchmarkId::new("shared_path_copy", format!("K{k}")),
            &k,
            |b, _| {
                b.iter(|| {
                    // `keep` shares the tree, so every update copies its root-to-leaf path.
                    map = keep.clone();
                    black_box(map.update(rng.random_range(0..k), |l| l.mean.x += 1e-6))
                })
            },
        );
    }
    g.finish();
}

/// A filter of `m` particles on a prior grid map of `k` landmarks, and 5 known-association
/// observations of it from the start pose.
fn stage_filter(
    m: usize,
    k: usize,
    resample: ResampleMode,
) -> (FastSlam<Unicycle>, Vec<Observation>) {
    let (map, pts) = grid_map(k);
    let config = Config {
        particles: m,
        association: Association::Known,
        resample,
        ..Config::default()
    };
    let start = Pose::new(1.0, 1.0, 0.3);
    let sensor = RangeBearing::from_std(0.1, 0.01);
    let slam = FastSlam::with_map(Unicycle::new(0.05, 0.01), sensor, config, start, map).unwrap();
    let obs = (0..5)
        .map(|i| {
            let id = (i * 7919) % k;
            let d = pts[id] - start.xy();
            Observation::with_id(d.norm().max(0.5), d.y.atan2(d.x) - 0.3, id)
        })
        .collect();
    (slam, obs)
}

/// The three stages on their own, M = 10 … 10,000 particles, K = 100 … 10,000 landmarks:
/// `predict` (FastSLAM 1.0 sampling), `update` (5 known observations, no resampling) and
/// `resample` (an update without observations that always resamples); throughput in particles.
fn stages(c: &mut Criterion) {
    let mut g = c.benchmark_group("stage");
    g.sample_size(10)
        .measurement_time(std::time::Duration::from_millis(1000))
        .warm_up_time(std::time::Duration::from_millis(200));
    let u = VelocityControl {
        v: 0.5,
        omega: 0.1,
        dt: 0.1,
    };
    for &k in &[100usize, 1000, 10_000] {
        for &m in &[10usize, 100, 1000, 10_000] {
            g.throughput(Throughput::Elements(m as u64));
            let id = format!("K{k}");
            let mut rng = StdRng::seed_from_u64(4);
            let (mut slam, obs) = stage_filter(m, k, ResampleMode::Never);
            g.bench_with_input(
                BenchmarkId::new(format!("predict/M{m}"), &id),
                &k,
                |b, _| b.iter(|| slam.predict(&u, &mut rng)),
            );
            g.bench_with_input(BenchmarkId::new(format!("update/M{m}"), &id), &k, |b, _| {
                b.iter(|| black_box(slam.update(&obs, &mut rng)))
            });
            let (mut slam, _) = stage_filter(m, k, ResampleMode::Always);
            g.bench_with_input(
                BenchmarkId::new(format!("resample/M{m}"), &id),
                &k,
                |b, _| b.iter(|| black_box(slam.update(&[], &mut rng))),
            );
        }
    }
    g.finish();
}

criterion_group!(
    benches,
    particle_update,
    stages,
    map_update_resample,
    map_update_one
);
criterion_main!(benches);
