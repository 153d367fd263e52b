//! The occupancy grid: log-odds cells in square tiles shared copy-on-write between particles.
//!
//! A grid covers a fixed rectangle of the world ([`GridGeometry`]). Its cells are stored in
//! tiles of [`TILE`] × [`TILE`] cells behind reference-counted pointers: cloning a grid (what
//! resampling does) copies one pointer per tile, and the first write into a shared tile copies
//! that tile only ([`Arc::make_mut`]). A tile nobody wrote is not allocated at all (all cells
//! unknown, log-odds 0). So the memory of a particle set grows with the tiles particles changed
//! since they last shared them, not with particles × cells.

use std::sync::Arc;

/// Cells per side of a tile.
pub const TILE: usize = 16;

/// Largest number of cells per side of a grid.
pub const MAX_CELLS: usize = 1 << 14;

/// Where a grid lies in the world and how fine it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridGeometry {
    /// Side of a cell, in the world's length unit (mm for the Khepera).
    pub resolution: f64,
    /// World x of the grid's lower-left corner (cell (0, 0)'s lower-left corner).
    pub origin_x: f64,
    /// World y of the grid's lower-left corner.
    pub origin_y: f64,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
}

impl GridGeometry {
    /// A grid of `resolution` covering `[-half_extent, half_extent]²` around `(cx, cy)`.
    pub fn centred(cx: f64, cy: f64, half_extent: f64, resolution: f64) -> GridGeometry {
        let cells = ((2.0 * half_extent / resolution).ceil().max(1.0) as usize).min(MAX_CELLS);
        let side = cells as f64 * resolution;
        GridGeometry {
            resolution,
            origin_x: cx - side / 2.0,
            origin_y: cy - side / 2.0,
            width: cells,
            height: cells,
        }
    }

    /// Checks the values; the message names the bad one.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.resolution > 0.0 && self.resolution.is_finite()) {
            return Err(format!(
                "grid resolution {} must be positive",
                self.resolution
            ));
        }
        if !(self.origin_x.is_finite() && self.origin_y.is_finite()) {
            return Err("grid origin must be finite".into());
        }
        if !(1..=MAX_CELLS).contains(&self.width) || !(1..=MAX_CELLS).contains(&self.height) {
            return Err(format!(
                "grid of {} × {} cells is not within 1..={MAX_CELLS} a side",
                self.width, self.height
            ));
        }
        Ok(())
    }

    /// The cell holding world point `(x, y)`, if inside the grid.
    pub fn cell(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let fx = (x - self.origin_x) / self.resolution;
        let fy = (y - self.origin_y) / self.resolution;
        if fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64 {
            Some((fx as usize, fy as usize))
        } else {
            None
        }
    }

    /// The world coordinates of cell `(ix, iy)`'s centre.
    pub fn centre(&self, ix: usize, iy: usize) -> (f64, f64) {
        (
            self.origin_x + (ix as f64 + 0.5) * self.resolution,
            self.origin_y + (iy as f64 + 0.5) * self.resolution,
        )
    }
}

/// How strongly one observation moves a cell, in log-odds, and the clamp that keeps cells
/// revisable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogOdds {
    /// Added to a cell observed occupied (positive).
    pub hit: f32,
    /// Added to a cell observed free (negative).
    pub miss: f32,
    /// Cells stay within `±clamp`.
    pub clamp: f32,
}

impl Default for LogOdds {
    /// `ln(0.7/0.3)` for a hit, `ln(0.4/0.6)` for a miss, clamped at ±`ln(0.97/0.03)`: the
    /// usual values of Thrun, Burgard and Fox's *Probabilistic Robotics* (ch. 9).
    fn default() -> Self {
        LogOdds {
            hit: 0.847,
            miss: -0.405,
            clamp: 3.476,
        }
    }
}

#[derive(Clone)]
struct Tile {
    cells: [f32; TILE * TILE],
}

/// An occupancy grid in log-odds (0 = unknown, > 0 = occupied, < 0 = free).
#[derive(Clone)]
pub struct OccupancyGrid {
    geometry: GridGeometry,
    tiles_x: usize,
    tiles: Vec<Option<Arc<Tile>>>,
}

impl std::fmt::Debug for OccupancyGrid {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OccupancyGrid")
            .field("geometry", &self.geometry)
            .field("tiles_allocated", &self.allocated_tiles())
            .finish()
    }
}

