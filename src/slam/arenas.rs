//! Arenas built for grid SLAM (the tests and `khepera demo` write them as KiKS ARENA files for
//! `khepera-emu --world FILE`).
//!
//! [`walls`]: an 800 × 600 mm arena with a partition wall from the top, a box on the bottom
//! wall, one on the right wall, one on the left wall and a free-standing pillar, the robot
//! starting at (150, 150) mm facing down (−y), 60 mm from the bottom wall. Coordinates are the
//! emulator's world frame (x right, y up from the bottom-left corner, mm).

use std::fmt::Write as _;

/// Arena width, mm.
pub const WALLS_WIDTH: usize = 800;
/// Arena height, mm.
pub const WALLS_HEIGHT: usize = 600;

/// The obstacles of [`walls`] as `(x_min, y_min, x_max, y_max)`, mm, world frame.
pub const WALLS_BLOCKS: [(usize, usize, usize, usize); 5] = [
    (300, 350, 320, 600), // the partition, down from the top wall
    (500, 0, 580, 60),    // a box on the bottom wall
    (740, 250, 800, 310), // a box on the right wall
    (0, 400, 40, 440),    // a box on the left wall
    (480, 300, 520, 340), // a free-standing pillar
];

/// The robot's start `(x, y, heading in degrees)`.
pub const WALLS_START: (usize, usize, i32) = (150, 150, 270);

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
        "# khepera walls arena: 800 x 600 mm, a partition, three boxes on the walls, a pillar\n",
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
        assert_eq!((w.width_mm, w.height_mm), (800.0, 600.0));
        assert_eq!(w.obstacles.len(), WALLS_BLOCKS.len());
        let (x, y, h) = w.start.unwrap();
        assert!((x - 150.5).abs() < 1e-9 && (y - 150.5).abs() < 1e-9);
        assert!((h.to_degrees() - 270.0).abs() < 1e-9);
        let partition = &w
            .obstacles
            .iter()
            .find(|o| o.rects.iter().any(|r| r.x_min == 300.0))
            .unwrap()
            .rects;
        let y_min = partition
            .iter()
            .map(|r| r.y_min)
            .fold(f64::INFINITY, f64::min);
        assert!((y_min - 350.0).abs() < 1e-9, "{y_min}");
    }
}
