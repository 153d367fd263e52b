//! The world: KiKS's obstacle and colour matrices (spec 6.3), one cell a millimetre.
//!
//! # Coordinates
//!
//! A world is an arena of `width_mm` columns by `height_mm` rows (the ARENA matrix, 1 cell =
//! 1 × 1 mm), surrounded by KiKS's 128 mm wall border. Matrix cells are numbered as in KiKS and
//! MATLAB: rows `1..=height` from the top, columns `1..=width` from the left. The world frame is
//! right-handed, in millimetres, with its origin at the arena's bottom-left corner:
//!
//! * cell (row `r`, column `c`) covers `x ∈ [c−1, c)`, `y ∈ [height−r, height−r+1)`;
//!   its centre is `(c − 0.5, height − r + 0.5)`;
//! * a heading is counter-clockwise from +x in radians; an ARENA start value `v < 0` means the
//!   heading `|v|` degrees. This is KiKS's own convention (`kiks_calculate_moverobot.m` moves
//!   `row −= sin θ`), so `−270` faces down the matrix (towards larger row numbers), which is −y.
//!
//! The border occupies `x < 0`, `x ≥ width`, `y < 0` and `y ≥ height`.
//!
//! # Static and moving things
//!
//! The grid holds the walls only. Balls and cylinders are discs beside it: a [`World`] alone
//! (what a lone [`Firmware`](crate::firmware::Firmware) lives in) treats them as fixed obstacles
//! at their ARENA places ([`World::colour_at`], [`World::disc_is_free`]); a
//! [`Scene`](crate::scene::Scene) moves them and sees them where they are, through
//! [`Surroundings`].

mod arena;
mod builtin;
mod distance;
mod export;
mod grid;
mod image;
mod surroundings;

pub use arena::parse_arena;
#[cfg(test)]
pub(crate) use arena::test_world;
pub use builtin::NAMES as BUILTIN_NAMES;
pub use export::{ObstacleExport, RectMm};
pub use grid::Grid;
pub use surroundings::{Surroundings, Walls};

use crate::pose::Pose;

use std::path::Path;

use crate::error::{EmuError, Result};

/// KiKS's wall border around every arena, mm (`KIKS_WALL_WIDTH`).
pub const BORDER_MM: usize = 128;
/// The largest arena side accepted, mm (a 4 m arena is far beyond any KiKS experiment).
pub const MAX_SIDE_MM: usize = 4000;
/// The smallest arena side accepted, mm (KiKS's minimum arena, spec 6.3).
pub const MIN_SIDE_MM: usize = 100;
/// Grey level of ARENA walls (code 1) and of the border: white, like KiKS's default walls.
pub const WALL_GREY: u8 = 255;
/// Grey level of a ball (spec 6.3).
pub const BALL_GREY: u8 = 25;
/// Grey level of a cylinder (spec 6.3).
pub const CYLINDER_GREY: u8 = 70;
/// Ball radius, mm (spec 6.3).
pub const BALL_RADIUS_MM: f64 = 32.0;
/// Cylinder radius, mm (spec 6.3).
pub const CYLINDER_RADIUS_MM: f64 = 16.0;

/// A light source (ARENA code 2), seen by the ambient sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// World x, mm.
    pub x: f64,
    /// World y, mm.
    pub y: f64,
}

/// A round object (ARENA codes 3 and 4): fixed in a lone [`World`], pushed about in a
/// [`Scene`](crate::scene::Scene).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoundObject {
    /// Centre x, mm.
    pub x: f64,
    /// Centre y, mm.
    pub y: f64,
    /// Radius, mm.
    pub radius: f64,
    /// Grey level.
    pub grey: u8,
}

/// A world the robot lives in: the wall grid (0 = free), lights, objects and start poses.
#[derive(Debug, Clone)]
pub struct World {
    name: String,
    grid: Grid,
    lights: Vec<Light>,
    objects: Vec<RoundObject>,
    starts: Vec<Pose>,
}

impl World {
    /// A world from an arena colour matrix (row-major, `height` rows of `width` cells, row 1
    /// first; 0 = free, any other value = a wall of that grey), lights, objects and a start pose.
    /// The 128 mm border is added around it. More start poses: [`World::with_starts`].
    pub fn from_cells(
        name: impl Into<String>,
        width: usize,
        height: usize,
        cells: &[u8],
        lights: Vec<Light>,
        objects: Vec<RoundObject>,
        start: Pose,
    ) -> Result<World> {
        check_size(width, height)?;
        if cells.len() != width * height {
            return Err(EmuError::World(format!(
                "{} cells given for a {width} × {height} arena",
                cells.len()
            )));
        }
        let mut grid = Grid::new(width, height, BORDER_MM, WALL_GREY);
        for row in 0..height {
            for col in 0..width {
                grid.set_arena(row, col, cells[row * width + col]);
            }
        }
        Ok(World {
            name: name.into(),
            grid,
            lights,
            objects,
            starts: vec![start],
        })
    }

