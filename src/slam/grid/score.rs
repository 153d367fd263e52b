//! A grid map against the world: occupied/free agreement over the cells the robot could have
//! seen (`map_precision`, `map_recall`, `map_iou` in `khepera score`).
//!
//! * The map's own cells are scored (its lattice in the start frame, extended to cover the
//!   arena), each cell's centre moved into the world by the run's [`Alignment`] (the true start
//!   pose; no fitting).
//! * A cell is **truly occupied** when its centre lies in an obstacle or outside the arena (the
//!   border wall).
//! * A cell **could have been seen** when a ray of a sensor's cone, cast along the true path
//!   (every truth row that moved 5 mm or turned 5° since the last one used), reaches it before
//!   any truly occupied cell and within the distance at which an obstacle on that ray gives a
//!   reading [`SEEN_COUNTS`] above the residual (the response and cone of [`IrBeams`]); the
//!   first occupied cell a ray meets is seen, what lies behind it is not.
//! * Over the seen cells, with "occupied" meaning mapped occupied (map_server's 0.65
//!   threshold): `precision = TP / (TP + FP)`, `recall = TP / (TP + FN)`,
//!   `IoU = TP / (TP + FP + FN)`, all of the occupied class, at the map's resolution and with
//!   no tolerance: a wall mapped one cell off counts as missed and as false.

use serde::Serialize;

use crate::fastslam::grid::{to_world, GridGeometry, OccupancyGrid};
use crate::fastslam::Pose;
use crate::slam::score::{Alignment, TruthRow};
use crate::slam::world::{Obstacle, World};

use super::export::{Cropped, OCCUPIED};
use super::ir::{distance_for, IrBeams};

/// Counts above the residual an obstacle must give on a ray for its cell to count as seen: the
/// emulator's noise (25 % relative near the residual, 1 % uniform background) makes weaker
/// readings ambiguous.
pub const SEEN_COUNTS: f64 = 50.0;

/// The map's scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MapScore {
    /// Of the seen cells mapped occupied, the share truly occupied.
    pub precision: Option<f64>,
    /// Of the seen cells truly occupied, the share mapped occupied.
    pub recall: Option<f64>,
    /// Intersection over union of the occupied cells.
    pub iou: Option<f64>,
    /// The IoU with a tolerance of one cell (see the module's description).
    pub iou_1cell: Option<f64>,
    /// Cells the robot could have seen.
    pub cells_seen: usize,
}

fn inside(o: &Obstacle, x: f64, y: f64) -> bool {
    o.rects.iter().any(|r| r.signed_distance(x, y) <= 0.0)
        || o.discs
            .iter()
            .any(|(cx, cy, r)| (x - cx).hypot(y - cy) <= *r)
}

/// Whether world point `(x, y)` is an obstacle or the border wall.
fn occupied(world: &World, x: f64, y: f64) -> bool {
    world.border_distance(x, y) < 0.0 || world.obstacles.iter().any(|o| inside(o, x, y))
}

fn world_to_start(a: &Alignment, x: f64, y: f64) -> (f64, f64) {
    let (s, c) = a.origin.2.sin_cos();
    let (dx, dy) = (x - a.origin.0, y - a.origin.1);
    (c * dx + s * dy, -s * dx + c * dy)
}

