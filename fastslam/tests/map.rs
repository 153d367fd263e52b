//! The persistent landmark map: copy-on-write semantics, structural sharing, and agreement with
//! a `BTreeMap` model under random operations.

use std::collections::BTreeMap;

use khepera_fastslam::{
    Association, Atomic, Config, FastSlam, Landmark, LandmarkMap, Local, Observation, ParticleMap,
    Pose, RangeBearing, ResampleMode, Sharing, Unicycle, VelocityControl,
};
use nalgebra::{Matrix2, Vector2};
use rand::{rngs::StdRng, RngExt, SeedableRng};

fn lm(x: f64) -> Landmark {
    Landmark {
        mean: Vector2::new(x, -x),
        cov: Matrix2::identity() * x.abs(),
        count: 1,
        observed: 1,
    }
}

#[test]
fn clone_then_modify_leaves_the_other_unchanged() {
    let mut a = LandmarkMap::new();
    for i in 0..100 {
        assert_eq!(a.insert(lm(i as f64)), i);
    }
    let mut b = a.clone();
    assert!(b.update(42, |l| l.mean.x = -1.0));
    assert!(b.remove(7));
    b.insert(lm(1000.0));
    assert_eq!(a.get(42).unwrap().mean.x, 42.0);
    assert!(a.get(7).is_some());
    assert_eq!(a.len(), 100);
    assert_eq!(b.get(42).unwrap().mean.x, -1.0);
    assert!(b.get(7).is_none());
    assert_eq!(b.len(), 100);
}

#[test]
fn an_update_copies_only_one_path() {
    // (landmarks, id to update, depth of leaves of 16 under nodes of 16): after the update the
    // copies share all but depth + 1 nodes.
    for (k, id, depth) in [
        (1usize, 0usize, 0u32),
        (2, 1, 0),
        (100, 42, 1),
        (1000, 999, 2),
        (4096, 0, 2),
        (10_000, 5000, 3),
    ] {
        let mut a = LandmarkMap::new();
        for i in 0..k {
            a.insert(lm(i as f64));
        }
        let mut b = a.clone();
        assert_eq!(
            a.shared_nodes(&b),
            a.node_count(),
            "a fresh clone shares everything"
        );
        assert!(b.update(id, |l| l.count += 1));
        let unshared = b.node_count() - a.shared_nodes(&b);
        assert_eq!(unshared, a.depth() as usize + 1, "K = {k}: copied nodes");
        assert_eq!(a.depth(), depth, "K = {k}: depth");
        assert_eq!(a.get(id).unwrap().count, 1);
        assert_eq!(b.get(id).unwrap().count, 2);
    }
}

#[test]
fn agrees_with_a_btreemap_model() {
    agrees_with_a_btreemap_model_under::<Atomic>();
}

#[test]
fn a_particle_map_agrees_with_a_btreemap_model() {
    agrees_with_a_btreemap_model_under::<Local>();
}

/// Random inserts, removals, updates and overwrites against a `BTreeMap`, with snapshots
/// (clones) taken along the way that must keep their contents.
fn agrees_with_a_btreemap_model_under<S: Sharing>() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut map = LandmarkMap::<S>::default();
    let mut model: BTreeMap<usize, Landmark> = BTreeMap::new();
    let mut snapshots: Vec<(LandmarkMap<S>, BTreeMap<usize, Landmark>)> = Vec::new();
    for step in 0..3000 {
        let op = rng.random_range(0..4u32);
        let id = rng.random_range(0..map.next_id().max(1) + 2);
        match op {
            0 => {
                let i = map.insert(lm(step as f64));
                model.insert(i, lm(step as f64));
            }
            1 => assert_eq!(map.remove(id), model.remove(&id).is_some()),
            2 => {
                let changed = map.update(id, |l| l.count += 3);
                assert_eq!(changed, model.get_mut(&id).map(|l| l.count += 3).is_some());
            }
            _ => {
                assert!(map.set(id, lm(-(step as f64))));
                model.insert(id, lm(-(step as f64)));
            }
        }
        if step % 500 == 0 {
            snapshots.push((map.clone(), model.clone()));
        }
    }
    snapshots.push((map, model));
    for (m, want) in &snapshots {
        assert_eq!(m.len(), want.len());
        let got: Vec<(usize, Landmark)> = m.iter().map(|(i, l)| (i, *l)).collect();
        let want: Vec<(usize, Landmark)> = want.iter().map(|(i, l)| (*i, *l)).collect();
        assert_eq!(got, want);
    }
}

