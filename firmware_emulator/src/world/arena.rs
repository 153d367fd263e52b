//! The KiKS ARENA text matrix: whitespace-separated integers, one matrix row a line.
//!
//! Codes (spec 6.3): `0` free, `1` wall, `2` light source, `3` ball, `4` cylinder, a negative
//! value = a robot's start cell with heading `|value|` degrees. Lines starting with `#` are
//! comments. Each 4-connected group of 2, 3, 4 or equal negative cells is one light, object or
//! start position, placed at the group's centre. Several start groups place several robots:
//! robot 1 on the group whose first cell comes first in row-major order (top row first, left to
//! right), robot 2 on the next, and so on.

use std::path::Path;

use super::grid::cell_centre;
use super::{
    check_size, Light, RoundObject, World, BALL_GREY, BALL_RADIUS_MM, CYLINDER_GREY,
    CYLINDER_RADIUS_MM, MAX_SIDE_MM, WALL_GREY,
};
use crate::error::{EmuError, Result};
use crate::pose::Pose;

/// Largest ARENA text file read, bytes (a 4000 × 4000 matrix of single digits is 32 MB).
pub const MAX_ARENA_BYTES: u64 = 40 * 1024 * 1024;

/// Reads an ARENA text file; every problem is reported naming the file.
pub fn load(path: &Path) -> Result<World> {
    let fail = |problem: String| EmuError::WorldFile {
        path: path.to_path_buf(),
        problem,
    };
    let bytes = super::read_world_file(path, MAX_ARENA_BYTES, "ARENA files", fail)?;
    let text = String::from_utf8(bytes)
        .map_err(|_| fail("not a text ARENA matrix (and not a PNG, TIFF or PGM image)".into()))?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "arena".into());
    parse_arena(&name, &text).map_err(|e| match e {
        EmuError::World(problem) => fail(problem),
        other => other,
    })
}

/// Parses ARENA text into a world named `name`; the robot's start must be on the floor.
pub fn parse_arena(name: &str, text: &str) -> Result<World> {
    let mut codes: Vec<i32> = Vec::new();
    let mut width = 0usize;
    let mut height = 0usize;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let before = codes.len();
        for word in line.split_whitespace() {
            let value: i32 = word.parse().map_err(|_| {
                EmuError::World(format!("line {}: {word:?} is not an integer", n + 1))
            })?;
            if !(-360..=4).contains(&value) {
                return Err(EmuError::World(format!(
                    "line {}: code {value} is not 0..4 or a start heading -1..-360",
                    n + 1
                )));
            }
            codes.push(value);
        }
        let row_len = codes.len() - before;
        if height == 0 {
            width = row_len;
            if width > MAX_SIDE_MM {
                return Err(EmuError::World(format!(
                    "arena width {width} mm exceeds the maximum of {MAX_SIDE_MM} mm"
                )));
            }
        } else if row_len != width {
            return Err(EmuError::World(format!(
                "line {}: row has {row_len} values, the first row has {width}",
                n + 1
            )));
        }
        height += 1;
        if height > MAX_SIDE_MM {
            return Err(EmuError::World(format!(
                "arena height exceeds the maximum of {MAX_SIDE_MM} mm"
            )));
        }
    }
    if height == 0 {
        return Err(EmuError::World("the matrix is empty".into()));
    }
    check_size(width, height)?;
    from_codes(name, width, height, &codes)
}

/// Builds a world from ARENA codes (row-major, row 1 first).
pub(crate) fn from_codes(name: &str, width: usize, height: usize, codes: &[i32]) -> Result<World> {
    let cells: Vec<u8> = codes
        .iter()
        .map(|&c| if c == 1 { WALL_GREY } else { 0 })
        .collect();
    let mut lights = Vec::new();
    let mut objects = Vec::new();
    let mut starts = Vec::new();
    for group in groups(width, height, codes) {
        let (x, y) = group.centre;
        match group.code {
            2 => lights.push(Light { x, y }),
            3 => objects.push(RoundObject {
                x,
                y,
                radius: BALL_RADIUS_MM,
                grey: BALL_GREY,
            }),
            4 => objects.push(RoundObject {
                x,
                y,
                radius: CYLINDER_RADIUS_MM,
                grey: CYLINDER_GREY,
            }),
            c => starts.push(Pose::new(x, y, f64::from(-c).to_radians())),
        }
    }
    let first = starts.first().copied().unwrap_or(Pose::new(
        width as f64 / 2.0,
        height as f64 / 2.0,
        std::f64::consts::FRAC_PI_2,
    ));
    let world =
        World::from_cells(name, width, height, &cells, lights, objects, first)?.with_starts(starts);
    super::check_start_free(&world)?;
    Ok(world)
}

