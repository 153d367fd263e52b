//! [`Grid`]: the padded colour matrix and the geometric queries on it.

use std::sync::OnceLock;

use super::distance::wall_distances;

/// Largest distance from a point to the centre of the cell holding it.
const HALF_DIAGONAL: f64 = std::f64::consts::FRAC_1_SQRT_2 + 1e-9;

/// The arena's colour matrix with its border, one cell a millimetre; 0 = free.
#[derive(Clone)]
pub struct Grid {
    width: usize,
    height: usize,
    border: usize,
    stride: usize,
    rows: usize,
    cells: Vec<u8>,
    distances: OnceLock<Vec<f32>>,
}

impl std::fmt::Debug for Grid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Grid")
            .field("width", &self.width)
            .field("height", &self.height)
            .field("border", &self.border)
            .finish_non_exhaustive()
    }
}

impl Grid {
    /// An empty arena of `width` × `height` cells inside a `border` of `border_grey` walls.
    pub fn new(width: usize, height: usize, border: usize, border_grey: u8) -> Grid {
        let stride = width + 2 * border;
        let rows = height + 2 * border;
        let mut cells = vec![border_grey; stride * rows];
        for row in 0..height {
            let start = (row + border) * stride + border;
            cells[start..start + width].fill(0);
        }
        Grid {
            width,
            height,
            border,
            stride,
            rows,
            cells,
            distances: OnceLock::new(),
        }
    }

    /// Arena width in cells (mm).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Arena height in cells (mm).
    pub fn height(&self) -> usize {
        self.height
    }

    /// The border width in cells (mm).
    pub fn border(&self) -> usize {
        self.border
    }

    /// Sets arena cell (0-based `row` from the top, 0-based `col`) to `grey`.
    pub fn set_arena(&mut self, row: usize, col: usize, grey: u8) {
        if row < self.height && col < self.width {
            self.cells[(row + self.border) * self.stride + col + self.border] = grey;
            self.distances = OnceLock::new();
        }
    }

    /// The grey of arena cell (0-based `row`, `col`); 0 = free.
    pub fn arena_cell(&self, row: usize, col: usize) -> u8 {
        if row < self.height && col < self.width {
            self.cells[(row + self.border) * self.stride + col + self.border]
        } else {
            0
        }
    }

    /// Padded-grid indices of world point (x, y), if inside the grid.
    fn index(&self, x: f64, y: f64) -> Option<usize> {
        let gx = (x + self.border as f64).floor();
        let gy = (self.height as f64 - y + self.border as f64).floor();
        if gx < 0.0 || gy < 0.0 || gx >= self.stride as f64 || gy >= self.rows as f64 {
            return None;
        }
        Some(gy as usize * self.stride + gx as usize)
    }

    /// The grey at world point (x, y); 255 (a wall) outside the grid.
    pub fn colour_at(&self, x: f64, y: f64) -> u8 {
        self.index(x, y).map_or(255, |i| self.cells[i])
    }

    /// Distance from the centre of the cell holding (x, y) to the nearest wall-cell centre, mm
    /// (computed once per grid, on first use); `None` outside the grid.
    pub fn wall_distance(&self, x: f64, y: f64) -> Option<f64> {
        let i = self.index(x, y)?;
        let d = self
            .distances
            .get_or_init(|| wall_distances(&self.cells, self.stride, self.rows));
        Some(f64::from(d[i]))
    }

    /// True when no wall cell's centre lies within `radius` of (x, y).
    ///
    /// The distance transform settles most queries at once; near contact only the annulus of
    /// cells where a wall can still be is checked.
    pub fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool {
        let Some(d) = self.wall_distance(x, y) else {
            return false;
        };
        if d - HALF_DIAGONAL > radius {
            return true;
        }
        if d + HALF_DIAGONAL <= radius {
            return false;
        }
        let inner = (d - HALF_DIAGONAL).max(0.0);
        let (r2, i2) = (radius * radius, inner * inner);
        let (y0, y1) = ((y - radius).floor() as i64, (y + radius).ceil() as i64);
        for cy in y0..=y1 {
            let dy = cy as f64 + 0.5 - y;
            let dy2 = dy * dy;
            if dy2 > r2 {
                continue;
            }
            let outer = (r2 - dy2).sqrt();
            let hole = if i2 > dy2 { (i2 - dy2).sqrt() } else { 0.0 };
            // Cells with hole ≤ |dx| ≤ outer: two segments (one when there is no hole).
            let segments = if hole > 0.0 {
                [(x - outer, x - hole), (x + hole, x + outer)]
            } else {
                [(x - outer, x + outer), (1.0, 0.0)]
            };
            for (lo, hi) in segments {
                if lo > hi {
                    continue;
                }
                let (x0, x1) = ((lo - 0.5).floor() as i64, (hi - 0.5).ceil() as i64);
                for cx in x0..=x1 {
                    let dx = cx as f64 + 0.5 - x;
                    if dx * dx + dy2 <= r2 && self.colour_at(cx as f64 + 0.5, cy as f64 + 0.5) != 0
                    {
                        return false;
                    }
                }
            }
        }
        true
    }

