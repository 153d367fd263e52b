//! Where N robots start in a world.
//!
//! Robot k (from 1) takes the world's k-th start pose (ARENA start cells, row-major). When
//! `--robots N` asks for more robots than there are start poses, each further robot goes to
//! the first point of an 80 mm lattice, scanned row by row from the arena's top-left corner
//! (x = 40, 120, …; y = height − 40, height − 120, …), where its body clears the walls, the
//! objects and the robots already placed by [`CLEARANCE_MM`]; it faces the way robot 1 does.
//! An arena with no such point left is an error that says how many robots fit.

use crate::error::{EmuError, Result};
use crate::pose::Pose;
use crate::world::World;

/// Lattice spacing of the extra robots, mm.
pub const LATTICE_MM: f64 = 80.0;
/// Free margin around an extra robot's body, mm.
pub const CLEARANCE_MM: f64 = 5.0;

/// The start poses of `count` robots of body `radius` in `world` (see the module documentation).
pub fn start_poses(world: &World, count: usize, radius: f64) -> Result<Vec<Pose>> {
    if count == 0 {
        return Err(EmuError::World("at least one robot is needed".into()));
    }
    let mut poses: Vec<Pose> = world.starts().iter().take(count).copied().collect();
    let heading = poses[0].theta;
    let (w, h) = (world.width_mm() as f64, world.height_mm() as f64);
    let half = LATTICE_MM / 2.0;
    let lattice = (0..)
        .map(|row| h - half - f64::from(row) * LATTICE_MM)
        .take_while(|y| *y > 0.0)
        .flat_map(|y| {
            (0..)
                .map(move |col| (half + f64::from(col) * LATTICE_MM, y))
                .take_while(move |(x, _)| *x < w)
        });
    let room = radius + CLEARANCE_MM;
    let mut spots = lattice.filter(|&(x, y)| world.disc_is_free(x, y, room));
    while poses.len() < count {
        let placed = poses.len();
        let spot = spots.by_ref().find(|&(x, y)| {
            poses
                .iter()
                .all(|p| (p.x - x).hypot(p.y - y) > 2.0 * radius + CLEARANCE_MM)
        });
        let Some((x, y)) = spot else {
            return Err(EmuError::World(format!(
                "room for {placed} robots in {} ({} start cells, then an {LATTICE_MM} mm lattice), \
                 {count} asked for",
                world.name(),
                world.starts().len().min(count),
            )));
        };
        poses.push(Pose::new(x, y, heading));
    }
    Ok(poses)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn extra_robots_fill_the_lattice_row_major_and_a_full_arena_is_an_error() {
        let world = World::load("empty").unwrap(); // 650 × 500, start (324.5, 250.5) facing +y
        let poses = start_poses(&world, 4, 35.0).unwrap();
        let got: Vec<(f64, f64)> = poses.iter().map(|p| (p.x, p.y)).collect();
        assert_eq!(
            got,
            vec![
                (324.5, 250.5),
                (40.0, 460.0),
                (120.0, 460.0),
                (200.0, 460.0)
            ]
        );
        assert!(poses.iter().all(|p| p.theta == poses[0].theta));
        // 8 columns × 6 rows, minus the lattice points too close to robot 1.
        let err = start_poses(&world, 60, 35.0).unwrap_err().to_string();
        assert!(err.contains("room for 45 robots"), "{err}");
    }
}