impl OccupancyGrid {
    /// An all-unknown grid (no tile allocated). `geometry` should be [`GridGeometry::validate`]d.
    pub fn new(geometry: GridGeometry) -> OccupancyGrid {
        let tiles_x = geometry.width.div_ceil(TILE);
        let tiles_y = geometry.height.div_ceil(TILE);
        OccupancyGrid {
            geometry,
            tiles_x,
            tiles: vec![None; tiles_x * tiles_y],
        }
    }

    /// Where the grid lies.
    pub fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    fn index(&self, ix: usize, iy: usize) -> (usize, usize) {
        (
            (iy / TILE) * self.tiles_x + ix / TILE,
            (iy % TILE) * TILE + ix % TILE,
        )
    }

    /// The log-odds of cell `(ix, iy)`; 0 (unknown) outside the grid.
    pub fn log_odds(&self, ix: usize, iy: usize) -> f32 {
        if ix >= self.geometry.width || iy >= self.geometry.height {
            return 0.0;
        }
        let (t, c) = self.index(ix, iy);
        self.tiles[t].as_ref().map_or(0.0, |tile| tile.cells[c])
    }

    /// The log-odds at world point `(x, y)`; 0 outside the grid.
    pub fn log_odds_at(&self, x: f64, y: f64) -> f32 {
        self.geometry
            .cell(x, y)
            .map_or(0.0, |(ix, iy)| self.log_odds(ix, iy))
    }

    /// The occupancy probability of cell `(ix, iy)` (0.5 = unknown).
    pub fn probability(&self, ix: usize, iy: usize) -> f64 {
        1.0 / (1.0 + (-f64::from(self.log_odds(ix, iy))).exp())
    }

    /// Adds `delta` to cell `(ix, iy)`, clamped to `±clamp`; ignored outside the grid. Copies the
    /// cell's tile first if another grid shares it.
    pub fn add(&mut self, ix: usize, iy: usize, delta: f32, clamp: f32) {
        if ix >= self.geometry.width || iy >= self.geometry.height || delta == 0.0 {
            return;
        }
        let (t, c) = self.index(ix, iy);
        let tile = self.tiles[t].get_or_insert_with(|| {
            Arc::new(Tile {
                cells: [0.0; TILE * TILE],
            })
        });
        let cell = &mut Arc::make_mut(tile).cells[c];
        *cell = (*cell + delta).clamp(-clamp, clamp);
    }

    /// Adds `delta` to the cell at world point `(x, y)` (see [`add`](Self::add)).
    pub fn add_at(&mut self, x: f64, y: f64, delta: f32, clamp: f32) {
        if let Some((ix, iy)) = self.geometry.cell(x, y) {
            self.add(ix, iy, delta, clamp);
        }
    }

    /// The cells a segment from `(x0, y0)` to `(x1, y1)` crosses, in order from the start
    /// (Amanatides and Woo's traversal), each with the distance along the segment at which the
    /// segment enters it. Cells outside the grid are skipped; `visit` returning `false` stops.
    pub fn trace(
        &self,
        (x0, y0): (f64, f64),
        (x1, y1): (f64, f64),
        mut visit: impl FnMut(usize, usize, f64) -> bool,
    ) {
        let g = &self.geometry;
        let (dx, dy) = (x1 - x0, y1 - y0);
        let length = dx.hypot(dy);
        if !length.is_finite() {
            return;
        }
        let fx = (x0 - g.origin_x) / g.resolution;
        let fy = (y0 - g.origin_y) / g.resolution;
        let (mut ix, mut iy) = (fx.floor() as i64, fy.floor() as i64);
        let cells = ((dx.abs() + dy.abs()) / g.resolution).ceil() as usize + 3;
        let step = |d: f64| if d > 0.0 { 1 } else { -1 };
        let (sx, sy) = (step(dx), step(dy));
        // Distance along the segment between vertical (horizontal) cell borders, and to the first.
        let dir = |d: f64| if length > 0.0 { d / length } else { 0.0 };
        let (ux, uy) = (dir(dx), dir(dy));
        let delta = |u: f64| {
            if u.abs() > 1e-12 {
                g.resolution / u.abs()
            } else {
                f64::INFINITY
            }
        };
        let (tdx, tdy) = (delta(ux), delta(uy));
        let first = |f: f64, i: i64, s: i64, td: f64| {
            if td.is_infinite() {
                f64::INFINITY
            } else {
                let border = if s > 0 { (i + 1) as f64 } else { i as f64 };
                (border - f).abs() * td
            }
        };
        let (mut tx, mut ty) = (first(fx, ix, sx, tdx), first(fy, iy, sy, tdy));
        let mut entered = 0.0;
        for _ in 0..cells {
            if entered > length {
                return;
            }
            let inside = ix >= 0 && iy >= 0 && (ix as usize) < g.width && (iy as usize) < g.height;
            if inside && !visit(ix as usize, iy as usize, entered) {
                return;
            }
            if tx < ty {
                entered = tx;
                tx += tdx;
                ix += sx;
            } else {
                entered = ty;
                ty += tdy;
                iy += sy;
            }
        }
    }

