//! Association, tentative landmarks and pose diversity on small hand-made scans.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use rand::{rngs::StdRng, SeedableRng};

use super::*;
use crate::motion::MotionModel;
use crate::{
    Algorithm, Association, Config, FastSlam, Observation, PerceptualRange, PoseIncrement,
    ResampleMode,
};

fn still() -> PoseIncrement {
    PoseIncrement {
        std: Vector3::zeros(),
    }
}

fn landmark(x: f64, y: f64, var: f64) -> Landmark {
    Landmark {
        mean: Vector2::new(x, y),
        cov: Matrix2::identity() * var,
        count: 1,
        observed: 1,
    }
}

/// A filter of `particles` particles at the origin on a prior map of `landmarks`.
fn filter(
    association: Association,
    algorithm: Algorithm,
    particles: usize,
    landmarks: &[Landmark],
) -> FastSlam<PoseIncrement> {
    let mut map = ParticleMap::default();
    for l in landmarks {
        map.insert(*l);
    }
    let config = Config {
        particles,
        algorithm,
        association,
        resample: ResampleMode::Never,
        new_landmark_likelihood: 1e-6,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.2, 0.02);
    FastSlam::with_map(still(), sensor, config, Pose::ORIGIN, map).unwrap()
}

/// The survival function of χ² with 2k degrees of freedom.
fn chi2_survival(x: f64, k: usize) -> f64 {
    let h = 0.5 * x;
    let (mut term, mut sum) = (1.0, 1.0);
    for j in 1..k {
        term *= h / j as f64;
        sum += term;
    }
    (-h).exp() * sum
}

#[test]
fn joint_gates_have_the_tail_probability_of_the_single_gate() {
    for gate in [9.21, 16.0, 25.0] {
        let gates = joint_gates(gate, 10);
        assert!((gates[0] - gate).abs() < 1e-9, "{gates:?}");
        let alpha = (-0.5 * gate).exp();
        for (k, g) in gates.iter().enumerate() {
            let q = chi2_survival(*g, k + 1);
            assert!((q / alpha - 1.0).abs() < 1e-6, "k = {}: Q = {q}", k + 1);
        }
        assert!(gates.windows(2).all(|w| w[1] > w[0] + 2.0), "{gates:?}");
    }
}

#[test]
fn mutual_exclusion_gives_each_landmark_one_observation() {
    // Landmarks at (10, ±0.6); two observations, one of them between the two landmarks but
    // nearer the upper one, the other right on the upper one. Greedy gives both to the upper
    // landmark; the joint assignment gives the stray one to the lower landmark.
    let lms = [landmark(10.0, 0.6, 0.04), landmark(10.0, -0.6, 0.04)];
    let obs = [Observation::new(10.0, 0.06), Observation::new(10.0, 0.015)];
    // (association, landmarks after the update, observations of the upper / lower landmark)
    let cases = [
        (Association::GreedyMaximumLikelihood, 2, (3, 1)),
        (Association::MaximumLikelihood, 2, (2, 2)),
    ];
    for (association, want_len, want_observed) in cases {
        for algorithm in [Algorithm::FastSlam1, Algorithm::FastSlam2] {
            let mut f = filter(association, algorithm, 1, &lms);
            f.update(&obs, &mut StdRng::seed_from_u64(1));
            let map = f.best_map();
            assert_eq!(map.len(), want_len, "{association:?} {algorithm:?}");
            let observed = (map[0].1.observed, map[1].1.observed);
            assert_eq!(
                observed, want_observed,
                "{association:?} {algorithm:?}: {map:?}"
            );
        }
    }
}

#[test]
fn joint_compatibility_rejects_pairings_that_are_only_individually_compatible() {
    // Landmarks ahead (10, 0) and behind (−10, 0); each observation is 0.9 m long in range,
    // d² ≈ 20 < 25 alone, but the two together (Σd² ≈ 40) exceed the joint gate of 4 degrees of
    // freedom (≈ 30.6 at the same tail probability), so only one of them pairs.
    let lms = [landmark(10.0, 0.0, 1e-4), landmark(-10.0, 0.0, 1e-4)];
    let obs = [
        Observation::new(10.9, 0.0),
        Observation::new(10.9, std::f64::consts::PI),
    ];
    assert!((30.0..31.0).contains(&joint_gates(25.0, 2)[1]));
    for (association, want) in [
        (Association::GreedyMaximumLikelihood, 2),
        (Association::MaximumLikelihood, 3),
    ] {
        let mut f = filter(association, Algorithm::FastSlam1, 1, &lms);
        f.update(&obs, &mut StdRng::seed_from_u64(2));
        let map = f.best_map();
        assert_eq!(map.len(), want, "{association:?}: {map:?}");
    }
}

