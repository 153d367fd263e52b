//! The landmark map of one particle: a persistent (copy-on-write) tree over landmark ids, after
//! Montemerlo et al. (2002), with reference-counted nodes: inner nodes of [`FANOUT`] children,
//! leaves that each hold a block of [`LEAF`] consecutive ids.
//!
//! Sharing a map is O(1) (one reference count), so resampling shares maps between the copies of
//! a particle. Reading a landmark is O(log K); changing one copies only the nodes on the path
//! from the root to its leaf (`make_mut`), everything else stays shared with the other
//! particles. The counts are atomic (`Arc`, [`Atomic`]) in a [`LandmarkMap`] and plain (`Rc`,
//! [`Local`]) in the [`ParticleMap`]s of a filter's particles, whose sharing the filter keeps
//! to itself. Ids are never reused, so the tree's depth is `⌈log₁₆(ids ever issued / LEAF)⌉`:
//! 1 up to 256 ids, 3 up to 65,536. A map of up to [`LEAF`] ids is one flat array. Wide nodes
//! keep the path short (three inner nodes at K = 10,000 instead of ten binary ones): fewer
//! nodes to walk, allocate and free per changed landmark, for more child pointers copied and
//! reference-counted per node.

use nalgebra::{Matrix2, Vector2};

use super::geometry::box_dist2;

mod pool;
mod sharing;

use pool::{Nodes, Pool, SharedPool};

pub use sharing::{Atomic, Local, Sharing};

/// The largest landmark id a map accepts (keeps the tree at most 12 levels deep).
pub const MAX_ID: usize = 1 << 48;

/// The ids one leaf holds (a power of two up to 32: the low bits of an id pick its slot).
pub const LEAF: usize = 1 << LEAF_BITS;
const LEAF_BITS: u32 = 4;

/// The children of an inner node (a power of two: the next bits of an id pick the child).
pub const FANOUT: usize = 1 << FAN_BITS;
const FAN_BITS: u32 = 4;

/// One landmark's Gaussian estimate and its existence counter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Landmark {
    /// Mean position.
    pub mean: Vector2<f64>,
    /// Position covariance.
    pub cov: Matrix2<f64>,
    /// Existence counter: +1 per observation, −1 per miss inside the perceptual range.
    pub count: i32,
    /// How many times the landmark was observed (never decremented).
    pub observed: u32,
}

/// Summary of a subtree: the bounding box of its landmarks' means and their largest covariance
/// trace, so that spatial queries can skip whole subtrees.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    min: Vector2<f64>,
    max: Vector2<f64>,
    max_var: f64,
}

impl Bounds {
    /// Bounds that no query prunes.
    const EVERYWHERE: Bounds = Bounds {
        min: Vector2::new(f64::NEG_INFINITY, f64::NEG_INFINITY),
        max: Vector2::new(f64::INFINITY, f64::INFINITY),
        max_var: f64::INFINITY,
    };

    #[inline]
    fn merge(&self, o: &Bounds) -> Self {
        Self {
            min: self.min.inf(&o.min),
            max: self.max.sup(&o.max),
            max_var: self.max_var.max(o.max_var),
        }
    }

    /// Squared distance from `p` to the box (0 inside).
    fn dist2(&self, p: &Vector2<f64>) -> f64 {
        box_dist2(&self.min, &self.max, p)
    }
}

/// A block of [`LEAF`] consecutive ids: the present ones' bits in `present`.
#[derive(Debug, Clone)]
struct Leaf {
    present: u32,
    slots: [Landmark; LEAF],
    bounds: Bounds,
}

impl Leaf {
    const EMPTY: Leaf = Leaf {
        present: 0,
        slots: [EMPTY; LEAF],
        bounds: Bounds {
            min: Vector2::new(0.0, 0.0),
            max: Vector2::new(0.0, 0.0),
            max_var: 0.0,
        },
    };

    fn get(&self, slot: usize) -> Option<&Landmark> {
        (self.present >> slot & 1 == 1).then(|| &self.slots[slot])
    }