#[test]
fn out_of_range_ids_are_rejected() {
    let mut m = LandmarkMap::new();
    assert!(!m.set(usize::MAX, lm(1.0)));
    assert!(m.get(usize::MAX).is_none());
    assert!(!m.remove(usize::MAX));
    assert!(m.is_empty());
}

#[test]
fn visit_near_finds_everything_a_scan_finds() {
    let mut rng = StdRng::seed_from_u64(5);
    let mut map = LandmarkMap::new();
    for _ in 0..2000 {
        let p = Vector2::new(
            rng.random_range(-100.0..100.0),
            rng.random_range(-100.0..100.0),
        );
        map.insert(Landmark {
            mean: p,
            cov: Matrix2::identity() * rng.random_range(0.0..2.0),
            count: 1,
            observed: 1,
        });
    }
    // Move, remove and overwrite some so the subtree bounds must have been maintained.
    let mut shared = map.clone();
    for _ in 0..500 {
        let id = rng.random_range(0..2000);
        let to = Vector2::new(
            rng.random_range(-300.0..300.0),
            rng.random_range(-300.0..300.0),
        );
        match rng.random_range(0..3u32) {
            0 => {
                map.update(id, |l| l.mean = to);
            }
            1 => {
                map.remove(id);
            }
            _ => {
                map.set(
                    id,
                    Landmark {
                        mean: to,
                        cov: Matrix2::identity(),
                        count: 1,
                        observed: 1,
                    },
                );
            }
        }
    }
    for m in [&map, &mut shared] {
        for _ in 0..200 {
            let c = Vector2::new(
                rng.random_range(-300.0..300.0),
                rng.random_range(-300.0..300.0),
            );
            let r: f64 = rng.random_range(0.0..60.0);
            let reach2 = |var: f64| (r + var).powi(2);
            let mut got = Vec::new();
            m.visit_near(&c, reach2, |id, l| {
                if (l.mean - c).norm_squared() <= reach2(l.cov.trace()) {
                    got.push(id)
                }
            });
            let want: Vec<usize> = m
                .iter()
                .filter(|(_, l)| (l.mean - c).norm_squared() <= reach2(l.cov.trace()))
                .map(|(i, _)| i)
                .collect();
            got.sort_unstable();
            assert_eq!(got, want, "query at {c:?} radius {r}");
        }
    }
}

#[test]
fn update_sorted_equals_one_update_per_id_and_copies_each_node_once() {
    let mut rng = StdRng::seed_from_u64(3);
    for k in [1usize, 16, 17, 100, 1000] {
        let mut base = LandmarkMap::new();
        for i in 0..k {
            base.insert(lm(i as f64));
        }
        base.remove(k / 2);
        for _ in 0..20 {
            // Sorted ids, some repeated, some absent (removed or beyond the map).
            let mut ids: Vec<usize> = (0..rng.random_range(1..12))
                .map(|_| rng.random_range(0..k + 20))
                .collect();
            ids.sort_unstable();
            let (mut one, mut many) = (base.clone(), base.clone());
            let mut present = 0;
            for (n, &id) in ids.iter().enumerate() {
                present += usize::from(one.update(id, |l| l.mean.x = l.mean.x * 2.0 + n as f64));
            }
            let done = many.update_sorted(&ids, |n, l| l.mean.x = l.mean.x * 2.0 + n as f64);
            assert_eq!(done, present, "K = {k}, {ids:?}");
            assert!(one.iter().eq(many.iter()), "K = {k}, {ids:?}");
            assert_eq!(
                base.get(ids[0]).map(|l| l.mean.x),
                (ids[0] < k && ids[0] != k / 2).then_some(ids[0] as f64)
            );
            assert!(
                many.node_count() - base.shared_nodes(&many)
                    <= one.node_count() - base.shared_nodes(&one)
            );
            // The boxes follow the moved landmarks: a query finds each where it now is.
            for (id, l) in many.iter() {
                let mut found = false;
                many.visit_near(&l.mean, |_| 0.0, |j, _| found |= j == id);
                assert!(found, "K = {k}: landmark {id} not found where it is");
            }
        }
    }
}

