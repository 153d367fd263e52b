//! The steady-state update allocates nothing: a counting global allocator counts the
//! allocations of 10 steps (predict + update) after a warm-up, for 100 and 1,000 particles,
//! FastSLAM 1.0 and 2.0, known, greedy, joint and sampled association (the joint and sampled
//! searches' candidates and stacks live in buffers the filter keeps), on a prior map of 100
//! landmarks of which 5 are seen at every step. Then the same with resampling at every step: a
//! resampled duplicate shares its map with its twin, and its next update copies the O(log K)
//! nodes on each touched landmark's path (the persistent map's copy-on-write) into spare nodes
//! the dropped particles gave back to the filter's pool, so once the pool is warm nothing is
//! allocated either.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use khepera_fastslam::{
    Algorithm, Association, Config, FastSlam, Landmark, LandmarkMap, Observation, Pose,
    RangeBearing, ResampleMode, Unicycle, VelocityControl,
};
use nalgebra::{Matrix2, Vector2};
use rand::{rngs::StdRng, SeedableRng};

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// The system allocator, counting this thread's allocations and reallocations.
struct Counting;

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc`/`realloc` above, i.e. from the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
        // SAFETY: as for `dealloc`; the caller upholds `realloc`'s contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn steady_state_allocations(
    particles: usize,
    algorithm: Algorithm,
    association: Association,
    resample: ResampleMode,
) -> usize {
    let mut map = LandmarkMap::new();
    let mut points = Vec::new();
    for i in 0..100 {
        let p = Vector2::new((i % 10) as f64 * 5.0, (i / 10) as f64 * 5.0);
        map.insert(Landmark {
            mean: p,
            cov: Matrix2::identity() * 0.01,
            count: 1,
            observed: 1,
        });
        points.push(p);
    }
    let config = Config {
        particles,
        algorithm,
        association,
        resample,
        // Sampled association draws a new landmark with probability p0 / Σ: keep it at nil.
        new_landmark_likelihood: if association == Association::Sampled {
            1e-30
        } else {
            Config::default().new_landmark_likelihood
        },
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.3, 0.05);
    let start = Pose::new(11.0, 11.0, 0.0);
    // Resampling: enough pose noise for the weights to differ, so that duplicates are drawn.
    let motion = if matches!(resample, ResampleMode::Never) {
        Unicycle::new(0.01, 0.001)
    } else {
        Unicycle::new(0.1, 0.02)
    };
    let mut slam = FastSlam::with_map(motion, sensor, config, start, map).unwrap();
    let mut rng = StdRng::seed_from_u64(1);
    let obs: Vec<Observation> = [11, 12, 21, 22, 13]
        .iter()
        .map(|&id| {
            let d = points[id] - start.xy();
            Observation::with_id(d.norm(), d.y.atan2(d.x), id)
        })
        .collect();
    let still = VelocityControl {
        v: 0.0,
        omega: 0.0,
        dt: 0.1,
    };
    // Warm-up: the buffers grow to their size and, when resampling, the node pool's spare lists
    // too (after 10 steps 5-7 of their reallocations were still to come, after 60 none).
    let warm_up = if matches!(resample, ResampleMode::Never) {
        3
    } else {
        60
    };
    for _ in 0..warm_up {
        slam.step(&still, &obs, &mut rng);
    }
    let before = allocations();
    for _ in 0..10 {
        slam.step(&still, &obs, &mut rng);
    }
    let n = allocations() - before;
    assert_eq!(slam.best_map().len(), 100, "no landmark may be added");
    n
}

#[test]
fn the_steady_state_update_allocates_nothing() {
    for particles in [100, 1000] {
        for algorithm in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
            for association in [
                Association::Known,
                Association::GreedyMaximumLikelihood,
                Association::MaximumLikelihood,
                Association::Sampled,
            ] {
                let n = steady_state_allocations(
                    particles,
                    algorithm,
                    association,
                    ResampleMode::Never,
                );
                assert_eq!(
                    n, 0,
                    "{particles} particles, {algorithm:?}, {association:?}: {n} allocations in 10 steps"
                );
            }
        }
    }
}

#[test]
fn resampling_every_step_allocates_nothing_once_the_node_pool_is_warm() {
    for particles in [100, 1000] {
        for algorithm in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
            for association in [Association::Known, Association::MaximumLikelihood] {
                let n = steady_state_allocations(
                    particles,
                    algorithm,
                    association,
                    ResampleMode::Always,
                );
                assert_eq!(
                    n, 0,
                    "{particles} particles, {algorithm:?}, {association:?}, resampling: {n} allocations in 10 steps"
                );
            }
        }
    }
}