    /// The present slots in increasing order.
    fn slots(&self) -> impl Iterator<Item = (usize, &Landmark)> {
        let mut bits = self.present;
        std::iter::from_fn(move || {
            (bits != 0).then(|| {
                let i = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                (i, &self.slots[i])
            })
        })
    }

    /// The bounding box of the present slots' means and their largest covariance trace, in
    /// slot order. A landmark with a NaN mean or trace makes the bounds cover the plane, since
    /// a NaN in the comparisons could drop the leaf's other landmarks from them (every query
    /// then visits that landmark, and no exact test accepts it).
    fn update_bounds(&mut self) {
        let mut slots = self.slots().map(|(_, l)| (l.mean, l.cov.trace()));
        let Some((first, first_var)) = slots.next() else {
            return;
        };
        let (mut min, mut max, mut max_var) = (first, first, first_var);
        let mut nan = first.x.is_nan() | first.y.is_nan() | first_var.is_nan();
        for (m, var) in slots {
            nan |= m.x.is_nan() | m.y.is_nan() | var.is_nan();
            min = min.inf(&m);
            max = max.sup(&m);
            max_var = max_var.max(var);
        }
        self.bounds = if nan {
            Bounds::EVERYWHERE
        } else {
            Bounds { min, max, max_var }
        };
    }
}

/// An inner node: up to [`FANOUT`] subtrees, one per value of the id's bits at its level.
#[derive(Debug, Clone)]
struct Inner<S: Sharing> {
    ch: [Option<Tree<S>>; FANOUT],
    bounds: Bounds,
}

impl<S: Sharing> Inner<S> {
    const EMPTY: Self = Inner {
        ch: [const { None }; FANOUT],
        bounds: Leaf::EMPTY.bounds,
    };
}

/// A subtree: inner nodes down to the leaf level, leaves there.
#[derive(Debug, Clone)]
enum Tree<S: Sharing> {
    Inner(S::Ptr<Inner<S>>),
    Leaf(S::Ptr<Leaf>),
}

impl<S: Sharing> Tree<S> {
    #[inline]
    fn bounds(&self) -> &Bounds {
        match self {
            Tree::Inner(n) => &n.bounds,
            Tree::Leaf(l) => &l.bounds,
        }
    }

    fn ptr_eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Tree::Inner(a), Tree::Inner(b)) => S::ptr_eq(a, b),
            (Tree::Leaf(a), Tree::Leaf(b)) => S::ptr_eq(a, b),
            _ => false,
        }
    }
}

/// The bounds of existing children; `None` when all are empty.
#[inline]
fn children_bounds<S: Sharing>(ch: &[Option<Tree<S>>; FANOUT]) -> Option<Bounds> {
    let mut it = ch.iter().flatten();
    let first = *it.next()?.bounds();
    Some(it.fold(first, |b, t| b.merge(t.bounds())))
}

/// The lowest id bit that picks a child below an inner node at `level` (1 = just above the
/// leaves).
fn child_shift(level: u32) -> u32 {
    LEAF_BITS + (level - 1) * FAN_BITS
}

/// The child of `id` below an inner node at `level`.
fn child_index(id: usize, level: u32) -> usize {
    (id >> child_shift(level)) & (FANOUT - 1)
}

/// A persistent map from landmark id to [`Landmark`], its nodes shared between copies through
/// `S` ([`Atomic`] by default; the filter's particles hold [`ParticleMap`]s).
#[derive(Debug)]
pub struct LandmarkMap<S: Sharing = Atomic> {
    root: Option<Tree<S>>,
    depth: u32,
    len: usize,
    next_id: usize,
    /// Updates leave the subtrees' bounding boxes as they were (a filter that never queries by
    /// position); the spatial queries then visit every landmark.
    unindexed: bool,
    /// The spare nodes of the filter this map belongs to (`None` outside a filter, and in
    /// every [`Atomic`] map).
    pool: Option<SharedPool<S>>,
}

impl ParticleMap {
    /// This map with a pool of spare nodes of its own, which its shares use too.
    pub(crate) fn pooled(mut self) -> Self {
        self.pool = Some(Pool::shared());
        self
    }
}