    /// Distance from `(x, y)` along `angle` to the first cell whose log-odds is above
    /// `threshold`, or `None` within `max_range` (unknown cells count as free).
    pub fn cast(
        &self,
        (x, y): (f64, f64),
        angle: f64,
        max_range: f64,
        threshold: f32,
    ) -> Option<f64> {
        let (s, c) = angle.sin_cos();
        let mut hit = None;
        self.trace(
            (x, y),
            (x + max_range * c, y + max_range * s),
            |ix, iy, d| {
                if self.log_odds(ix, iy) > threshold {
                    hit = Some(d);
                    false
                } else {
                    true
                }
            },
        );
        hit
    }

    /// What a ray from `(x, y)` along `angle` meets within `max_range`: the first cell above
    /// `occupied`, and the first cell before it that is not below `free` (not known free).
    /// Cells outside the grid are skipped.
    pub fn cast_known(
        &self,
        (x, y): (f64, f64),
        angle: f64,
        max_range: f64,
        occupied: f32,
        free: f32,
    ) -> Cast {
        let (s, c) = angle.sin_cos();
        let to = (x + max_range * c, y + max_range * s);
        let mut out = Cast {
            hit: None,
            unknown: None,
        };
        self.trace((x, y), to, |ix, iy, d| {
            let l = self.log_odds(ix, iy);
            if l > occupied {
                out.hit = Some(d);
                return false;
            }
            if l >= free && out.unknown.is_none() {
                out.unknown = Some(d);
            }
            true
        });
        out
    }

    /// Tiles this grid has allocated (written at least once).
    pub fn allocated_tiles(&self) -> usize {
        self.tiles.iter().filter(|t| t.is_some()).count()
    }

    /// Distinct tiles allocated over a set of grids (a tile shared by several counts once):
    /// times [`tile_bytes`] and plus the pointer arrays, the memory the cells take.
    pub fn distinct_tiles<'a>(grids: impl IntoIterator<Item = &'a OccupancyGrid>) -> usize {
        let mut seen: Vec<*const Tile> = grids
            .into_iter()
            .flat_map(|g| g.tiles.iter().flatten().map(Arc::as_ptr))
            .collect();
        seen.sort_unstable();
        seen.dedup();
        seen.len()
    }

    /// Every cell's log-odds, row by row from the bottom (`iy = 0`), `width` per row.
    pub fn to_cells(&self) -> Vec<f32> {
        let g = &self.geometry;
        let mut out = Vec::with_capacity(g.width * g.height);
        for iy in 0..g.height {
            for ix in 0..g.width {
                out.push(self.log_odds(ix, iy));
            }
        }
        out
    }
}

/// What a ray meets ([`OccupancyGrid::cast_known`]): distances along it at which it enters a
/// cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cast {
    /// The first occupied cell.
    pub hit: Option<f64>,
    /// The first cell before the hit (or the ray's end) not known to be free.
    pub unknown: Option<f64>,
}