/// The map's lattice extended over the arena (and 30 mm of its wall), in the start frame.
fn lattice(map: &GridGeometry, world: &World, align: &Alignment) -> GridGeometry {
    let m = 30.0;
    let corners = [
        (-m, -m),
        (world.width_mm + m, -m),
        (-m, world.height_mm + m),
        (world.width_mm + m, world.height_mm + m),
    ]
    .map(|(x, y)| world_to_start(align, x, y));
    let r = map.resolution;
    let lo = |v: f64, o: f64| ((v - o) / r).floor();
    let xs = corners.map(|c| c.0);
    let ys = corners.map(|c| c.1);
    let (min_x, max_x) = (
        xs.iter().copied().fold(f64::INFINITY, f64::min),
        xs.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (min_y, max_y) = (
        ys.iter().copied().fold(f64::INFINITY, f64::min),
        ys.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    );
    let (ix0, iy0) = (lo(min_x, map.origin_x), lo(min_y, map.origin_y));
    GridGeometry {
        resolution: r,
        origin_x: map.origin_x + ix0 * r,
        origin_y: map.origin_y + iy0 * r,
        width: ((max_x - min_x) / r).ceil() as usize + 2,
        height: ((max_y - min_y) / r).ceil() as usize + 2,
    }
}

/// Scores `map` (start frame) against `world` along the true path `truth`.
pub fn score_map(map: &Cropped, truth: &[TruthRow], world: &World, align: &Alignment) -> MapScore {
    let geometry = lattice(&map.geometry, world, align);
    if geometry.validate().is_err() {
        return MapScore {
            precision: None,
            recall: None,
            iou: None,
            iou_1cell: None,
            cells_seen: 0,
        };
    }
    let (w, h) = (geometry.width, geometry.height);
    let mut truth_occ = vec![false; w * h];
    for iy in 0..h {
        for ix in 0..w {
            let (x, y) = geometry.centre(ix, iy);
            let (wx, wy) = align.point(x, y);
            truth_occ[iy * w + ix] = occupied(world, wx, wy);
        }
    }
    let ir = IrBeams::default();
    let detect = SEEN_COUNTS / (1023.0 - ir.residual);
    let rays: Vec<(f64, f64)> = (0..ir.rays)
        .map(|j| {
            let spread = ir.spread_deg.to_radians();
            let n = ir.rays.max(2) - 1;
            let offset = -spread + 2.0 * spread * j as f64 / n as f64;
            let g = offset.cos().powi(2);
            (offset, distance_for(detect / g).min(ir.range_mm))
        })
        .collect();
    let tracer = OccupancyGrid::new(geometry);
    let mut seen = vec![false; w * h];
    let mut last: Option<&TruthRow> = None;
    for t in truth {
        if let Some(l) = last {
            let turned = crate::fastslam::wrap_angle(t.heading - l.heading).abs();
            if (t.x - l.x).hypot(t.y - l.y) < 5.0 && turned < 5f64.to_radians() {
                continue;
            }
        }
        last = Some(t);
        let (sx, sy) = world_to_start(align, t.x, t.y);
        let pose = Pose::new(sx, sy, t.heading - align.origin.2);
        for m in &ir.mounts {
            let from = to_world(&pose, m.x, m.y);
            for &(offset, reach) in &rays {
                let a = pose.theta + m.direction + offset;
                let to = (from.0 + reach * a.cos(), from.1 + reach * a.sin());
                tracer.trace(from, to, |ix, iy, _| {
                    seen[iy * w + ix] = true;
                    !truth_occ[iy * w + ix]
                });
            }
        }
    }
    let mapped: Vec<bool> = (0..w * h)
        .map(|k| {
            let (x, y) = geometry.centre(k % w, k / w);
            map.at(x, y) == OCCUPIED
        })
        .collect();
    // Whether `cells` holds a true cell on (ix, iy) or among its eight neighbours.
    let near = |cells: &[bool], ix: usize, iy: usize| {
        (iy.saturating_sub(1)..(iy + 2).min(h))
            .any(|y| (ix.saturating_sub(1)..(ix + 2).min(w)).any(|x| cells[y * w + x]))
    };
    let (mut tp, mut fp, mut fn_) = (0usize, 0usize, 0usize);
    let (mut found, mut missed, mut false_) = (0usize, 0usize, 0usize);
    for iy in 0..h {
        for ix in 0..w {
            let k = iy * w + ix;
            if !seen[k] {
                continue;
            }
            match (mapped[k], truth_occ[k]) {
                (true, true) => tp += 1,
                (true, false) => fp += 1,
                (false, true) => fn_ += 1,
                (false, false) => {}
            }
            if truth_occ[k] {
                if near(&mapped, ix, iy) {
                    found += 1;
                } else {
                    missed += 1;
                }
            }
            if mapped[k] && !near(&truth_occ, ix, iy) {
                false_ += 1;
            }
        }
    }
    let ratio = |a: usize, b: usize| (b > 0).then(|| a as f64 / b as f64);
    MapScore {
        precision: ratio(tp, tp + fp),
        recall: ratio(tp, tp + fn_),
        iou: ratio(tp, tp + fp + fn_),
        iou_1cell: ratio(found, found + missed + false_),
        cells_seen: seen.iter().filter(|s| **s).count(),
    }
}

#[cfg(test)]
mod tests {
    use super::super::export::crop;
    use super::*;

    fn row(x: f64, y: f64, heading: f64) -> TruthRow {
        TruthRow {
            x,
            y,
            heading,
            enc_left: 0,
            enc_right: 0,
        }
    }

    #[test]
    fn a_perfect_map_scores_one_and_a_shifted_one_less() {
        // The fig11 arena (500 × 500, a 21 mm square at x 279..300, y 315..336); the robot at
        // (230, 300) facing +x turns on the spot, so the sensors sweep the square's near faces.
        let world = World::builtin("fig11").unwrap();
        let align = Alignment {
            origin: (230.0, 300.0, 0.0),
        };
        let truth: Vec<TruthRow> = (0..36)
            .map(|k| row(230.0, 300.0, f64::from(k) * 10f64.to_radians()))
            .collect();
        let geometry = GridGeometry::centred(0.0, 0.0, 400.0, 5.0);
        let build = |shift: f64| {
            let mut g = OccupancyGrid::new(geometry);
            for iy in 0..geometry.height {
                for ix in 0..geometry.width {
                    let (x, y) = geometry.centre(ix, iy);
                    let (wx, wy) = align.point(x + shift, y);
                    let v = if occupied(&world, wx, wy) { 3.0 } else { -3.0 };
                    g.add(ix, iy, v, 3.5);
                }
            }
            score_map(&crop(&g), &truth, &world, &align)
        };
        let perfect = build(0.0);
        assert!(perfect.cells_seen > 100, "{perfect:?}");
        assert_eq!(
            (
                perfect.precision,
                perfect.recall,
                perfect.iou,
                perfect.iou_1cell
            ),
            (Some(1.0), Some(1.0), Some(1.0), Some(1.0))
        );
        // One cell (5 mm) off: strict IoU falls, the tolerant one forgives it; four cells not.
        let shifted = build(5.0);
        assert!(shifted.iou.unwrap() < 0.8, "{shifted:?}");
        assert!(shifted.iou_1cell.unwrap() > 0.95, "{shifted:?}");
        let far = build(20.0);
        assert!(far.iou_1cell.unwrap() < 0.5, "{far:?}");
        let empty = score_map(&crop(&OccupancyGrid::new(geometry)), &truth, &world, &align);
        assert_eq!((empty.precision, empty.recall), (None, Some(0.0)));
    }
}