impl LandmarkMap {
    /// An empty map (an empty [`ParticleMap`] is its `default()`).
    pub fn new() -> Self {
        Self::default()
    }
}

impl<S: Sharing> LandmarkMap<S> {
    /// A copy that shares every node with `self` (O(1)), whatever `S`. For a [`ParticleMap`]
    /// only the filter may call it: the two must stay on one thread (see its `Send`).
    pub(crate) fn share(&self) -> Self {
        let mut map = self.with_root(self.root.clone());
        map.pool = self.pool.clone();
        map
    }

    /// A copy of every node into a map of the other sharing (O(K)); it shares nothing with
    /// `self`, not even a pool.
    pub fn deep_copy<T: Sharing>(&self) -> LandmarkMap<T> {
        self.with_root(self.root.as_ref().map(copy_tree))
    }

    /// This map's fields around the tree `root`.
    fn with_root<T: Sharing>(&self, root: Option<Tree<T>>) -> LandmarkMap<T> {
        LandmarkMap {
            root,
            depth: self.depth,
            len: self.len,
            next_id: self.next_id,
            unindexed: self.unindexed,
            pool: None,
        }
    }

    /// Number of landmarks present.
    pub fn len(&self) -> usize {
        self.len
    }

    /// True when the map holds no landmark.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The id the next [`insert`](Self::insert) will return.
    pub fn next_id(&self) -> usize {
        self.next_id
    }

    /// Depth of the tree (number of inner levels above the leaves).
    pub fn depth(&self) -> u32 {
        self.depth
    }

    /// Stops keeping the bounding boxes up to date on [`update`](Self::update), for a map that
    /// is read by id only (the filter's known association without existence rules): saves the
    /// boxes' recomputation on every update. [`visit_near`](Self::visit_near) stays correct but
    /// visits every landmark. Not undone; a clone keeps it.
    pub(crate) fn drop_spatial_index(&mut self) {
        self.unindexed = true;
    }

    fn capacity(&self) -> usize {
        1usize
            .checked_shl(LEAF_BITS + self.depth * FAN_BITS)
            .unwrap_or(usize::MAX)
    }

    /// The landmark with id `id`, if present. O(log K).
    pub fn get(&self, id: usize) -> Option<&Landmark> {
        if id >= self.capacity() {
            return None;
        }
        let mut node = self.root.as_ref()?;
        for level in (1..=self.depth).rev() {
            match node {
                Tree::Inner(n) => node = n.ch[child_index(id, level)].as_ref()?,
                Tree::Leaf(_) => return None,
            }
        }
        match node {
            Tree::Leaf(l) => l.get(id & (LEAF - 1)),
            Tree::Inner(_) => None,
        }
    }

    /// The landmark `id` if [`visit_boxes`](Self::visit_boxes) with `prune` would visit it:
    /// present, and no box on its path pruned. O(log K).
    pub(crate) fn get_unpruned(
        &self,
        id: usize,
        prune: impl Fn(&Vector2<f64>, &Vector2<f64>, f64) -> bool,
    ) -> Option<&Landmark> {
        if id >= self.capacity() {
            return None;
        }
        let pruned = |node: &Tree<S>| {
            let b = node.bounds();
            !self.unindexed && prune(&b.min, &b.max, b.max_var)
        };
        let mut node = self.root.as_ref()?;
        for level in (1..=self.depth).rev() {
            match node {
                Tree::Inner(n) if !pruned(node) => node = n.ch[child_index(id, level)].as_ref()?,
                _ => return None,
            }
        }
        match node {
            Tree::Leaf(l) if !pruned(node) => l.get(id & (LEAF - 1)),
            _ => None,
        }
    }

    /// Adds a landmark under a fresh id and returns the id. O(log K).
    pub fn insert(&mut self, landmark: Landmark) -> usize {
        let id = self.next_id;
        self.next_id += 1;
        self.grow_to(id);
        self.put(id, Some(landmark));
        id
    }

