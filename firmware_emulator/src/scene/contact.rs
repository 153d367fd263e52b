//! Contact between discs in one 10 ms tick: robots and objects pushing each other, stopped by
//! walls. Position-based and deterministic (fixed order, no randomness):
//!
//! 1. The tick is cut into substeps of at most [`SUBSTEP_MM`] of travel for the fastest body,
//!    so no body ever moves more than a millimetre between two contact checks (no tunnelling:
//!    the smallest body is 16 mm in radius, a wall one cell thick).
//! 2. Each substep every body moves by its share of its free displacement; one that would enter
//!    a wall slides along it (the displacement less its part into the wall, whose direction is
//!    the gradient of the wall clearance), or else goes as far as it can and slides along x
//!    or y as a lone robot does.
//! 3. Overlapping pairs are pushed apart along the line of centres, each side taking the share
//!    of the overlap given by the other's mass (`m_other / (m_a + m_b)`); a body pushed into a
//!    wall slides along it the same way, and one that cannot move at all becomes
//!    immovable for the rest of the substep, the other side taking the whole push. A few passes
//!    over the pairs, in index order.
//! 4. Whatever still overlaps goes back to where it was at the start of the substep, until
//!    nothing overlaps: bodies never interpenetrate, whatever the speeds.

use crate::robot::body::blocked_move;
use crate::world::{Surroundings, Walls};

/// Largest travel of any body between two contact checks, mm.
pub const SUBSTEP_MM: f64 = 1.0;
/// Most substeps in a tick (a body faster than this many millimetres a tick moves in bigger
/// steps; objects are capped well below).
pub const MAX_SUBSTEPS: usize = 32;
/// Passes over the overlapping pairs in a substep.
const PASSES: usize = 4;
/// How far a disc sliding along a wall is lifted off it each substep, mm.
pub const LIFT_MM: f64 = 0.01;
/// Overlap tolerated as contact without correction, mm.
const SLOP: f64 = 1e-9;

/// One body in the tick's contact problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Mover {
    /// Centre, mm.
    pub x: f64,
    /// Centre, mm.
    pub y: f64,
    /// Free displacement over the tick, mm.
    pub dx: f64,
    /// Free displacement over the tick, mm.
    pub dy: f64,
    /// Radius, mm.
    pub radius: f64,
    /// Mass, g.
    pub mass: f64,
    /// Set when the body met a wall or another body during the tick.
    pub contact: bool,
}

fn overlap(a: &Mover, b: &Mover) -> f64 {
    a.radius + b.radius - (b.x - a.x).hypot(b.y - a.y)
}

/// Moves every body through one tick, resolving contacts (see the module documentation).
pub(crate) fn solve(walls: Walls<'_>, bodies: &mut [Mover]) {
    let longest = bodies
        .iter()
        .map(|b| b.dx.hypot(b.dy))
        .fold(0.0f64, f64::max);
    let steps = ((longest / SUBSTEP_MM).ceil() as usize).clamp(1, MAX_SUBSTEPS);
    let share = 1.0 / steps as f64;
    for _ in 0..steps {
        substep(walls, bodies, share);
    }
}

fn substep(walls: Walls<'_>, bodies: &mut [Mover], share: f64) {
    let start: Vec<(f64, f64)> = bodies.iter().map(|b| (b.x, b.y)).collect();
    for b in bodies.iter_mut() {
        let (sx, sy) = (b.dx * share, b.dy * share);
        if sx == 0.0 && sy == 0.0 {
            continue;
        }
        if walls.disc_is_free(b.x + sx, b.y + sy, b.radius) {
            b.x += sx;
            b.y += sy;
        } else {
            (b.x, b.y) = slide(walls, (b.x, b.y), (sx, sy), b.radius);
            b.contact = true;
        }
    }
    let mut pinned = vec![false; bodies.len()];
    for _ in 0..PASSES {
        if !separate(walls, bodies, &mut pinned) {
            break;
        }
    }
    settle(walls, bodies, &start);
}

/// One pass of pairwise pushes; returns whether any pair overlapped.
fn separate(walls: Walls<'_>, bodies: &mut [Mover], pinned: &mut [bool]) -> bool {
    let mut any = false;
    for i in 0..bodies.len() {
        for j in i + 1..bodies.len() {
            let depth = overlap(&bodies[i], &bodies[j]);
            if depth <= SLOP {
                continue;
            }
            any = true;
            bodies[i].contact = true;
            bodies[j].contact = true;
            let (a, b) = (bodies[i], bodies[j]);
            let dist = (b.x - a.x).hypot(b.y - a.y);
            let (nx, ny) = if dist > 0.0 {
                ((b.x - a.x) / dist, (b.y - a.y) / dist)
            } else {
                (1.0, 0.0)
            };
            let (ia, ib) = (
                if pinned[i] { 0.0 } else { 1.0 / a.mass },
                if pinned[j] { 0.0 } else { 1.0 / b.mass },
            );
            if ia + ib == 0.0 {
                continue;
            }
            let (wa, wb) = (ia / (ia + ib), ib / (ia + ib));
            push(
                walls,
                &mut bodies[i],
                &mut pinned[i],
                (-nx, -ny),
                depth * wa,
            );
            push(walls, &mut bodies[j], &mut pinned[j], (nx, ny), depth * wb);
        }
    }
    any
}

