//! Spare nodes for the maps of one filter's particles: a discarded map gives back the nodes no
//! other map shares, and the copy-on-write of an update takes its copies from them, so that a
//! resampling step reuses memory instead of freeing and allocating every copied path.

use std::cell::{RefCell, RefMut};
use std::fmt::Debug;
use std::rc::Rc;

use super::{Inner, Leaf, Sharing, Tree};

/// Spare nodes of each kind kept at most (beyond it, discarded nodes are freed).
const CAPACITY: usize = 1 << 14;

/// The spare nodes, each unique (no map points to it).
#[derive(Debug)]
pub(super) struct Pool<S: Sharing> {
    leaves: Vec<S::Ptr<Leaf>>,
    inners: Vec<S::Ptr<Inner<S>>>,
}

/// The pool the maps of one filter share.
pub(super) type SharedPool<S> = Rc<RefCell<Pool<S>>>;

impl<S: Sharing> Pool<S> {
    /// An empty pool for the maps of one filter.
    pub(super) fn shared() -> SharedPool<S> {
        Rc::new(RefCell::new(Pool {
            leaves: Vec::new(),
            inners: Vec::new(),
        }))
    }

    /// How many spare nodes the pool holds.
    #[cfg(test)]
    pub(super) fn spares(&self) -> usize {
        self.leaves.len() + self.inners.len()
    }

    /// Takes back the nodes of `tree` that no other map shares (their shared children are
    /// released, as a drop would).
    pub(super) fn recycle(&mut self, tree: Tree<S>) {
        match tree {
            Tree::Leaf(mut leaf) => {
                if self.leaves.len() < CAPACITY && S::get_mut(&mut leaf).is_some() {
                    self.leaves.push(leaf);
                }
            }
            Tree::Inner(mut node) => {
                if let Some(inner) = S::get_mut(&mut node) {
                    for child in inner.ch.iter_mut().filter_map(Option::take) {
                        self.recycle(child);
                    }
                    if self.inners.len() < CAPACITY {
                        self.inners.push(node);
                    }
                }
            }
        }
    }
}

/// Where one map operation takes the nodes it copies or creates: its filter's pool, or fresh
/// allocations for a map without one (or whose pool is in use).
pub(super) struct Nodes<'a, S: Sharing>(Option<RefMut<'a, Pool<S>>>);

impl<'a, S: Sharing> Nodes<'a, S> {
    /// The nodes of a map with `pool`.
    pub(super) fn of(pool: &'a Option<SharedPool<S>>) -> Self {
        Nodes(pool.as_ref().and_then(|p| p.try_borrow_mut().ok()))
    }

    /// The leaf behind `ptr`, copied first if another map shares it.
    pub(super) fn leaf_mut<'p>(&mut self, ptr: &'p mut S::Ptr<Leaf>) -> &'p mut Leaf {
        copy_on_write::<S, _>(ptr, self.0.as_mut().map(|p| &mut p.leaves))
    }

    /// The inner node behind `ptr`, copied first if another map shares it.
    pub(super) fn inner_mut<'p>(&mut self, ptr: &'p mut S::Ptr<Inner<S>>) -> &'p mut Inner<S> {
        copy_on_write::<S, _>(ptr, self.0.as_mut().map(|p| &mut p.inners))
    }

    /// A new empty leaf.
    pub(super) fn new_leaf(&mut self) -> S::Ptr<Leaf> {
        fresh::<S, _>(Leaf::EMPTY, self.0.as_mut().map(|p| &mut p.leaves))
    }

    /// A new empty inner node.
    pub(super) fn new_inner(&mut self) -> S::Ptr<Inner<S>> {
        fresh::<S, _>(Inner::EMPTY, self.0.as_mut().map(|p| &mut p.inners))
    }
}

/// `ptr`'s node made unique: if shared, replaced by a copy in a spare (or a new allocation).
fn copy_on_write<'p, S: Sharing, T: Clone + Debug>(
    ptr: &'p mut S::Ptr<T>,
    spares: Option<&mut Vec<S::Ptr<T>>>,
) -> &'p mut T {
    if S::get_mut(ptr).is_none() {
        let copy = match spares.and_then(Vec::pop) {
            Some(mut spare) => {
                S::get_mut(&mut spare)
                    .expect("spare nodes are unique")
                    .clone_from(&**ptr);
                spare
            }
            None => S::new((**ptr).clone()),
        };
        *ptr = copy;
    }
    S::get_mut(ptr).expect("a node is unique after its copy")
}

/// A unique node holding `value`: a spare if there is one.
fn fresh<S: Sharing, T: Clone + Debug>(value: T, spares: Option<&mut Vec<S::Ptr<T>>>) -> S::Ptr<T> {
    match spares.and_then(Vec::pop) {
        Some(mut spare) => {
            *S::get_mut(&mut spare).expect("spare nodes are unique") = value;
            spare
        }
        None => S::new(value),
    }
}
