//! How the nodes of a [`LandmarkMap`](super::LandmarkMap) are shared between its copies: with
//! atomic reference counts ([`Atomic`], `Arc`, the default), or with plain ones ([`Local`],
//! `Rc`) for the maps of one filter's particles, which never leave the filter apart.
//!
//! A copy-on-write update after resampling copies the root-to-leaf path and bumps the reference
//! count of every child of each copied node; dropping a particle's map takes them down again.
//! With `Arc` each of those is an atomic read-modify-write; with `Rc` it is a plain add.

use std::fmt::Debug;
use std::ops::Deref;
use std::rc::Rc;
use std::sync::Arc;

mod sealed {
    pub trait Sealed {}
}

/// The reference-counted pointer a map's nodes are shared through. Implemented by [`Atomic`]
/// and [`Local`] only.
pub trait Sharing: sealed::Sealed + Clone + Debug + Sized + 'static {
    /// The pointer to a shared node.
    type Ptr<T: Clone + Debug>: Clone + Debug + Deref<Target = T>;
    /// Whether [`Clone`] of a map shares its nodes (O(1)) rather than copying them (O(K)).
    const CLONE_SHARES: bool;
    /// A node of its own.
    fn new<T: Clone + Debug>(value: T) -> Self::Ptr<T>;
    /// The node if no other map shares it.
    fn get_mut<T: Clone + Debug>(ptr: &mut Self::Ptr<T>) -> Option<&mut T>;
    /// Whether both point to the same node.
    fn ptr_eq<T: Clone + Debug>(a: &Self::Ptr<T>, b: &Self::Ptr<T>) -> bool;
}

/// Nodes behind `Arc`: a clone of the map is O(1) and may go to another thread. The default of
/// [`LandmarkMap`](super::LandmarkMap), for maps a program keeps, passes around and snapshots.
#[derive(Debug, Clone)]
pub enum Atomic {}

/// Nodes behind `Rc`, shared only between the particles of one filter
/// ([`ParticleMap`](super::ParticleMap)): no atomic operation on the copy-on-write path. A
/// [`Clone`] of such a map copies its nodes (O(K)), so a clone never shares a node with the
/// filter's maps and can go anywhere; only the filter itself shares such maps, on resampling.
#[derive(Debug, Clone)]
pub enum Local {}

impl sealed::Sealed for Atomic {}
impl sealed::Sealed for Local {}

impl Sharing for Atomic {
    type Ptr<T: Clone + Debug> = Arc<T>;
    const CLONE_SHARES: bool = true;

    fn new<T: Clone + Debug>(value: T) -> Arc<T> {
        Arc::new(value)
    }

    fn get_mut<T: Clone + Debug>(ptr: &mut Arc<T>) -> Option<&mut T> {
        Arc::get_mut(ptr)
    }

    fn ptr_eq<T: Clone + Debug>(a: &Arc<T>, b: &Arc<T>) -> bool {
        Arc::ptr_eq(a, b)
    }
}

impl Sharing for Local {
    type Ptr<T: Clone + Debug> = Rc<T>;
    const CLONE_SHARES: bool = false;

    fn new<T: Clone + Debug>(value: T) -> Rc<T> {
        Rc::new(value)
    }

    fn get_mut<T: Clone + Debug>(ptr: &mut Rc<T>) -> Option<&mut T> {
        Rc::get_mut(ptr)
    }

    fn ptr_eq<T: Clone + Debug>(a: &Rc<T>, b: &Rc<T>) -> bool {
        Rc::ptr_eq(a, b)
    }
}