/// Moves `b` by `amount` along `n`; against a wall it goes as far as it can and slides along x
/// or y, and a body that cannot move at all is pinned.
fn push(walls: Walls<'_>, b: &mut Mover, pinned: &mut bool, n: (f64, f64), amount: f64) {
    if amount <= 0.0 {
        return;
    }
    let (dx, dy) = (n.0 * amount, n.1 * amount);
    if walls.disc_is_free(b.x + dx, b.y + dy, b.radius) {
        b.x += dx;
        b.y += dy;
        return;
    }
    b.contact = true;
    let (x, y) = slide(walls, (b.x, b.y), (dx, dy), b.radius);
    *pinned = (x, y) == (b.x, b.y);
    b.x = x;
    b.y = y;
}

/// Where a disc at `from` blocked by a wall on its way by `d` ends: the part of `d` along the
/// wall, lifted off it by [`LIFT_MM`] (the millimetre grid's wall is ridged: a disc pressed
/// into it would catch between two cell centres), or else as far as it can go, sliding along x
/// or y.
fn slide(walls: Walls<'_>, from: (f64, f64), d: (f64, f64), radius: f64) -> (f64, f64) {
    if let Some((nx, ny)) = walls.away(from.0, from.1, 2.0) {
        let into = (d.0 * nx + d.1 * ny).min(0.0);
        let (tx, ty) = (
            d.0 - into * nx + LIFT_MM * nx,
            d.1 - into * ny + LIFT_MM * ny,
        );
        if walls.disc_is_free(from.0 + tx, from.1 + ty, radius) {
            return (from.0 + tx, from.1 + ty);
        }
    }
    blocked_move(&walls, from, d, radius)
}

/// Sends bodies that still overlap something back to their substep start until none does.
fn settle(walls: Walls<'_>, bodies: &mut [Mover], start: &[(f64, f64)]) {
    loop {
        let mut changed = false;
        for i in 0..bodies.len() {
            if (bodies[i].x, bodies[i].y) == start[i] {
                continue;
            }
            let b = bodies[i];
            let blocked = !walls.disc_is_free(b.x, b.y, b.radius)
                || bodies
                    .iter()
                    .enumerate()
                    .any(|(j, o)| j != i && overlap(&b, o) > SLOP);
            if blocked {
                (bodies[i].x, bodies[i].y) = start[i];
                bodies[i].contact = true;
                changed = true;
            }
        }
        if !changed {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::World;

    fn mover(x: f64, y: f64, dx: f64, radius: f64, mass: f64) -> Mover {
        Mover {
            x,
            y,
            dx,
            dy: 0.0,
            radius,
            mass,
            contact: false,
        }
    }

    #[test]
    fn equal_bodies_head_on_stop_at_contact() {
        let world = World::load("empty").unwrap();
        let mut b = [
            mover(300.0, 250.0, 8.0, 35.0, 80.0),
            mover(375.0, 250.0, -8.0, 35.0, 80.0),
        ];
        for _ in 0..5 {
            solve(world.walls(), &mut b);
            b.iter_mut().for_each(|m| m.contact = false);
        }
        let gap = b[1].x - b[0].x;
        assert!((gap - 70.0).abs() < 1e-6, "gap {gap}");
        assert!((b[0].x + b[1].x - 675.0).abs() < 1e-6, "symmetric");
    }

    #[test]
    fn a_body_pushes_a_lighter_one_and_a_wall_stops_both() {
        let world = World::load("empty").unwrap(); // right wall at x = 650
        let mut b = [
            mover(500.0, 250.0, 8.0, 35.0, 80.0),
            mover(567.0, 250.0, 0.0, 32.0, 30.0),
        ];
        solve(world.walls(), &mut b);
        assert!(b[1].x > 567.0, "pushed: {:?}", b[1]);
        assert!(b[1].x - b[0].x >= 67.0 - 1e-9, "no overlap");
        for _ in 0..50 {
            solve(world.walls(), &mut b);
        }
        // Wall cells' centres are at x ≥ 650.5: the ball stops 32 mm short of them (a hair
        // less between two cell rows).
        assert!(b[1].x < 618.6 && b[1].x > 617.5, "{:?}", b[1]);
        assert!(b[1].x - b[0].x >= 67.0 - 1e-9, "{:?}", b);
    }

    #[test]
    fn nothing_tunnels_however_fast() {
        let world = World::load("empty").unwrap();
        let mut b = [
            mover(100.0, 250.0, 400.0, 16.0, 20.0),
            mover(200.0, 250.0, 0.0, 16.0, 20.0),
        ];
        solve(world.walls(), &mut b);
        assert!(b[0].x < b[1].x && b[1].x - b[0].x >= 32.0 - 1e-9, "{b:?}");
    }
}