    /// Inserts or replaces the landmark with a caller-chosen id (known data association); ids
    /// issued by [`insert`](Self::insert) afterwards start above it. O(log K). Returns `false`
    /// (and changes nothing) for an id above [`MAX_ID`].
    pub fn set(&mut self, id: usize, landmark: Landmark) -> bool {
        if id > MAX_ID {
            return false;
        }
        if id >= self.next_id {
            self.next_id = id + 1;
        }
        self.grow_to(id);
        self.put(id, Some(landmark));
        true
    }

    /// Adds levels above the root until `id` fits.
    fn grow_to(&mut self, id: usize) {
        while id >= self.capacity() {
            if let Some(old) = self.root.take() {
                let bounds = *old.bounds();
                let mut inner = Inner::EMPTY;
                inner.bounds = bounds;
                inner.ch[0] = Some(old);
                self.root = Some(Tree::Inner(S::new(inner)));
            }
            self.depth += 1;
        }
    }

    /// Removes a landmark; returns whether it was present. O(log K).
    pub fn remove(&mut self, id: usize) -> bool {
        if self.get(id).is_none() {
            return false;
        }
        self.put(id, None);
        true
    }

    /// Changes one landmark in place (copying only the path to it if shared). Returns `false`
    /// when `id` is absent.
    pub fn update(&mut self, id: usize, f: impl FnOnce(&mut Landmark)) -> bool {
        if id >= self.capacity() {
            return false;
        }
        let (depth, bounds) = (self.depth, !self.unindexed);
        match self.root.as_mut() {
            Some(root) => update_rec(root, id, depth, bounds, f, &mut Nodes::of(&self.pool)),
            None => false,
        }
    }

    /// Changes the landmarks `ids` (sorted, absent ones skipped) in one walk: each node on their
    /// paths is copied at most once if shared and its box recomputed once. `f` gets the index
    /// into `ids` and the landmark; an id listed twice gets `f` twice, in order. Returns how
    /// many of `ids` were present.
    pub fn update_sorted(
        &mut self,
        ids: &[usize],
        mut f: impl FnMut(usize, &mut Landmark),
    ) -> usize {
        debug_assert!(ids.windows(2).all(|w| w[0] <= w[1]), "ids not sorted");
        let ids = &ids[..ids.partition_point(|&id| id < self.capacity())];
        let (depth, bounds) = (self.depth, !self.unindexed);
        match self.root.as_mut() {
            Some(root) if !ids.is_empty() => {
                let nodes = &mut Nodes::of(&self.pool);
                update_sorted_rec(root, ids, 0, depth, bounds, &mut f, nodes)
            }
            _ => 0,
        }
    }

    /// Visits every landmark whose subtree may lie within reach of `p`: a subtree is skipped
    /// when the squared distance from `p` to its bounding box exceeds `reach2(max_var)`, where
    /// `max_var` is the largest covariance trace inside it. The caller applies its exact test to
    /// each visited landmark. Landmarks are visited in id order. Ids are issued in creation
    /// order, so subtrees are spatially coherent along a trajectory and a local query visits
    /// O(log K + nearby) nodes. Allocates nothing.
    pub fn visit_near(
        &self,
        p: &Vector2<f64>,
        reach2: impl Fn(f64) -> f64,
        visit: impl FnMut(usize, &Landmark),
    ) {
        let far = |min: &Vector2<f64>, max: &Vector2<f64>, max_var: f64| {
            let b = Bounds {
                min: *min,
                max: *max,
                max_var,
            };
            b.dist2(p) > reach2(max_var)
        };
        self.visit_boxes(far, visit);
    }

    /// Visits, in id order, every landmark except those of the subtrees whose bounding box
    /// `prune` rejects (called with the box's lower and upper corners and the largest covariance
    /// trace inside it): the general form of [`visit_near`](Self::visit_near) for callers whose region is not
    /// a disc. Allocates nothing.
    pub(crate) fn visit_boxes(
        &self,
        prune: impl Fn(&Vector2<f64>, &Vector2<f64>, f64) -> bool,
        mut visit: impl FnMut(usize, &Landmark),
    ) {
        match &self.root {
            Some(r) if self.unindexed => {
                let none = |_: &Vector2<f64>, _: &Vector2<f64>, _: f64| false;
                visit_rec(r, self.depth, 0, &none, &mut visit);
            }
            Some(r) => visit_rec(r, self.depth, 0, &prune, &mut visit),
            None => {}
        }
    }

