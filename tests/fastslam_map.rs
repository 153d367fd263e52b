//! The persistent landmark map: copy-on-write semantics, structural sharing, and agreement with
//! a `BTreeMap` model under random operations.

use std::collections::BTreeMap;

use khepera::fastslam::{Landmark, LandmarkMap};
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
    // (landmarks, id to update): after the update the copies share all but depth + 1 nodes.
    for (k, id) in [
        (1usize, 0usize),
        (2, 1),
        (100, 42),
        (1000, 999),
        (4096, 0),
        (10_000, 5000),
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
        assert!(a.depth() as f64 <= (k as f64).log2().ceil() + 1e-9);
        assert_eq!(a.get(id).unwrap().count, 1);
        assert_eq!(b.get(id).unwrap().count, 2);
    }
}

#[test]
fn agrees_with_a_btreemap_model() {
    let mut rng = StdRng::seed_from_u64(11);
    let mut map = LandmarkMap::new();
    let mut model: BTreeMap<usize, Landmark> = BTreeMap::new();
    let mut snapshots: Vec<(LandmarkMap, BTreeMap<usize, Landmark>)> = Vec::new();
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
