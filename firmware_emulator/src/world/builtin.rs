//! The built-in worlds: `empty`, the report's two arenas (seed-implementation.md) and `walls`,
//! the arena of walls and obstacles that `khepera demo` maps with grid SLAM.
//!
//! Rows and columns below are 1-based as in MATLAB/KiKS (the report's for its arenas), ranges
//! inclusive; row 1 is the top (y = height − 1 .. height mm), column 1 the left (x = 0 .. 1 mm).

use super::arena::from_codes;
use super::World;
use crate::error::Result;

/// The names `--world` accepts besides a file.
pub const NAMES: [&str; 4] = ["empty", "fig11", "fig15", "walls"];

/// A rectangle of wall cells: rows `r0..=r1`, columns `c0..=c1`, 1-based.
type Block = (usize, usize, usize, usize);

struct Spec {
    width: usize,
    height: usize,
    start: (usize, usize, i32),
    blocks: &'static [Block],
}

/// KiKS's default arena size, 500 × 650 mm, robot in the middle facing +y.
const EMPTY: Spec = Spec {
    width: 650,
    height: 500,
    start: (250, 325, -90),
    blocks: &[],
};

/// "Simple sensor model" (report figures 11–14): 500 × 500 mm, one 21 mm square.
const FIG11: Spec = Spec {
    width: 500,
    height: 500,
    start: (130, 250, -270),
    blocks: &[(165, 185, 280, 300)],
};

/// "Look-up table" (report figures 15–18): 800 × 800 mm, three obstacles.
const FIG15: Spec = Spec {
    width: 800,
    height: 800,
    start: (300, 400, -270),
    blocks: &[
        (340, 360, 450, 470),
        (550, 570, 300, 380),
        (340, 400, 130, 150),
    ],
};

/// Walls and obstacles (`khepera demo`'s grid SLAM arena): 600 × 450 mm, a partition down from
/// the top wall (x 220..240, y 260..450 mm), boxes on the bottom (x 370..430, y 0..45), right
/// (x 555..600, y 190..235) and left (x 0..30, y 300..330) walls and a free-standing pillar
/// (x 360..390, y 220..250); the robot at (110.5, 110.5) mm facing down (−y), 65 mm from the
/// bottom wall. Its size is what grid SLAM can close: following its walls is a loop of about
/// 2.4 m, closed some 60 s into `explore:90` (an 800 × 600 arena's 3.5 m loop came back some
/// 80° off with a 1 % wheel error; docs/results.md, "Grid SLAM on the emulator").
const WALLS: Spec = Spec {
    width: 600,
    height: 450,
    start: (340, 111, -270),
    blocks: &[
        (1, 190, 221, 240),
        (406, 450, 371, 430),
        (216, 260, 556, 600),
        (121, 150, 1, 30),
        (201, 230, 361, 390),
    ],
};

/// The built-in world called `name`, if there is one.
pub fn builtin(name: &str) -> Option<Result<World>> {
    let spec = match name {
        "empty" => &EMPTY,
        "fig11" => &FIG11,
        "fig15" => &FIG15,
        "walls" => &WALLS,
        _ => return None,
    };
    let mut codes = vec![0i32; spec.width * spec.height];
    for &(r0, r1, c0, c1) in spec.blocks {
        for row in r0..=r1 {
            for col in c0..=c1 {
                codes[(row - 1) * spec.width + col - 1] = 1;
            }
        }
    }
    let (row, col, heading) = spec.start;
    codes[(row - 1) * spec.width + col - 1] = heading;
    Some(from_codes(name, spec.width, spec.height, &codes))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig11_matches_the_report() {
        let w = builtin("fig11").unwrap().unwrap();
        assert_eq!((w.width_mm(), w.height_mm()), (500, 500));
        // Row 165..185 → y ∈ [315, 336); column 280..300 → x ∈ [279, 300).
        let cases = [
            (279.5, 335.5, true),
            (299.5, 315.5, true),
            (278.5, 320.0, false),
            (300.5, 320.0, false),
            (290.0, 336.5, false),
            (290.0, 314.5, false),
        ];
        for (x, y, wall) in cases {
            assert_eq!(w.colour_at(x, y) != 0, wall, "({x}, {y})");
        }
        let s = w.start();
        assert!((s.x - 249.5).abs() < 1e-9 && (s.y - 370.5).abs() < 1e-9);
    }

    #[test]
    fn walls_has_its_partition_boxes_and_pillar() {
        let w = builtin("walls").unwrap().unwrap();
        assert_eq!((w.width_mm(), w.height_mm()), (600, 450));
        let cases = [
            (230.0, 449.5, true),  // the partition, from the top wall
            (230.0, 260.5, true),  // its lower end
            (230.0, 259.5, false), // below it
            (400.0, 0.5, true),    // the box on the bottom wall
            (599.5, 212.0, true),  // the box on the right wall
            (15.0, 315.0, true),   // the box on the left wall
            (375.0, 235.0, true),  // the pillar
            (375.0, 251.0, false),
            (300.0, 150.0, false),
        ];
        for (x, y, wall) in cases {
            assert_eq!(w.colour_at(x, y) != 0, wall, "({x}, {y})");
        }
        let s = w.start();
        assert!((s.x - 110.5).abs() < 1e-9 && (s.y - 110.5).abs() < 1e-9);
        assert!(
            (s.theta.sin() + 1.0).abs() < 1e-9,
            "facing down, not {}",
            s.theta
        );
    }

    #[test]
    fn every_builtin_builds_and_starts_free() {
        for name in NAMES {
            let w = builtin(name).unwrap().unwrap();
            let s = w.start();
            assert!(w.disc_is_free(s.x, s.y, 35.0), "{name}");
        }
        assert!(builtin("nope").is_none());
    }
}
