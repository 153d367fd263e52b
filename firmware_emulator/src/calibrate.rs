//! The report's proximity look-up table (seed-implementation.md, "look-up table"): mean
//! readings of the 6 front sensors for a 21 mm square calibration obstacle placed on a 10 mm
//! grid in the robot frame, 11 lateral positions (−30..70 mm) × 16 ahead (−70..80 mm).
//!
//! Robot frame: x ahead, y to the left, origin at the wheel-axle centre; the square is aligned
//! with the robot and centred on the grid point. Cells where the square overlaps the body are
//! included (their readings are saturated), as the grid of the report covers them too.

use rand::rngs::StdRng;
use rand::SeedableRng;
use serde::Serialize;

use crate::error::Result;
use crate::pose::Pose;
use crate::sensors::Sensors;
use crate::world::World;

/// Side of the calibration square, mm.
pub const SQUARE_MM: usize = 21;
/// Lateral grid positions, mm (left positive).
pub const LATERAL_MM: [i32; 11] = [-30, -20, -10, 0, 10, 20, 30, 40, 50, 60, 70];
/// Ahead grid positions, mm.
pub const AHEAD_MM: [i32; 16] = [
    -70, -60, -50, -40, -30, -20, -10, 0, 10, 20, 30, 40, 50, 60, 70, 80,
];
/// Side of the calibration arena, mm: the border stays out of sensor range.
const ARENA_MM: usize = 600;

/// One grid cell of the table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LookupCell {
    /// Obstacle centre ahead of the robot, mm.
    pub ahead_mm: i32,
    /// Obstacle centre to the robot's left, mm.
    pub lateral_mm: i32,
    /// Mean readings of sensors 0..5.
    pub means: [f64; 6],
}

/// The table as written by `khepera-emu calibrate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LookupTable {
    /// Format tag: `khepera-emu-lookup/1`.
    pub format: &'static str,
    /// Side of the calibration square, mm.
    pub square_mm: usize,
    /// Sensors whose means are given, in order.
    pub sensors: [usize; 6],
    /// Noisy readings averaged per cell.
    pub samples: usize,
    /// Seed of the noise.
    pub seed: u64,
    /// Lateral positions, mm.
    pub lateral_mm: Vec<i32>,
    /// Ahead positions, mm.
    pub ahead_mm: Vec<i32>,
    /// The cells, ahead-major (all lateral positions of the first ahead position, then …).
    pub cells: Vec<LookupCell>,
}

/// A world holding only the calibration square centred at robot-frame (`ahead`, `lateral`),
/// with the robot at the arena centre facing +x.
pub fn calibration_world(ahead: f64, lateral: f64) -> Result<(World, Pose)> {
    let centre = ARENA_MM as f64 / 2.0;
    let pose = Pose::new(centre, centre, 0.0);
    let (ox, oy) = (centre + ahead, centre + lateral);
    let half = SQUARE_MM as f64 / 2.0;
    let mut cells = vec![0u8; ARENA_MM * ARENA_MM];
    for row in 0..ARENA_MM {
        let y = ARENA_MM as f64 - row as f64 - 0.5;
        if (y - oy).abs() > half {
            continue;
        }
        for col in 0..ARENA_MM {
            let x = col as f64 + 0.5;
            if (x - ox).abs() <= half {
                cells[row * ARENA_MM + col] = 255;
            }
        }
    }
    let world = World::from_cells(
        "calibration",
        ARENA_MM,
        ARENA_MM,
        &cells,
        vec![],
        vec![],
        pose,
    )?;
    Ok((world, pose))
}

/// Builds the table with `samples` noisy readings per cell.
pub fn lookup_table(sensors: &Sensors, samples: usize, seed: u64) -> Result<LookupTable> {
    let mut rng = StdRng::seed_from_u64(seed);
    let samples = samples.max(1);
    let mut cells = Vec::with_capacity(AHEAD_MM.len() * LATERAL_MM.len());
    for &ahead in &AHEAD_MM {
        for &lateral in &LATERAL_MM {
            let (world, pose) = calibration_world(f64::from(ahead), f64::from(lateral))?;
            let mut sums = [0.0f64; 6];
            for _ in 0..samples {
                let r = sensors.proximity(&world, pose, &mut rng);
                for (s, v) in sums.iter_mut().zip(r) {
                    *s += f64::from(v);
                }
            }
            cells.push(LookupCell {
                ahead_mm: ahead,
                lateral_mm: lateral,
                means: sums.map(|s| s / samples as f64),
            });
        }
    }
    Ok(LookupTable {
        format: "khepera-emu-lookup/1",
        square_mm: SQUARE_MM,
        sensors: [0, 1, 2, 3, 4, 5],
        samples,
        seed,
        lateral_mm: LATERAL_MM.to_vec(),
        ahead_mm: AHEAD_MM.to_vec(),
        cells,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_square_ahead_lights_the_front_sensors_only() {
        let t = lookup_table(&Sensors::default(), 4, 1).unwrap();
        assert_eq!(t.cells.len(), 176);
        let cell = |a, l| {
            t.cells
                .iter()
                .find(|c| c.ahead_mm == a && c.lateral_mm == l)
                .unwrap()
        };
        let front = cell(60, 0);
        assert!(
            front.means[2] > 200.0 && front.means[3] > 200.0,
            "{front:?}"
        );
        assert!(
            front.means[0] < 100.0 && front.means[5] < 100.0,
            "{front:?}"
        );
        let left = cell(0, 60);
        assert!(left.means[0] > left.means[5] + 100.0, "{left:?}");
        let far = cell(80, -30);
        assert!(far.means.iter().all(|m| *m < front.means[2]), "{far:?}");
    }
}