struct Group {
    code: i32,
    centre: (f64, f64),
}

/// 4-connected groups of cells with the same special code (2, 3, 4 or negative).
fn groups(width: usize, height: usize, codes: &[i32]) -> Vec<Group> {
    let special = |c: i32| !(0..2).contains(&c);
    let mut seen = vec![false; codes.len()];
    let mut out = Vec::new();
    for start in 0..codes.len() {
        if seen[start] || !special(codes[start]) {
            continue;
        }
        let code = codes[start];
        let mut stack = vec![start];
        seen[start] = true;
        let (mut sx, mut sy, mut n) = (0.0, 0.0, 0.0);
        while let Some(i) = stack.pop() {
            let (row, col) = (i / width, i % width);
            let (x, y) = cell_centre(height, row, col);
            sx += x;
            sy += y;
            n += 1.0;
            let mut visit = |j: usize| {
                if !seen[j] && codes[j] == code {
                    seen[j] = true;
                    stack.push(j);
                }
            };
            if row > 0 {
                visit(i - width);
            }
            if row + 1 < height {
                visit(i + width);
            }
            if col > 0 {
                visit(i - 1);
            }
            if col + 1 < width {
                visit(i + 1);
            }
        }
        out.push(Group {
            code,
            centre: (sx / n, sy / n),
        });
    }
    out
}

/// A test world: an ARENA `rows` × `cols`, free but for `set` (0-based row, column, code).
#[cfg(test)]
pub(crate) fn test_world(rows: usize, cols: usize, set: &[(usize, usize, i32)]) -> World {
    let mut codes = vec![0i32; rows * cols];
    for &(r, c, v) in set {
        codes[r * cols + c] = v;
    }
    from_codes("test", cols, rows, &codes).unwrap()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matrix(rows: usize, cols: usize, set: &[(usize, usize, i32)]) -> String {
        let mut m = vec![vec![0i32; cols]; rows];
        for &(r, c, v) in set {
            m[r][c] = v;
        }
        m.iter()
            .map(|r| {
                r.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn codes_become_walls_lights_objects_and_a_start() {
        let text = format!(
            "# test fixture\n{}",
            matrix(
                120,
                150,
                &[(0, 0, 1), (10, 20, 2), (50, 50, 4), (99, 9, -270)]
            )
        );
        let w = parse_arena("t", &text).unwrap();
        assert_eq!((w.width_mm(), w.height_mm()), (150, 120));
        assert_eq!(w.colour_at(0.5, 119.5), WALL_GREY);
        assert_eq!(w.lights(), &[Light { x: 20.5, y: 109.5 }]);
        assert_eq!(w.objects().len(), 1);
        assert_eq!(w.colour_at(50.5, 69.5), CYLINDER_GREY);
        assert_eq!(
            w.grid().colour_at(50.5, 69.5),
            0,
            "objects are not in the wall grid"
        );
        let s = w.start();
        assert!((s.x - 9.5).abs() < 1e-9 && (s.y - 20.5).abs() < 1e-9);
        assert!((s.theta - 270f64.to_radians()).abs() < 1e-9);
    }

    #[test]
    fn several_start_cells_place_robots_in_row_major_order() {
        let text = matrix(
            120,
            150,
            &[
                (80, 10, -90),
                (20, 100, -180),
                (20, 101, -180),
                (80, 120, -45),
            ],
        );
        let w = parse_arena("t", &text).unwrap();
        let got: Vec<(f64, f64, f64)> = w
            .starts()
            .iter()
            .map(|p| (p.x, p.y, p.theta.to_degrees().round()))
            .collect();
        assert_eq!(
            got,
            vec![
                (101.0, 99.5, 180.0),
                (10.5, 39.5, 90.0),
                (120.5, 39.5, 45.0)
            ]
        );
        assert_eq!(w.start(), w.starts()[0]);
    }

    #[test]
    fn bad_matrices_are_refused_with_the_reason() {
        let ragged = format!("{}\n0 0", matrix(100, 100, &[]));
        let cases: Vec<(String, &str)> = vec![
            (String::new(), "empty"),
            (matrix(100, 100, &[(3, 3, 7)]), "code 7"),
            (ragged, "row has 2 values"),
            (matrix(50, 100, &[]), "below the minimum"),
            ("0 x\n".into(), "not an integer"),
        ];
        for (text, want) in cases {
            let err = parse_arena("t", &text).unwrap_err().to_string();
            assert!(err.contains(want), "{err:?} should mention {want:?}");
        }
    }
}