#[test]
fn sampled_association_spreads_hypotheses_over_particles() {
    // Two landmarks equally likely for the one observation: about half the particles take each,
    // and every particle's weight is the same normaliser (so the weights stay uniform).
    let lms = [landmark(10.0, 0.1, 0.04), landmark(10.0, -0.1, 0.04)];
    let mut f = filter(Association::Sampled, Algorithm::FastSlam1, 400, &lms);
    f.update(
        &[Observation::new(10.0, 0.0)],
        &mut StdRng::seed_from_u64(3),
    );
    let upper = f
        .particles()
        .iter()
        .filter(|p| p.map.get(0).is_some_and(|l| l.observed == 2))
        .count();
    assert!(
        (150..=250).contains(&upper),
        "{upper} of 400 took the upper landmark"
    );
    let w = f.weights();
    assert!(w.iter().all(|x| (x - 1.0 / 400.0).abs() < 1e-12));
    // The joint ML filter takes the same (first, on the tie) landmark in every particle.
    let mut g = filter(
        Association::MaximumLikelihood,
        Algorithm::FastSlam1,
        50,
        &lms,
    );
    g.update(
        &[Observation::new(10.0, 0.0)],
        &mut StdRng::seed_from_u64(3),
    );
    let taken: Vec<u32> = g
        .particles()
        .iter()
        .map(|p| p.map.get(0).map_or(0, |l| l.observed))
        .collect();
    assert!(taken.iter().all(|&o| o == taken[0]), "{taken:?}");
}

/// A one-particle filter on an empty map whose sensor sees 20 m within ±90°, occlusion radius
/// 0.5, with tentative landmarks confirmed after 2 observations.
fn tentative_filter(negative_evidence: bool) -> FastSlam<PoseIncrement> {
    let config = Config {
        particles: 1,
        association: Association::MaximumLikelihood,
        resample: ResampleMode::Never,
        confirm_after: 2,
        negative_evidence,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.1, 0.01)
        .with_field_of_view(PerceptualRange {
            min_range: 0.0,
            max_range: 20.0,
            half_fov: std::f64::consts::FRAC_PI_2,
        })
        .with_occlusion_radius(0.5);
    FastSlam::new(still(), sensor, config, Pose::ORIGIN).unwrap()
}

/// The `(observed, count)` of every landmark, sorted.
type Counts = Vec<(u32, i32)>;

#[test]
fn tentative_landmarks_need_a_second_sighting() {
    let seen = |f: &FastSlam<PoseIncrement>| {
        let mut v: Counts = f
            .best_map()
            .iter()
            .map(|(_, l)| (l.observed, l.count))
            .collect();
        v.sort();
        v
    };
    let mut rng = StdRng::seed_from_u64(4);
    // (scan, landmarks (observed, count) after it): a tentative landmark missed once goes; a
    // confirmed one stays (no negative evidence); one behind an observed landmark is occluded.
    let ahead = Observation::new(10.0, 0.0);
    let behind = Observation::new(15.0, 0.0);
    let aside = Observation::new(10.0, 1.0);
    let mut f = tentative_filter(false);
    let steps: [(&[Observation], Counts); 6] = [
        (&[ahead, aside], vec![(1, 1), (1, 1)]),
        (&[ahead], vec![(2, 2)]),
        (&[], vec![(2, 2)]),
        (&[behind], vec![(1, 1), (2, 2)]),
        (&[ahead], vec![(1, 1), (3, 3)]),
        (&[aside], vec![(1, 1), (3, 3)]),
    ];
    for (i, (scan, want)) in steps.iter().enumerate() {
        f.update(scan, &mut rng);
        assert_eq!(seen(&f), *want, "scan {i}");
    }
    // With negative evidence the confirmed landmark counts down when missed.
    let mut g = tentative_filter(true);
    for scan in [&[ahead][..], &[ahead], &[]] {
        g.update(scan, &mut rng);
    }
    assert_eq!(seen(&g), vec![(2, 1)]);
}

#[test]
fn occlusion_needs_a_nearer_observation_on_the_line_of_sight() {
    let obs = [Vector2::new(10.0, 0.0)];
    // (range, bearing, occluded)
    let cases = [
        (15.0, 0.0, true),
        (15.0, 0.04, true),
        (15.0, 0.06, false),
        (10.2, 0.0, false),
        (9.0, 0.0, false),
    ];
    for (r, b, want) in cases {
        assert_eq!(existence::occluded(r, b, &obs, 0.5), want, "({r}, {b})");
        assert!(!existence::occluded(r, b, &obs, 0.0));
    }
}