    fn put(&mut self, id: usize, value: Option<Landmark>) {
        let depth = self.depth;
        let nodes = &mut Nodes::of(&self.pool);
        let (added, removed) = put_rec(&mut self.root, id, depth, value, nodes);
        self.len = self.len + usize::from(added) - usize::from(removed);
    }

    /// All `(id, landmark)` pairs in id order.
    pub fn iter(&self) -> Iter<'_, S> {
        let mut stack = Vec::new();
        if let Some(r) = &self.root {
            stack.push((r, self.depth, 0usize));
        }
        Iter { stack, leaf: None }
    }

    /// Number of tree nodes (inner and leaves) reachable from the root.
    pub fn node_count(&self) -> usize {
        self.root.as_ref().map_or(0, count_nodes::<S>)
    }

    /// Whether `other` is this map node for node (the two share their root), so that they hold
    /// the same landmarks. O(1).
    pub(crate) fn is_same(&self, other: &Self) -> bool {
        let roots = match (&self.root, &other.root) {
            (None, None) => true,
            (Some(a), Some(b)) => a.ptr_eq(b),
            _ => false,
        };
        roots
            && (self.depth, self.len, self.next_id, self.unindexed)
                == (other.depth, other.len, other.next_id, other.unindexed)
    }

    /// Number of nodes that `self` and `other` share physically (same allocation at the same
    /// position): a measure of structural sharing.
    pub fn shared_nodes(&self, other: &Self) -> usize {
        if self.depth != other.depth {
            return 0;
        }
        shared_rec(self.root.as_ref(), other.root.as_ref())
    }
}

/// The maps of a filter's particles: nodes shared without atomic operations. A clone is a
/// deep copy (see [`Local`]).
pub type ParticleMap = LandmarkMap<Local>;

impl<S: Sharing> Default for LandmarkMap<S> {
    fn default() -> Self {
        Self {
            root: None,
            depth: 0,
            len: 0,
            next_id: 0,
            unindexed: false,
            pool: None,
        }
    }
}

impl<S: Sharing> Clone for LandmarkMap<S> {
    /// O(1) sharing every node for [`Atomic`]; an O(K) copy of every node for [`Local`].
    fn clone(&self) -> Self {
        if S::CLONE_SHARES {
            self.share()
        } else {
            self.deep_copy()
        }
    }
}

impl<S: Sharing> Drop for LandmarkMap<S> {
    /// Gives the nodes no other map shares back to the filter's pool, if there is one.
    fn drop(&mut self) {
        if let Some(pool) = &self.pool {
            if let (Some(root), Ok(mut pool)) = (self.root.take(), pool.try_borrow_mut()) {
                pool.recycle(root);
            }
        }
    }
}

// SAFETY: the `Rc` counts of a `ParticleMap`'s nodes and of its pool (and the pool's `RefCell`)
// are touched only by `share`, by the copy-on-write and pool of methods taking `&mut self`, and
// by drops. `Clone` copies every node and takes no pool, and reads touch neither, so any number
// of threads may read one map (`Sync`). Maps that share nodes or a pool come only from `share`,
// which the crate calls on the particles of one `FastSlam` (and its scratch), from methods
// taking `&mut FastSlam` or owning it; the filter is not `Clone` and hands out no owned particle
// or map, so every map sharing a node or a pool is inside the same filter and moves with it
// (`Send`).
unsafe impl Send for LandmarkMap<Local> {}
// SAFETY: see `Send` above.
unsafe impl Sync for LandmarkMap<Local> {}
// SAFETY: the impls above replace the automatic ones for every `S`; for `Atomic` these are the
// automatic impls again, their bounds checked by the compiler (`Arc`-shared plain data).
// Their pool is always `None` (only `ParticleMap::pooled` makes one).
unsafe impl Send for LandmarkMap<Atomic> where Option<Tree<Atomic>>: Send {}
// SAFETY: see `Send` above.
unsafe impl Sync for LandmarkMap<Atomic> where Option<Tree<Atomic>>: Sync {}

