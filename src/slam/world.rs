//! The ground-truth world for scoring and plots: the arena's obstacles in the emulator's world
//! frame (x = column − 0.5, y = height − row + 0.5 for a 1-based cell's centre, mm; heading
//! counter-clockwise from +x; see `khepera-emu`'s world module).
//!
//! A world comes from a built-in name (`empty`, `fig11`, `fig15`: the report's arenas; `walls`:
//! the grid demo's; the same rows and columns as the emulator's, tests/builtin_worlds.rs), from
//! the `*.obstacles.json` file `khepera-emu --truth` writes (format `khepera-emu-obstacles/1`),
//! or from a KiKS ARENA text matrix.

use std::path::Path;

use serde::Deserialize;
use thiserror::Error;

use crate::input::{read_text, InputError};

/// Largest world file read, bytes.
pub const MAX_WORLD_BYTES: u64 = 40 << 20;

/// Largest arena side, mm.
const MAX_SIDE: usize = 4000;

/// Why a world could not be loaded.
#[derive(Debug, Error)]
#[error("world {name}: {message}")]
pub struct WorldError {
    /// The name or file.
    pub name: String,
    /// What is wrong.
    pub message: String,
}

/// An axis-aligned rectangle, mm: `x_min ≤ x ≤ x_max`, `y_min ≤ y ≤ y_max`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, serde::Serialize)]
pub struct Rect {
    /// Left edge.
    pub x_min: f64,
    /// Bottom edge.
    pub y_min: f64,
    /// Right edge.
    pub x_max: f64,
    /// Top edge.
    pub y_max: f64,
}

impl Rect {
    /// Signed distance to the boundary: positive outside, negative inside (minus the depth).
    pub fn signed_distance(&self, x: f64, y: f64) -> f64 {
        let dx = (self.x_min - x).max(x - self.x_max);
        let dy = (self.y_min - y).max(y - self.y_max);
        if dx <= 0.0 && dy <= 0.0 {
            dx.max(dy)
        } else {
            dx.max(0.0).hypot(dy.max(0.0))
        }
    }

    /// The matrix cells rows `r0..=r1`, columns `c0..=c1` (1-based) of an arena `height` rows high.
    pub fn from_cells(height: usize, r0: usize, r1: usize, c0: usize, c1: usize) -> Rect {
        Rect {
            x_min: c0 as f64 - 1.0,
            x_max: c1 as f64,
            y_min: height as f64 - r1 as f64,
            y_max: height as f64 - r0 as f64 + 1.0,
        }
    }

    fn touches(&self, o: &Rect) -> bool {
        self.x_min <= o.x_max + 0.5
            && o.x_min <= self.x_max + 0.5
            && self.y_min <= o.y_max + 0.5
            && o.y_min <= self.y_max + 0.5
    }
}

/// One obstacle: touching rectangles and discs, scored as one.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Obstacle {
    /// Its rectangles.
    pub rects: Vec<Rect>,
    /// Its discs `(x, y, radius)`.
    pub discs: Vec<(f64, f64, f64)>,
}

impl Obstacle {
    /// Distance from `(x, y)` to the obstacle's boundary (inside or outside), mm.
    pub fn boundary_distance(&self, x: f64, y: f64) -> f64 {
        let mut outside = f64::INFINITY;
        let mut depth: f64 = 0.0;
        let mut inside = false;
        let shapes = self.rects.iter().map(|r| r.signed_distance(x, y)).chain(
            self.discs
                .iter()
                .map(|(cx, cy, r)| (x - cx).hypot(y - cy) - r),
        );
        for d in shapes {
            if d <= 0.0 {
                inside = true;
                depth = depth.max(-d);
            } else {
                outside = outside.min(d);
            }
        }
        if inside {
            depth
        } else {
            outside
        }
    }