#[test]
fn a_particle_map_clone_copies_every_node() {
    let mut a = LandmarkMap::new();
    for i in 0..1000 {
        a.insert(lm(i as f64));
    }
    let p: ParticleMap = a.deep_copy();
    let q = p.clone();
    assert_eq!(p.shared_nodes(&q), 0, "a ParticleMap clone shares no node");
    assert_eq!(q.node_count(), a.node_count());
    assert!(p.iter().eq(a.iter()) && q.iter().eq(a.iter()));
    assert_eq!(
        (q.len(), q.next_id(), q.depth()),
        (a.len(), a.next_id(), a.depth())
    );
    let back: LandmarkMap = q.deep_copy();
    assert!(back.iter().eq(a.iter()));
}

/// A filter of `particles` particles that resamples every step, on a prior of `landmarks`
/// landmarks spaced `spacing` apart.
fn resampling_filter(particles: usize, landmarks: usize, spacing: f64) -> FastSlam<Unicycle> {
    let mut prior = LandmarkMap::new();
    for i in 0..landmarks {
        prior.insert(lm(i as f64 * spacing));
    }
    let config = Config {
        particles,
        association: Association::Known,
        resample: ResampleMode::Always,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.1, 0.01);
    let motion = Unicycle::new(0.05, 0.01);
    FastSlam::with_map(motion, sensor, config, Pose::ORIGIN, prior).unwrap()
}

#[test]
fn resampled_particles_share_their_maps_and_a_particle_clone_does_not() {
    let mut slam = resampling_filter(20, 100, 1.0);
    let mut rng = StdRng::seed_from_u64(7);
    let u = VelocityControl {
        v: 0.1,
        omega: 0.0,
        dt: 0.1,
    };
    slam.step(&u, &[], &mut rng);
    let ps = slam.particles();
    let nodes = ps[0].map.node_count();
    assert!(ps.iter().all(|p| p.map.shared_nodes(&ps[0].map) == nodes));
    let copy = ps[3].clone();
    assert_eq!(copy.map.shared_nodes(&ps[3].map), 0);
    assert!(copy.map.iter().eq(ps[3].map.iter()));
}

#[test]
fn maps_and_filters_go_to_other_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<LandmarkMap>();
    send_sync::<ParticleMap>();
    send_sync::<FastSlam<Unicycle>>();
}

/// A particle's x, log-weight and every 97th landmark's (id, mean x).
type ParticleSummary = (f64, f64, Vec<(usize, f64)>);

/// A filter on a prior of 1,000 landmarks that resamples every step, after `steps` steps of 5
/// known observations drawn with `seed`; `hop` moves it to a new thread every `hop` steps.
fn run_filter(seed: u64, steps: usize, hop: Option<usize>) -> Vec<ParticleSummary> {
    let mut slam = resampling_filter(50, 1000, 0.1);
    let mut rng = StdRng::seed_from_u64(seed);
    let u = VelocityControl {
        v: 0.1,
        omega: 0.05,
        dt: 0.1,
    };
    for step in 0..steps {
        let obs: Vec<Observation> = (0..5)
            .map(|_| {
                Observation::with_id(rng.random_range(1.0..5.0), 0.1, rng.random_range(0..1000))
            })
            .collect();
        if hop.is_some_and(|h| step % h == 0) {
            let (moved, back) = std::thread::spawn(move || {
                slam.step(&u, &obs, &mut rng);
                (slam, rng)
            })
            .join()
            .unwrap();
            (slam, rng) = (moved, back);
        } else {
            slam.step(&u, &obs, &mut rng);
        }
    }
    slam.particles()
        .iter()
        .map(|p| {
            let means = p
                .map
                .iter()
                .step_by(97)
                .map(|(i, l)| (i, l.mean.x))
                .collect();
            (p.pose.x, p.log_weight, means)
        })
        .collect()
}

#[test]
fn filters_on_other_threads_give_the_results_they_give_alone() {
    let alone: Vec<_> = (1..=3).map(|seed| run_filter(seed, 60, None)).collect();
    let threads: Vec<_> = (1..=3)
        .map(|seed| std::thread::spawn(move || run_filter(seed, 60, None)))
        .collect();
    for (seed, (t, want)) in threads.into_iter().zip(&alone).enumerate() {
        assert_eq!(
            &t.join().unwrap(),
            want,
            "seed {}: on its own thread",
            seed + 1
        );
    }
    assert_eq!(
        run_filter(1, 60, Some(7)),
        alone[0],
        "moved between threads"
    );
    assert_ne!(alone[0], alone[1]);
}