    /// The same world with these start poses (robot 1 first); an empty list keeps the old ones.
    pub fn with_starts(mut self, starts: Vec<Pose>) -> World {
        if !starts.is_empty() {
            self.starts = starts;
        }
        self
    }

    /// A built-in world (`empty`, `fig11`, `fig15`, `walls`) or a world file (ARENA text matrix, or a
    /// PNG/TIFF/PGM image), chosen the way `--world NAME|FILE` does.
    pub fn load(name_or_path: &str) -> Result<World> {
        if let Some(world) = builtin::builtin(name_or_path) {
            return world;
        }
        let path = Path::new(name_or_path);
        if !path.exists() {
            return Err(EmuError::WorldFile {
                path: path.to_path_buf(),
                problem: format!(
                    "no such file (and not a built-in world: {})",
                    builtin::NAMES.join(", ")
                ),
            });
        }
        if image::is_image(path) {
            image::load(path)
        } else {
            arena::load(path)
        }
    }

    /// The world's name (built-in name or file name).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Arena width (columns), mm.
    pub fn width_mm(&self) -> usize {
        self.grid.width()
    }

    /// Arena height (rows), mm.
    pub fn height_mm(&self) -> usize {
        self.grid.height()
    }

    /// The wall grid (objects are not in it).
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Light sources.
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    /// Round objects.
    pub fn objects(&self) -> &[RoundObject] {
        &self.objects
    }

    /// The first robot's start pose.
    pub fn start(&self) -> Pose {
        self.starts[0]
    }

    /// Every start pose, robot 1 first (ARENA start cells in row-major order; never empty).
    pub fn starts(&self) -> &[Pose] {
        &self.starts
    }

    /// The walls alone, without the objects.
    pub fn walls(&self) -> Walls<'_> {
        Walls(&self.grid)
    }

    /// The grey level at world point (x, y): 0 = free, anything else a wall or an object at its
    /// ARENA place (outside the grid: a wall).
    pub fn colour_at(&self, x: f64, y: f64) -> u8 {
        match self.grid.colour_at(x, y) {
            0 => self
                .objects
                .iter()
                .find(|o| (o.x - x).powi(2) + (o.y - y).powi(2) <= o.radius * o.radius)
                .map_or(0, |o| o.grey),
            wall => wall,
        }
    }

    /// True when a disc of `radius` mm centred at (x, y) touches no wall and no object.
    pub fn disc_is_free(&self, x: f64, y: f64, radius: f64) -> bool {
        self.grid.disc_is_free(x, y, radius)
            && self.objects.iter().all(|o| {
                let reach = o.radius + radius;
                (o.x - x).powi(2) + (o.y - y).powi(2) > reach * reach
            })
    }

    /// The world's obstacles, as rectangles and circles for scoring (see [`ObstacleExport`]).
    pub fn export(&self) -> ObstacleExport {
        export::export(self)
    }
}

/// Reads a world file of at most `limit` bytes: the limit is on the bytes read, so a device, a
/// FIFO or a `/proc` file is refused after `limit + 1` bytes whatever size it records. `fail`
/// turns a problem into the error that names the file; `kind` says which limit applies
/// ("ARENA files", "image worlds").
pub(crate) fn read_world_file(
    path: &Path,
    limit: u64,
    kind: &str,
    fail: impl Fn(String) -> EmuError,
) -> Result<Vec<u8>> {
    use std::io::Read;
    let file = std::fs::File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read: {e}")))?;
    if bytes.len() as u64 > limit {
        return Err(fail(format!("more than the {limit}-byte limit for {kind}")));
    }
    Ok(bytes)
}

/// Checks that a world read from a file starts every robot on the floor (an arena that is all
/// wall has no place for one).
pub(crate) fn check_start_free(world: &World) -> Result<()> {
    match world
        .starts()
        .iter()
        .find(|s| world.colour_at(s.x, s.y) != 0)
    {
        None => Ok(()),
        Some(start) => Err(EmuError::World(format!(
            "the robot's start ({:.1}, {:.1}) mm is inside a wall (the arena needs a free cell \
             for the robot)",
            start.x, start.y
        ))),
    }
}

/// Checks an arena's size against KiKS's minimum and our maximum.
pub(crate) fn check_size(width: usize, height: usize) -> Result<()> {
    for (what, side) in [("width", width), ("height", height)] {
        if side < MIN_SIDE_MM {
            return Err(EmuError::World(format!(
                "arena {what} {side} mm is below the minimum of {MIN_SIDE_MM} mm"
            )));
        }
        if side > MAX_SIDE_MM {
            return Err(EmuError::World(format!(
                "arena {what} {side} mm exceeds the maximum of {MAX_SIDE_MM} mm"
            )));
        }
    }
    Ok(())
}
