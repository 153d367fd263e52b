//! The world's obstacles for scoring: [`ObstacleExport`], written beside a truth file as JSON.

use serde::Serialize;

use super::World;

/// An axis-aligned rectangle in the world frame, mm: `x_min ≤ x < x_max`, `y_min ≤ y < y_max`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RectMm {
    /// Left edge.
    pub x_min: f64,
    /// Bottom edge.
    pub y_min: f64,
    /// Right edge.
    pub x_max: f64,
    /// Top edge.
    pub y_max: f64,
    /// Grey level (255 = white).
    pub grey: u8,
    /// The same rectangle in matrix terms: first and last row, 1-based (row 1 at the top).
    pub rows: [usize; 2],
    /// First and last column, 1-based.
    pub columns: [usize; 2],
}

/// A circle in the world frame, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CircleMm {
    /// Centre x.
    pub x: f64,
    /// Centre y.
    pub y: f64,
    /// Radius.
    pub radius: f64,
    /// Grey level.
    pub grey: u8,
}

/// A point in the world frame, mm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PointMm {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
}

/// The start pose, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StartPose {
    /// x, mm.
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading_rad: f64,
}

/// Everything a scorer needs to know about the world (the `*.obstacles.json` file).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleExport {
    /// Format tag: `khepera-emu-obstacles/1`.
    pub format: &'static str,
    /// The world's name.
    pub world: String,
    /// How matrix cells map to the world frame.
    pub frame: &'static str,
    /// Arena width (columns), mm.
    pub width_mm: usize,
    /// Arena height (rows), mm.
    pub height_mm: usize,
    /// Border wall width around the arena, mm.
    pub border_mm: usize,
    /// The robot's start pose.
    pub start: StartPose,
    /// Wall cells inside the arena, merged into rectangles (the border is not included).
    pub obstacles: Vec<RectMm>,
    /// Round objects (balls, cylinders).
    pub circles: Vec<CircleMm>,
    /// Light sources.
    pub lights: Vec<PointMm>,
}

/// The frame description written into the export.
pub const FRAME: &str = "x = column - 0.5, y = height - row + 0.5 for the centre of 1-based cell (row, column); mm; heading counter-clockwise from +x";

pub(super) fn export(world: &World) -> ObstacleExport {
    let grid = world.grid();
    let (width, height) = (grid.width(), grid.height());
    // Runs of equal grey per row, merged downwards with identical runs of the row above.
    let mut open: Vec<(usize, usize, u8, usize)> = Vec::new(); // (c0, c1, grey, first row)
    let mut rects = Vec::new();
    let close = |(c0, c1, grey, r0): (usize, usize, u8, usize), r1: usize| RectMm {
        x_min: c0 as f64,
        x_max: (c1 + 1) as f64,
        y_min: (height - r1 - 1) as f64,
        y_max: (height - r0) as f64,
        grey,
        rows: [r0 + 1, r1 + 1],
        columns: [c0 + 1, c1 + 1],
    };
    for row in 0..=height {
        let mut runs = Vec::new();
        if row < height {
            let mut col = 0;
            while col < width {
                let g = grid.arena_cell(row, col);
                if g == 0 {
                    col += 1;
                    continue;
                }
                let c0 = col;
                while col + 1 < width && grid.arena_cell(row, col + 1) == g {
                    col += 1;
                }
                runs.push((c0, col, g));
                col += 1;
            }
        }
        let mut next_open = Vec::new();
        for o in open.drain(..) {
            if let Some(k) = runs
                .iter()
                .position(|&(c0, c1, g)| (c0, c1, g) == (o.0, o.1, o.2))
            {
                runs.remove(k);
                next_open.push(o);
            } else {
                rects.push(close(o, row - 1));
            }
        }
        for (c0, c1, g) in runs {
            next_open.push((c0, c1, g, row));
        }
        open = next_open;
    }
    let start = world.start();
    ObstacleExport {
        format: "khepera-emu-obstacles/1",
        world: world.name().to_string(),
        frame: FRAME,
        width_mm: width,
        height_mm: height,
        border_mm: grid.border(),
        start: StartPose {
            x: start.x,
            y: start.y,
            heading_rad: start.heading(),
        },
        obstacles: rects,
        circles: world
            .objects()
            .iter()
            .map(|o| CircleMm {
                x: o.x,
                y: o.y,
                radius: o.radius,
                grey: o.grey,
            })
            .collect(),
        lights: world
            .lights()
            .iter()
            .map(|l| PointMm { x: l.x, y: l.y })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use crate::world::World;

    #[test]
    fn fig15_exports_its_three_obstacles() {
        let w = World::load("fig15").unwrap();
        let e = w.export();
        let mut got: Vec<_> = e
            .obstacles
            .iter()
            .map(|r| (r.rows, r.columns, r.x_max - r.x_min, r.y_max - r.y_min))
            .collect();
        got.sort_by_key(|g| g.0);
        assert_eq!(
            got,
            vec![
                ([340, 360], [450, 470], 21.0, 21.0),
                ([340, 400], [130, 150], 21.0, 61.0),
                ([550, 570], [300, 380], 81.0, 21.0),
            ]
        );
        let square = e.obstacles.iter().find(|r| r.rows == [340, 360]).unwrap();
        assert_eq!((square.x_min, square.y_min), (449.0, 440.0));
    }
}