/// A copy of `tree`'s every node under the sharing `T`.
fn copy_tree<S: Sharing, T: Sharing>(tree: &Tree<S>) -> Tree<T> {
    match tree {
        Tree::Leaf(l) => Tree::Leaf(T::new(Leaf::clone(l))),
        Tree::Inner(n) => {
            let mut inner = Inner::EMPTY;
            inner.bounds = n.bounds;
            for (to, from) in inner.ch.iter_mut().zip(&n.ch) {
                *to = from.as_ref().map(copy_tree);
            }
            Tree::Inner(T::new(inner))
        }
    }
}

fn visit_rec<S: Sharing>(
    node: &Tree<S>,
    level: u32,
    prefix: usize,
    prune: &impl Fn(&Vector2<f64>, &Vector2<f64>, f64) -> bool,
    visit: &mut impl FnMut(usize, &Landmark),
) {
    let b = node.bounds();
    if prune(&b.min, &b.max, b.max_var) {
        return;
    }
    match node {
        Tree::Leaf(l) => {
            for (i, lm) in l.slots() {
                visit(prefix | i, lm);
            }
        }
        Tree::Inner(n) => {
            let shift = child_shift(level);
            for (i, c) in n.ch.iter().enumerate() {
                if let Some(c) = c {
                    visit_rec(c, level - 1, prefix | (i << shift), prune, visit);
                }
            }
        }
    }
}

/// Returns (slot was empty and is now filled, slot was filled and is now empty).
fn put_rec<S: Sharing>(
    slot: &mut Option<Tree<S>>,
    id: usize,
    level: u32,
    value: Option<Landmark>,
    nodes: &mut Nodes<S>,
) -> (bool, bool) {
    if value.is_none() && slot.is_none() {
        return (false, false);
    }
    if level == 0 {
        let mut leaf = match slot.take() {
            Some(Tree::Leaf(l)) => l,
            _ => nodes.new_leaf(),
        };
        let l = nodes.leaf_mut(&mut leaf);
        let i = id & (LEAF - 1);
        let was = l.present >> i & 1 == 1;
        let now = value.is_some();
        if let Some(v) = value {
            l.slots[i] = v;
            l.present |= 1 << i;
        } else {
            l.present &= !(1 << i);
        }
        if l.present != 0 {
            l.update_bounds();
            *slot = Some(Tree::Leaf(leaf));
        }
        return (!was && now, was && !now);
    }
    let mut node = match slot.take() {
        Some(Tree::Inner(n)) => n,
        _ => nodes.new_inner(),
    };
    let n = nodes.inner_mut(&mut node);
    let res = put_rec(
        &mut n.ch[child_index(id, level)],
        id,
        level - 1,
        value,
        nodes,
    );
    if let Some(b) = children_bounds(&n.ch) {
        n.bounds = b;
        *slot = Some(Tree::Inner(node));
    }
    res
}

/// Applies `f` to landmark `id` below `node`, recomputing the bounding boxes on the path when
/// `bounds`.
fn update_rec<S: Sharing>(
    node: &mut Tree<S>,
    id: usize,
    level: u32,
    bounds: bool,
    f: impl FnOnce(&mut Landmark),
    nodes: &mut Nodes<S>,
) -> bool {
    match node {
        Tree::Leaf(leaf) if level == 0 => {
            let i = id & (LEAF - 1);
            if leaf.present >> i & 1 == 0 {
                return false;
            }
            let l = nodes.leaf_mut(leaf);
            f(&mut l.slots[i]);
            if bounds {
                l.update_bounds();
            }
            true
        }
        Tree::Inner(inner) if level > 0 => {
            let n = nodes.inner_mut(inner);
            let Some(c) = n.ch[child_index(id, level)].as_mut() else {
                return false;
            };
            let done = update_rec(c, id, level - 1, bounds, f, nodes);
            if bounds {
                if let Some(b) = children_bounds(&n.ch) {
                    n.bounds = b;
                }
            }
            done
        }
        _ => false,
    }
}

