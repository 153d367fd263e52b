//! The landmark map of one particle: a persistent (copy-on-write) balanced binary tree over
//! landmark ids, after Montemerlo et al. (2002), with `Arc`-shared nodes.
//!
//! Cloning a map is O(1) (one `Arc` increment), so resampling shares maps between the copies of
//! a particle. Reading a landmark is O(log K); changing one copies only the O(log K) nodes on the
//! path from the root to its leaf (`Arc::make_mut`), everything else stays shared with the other
//! particles. Ids are never reused, so the tree's depth is `⌈log₂(ids ever issued)⌉`.

use std::sync::Arc;

use nalgebra::{Matrix2, Vector2};

/// The largest landmark id a map accepts (keeps the tree at most 48 levels deep).
pub const MAX_ID: usize = 1 << 48;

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
    fn of(l: &Landmark) -> Self {
        Self {
            min: l.mean,
            max: l.mean,
            max_var: l.cov.trace(),
        }
    }

    fn merge(&self, o: &Bounds) -> Self {
        Self {
            min: self.min.inf(&o.min),
            max: self.max.sup(&o.max),
            max_var: self.max_var.max(o.max_var),
        }
    }

    /// Squared distance from `p` to the box (0 inside).
    fn dist2(&self, p: &Vector2<f64>) -> f64 {
        let dx = (self.min.x - p.x).max(p.x - self.max.x).max(0.0);
        let dy = (self.min.y - p.y).max(p.y - self.max.y).max(0.0);
        dx * dx + dy * dy
    }
}

#[derive(Debug, Clone)]
enum Node {
    Leaf(Landmark),
    Inner {
        ch: [Option<Arc<Node>>; 2],
        bounds: Bounds,
    },
}

fn node_bounds(n: &Node) -> Bounds {
    match n {
        Node::Leaf(l) => Bounds::of(l),
        Node::Inner { bounds, .. } => *bounds,
    }
}

/// The bounds of existing children; `None` when both are empty.
fn children_bounds(ch: &[Option<Arc<Node>>; 2]) -> Option<Bounds> {
    match (
        ch[0].as_deref().map(node_bounds),
        ch[1].as_deref().map(node_bounds),
    ) {
        (Some(a), Some(b)) => Some(a.merge(&b)),
        (a, b) => a.or(b),
    }
}

fn inner(ch: [Option<Arc<Node>>; 2]) -> Option<Node> {
    let bounds = children_bounds(&ch)?;
    Some(Node::Inner { ch, bounds })
}

/// A persistent map from landmark id to [`Landmark`].
#[derive(Debug, Clone, Default)]
pub struct LandmarkMap {
    root: Option<Arc<Node>>,
    depth: u32,
    len: usize,
    next_id: usize,
}

impl LandmarkMap {
    /// An empty map.
    pub fn new() -> Self {
        Self::default()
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

    /// Depth of the tree (number of inner levels).
    pub fn depth(&self) -> u32 {
        self.depth
    }

    fn capacity(&self) -> usize {
        1usize.checked_shl(self.depth).unwrap_or(usize::MAX)
    }

    /// The landmark with id `id`, if present. O(log K).
    pub fn get(&self, id: usize) -> Option<&Landmark> {
        if id >= self.capacity() {
            return None;
        }
        let mut node = self.root.as_deref()?;
        for level in (0..self.depth).rev() {
            match node {
                Node::Inner { ch, .. } => node = ch[(id >> level) & 1].as_deref()?,
                Node::Leaf(_) => return None,
            }
        }
        match node {
            Node::Leaf(l) => Some(l),
            Node::Inner { .. } => None,
        }
    }

    /// Adds a landmark under a fresh id and returns the id. O(log K).
    pub fn insert(&mut self, landmark: Landmark) -> usize {
        let id = self.next_id;
        self.next_id += 1;
        while id >= self.capacity() {
            if let Some(old) = self.root.take() {
                self.root = inner([Some(old), None]).map(Arc::new);
            }
            self.depth += 1;
        }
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
        while id >= self.capacity() {
            if let Some(old) = self.root.take() {
                self.root = inner([Some(old), None]).map(Arc::new);
            }
            self.depth += 1;
        }
        self.put(id, Some(landmark));
        true
    }

    /// Removes a landmark; returns whether it was present. O(log K).
    pub fn remove(&mut self, id: usize) -> bool {
        if id >= self.capacity() || self.get(id).is_none() {
            return false;
        }
        self.put(id, None);
        true
    }

    /// Changes one landmark in place (copying only the path to it if shared). Returns `false`
    /// when `id` is absent.
    pub fn update(&mut self, id: usize, f: impl FnOnce(&mut Landmark)) -> bool {
        if self.get(id).is_none() {
            return false;
        }
        let depth = self.depth;
        let mut f = Some(f);
        update_rec(&mut self.root, id, depth, &mut f)
    }

    /// Visits every landmark whose subtree may lie within reach of `p`: a subtree is skipped
    /// when the squared distance from `p` to its bounding box exceeds `reach2(max_var)`, where
    /// `max_var` is the largest covariance trace inside it. The caller applies its exact test to
    /// each visited landmark. Ids are issued in creation order, so subtrees are spatially
    /// coherent along a trajectory and a local query visits O(log K + nearby) nodes.
    pub fn visit_near(
        &self,
        p: &Vector2<f64>,
        reach2: impl Fn(f64) -> f64,
        mut visit: impl FnMut(usize, &Landmark),
    ) {
        // A depth-first walk keeps at most one pending sibling per level: a fixed stack (ids
        // below 2^48 keep the depth at most 49), so a query allocates nothing.
        let mut stack: [Option<(&Node, u32, usize)>; 2 * 50 + 2] = [None; 2 * 50 + 2];
        let mut top = 0;
        if let Some(r) = self.root.as_deref() {
            stack[0] = Some((r, self.depth, 0));
            top = 1;
        }
        while top > 0 {
            top -= 1;
            let Some((node, level, prefix)) = stack[top].take() else {
                break;
            };
            match node {
                Node::Leaf(l) => visit(prefix, l),
                Node::Inner { ch, bounds } => {
                    if bounds.dist2(p) > reach2(bounds.max_var) {
                        continue;
                    }
                    let l = level.saturating_sub(1);
                    for bit in [1usize, 0] {
                        if let Some(c) = ch[bit].as_deref() {
                            stack[top] = Some((c, l, prefix | (bit << l)));
                            top += 1;
                        }
                    }
                }
            }
        }
    }

    fn put(&mut self, id: usize, value: Option<Landmark>) {
        let depth = self.depth;
        let (added, removed) = put_rec(&mut self.root, id, depth, value);
        self.len = self.len + usize::from(added) - usize::from(removed);
    }

    /// All `(id, landmark)` pairs in id order.
    pub fn iter(&self) -> Iter<'_> {
        let mut stack = Vec::new();
        if let Some(r) = self.root.as_deref() {
            stack.push((r, self.depth, 0usize));
        }
        Iter { stack }
    }