/// Bytes one allocated tile takes (cells plus the reference counts).
pub fn tile_bytes() -> usize {
    std::mem::size_of::<Tile>() + 2 * std::mem::size_of::<usize>()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn geometry() -> GridGeometry {
        GridGeometry {
            resolution: 10.0,
            origin_x: -100.0,
            origin_y: -50.0,
            width: 40,
            height: 20,
        }
    }

    #[test]
    fn cells_and_centres() {
        let g = geometry();
        // (point, cell)
        let cases = [
            ((-100.0, -50.0), Some((0, 0))),
            ((-95.0, -41.0), Some((0, 0))),
            ((0.0, 0.0), Some((10, 5))),
            ((299.9, 149.9), Some((39, 19))),
            ((300.0, 0.0), None),
            ((-100.1, 0.0), None),
        ];
        for (p, want) in cases {
            assert_eq!(g.cell(p.0, p.1), want, "{p:?}");
        }
        assert_eq!(g.centre(10, 5), (5.0, 5.0));
        assert!(g.validate().is_ok());
        let bad = GridGeometry {
            resolution: 0.0,
            ..g
        };
        assert!(bad.validate().unwrap_err().contains("resolution"));
        let c = GridGeometry::centred(0.0, 0.0, 100.0, 10.0);
        assert_eq!((c.width, c.height, c.origin_x), (20, 20, -100.0));
    }

    #[test]
    fn writes_copy_only_the_shared_tile() {
        let mut a = OccupancyGrid::new(geometry());
        assert_eq!(a.allocated_tiles(), 0);
        a.add(1, 1, 0.8, 3.0);
        a.add(30, 1, -0.4, 3.0);
        let mut b = a.clone();
        assert_eq!(OccupancyGrid::distinct_tiles([&a, &b]), 2);
        b.add(2, 2, 0.8, 3.0);
        assert_eq!(OccupancyGrid::distinct_tiles([&a, &b]), 3);
        assert!((a.log_odds(2, 2)).abs() < 1e-9 && (b.log_odds(2, 2) - 0.8).abs() < 1e-6);
        for _ in 0..10 {
            b.add(1, 1, 0.8, 3.0);
        }
        assert!((b.log_odds(1, 1) - 3.0).abs() < 1e-6 && (a.log_odds(1, 1) - 0.8).abs() < 1e-6);
        // Outside: ignored, unknown.
        b.add(40, 0, 1.0, 3.0);
        assert_eq!(b.log_odds(40, 0), 0.0);
        assert!((b.probability(30, 1) - 1.0 / (1.0 + 0.4f64.exp())).abs() < 1e-6);
    }

    #[test]
    fn trace_visits_the_crossed_cells_in_order() {
        let grid = OccupancyGrid::new(geometry());
        // (from, to, cells expected)
        type Case<'a> = ((f64, f64), (f64, f64), &'a [(usize, usize)]);
        let cases: [Case<'_>; 4] = [
            (
                (5.0, 5.0),
                (34.0, 5.0),
                &[(10, 5), (11, 5), (12, 5), (13, 5)],
            ),
            ((5.0, 5.0), (5.0, -14.0), &[(10, 5), (10, 4), (10, 3)]),
            ((5.0, 5.0), (5.0, 5.0), &[(10, 5)]),
            ((1.0, 1.0), (19.0, 15.0), &[(10, 5), (11, 5), (11, 6)]),
        ];
        for (from, to, want) in cases {
            let mut got = Vec::new();
            grid.trace(from, to, |ix, iy, _| {
                got.push((ix, iy));
                true
            });
            assert_eq!(got, want, "{from:?} -> {to:?}");
        }
    }

    #[test]
    fn cast_stops_at_the_first_occupied_cell() {
        let mut grid = OccupancyGrid::new(geometry());
        grid.add_at(45.0, 5.0, 2.0, 3.0);
        let d = grid.cast((5.0, 5.0), 0.0, 100.0, 0.0).unwrap();
        assert!((d - 35.0).abs() < 1e-9, "{d}");
        assert!(grid.cast((5.0, 5.0), 0.0, 30.0, 0.0).is_none());
        assert!(grid
            .cast((5.0, 5.0), std::f64::consts::PI, 100.0, 0.0)
            .is_none());
        assert!(grid.cast((5.0, 5.0), 0.0, 100.0, 2.5).is_none());
        // Known: only cells observed free let the ray through.
        let cast =
            |g: &OccupancyGrid, a: f64, max: f64| g.cast_known((5.0, 5.0), a, max, 0.0, -0.1);
        let c = |hit, unknown| Cast { hit, unknown };
        assert_eq!(cast(&grid, 0.0, 100.0), c(Some(35.0), Some(0.0)));
        for x in [5.0, 15.0, 35.0] {
            grid.add_at(x, 5.0, -1.0, 3.0);
        }
        assert_eq!(cast(&grid, 0.0, 100.0), c(Some(35.0), Some(15.0)));
        grid.add_at(25.0, 5.0, -1.0, 3.0);
        assert_eq!(cast(&grid, 0.0, 100.0), c(Some(35.0), None));
        assert_eq!(cast(&grid, 0.0, 25.0), c(None, None));
        assert_eq!(
            cast(&grid, std::f64::consts::FRAC_PI_2, 25.0),
            c(None, Some(5.0))
        );
    }
}