/// [`LandmarkMap::update_sorted`] below `node`: `ids` (sorted, all below `node`) start at index
/// `first` of the caller's list.
fn update_sorted_rec<S: Sharing>(
    node: &mut Tree<S>,
    ids: &[usize],
    first: usize,
    level: u32,
    bounds: bool,
    f: &mut impl FnMut(usize, &mut Landmark),
    nodes: &mut Nodes<S>,
) -> usize {
    match node {
        Tree::Leaf(leaf) if level == 0 => {
            let present = |id: &usize| leaf.present >> (id & (LEAF - 1)) & 1 == 1;
            if !ids.iter().any(present) {
                return 0;
            }
            let l = nodes.leaf_mut(leaf);
            let mut n = 0;
            for (k, id) in ids.iter().enumerate() {
                let i = id & (LEAF - 1);
                if l.present >> i & 1 == 1 {
                    f(first + k, &mut l.slots[i]);
                    n += 1;
                }
            }
            if bounds {
                l.update_bounds();
            }
            n
        }
        Tree::Inner(inner) if level > 0 => {
            let n = nodes.inner_mut(inner);
            let (mut done, mut at) = (0, 0);
            while at < ids.len() {
                let child = child_index(ids[at], level);
                let len = ids[at..].partition_point(|&id| child_index(id, level) == child);
                if let Some(c) = n.ch[child].as_mut() {
                    let chunk = &ids[at..at + len];
                    done += update_sorted_rec(c, chunk, first + at, level - 1, bounds, f, nodes);
                }
                at += len;
            }
            if bounds {
                if let Some(b) = children_bounds(&n.ch) {
                    n.bounds = b;
                }
            }
            done
        }
        _ => 0,
    }
}

const EMPTY: Landmark = Landmark {
    mean: Vector2::new(0.0, 0.0),
    cov: Matrix2::new(0.0, 0.0, 0.0, 0.0),
    count: 0,
    observed: 0,
};

fn count_nodes<S: Sharing>(n: &Tree<S>) -> usize {
    match n {
        Tree::Leaf(_) => 1,
        Tree::Inner(n) => 1 + n.ch.iter().flatten().map(count_nodes::<S>).sum::<usize>(),
    }
}

fn shared_rec<S: Sharing>(a: Option<&Tree<S>>, b: Option<&Tree<S>>) -> usize {
    match (a, b) {
        (Some(a), Some(b)) if a.ptr_eq(b) => count_nodes(a),
        (Some(Tree::Inner(a)), Some(Tree::Inner(b))) => (a.ch.iter().zip(&b.ch))
            .map(|(a, b)| shared_rec(a.as_ref(), b.as_ref()))
            .sum(),
        _ => 0,
    }
}