    /// The exhaustive form of [`Grid::disc_is_free`] (every cell of the bounding box).
    pub fn disc_is_free_exhaustive(&self, x: f64, y: f64, radius: f64) -> bool {
        let r2 = radius * radius;
        let (x0, x1) = ((x - radius).floor() as i64, (x + radius).ceil() as i64);
        let (y0, y1) = ((y - radius).floor() as i64, (y + radius).ceil() as i64);
        for cy in y0..=y1 {
            let dy = cy as f64 + 0.5 - y;
            for cx in x0..=x1 {
                let dx = cx as f64 + 0.5 - x;
                if dx * dx + dy * dy <= r2 && self.colour_at(cx as f64 + 0.5, cy as f64 + 0.5) != 0
                {
                    return false;
                }
            }
        }
        true
    }

    /// Paints a disc of `grey` centred at world (x, y).
    pub fn paint_disc(&mut self, x: f64, y: f64, radius: f64, grey: u8) {
        let r2 = radius * radius;
        let (x0, x1) = ((x - radius).floor() as i64, (x + radius).ceil() as i64);
        let (y0, y1) = ((y - radius).floor() as i64, (y + radius).ceil() as i64);
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                let (px, py) = (cx as f64 + 0.5, cy as f64 + 0.5);
                if (px - x).powi(2) + (py - y).powi(2) <= r2 {
                    if let Some(i) = self.index(px, py) {
                        self.cells[i] = grey;
                        self.distances = OnceLock::new();
                    }
                }
            }
        }
    }
}

/// The world centre of 0-based arena cell (`row`, `col`) in an arena `height` rows tall.
pub fn cell_centre(height: usize, row: usize, col: usize) -> (f64, f64) {
    (col as f64 + 0.5, height as f64 - row as f64 - 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_map_to_the_documented_world_points() {
        let mut g = Grid::new(100, 200, 10, 255);
        g.set_arena(0, 0, 7); // row 1, column 1: x ∈ [0,1), y ∈ [199,200)
        g.set_arena(199, 99, 9); // row 200, column 100: x ∈ [99,100), y ∈ [0,1)
        let cases = [
            (0.5, 199.5, 7),
            (99.5, 0.5, 9),
            (50.0, 100.0, 0),
            (-0.5, 50.0, 255),
            (50.0, 200.5, 255),
            (-50.0, 50.0, 255),
        ];
        for (x, y, want) in cases {
            assert_eq!(g.colour_at(x, y), want, "({x}, {y})");
        }
        assert_eq!(cell_centre(200, 0, 0), (0.5, 199.5));
    }

    #[test]
    fn discs() {
        let g = Grid::new(200, 200, 10, 255);
        let cases = [
            (100.0, 100.0, 35.0, true),
            (36.0, 100.0, 35.0, true),
            (34.0, 100.0, 35.0, false),
            (100.0, 166.0, 35.0, false),
        ];
        for (x, y, r, want) in cases {
            assert_eq!(g.disc_is_free(x, y, r), want, "({x}, {y}, {r})");
        }
    }

    #[test]
    fn the_fast_disc_test_agrees_with_the_exhaustive_one() {
        let mut g = Grid::new(120, 100, 20, 255);
        for (row, col) in [(10, 10), (50, 60), (51, 60), (99, 0), (30, 100)] {
            g.set_arena(row, col, 9);
        }
        let mut disagree = Vec::new();
        for i in 0..4000 {
            let x = -5.0 + (i % 67) as f64 * 1.9 + (i / 67) as f64 * 0.013;
            let y = -5.0 + (i / 67) as f64 * 1.83;
            for r in [3.0, 17.5, 35.0] {
                if g.disc_is_free(x, y, r) != g.disc_is_free_exhaustive(x, y, r) {
                    disagree.push((x, y, r));
                }
            }
        }
        assert!(
            disagree.is_empty(),
            "{:?}",
            &disagree[..disagree.len().min(5)]
        );
    }
}
