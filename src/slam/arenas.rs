//! Arenas built for grid SLAM (the tests and `khepera demo` write them as KiKS ARENA files for
//! `khepera-emu --world FILE`).
//!
//! [`walls`]: a 600 × 450 mm arena with a partition wall from the top, a box on the bottom
//! wall, one on the right wall, one on the left wall and a free-standing pillar, the robot
//! starting at (110, 110) mm facing down (−y), 65 mm from the bottom wall. Coordinates are the
//! emulator's world frame (x right, y up from the bottom-left corner, mm).
//!
//! Its size is set by what grid SLAM can close: following its walls is a loop of about 2.4 m,
//! closed some 60 s into `explore:90`. A 1 % wheel error turns the heading by about 0.4° per
//! 10 mm, so an 800 × 600 arena's 3.5 m loop came back some 80° off, beyond what 100
//! particles recovered (docs/results.md, "Grid SLAM on the emulator").

use std::fmt::Write as _;

/// Arena width, mm.
pub const WALLS_WIDTH: usize = 600;
/// Arena height, mm.
pub const WALLS_HEIGHT: usize = 450;

/// The obstacles of [`walls`] as `(x_min, y_min, x_max, y_max)`, mm, world frame.
pub const WALLS_BLOCKS: [(usize, usize, usize, usize); 5] = [
    (220, 260, 240, 450),
    (370, 0, 430, 45),
    (555, 190, 600, 235),
    (0, 300, 30, 330),
    (360, 220, 390, 250),
];

/// The robot's start `(x, y, heading in degrees)`.
pub const WALLS_START: (usize, usize, i32) = (110, 110, 270);

/// The ARENA text of the walls-and-obstacles arena.
pub fn walls() -> String {
    let (w, h) = (WALLS_WIDTH, WALLS_HEIGHT);
    let mut codes = vec![0i32; w * h];
    // Row r (0-based from the top) covers y ∈ [h − r − 1, h − r); column c covers x ∈ [c, c + 1).
    for &(x0, y0, x1, y1) in &WALLS_BLOCKS {
        for y in y0..y1 {
            for x in x0..x1 {
                codes[(h - 1 - y) * w + x] = 1;
            }
        }
    }
    let (sx, sy, heading) = WALLS_START;
    codes[(h - 1 - sy) * w + sx] = -heading;
    let mut text = String::with_capacity(2 * w * h + 200);
    text.push_str(
        "# khepera walls arena: 600 x 450 mm, a partition, three boxes on the walls, a pillar\n",
    );
    for row in codes.chunks(w) {
        for (i, c) in row.iter().enumerate() {
            if i > 0 {
                text.push(' ');
            }
            let _ = write!(text, "{c}");
        }
        text.push('\n');
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::slam::world::World;

    #[test]
    fn the_arena_parses_with_its_obstacles_and_start() {
        let w = World::from_arena("walls", &walls()).unwrap();
        assert_eq!((w.width_mm, w.height_mm), (600.0, 450.0));
        assert_eq!(w.obstacles.len(), WALLS_BLOCKS.len());
        let (x, y, h) = w.start.unwrap();
        assert!((x - 110.5).abs() < 1e-9 && (y - 110.5).abs() < 1e-9);
        assert!((h.to_degrees() - 270.0).abs() < 1e-9);
        let partition = &w
            .obstacles
            .iter()
            .find(|o| o.rects.iter().any(|r| r.x_min == 220.0))
            .unwrap()
            .rects;
        let y_min = partition
            .iter()
            .map(|r| r.y_min)
            .fold(f64::INFINITY, f64::min);
        assert!((y_min - 260.0).abs() < 1e-9, "{y_min}");
    }
}