#[test]
fn tentative_landmarks_need_a_field_of_view() {
    let config = Config {
        confirm_after: 2,
        ..Config::default()
    };
    let sensor = RangeBearing::from_std(0.1, 0.01);
    assert!(FastSlam::new(still(), sensor, config, Pose::ORIGIN).is_err());
}

#[test]
fn fastslam2_samples_long_predictions() {
    // 50 predictions with heading noise 0.01 per step (σ 0.07 after 50): with a 0.02 limit the
    // particles spread, with ∞ they stay at one pose and carry the covariance instead; the
    // reported pose covariance counts it either way.
    let motion = PoseIncrement {
        std: Vector3::new(0.01, 0.01, 0.01),
    };
    for (limit, spread) in [(0.02, true), (f64::INFINITY, false)] {
        let config = Config {
            particles: 100,
            algorithm: Algorithm::FastSlam2,
            max_pending_heading_std: limit,
            ..Config::default()
        };
        let sensor = RangeBearing::from_std(0.1, 0.01);
        let mut f = FastSlam::new(motion, sensor, config, Pose::ORIGIN).unwrap();
        let mut rng = StdRng::seed_from_u64(5);
        for _ in 0..50 {
            f.predict(&Vector3::new(0.1, 0.0, 0.0), &mut rng);
        }
        let headings: Vec<f64> = f.particles().iter().map(|p| p.pose.theta).collect();
        let distinct = headings.iter().any(|h| (h - headings[0]).abs() > 1e-9);
        assert_eq!(distinct, spread, "limit {limit}");
        let var = f.pose_covariance()[(2, 2)];
        assert!(
            (0.5 * 0.005..=2.0 * 0.005).contains(&var),
            "limit {limit}: var {var}"
        );
    }
}

#[test]
fn ln_tau_is_the_logarithm_of_two_pi() {
    assert_eq!(LN_TAU, std::f64::consts::TAU.ln());
}

/// A deterministic stream of uniform values in `[0, 1)` (xorshift).
fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// What a scan of `map` seen from `mean` (pose covariance `pose_cov`) is associated in, with
/// `ln p0 = −10`.
fn scan_context<'a>(
    sensor: &'a RangeBearing,
    map: &'a ParticleMap,
    mean: Pose,
    pose_cov: Matrix3<f64>,
    gate: f64,
) -> Context<'a> {
    Context {
        sensor,
        map,
        mean,
        pose_cov,
        gate,
        log_p0: -10.0,
    }
}