/// Iterator over a [`LandmarkMap`] in id order.
#[derive(Debug)]
pub struct Iter<'a, S: Sharing = Atomic> {
    stack: Vec<(&'a Tree<S>, u32, usize)>,
    /// The leaf being walked: it, its first id and the slots still to visit.
    leaf: Option<(&'a Leaf, usize, u32)>,
}

impl<'a, S: Sharing> Iterator for Iter<'a, S> {
    type Item = (usize, &'a Landmark);

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if let Some((leaf, base, bits)) = &mut self.leaf {
                if *bits != 0 {
                    let i = bits.trailing_zeros() as usize;
                    *bits &= *bits - 1;
                    return Some((*base | i, &leaf.slots[i]));
                }
                self.leaf = None;
            }
            let (node, level, prefix) = self.stack.pop()?;
            match node {
                Tree::Leaf(l) => self.leaf = Some((l, prefix, l.present)),
                Tree::Inner(n) => {
                    let shift = child_shift(level);
                    for (i, c) in n.ch.iter().enumerate().rev() {
                        if let Some(c) = c {
                            self.stack.push((c, level - 1, prefix | (i << shift)));
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use rand::{rngs::StdRng, RngExt, SeedableRng};

    use super::*;

    fn at(x: f64) -> Landmark {
        Landmark {
            mean: Vector2::new(x, -x),
            cov: Matrix2::identity(),
            ..EMPTY
        }
    }

    #[test]
    fn pooled_maps_reuse_dropped_nodes_and_never_one_still_in_use() {
        let mut rng = StdRng::seed_from_u64(9);
        let mut base = ParticleMap::default().pooled();
        for i in 0..300 {
            base.insert(at(i as f64));
        }
        let model: BTreeMap<usize, Landmark> = base.iter().map(|(i, l)| (i, *l)).collect();
        let mut live = vec![(base.share(), model)];
        let mut reused = 0;
        for step in 0..3000 {
            let from = rng.random_range(0..live.len());
            let (mut map, mut model) = (live[from].0.share(), live[from].1.clone());
            let before = map.pool.as_ref().unwrap().borrow().spares();
            let id = rng.random_range(0..map.next_id() + 3);
            match rng.random_range(0..4u32) {
                0 => {
                    let i = map.insert(at(step as f64));
                    model.insert(i, at(step as f64));
                }
                1 => assert_eq!(map.remove(id), model.remove(&id).is_some()),
                2 => {
                    let ids = [id / 2, id];
                    map.update_sorted(&ids, |_, l| l.count += 1);
                    for i in ids {
                        if let Some(l) = model.get_mut(&i) {
                            l.count += 1;
                        }
                    }
                }
                _ => {
                    assert!(map.set(id, at(-(step as f64))));
                    model.insert(id, at(-(step as f64)));
                }
            }
            reused += before.saturating_sub(map.pool.as_ref().unwrap().borrow().spares());
            live.push((map, model));
            if live.len() > 6 {
                // Drops a map: its unshared nodes go back to the pool.
                live.swap_remove(rng.random_range(0..live.len()));
            }
        }
        for (map, model) in &live {
            assert_eq!(map.len(), model.len());
            assert!(map
                .iter()
                .map(|(i, l)| (i, *l))
                .eq(model.iter().map(|(i, l)| (*i, *l))));
        }
        assert!(base.iter().all(|(i, l)| l.mean.x == i as f64));
        assert!(
            reused > 1000,
            "the copies came from the pool ({reused} spares used)"
        );
    }

    #[test]
    fn a_landmark_with_nan_never_hides_its_neighbours() {
        // A NaN mean or covariance must not shrink a box's bounds below its other landmarks.
        let mut map = LandmarkMap::new();
        for i in 0..300 {
            let mut lm = Landmark {
                mean: Vector2::new(i as f64, (i % 7) as f64),
                cov: Matrix2::identity() * 0.01,
                ..EMPTY
            };
            match i % 37 {
                5 => lm.mean.x = f64::NAN,
                11 => lm.mean.y = f64::NAN,
                17 => lm.cov[(1, 1)] = f64::NAN,
                _ => {}
            }
            map.insert(lm);
        }
        for q in 0..60 {
            let p = Vector2::new(q as f64 * 5.1, (q % 5) as f64);
            let within = |lm: &Landmark| (lm.mean - p).norm_squared() <= 9.0;
            let mut found = Vec::new();
            map.visit_near(
                &p,
                |v| 9.0 + v,
                |id, lm| {
                    if within(lm) {
                        found.push(id);
                    }
                },
            );
            let all: Vec<usize> = map
                .iter()
                .filter(|(_, l)| within(l))
                .map(|(i, _)| i)
                .collect();
            assert_eq!(found, all, "query at {p:?}");
        }
    }

    #[test]
    fn a_map_without_the_index_still_finds_moved_landmarks() {
        let mut map = LandmarkMap::new();
        for i in 0..40 {
            map.insert(Landmark {
                mean: Vector2::new(i as f64, 0.0),
                cov: Matrix2::identity(),
                ..EMPTY
            });
        }
        map.drop_spatial_index();
        // Moved far from where the boxes were last computed.
        assert!(map.update(3, |l| l.mean = Vector2::new(500.0, 500.0)));
        let mut near = Vec::new();
        map.visit_near(
            &Vector2::new(500.0, 500.0),
            |_| 4.0,
            |id, lm| {
                if (lm.mean - Vector2::new(500.0, 500.0)).norm_squared() <= 4.0 {
                    near.push(id);
                }
            },
        );
        assert_eq!(near, vec![3]);
    }
}