    /// The obstacle's centre (mean of its shapes' centres, area-weighted for rectangles).
    pub fn centre(&self) -> (f64, f64) {
        let mut acc = (0.0, 0.0, 0.0);
        for r in &self.rects {
            let a = ((r.x_max - r.x_min) * (r.y_max - r.y_min)).max(1e-9);
            acc = (
                acc.0 + a * 0.5 * (r.x_min + r.x_max),
                acc.1 + a * 0.5 * (r.y_min + r.y_max),
                acc.2 + a,
            );
        }
        for (x, y, r) in &self.discs {
            let a = std::f64::consts::PI * r * r;
            acc = (acc.0 + a * x, acc.1 + a * y, acc.2 + a);
        }
        if acc.2 > 0.0 {
            (acc.0 / acc.2, acc.1 / acc.2)
        } else {
            (0.0, 0.0)
        }
    }
}

/// The arena: its size, its obstacles and the robot's start pose.
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    /// The name.
    pub name: String,
    /// Arena width, mm (the border wall lies outside `0..width`).
    pub width_mm: f64,
    /// Arena height, mm.
    pub height_mm: f64,
    /// The obstacles inside the arena (the border wall is not one).
    pub obstacles: Vec<Obstacle>,
    /// Start pose `(x, y, heading rad)`, when known.
    pub start: Option<(f64, f64, f64)>,
}

#[derive(Deserialize)]
struct ExportStart {
    x: f64,
    y: f64,
    heading_rad: f64,
}

#[derive(Deserialize)]
struct ExportCircle {
    x: f64,
    y: f64,
    radius: f64,
}

#[derive(Deserialize)]
struct Export {
    format: String,
    world: String,
    width_mm: f64,
    height_mm: f64,
    start: Option<ExportStart>,
    obstacles: Vec<Rect>,
    #[serde(default)]
    circles: Vec<ExportCircle>,
}

/// `(width, height, start (row, col, heading °), blocks (r0, r1, c0, c1))`, 1-based, inclusive.
type Spec = (
    usize,
    usize,
    (usize, usize, f64),
    &'static [(usize, usize, usize, usize)],
);

const BUILTIN: [(&str, Spec); 4] = [
    ("empty", (650, 500, (250, 325, 90.0), &[])),
    (
        "fig11",
        (500, 500, (130, 250, 270.0), &[(165, 185, 280, 300)]),
    ),
    (
        "fig15",
        (
            800,
            800,
            (300, 400, 270.0),
            &[
                (340, 360, 450, 470),
                (550, 570, 300, 380),
                (340, 400, 130, 150),
            ],
        ),
    ),
    (
        "walls",
        (
            600,
            450,
            (340, 111, 270.0),
            &[
                (1, 190, 221, 240),
                (406, 450, 371, 430),
                (216, 260, 556, 600),
                (121, 150, 1, 30),
                (201, 230, 361, 390),
            ],
        ),
    ),
];

/// The built-in worlds' names.
pub fn builtin_names() -> impl Iterator<Item = &'static str> {
    BUILTIN.iter().map(|(name, _)| *name)
}

impl World {
    /// A built-in world by name.
    pub fn builtin(name: &str) -> Option<World> {
        let (_, (w, h, (row, col, heading), blocks)) = BUILTIN.iter().find(|(n, _)| *n == name)?;
        let rects = blocks
            .iter()
            .map(|&(r0, r1, c0, c1)| Rect::from_cells(*h, r0, r1, c0, c1))
            .collect();
        Some(World {
            name: name.to_string(),
            width_mm: *w as f64,
            height_mm: *h as f64,
            obstacles: group(rects, Vec::new()),
            start: Some((
                *col as f64 - 0.5,
                *h as f64 - *row as f64 + 0.5,
                heading.to_radians(),
            )),
        })
    }

    /// A built-in name, an obstacles JSON file or an ARENA text matrix.
    pub fn load(spec: &str) -> Result<World, WorldError> {
        if let Some(w) = World::builtin(spec) {
            return Ok(w);
        }
        let fail = |message: String| WorldError {
            name: spec.to_string(),
            message,
        };
        let text = read_text(Path::new(spec), MAX_WORLD_BYTES, "world files").map_err(|e| {
            fail(match e {
                InputError::Io { error, .. } => format!(
                    "not a built-in world ({}) and not a readable file: {error}",
                    builtin_names().collect::<Vec<_>>().join(", ")
                ),
                other => other.to_string(),
            })
        })?;
        if text.trim_start().starts_with('{') {
            World::from_export_json(&text).map_err(fail)
        } else {
            World::from_arena(spec, &text).map_err(fail)
        }
    }