    /// Number of tree nodes (inner and leaves) reachable from the root.
    pub fn node_count(&self) -> usize {
        self.root.as_deref().map_or(0, count_nodes)
    }

    /// Number of nodes that `self` and `other` share physically (same allocation at the same
    /// position): a measure of structural sharing.
    pub fn shared_nodes(&self, other: &LandmarkMap) -> usize {
        if self.depth != other.depth {
            return 0;
        }
        shared_rec(self.root.as_ref(), other.root.as_ref())
    }
}

/// Returns (slot was empty and is now filled, slot was filled and is now empty).
fn put_rec(
    slot: &mut Option<Arc<Node>>,
    id: usize,
    level: u32,
    value: Option<Landmark>,
) -> (bool, bool) {
    if level == 0 {
        let was = slot.is_some();
        let now = value.is_some();
        *slot = value.map(|l| Arc::new(Node::Leaf(l)));
        return (!was && now, was && !now);
    }
    if value.is_none() && slot.is_none() {
        return (false, false);
    }
    let placeholder = || {
        Arc::new(Node::Inner {
            ch: [None, None],
            bounds: Bounds::of(&EMPTY),
        })
    };
    let node = Arc::make_mut(slot.get_or_insert_with(placeholder));
    if let Node::Leaf(_) = node {
        *node = Node::Inner {
            ch: [None, None],
            bounds: Bounds::of(&EMPTY),
        };
    }
    let Node::Inner { ch, bounds } = node else {
        return (false, false);
    };
    let res = put_rec(&mut ch[(id >> (level - 1)) & 1], id, level - 1, value);
    match children_bounds(ch) {
        Some(b) => *bounds = b,
        None => *slot = None,
    }
    res
}

fn update_rec(
    slot: &mut Option<Arc<Node>>,
    id: usize,
    level: u32,
    f: &mut Option<impl FnOnce(&mut Landmark)>,
) -> bool {
    let Some(node) = slot.as_mut() else {
        return false;
    };
    match Arc::make_mut(node) {
        Node::Leaf(l) if level == 0 => match f.take() {
            Some(f) => {
                f(l);
                true
            }
            None => false,
        },
        Node::Inner { ch, bounds } if level > 0 => {
            let done = update_rec(&mut ch[(id >> (level - 1)) & 1], id, level - 1, f);
            if let Some(b) = children_bounds(ch) {
                *bounds = b;
            }
            done
        }
        _ => false,
    }
}

const EMPTY: Landmark = Landmark {
    mean: Vector2::new(0.0, 0.0),
    cov: Matrix2::new(0.0, 0.0, 0.0, 0.0),
    count: 0,
    observed: 0,
};

fn count_nodes(n: &Node) -> usize {
    match n {
        Node::Leaf(_) => 1,
        Node::Inner { ch, .. } => 1 + ch.iter().flatten().map(|c| count_nodes(c)).sum::<usize>(),
    }
}

fn shared_rec(a: Option<&Arc<Node>>, b: Option<&Arc<Node>>) -> usize {
    match (a, b) {
        (Some(a), Some(b)) if Arc::ptr_eq(a, b) => count_nodes(a),
        (Some(a), Some(b)) => match (&**a, &**b) {
            (Node::Inner { ch: ca, .. }, Node::Inner { ch: cb, .. }) => {
                shared_rec(ca[0].as_ref(), cb[0].as_ref())
                    + shared_rec(ca[1].as_ref(), cb[1].as_ref())
            }
            _ => 0,
        },
        _ => 0,
    }
}

/// Iterator over a [`LandmarkMap`] in id order.
#[derive(Debug)]
pub struct Iter<'a> {
    stack: Vec<(&'a Node, u32, usize)>,
}

impl<'a> Iterator for Iter<'a> {
    type Item = (usize, &'a Landmark);

    fn next(&mut self) -> Option<Self::Item> {
        while let Some((node, level, prefix)) = self.stack.pop() {
            match node {
                Node::Leaf(l) => return Some((prefix, l)),
                Node::Inner { ch, .. } => {
                    for bit in [1usize, 0] {
                        if let Some(c) = ch[bit].as_deref() {
                            let l = level.saturating_sub(1);
                            self.stack.push((c, l, prefix | (bit << l)));
                        }
                    }
                }
            }
        }
        None
    }
}
