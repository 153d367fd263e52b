//! The built-in worlds: `empty` and the report's two arenas (seed-implementation.md).
//!
//! Rows and columns below are the report's, 1-based as in MATLAB/KiKS, ranges inclusive.

use super::arena::from_codes;
use super::World;
use crate::error::Result;

/// The names `--world` accepts besides a file.
pub const NAMES: [&str; 3] = ["empty", "fig11", "fig15"];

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

/// The built-in world called `name`, if there is one.
pub fn builtin(name: &str) -> Option<Result<World>> {
    let spec = match name {
        "empty" => &EMPTY,
        "fig11" => &FIG11,
        "fig15" => &FIG15,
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
    fn every_builtin_builds_and_starts_free() {
        for name in NAMES {
            let w = builtin(name).unwrap().unwrap();
            let s = w.start();
            assert!(w.disc_is_free(s.x, s.y, 35.0), "{name}");
        }
        assert!(builtin("nope").is_none());
    }
}