    /// Parses `khepera-emu`'s obstacles export.
    pub fn from_export_json(text: &str) -> Result<World, String> {
        let e: Export = serde_json::from_str(text)
            .map_err(|e| format!("not a khepera-emu obstacles file: {e}"))?;
        if !e.format.starts_with("khepera-emu-obstacles/") {
            return Err(format!(
                "format {:?} is not khepera-emu-obstacles/1",
                e.format
            ));
        }
        let discs = e.circles.iter().map(|c| (c.x, c.y, c.radius)).collect();
        Ok(World {
            name: e.world,
            width_mm: e.width_mm,
            height_mm: e.height_mm,
            obstacles: group(e.obstacles, discs),
            start: e.start.map(|s| (s.x, s.y, s.heading_rad)),
        })
    }

    /// Parses a KiKS ARENA text matrix: code 1 cells are walls (each row's runs become
    /// rectangles, touching ones one obstacle), a negative code is the start cell.
    pub fn from_arena(name: &str, text: &str) -> Result<World, String> {
        let mut rows: Vec<Vec<i32>> = Vec::new();
        for (n, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let row: Result<Vec<i32>, _> = line.split_whitespace().map(str::parse::<i32>).collect();
            let row =
                row.map_err(|_| format!("line {}: not whitespace-separated integers", n + 1))?;
            if row.len() > MAX_SIDE || rows.len() >= MAX_SIDE {
                return Err(format!("larger than {MAX_SIDE} × {MAX_SIDE} cells"));
            }
            if rows.first().is_some_and(|r| r.len() != row.len()) {
                return Err(format!(
                    "line {}: {} values, the first row has {}",
                    n + 1,
                    row.len(),
                    rows[0].len()
                ));
            }
            rows.push(row);
        }
        let h = rows.len();
        let w = rows.first().map_or(0, Vec::len);
        if h == 0 || w == 0 {
            return Err("empty matrix".into());
        }
        let mut rects = Vec::new();
        let mut start = None;
        for (r, row) in rows.iter().enumerate() {
            let mut c = 0;
            while c < w {
                if row[c] < 0 {
                    start = Some((
                        c as f64 + 0.5,
                        (h - r) as f64 - 0.5,
                        f64::from(-row[c]).to_radians(),
                    ));
                }
                if row[c] != 1 {
                    c += 1;
                    continue;
                }
                let c0 = c;
                while c + 1 < w && row[c + 1] == 1 {
                    c += 1;
                }
                rects.push(Rect::from_cells(h, r + 1, r + 1, c0 + 1, c + 1));
                c += 1;
            }
        }
        Ok(World {
            name: name.to_string(),
            width_mm: w as f64,
            height_mm: h as f64,
            obstacles: group(rects, Vec::new()),
            start,
        })
    }

    /// Distance from `(x, y)` to the arena's border wall, mm (negative outside the arena).
    pub fn border_distance(&self, x: f64, y: f64) -> f64 {
        x.min(self.width_mm - x).min(y).min(self.height_mm - y)
    }
}