#[test]
fn candidates_are_those_of_a_brute_force_scan_bit_for_bit() {
    // Random maps (covariances from tiny to huge, some nearly singular), poses with and without
    // pose covariance, scans of observations of landmarks and of nothing: the scan's candidates
    // (hull, box pruning, range pre-gate) are exactly the landmarks each observation's reach
    // finds near and `score` puts inside the gate, with the same scores.
    let sensor = RangeBearing::from_std(0.3, 0.03);
    let gate = 9.21;
    let mut u = uniform(0x1234_5678_9abc_def1);
    let (mut found, mut pregated) = (0, 0);
    for trial in 0..60 {
        let mut map = ParticleMap::default();
        for _ in 0..300 {
            let var = 10f64.powf(u() * 6.0 - 4.0);
            let mut lm = landmark(u() * 200.0 - 100.0, u() * 200.0 - 100.0, var);
            if trial % 3 == 0 {
                lm.cov[(0, 1)] = var * (1.0 - 1e-9);
                lm.cov[(1, 0)] = lm.cov[(0, 1)];
            }
            map.insert(lm);
        }
        let mean = Pose::new(u() * 100.0 - 50.0, u() * 100.0 - 50.0, u() * 6.0 - 3.0);
        let pose_cov = match trial % 4 {
            0 => Matrix3::zeros(),
            1 => Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, 0.01)),
            2 => Matrix3::new(1.0, 0.999, 0.0, 0.999, 1.0, 0.0, 0.0, 0.0, 1e-8),
            _ => Matrix3::from_diagonal(&Vector3::new(1e-4, 1e-4, 1e-6)),
        };
        let cx = scan_context(&sensor, &map, mean, pose_cov, gate);
        let mut scan = ScanBuffers::default();
        let landmarks: Vec<(usize, Landmark)> = map.iter().map(|(id, lm)| (id, *lm)).collect();
        for k in 0..8 {
            let z = if k % 2 == 0 {
                let (_, lm) = landmarks[(u() * landmarks.len() as f64) as usize];
                let p = sensor.predict(&mean, &lm.mean).unwrap().z;
                Vector2::new(p.x + (u() - 0.5) * 2.0, p.y + (u() - 0.5) * 0.2)
            } else {
                Vector2::new(u() * 40.0, u() * 6.0 - 3.0)
            };
            scan.observations.push((z, sensor.r));
        }
        scan.collect_candidates(&cx);
        for (i, (z, r)) in scan.observations.iter().enumerate() {
            let reach = Reach::new(&cx, r, z);
            let mut want = Vec::new();
            for (id, lm) in &landmarks {
                let near = reach.near(&lm.mean, lm.cov.trace(), 2.0 * gate);
                let Some(c) = score(&sensor, &mean, &pose_cov, r, z, *id, lm) else {
                    continue;
                };
                // The reach, a bound through the linearised Cartesian covariance, leaves out no
                // pairing of these scans that is inside the gate.
                assert!(
                    near || c.d2 > gate,
                    "trial {trial}: {id} in the gate, out of reach"
                );
                if !near {
                    continue;
                }
                let at = Scoring {
                    sensor: &sensor,
                    mean: &mean,
                    pose_cov: &pose_cov,
                };
                let within = score_within(&at, r, z, *id, lm, gate);
                if c.d2 <= gate {
                    want.push(c);
                    let w = within.expect("a pairing inside the gate is scored");
                    assert_eq!(w.log_lik.to_bits(), c.log_lik.to_bits());
                } else if within.is_none() {
                    pregated += 1;
                }
            }
            let got = &scan.candidates[i];
            assert_eq!(got.len(), want.len(), "trial {trial} observation {i}");
            for (g, w) in got.iter().zip(&want) {
                assert_eq!(g.prior.id, w.id);
                assert_eq!(g.prior.d2.to_bits(), w.d2.to_bits());
                assert_eq!(g.prior_score().log_lik.to_bits(), w.log_lik.to_bits());
            }
            found += want.len();
        }
    }
    assert!(
        found > 100 && pregated > 100,
        "{found} candidates, {pregated} pre-gated"
    );
}

#[test]
fn the_assignments_posterior_is_the_prior_conditioned_on_its_pairings() {
    // FastSLAM 2.0's proposal is the assignment's posterior: the prior conditioned on each
    // pairing in the order the assignment made it (the search's order for the joint one, fewest
    // candidates first; the scan's for the sampled one), each pairing scored at the pose its
    // predecessors left. Its log-likelihood is the sum of those pairings' and `p0` per new one.
    let sensor = RangeBearing::from_std(0.3, 0.03);
    let gate = 9.21;
    let gates = joint_gates(gate, 16);
    let mut u = uniform(0x0dd_ba11_cafe);
    let mut paired = 0;
    for trial in 0..40 {
        let mut map = ParticleMap::default();
        for _ in 0..60 {
            let lm = landmark(
                u() * 40.0 - 20.0,
                u() * 40.0 - 20.0,
                10f64.powf(u() * 2.0 - 3.0),
            );
            map.insert(lm);
        }
        let mean = Pose::new(u() * 4.0 - 2.0, u() * 4.0 - 2.0, u() * 6.0 - 3.0);
        let pose_cov = Matrix3::from_diagonal(&Vector3::new(0.3, 0.2, 0.01));
        let cx = scan_context(&sensor, &map, mean, pose_cov, gate);
        let landmarks: Vec<Landmark> = map.iter().map(|(_, lm)| *lm).collect();
        let mut scan = ScanBuffers::default();
        for k in 0..6 {
            let lm = landmarks[(u() * landmarks.len() as f64) as usize];
            let p = sensor.predict(&mean, &lm.mean).unwrap().z;
            let z = Vector2::new(p.x + (u() - 0.5), p.y + (u() - 0.5) * 0.1 * k as f64);
            scan.observations.push((z, sensor.r));
        }
        scan.collect_candidates(&cx);
        let n = scan.observations.len();
        let candidates = &scan.candidates[..n];
        let mut search_order: Vec<usize> = (0..n).collect();
        search_order.sort_by_key(|&i| candidates[i].len());
        let mut rng = StdRng::seed_from_u64(trial);
        for joint in [true, false] {
            let l = if joint {
                joint::assign(
                    &cx,
                    &scan.observations,
                    joint::Gated {
                        candidates,
                        bounds: &scan.bounds,
                    },
                    &gates,
                    10_000,
                    &mut scan.joint,
                    &mut scan.assignment,
                )
            } else {
                sample::assign(
                    &cx,
                    &scan.observations,
                    candidates,
                    &gates,
                    &mut rng,
                    &mut scan.sample,
                    &mut scan.assignment,
                )
            };
            let order: Vec<usize> = if joint {
                search_order.clone()
            } else {
                (0..n).collect()
            };
            let (mut m, mut p) = (mean, pose_cov);
            let mut sum = 0.0;
            let mut first = true;
            for &i in &order {
                let Decision::Existing(id) = scan.assignment.decisions[i] else {
                    sum += cx.log_p0;
                    continue;
                };
                let cand = candidates[i].iter().find(|c| c.prior.id == id).unwrap();
                let (z, r) = &scan.observations[i];
                let c = if first {
                    cand.prior_score()
                } else {
                    score(&sensor, &m, &p, r, z, id, &cand.lm).unwrap()
                };
                first = false;
                (m, p) = condition(&m, &p, &c);
                paired += 1;
                if joint {
                    sum += c.log_lik;
                }
            }
            let (got_m, got_p) = scan.assignment.posterior;
            let bits = |m: &Pose, p: &Matrix3<f64>| {
                ([m.x, m.y, m.theta].map(f64::to_bits), p.map(f64::to_bits))
            };
            assert_eq!(
                bits(&got_m, &got_p),
                bits(&m, &p),
                "trial {trial}, joint {joint}"
            );
            if joint {
                assert_eq!(l.to_bits(), sum.to_bits(), "trial {trial}");
            }
        }
    }
    assert!(paired > 100, "{paired} pairings");
}

#[test]
fn listed_tentative_landmarks_miss_as_the_walk_does() {
    // Two filters on the same draws, one testing its particles' listed tentative landmarks, the
    // other walking the map: a robot turning and moving among landmarks near and beyond the
    // field of view, with spurious observations (tentative landmarks that are missed or never
    // seen again): the same maps, bit for bit, at every step.
    let run = |walk: bool| {
        let config = Config {
            particles: 8,
            algorithm: Algorithm::FastSlam2,
            association: Association::MaximumLikelihood,
            confirm_after: 2,
            ..Config::default()
        };
        let sensor = RangeBearing::from_std(0.1, 0.01).with_field_of_view(PerceptualRange {
            min_range: 1.0,
            max_range: 12.0,
            half_fov: 1.2,
        });
        let motion = PoseIncrement {
            std: Vector3::new(0.02, 0.02, 0.005),
        };
        let mut f = FastSlam::new(motion, sensor, config, Pose::ORIGIN).unwrap();
        if walk {
            for p in &mut f.particles {
                p.tentative.walk_only();
            }
        }
        let mut u = uniform(77);
        let truth: Vec<Vector2<f64>> = (0..40)
            .map(|_| Vector2::new(u() * 40.0 - 20.0, u() * 40.0 - 20.0))
            .collect();
        let mut rng = StdRng::seed_from_u64(5);
        let mut pose = Pose::ORIGIN;
        let mut maps = Vec::new();
        for step in 0..120 {
            let control = Vector3::new(0.1 * (step as f64 * 0.05).cos(), 0.1, 0.05);
            pose = f.motion().predict(&pose, &control);
            let mut scan: Vec<Observation> = truth
                .iter()
                .filter_map(|m| {
                    let z = f.sensor().predict(&pose, m)?.z;
                    (z.x < 13.0 && z.y.abs() < 1.3 && u() < 0.8).then(|| Observation::new(z.x, z.y))
                })
                .collect();
            if u() < 0.5 {
                scan.push(Observation::new(1.0 + u() * 11.0, u() * 2.4 - 1.2));
            }
            f.step(&control, &scan, &mut rng);
            let bits: Vec<Vec<(usize, [u64; 2], u32)>> = f
                .particles()
                .iter()
                .map(|p| {
                    p.map
                        .iter()
                        .map(|(id, l)| (id, [l.mean.x.to_bits(), l.mean.y.to_bits()], l.observed))
                        .collect()
                })
                .collect();
            maps.push(bits);
        }
        maps
    };
    let (listed, walked) = (run(false), run(true));
    let removed = listed
        .windows(2)
        .filter(|w| w[1][0].len() < w[0][0].len())
        .count();
    assert!(removed > 0, "no tentative landmark was missed");
    for (step, (a, b)) in listed.iter().zip(&walked).enumerate() {
        assert_eq!(a, b, "step {step}");
    }
}