/// Groups touching rectangles into obstacles; every disc is its own obstacle.
fn group(rects: Vec<Rect>, discs: Vec<(f64, f64, f64)>) -> Vec<Obstacle> {
    let n = rects.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], i: usize) -> usize {
        let mut i = i;
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    // Sorted by x_min, so only rectangles overlapping in x need checking.
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|a, b| rects[*a].x_min.total_cmp(&rects[*b].x_min));
    for (k, &i) in order.iter().enumerate() {
        for &j in &order[k + 1..] {
            if rects[j].x_min > rects[i].x_max + 0.5 {
                break;
            }
            if rects[i].touches(&rects[j]) {
                let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    let mut groups: Vec<(usize, Obstacle)> = Vec::new();
    for (i, r) in rects.into_iter().enumerate() {
        let root = find(&mut parent, i);
        match groups.iter_mut().find(|(g, _)| *g == root) {
            Some((_, o)) => o.rects.push(r),
            None => groups.push((
                root,
                Obstacle {
                    rects: vec![r],
                    discs: vec![],
                },
            )),
        }
    }
    let mut out: Vec<Obstacle> = groups.into_iter().map(|(_, o)| o).collect();
    out.extend(discs.into_iter().map(|d| Obstacle {
        rects: vec![],
        discs: vec![d],
    }));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_worlds_in_the_emulator_frame() {
        let w = World::builtin("fig11").unwrap();
        assert_eq!(w.obstacles.len(), 1);
        // Rows 165..185, columns 280..300 of a 500-row arena: x ∈ [279, 300], y ∈ [315, 336].
        assert_eq!(
            w.obstacles[0].rects[0],
            Rect {
                x_min: 279.0,
                x_max: 300.0,
                y_min: 315.0,
                y_max: 336.0
            }
        );
        let (x, y, h) = w.start.unwrap();
        assert!(
            (x - 249.5).abs() < 1e-9
                && (y - 370.5).abs() < 1e-9
                && (h.to_degrees() - 270.0).abs() < 1e-9
        );
        let f = World::builtin("fig15").unwrap();
        assert_eq!(f.obstacles.len(), 3);
        assert!(World::builtin("fig16").is_none());
    }

    #[test]
    fn boundary_distances() {
        let o = Obstacle {
            rects: vec![Rect {
                x_min: 0.0,
                x_max: 20.0,
                y_min: 0.0,
                y_max: 10.0,
            }],
            discs: vec![],
        };
        let cases = [
            ((25.0, 5.0), 5.0),
            ((10.0, 5.0), 5.0),
            ((18.0, 5.0), 2.0),
            ((23.0, 14.0), 5.0),
            ((10.0, -1.0), 1.0),
        ];
        for ((x, y), want) in cases {
            assert!(
                (o.boundary_distance(x, y) - want).abs() < 1e-9,
                "({x}, {y})"
            );
        }
        let d = Obstacle {
            rects: vec![],
            discs: vec![(0.0, 0.0, 16.0)],
        };
        assert!(
            (d.boundary_distance(20.0, 0.0) - 4.0).abs() < 1e-9
                && (d.boundary_distance(0.0, 6.0) - 10.0).abs() < 1e-9
        );
    }

    #[test]
    fn arena_matrix_groups_touching_cells() {
        let text = "# an L and a dot\n0 0 0 0 0\n0 1 1 0 0\n0 1 0 0 1\n-90 0 0 0 0\n";
        let w = World::from_arena("a", text).unwrap();
        assert_eq!((w.width_mm, w.height_mm), (5.0, 4.0));
        assert_eq!(w.obstacles.len(), 2);
        let (x, y, h) = w.start.unwrap();
        assert!(
            (x - 0.5).abs() < 1e-9
                && (y - 0.5).abs() < 1e-9
                && (h.to_degrees() - 90.0).abs() < 1e-9
        );
        for (bad, fragment) in [("0 1\n0\n", "values"), ("0 x\n", "integers"), ("", "empty")] {
            assert!(
                World::from_arena("b", bad).unwrap_err().contains(fragment),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn export_json_is_read() {
        let text = r#"{"format":"khepera-emu-obstacles/1","world":"fig11","frame":"...","width_mm":500,"height_mm":500,
            "border_mm":128,"start":{"x":249.5,"y":370.5,"heading_rad":4.712},
            "obstacles":[{"x_min":279.0,"y_min":315.0,"x_max":300.0,"y_max":336.0,"grey":255,"rows":[165,185],"columns":[280,300]}],
            "circles":[{"x":10.0,"y":10.0,"radius":16.0,"grey":70}],"lights":[]}"#;
        let w = World::from_export_json(text).unwrap();
        assert_eq!(w.obstacles.len(), 2);
        assert_eq!(
            w.obstacles[0],
            World::builtin("fig11").unwrap().obstacles[0]
        );
        assert!(World::from_export_json(r#"{"format":"other"}"#).is_err());
    }
}
