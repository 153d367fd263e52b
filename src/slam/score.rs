//! Scoring a run against ground truth (`khepera score`).
//!
//! * **Alignment.** The run's poses are in the start frame (the filter starts at `(0, 0, 0)`);
//!   the truth's pose at the start (the first truth row with the run's initial encoder counts)
//!   maps them into the world frame. SLAM is defined up to that pose, so this is the only
//!   alignment made (no fitting).
//! * **Matching steps to truth.** `khepera-emu --truth` writes the true pose and both encoder
//!   counts at every command. The controller never resets the encoders and records the counts
//!   it read at the end of each step, so step `k` is the first truth row, after step `k−1`'s, with
//!   exactly those counts.
//! * `pose_rmse_mm`: root mean square of the position error over the matched steps.
//! * A landmark **belongs** to the obstacle whose boundary is nearest, if that is within
//!   [`BELONG_MM`] (30 mm: the report's weighted model puts landmarks up to ~20 mm off the
//!   surface, and the table models at the obstacle's centre, ~10–40 mm inside); landmarks near no
//!   obstacle are `false_landmarks` (those within [`BELONG_MM`] of the arena's border wall are
//!   counted apart, as `wall_landmarks`).
//! * `landmark_error_mm`: mean distance from each belonging landmark to its obstacle's boundary.
//! * `obstacles_found`: obstacles with at least one landmark; `obstacles_total`: all obstacles
//!   inside the arena (the border wall is not one).

use std::path::Path;

use serde::Serialize;

use khepera_protocol::RobotUnits;

use crate::fastslam::{DiffDrive, MotionModel, Pose, WheelTravel};

use super::grid::export::Cropped;
use super::grid::score::score_map;
use super::output::{load_trajectory, read_bounded, MapFile, TrajectoryRow};
use super::world::World;

/// A landmark farther than this from every obstacle's boundary is a false landmark, mm.
pub const BELONG_MM: f64 = 30.0;

/// One true pose with the encoder counts at that moment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthRow {
    /// x, mm (world frame).
    pub x: f64,
    /// y, mm.
    pub y: f64,
    /// Heading, rad.
    pub heading: f64,
    /// Left encoder, pulses.
    pub enc_left: i64,
    /// Right encoder, pulses.
    pub enc_right: i64,
}

/// The scores (`score.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Score {
    /// RMS position error over the matched steps, mm.
    pub pose_rmse_mm: Option<f64>,
    /// RMS position error of dead reckoning (the encoders integrated, no SLAM) over the same
    /// steps, mm: the baseline SLAM has to beat.
    pub odometry_rmse_mm: Option<f64>,
    /// RMS heading error over the matched steps, degrees.
    pub heading_rmse_deg: Option<f64>,
    /// Final position error, mm.
    pub final_pose_error_mm: Option<f64>,
    /// Mean distance from each belonging landmark to its obstacle's boundary, mm.
    pub landmark_error_mm: Option<f64>,
    /// Obstacles with at least one landmark.
    pub obstacles_found: usize,
    /// Obstacles in the arena.
    pub obstacles_total: usize,
    /// Landmarks near no obstacle and not near the border wall.
    pub false_landmarks: usize,
    /// Landmarks near the border wall.
    pub wall_landmarks: usize,
    /// Landmarks in the map.
    pub landmarks: usize,
    /// Steps matched to truth rows / steps in the trajectory.
    pub steps_matched: usize,
    /// Steps in the trajectory (including the start row).
    pub steps_total: usize,
    /// Grid maps: of the seen cells mapped occupied, the share truly occupied (see
    /// [`super::grid::score`]).
    pub map_precision: Option<f64>,
    /// Grid maps: of the seen cells truly occupied, the share mapped occupied.
    pub map_recall: Option<f64>,
    /// Grid maps: intersection over union of the occupied cells seen.
    pub map_iou: Option<f64>,
    /// Grid maps: the same with a tolerance of one cell.
    pub map_iou_1cell: Option<f64>,
    /// Grid maps: cells the robot could have seen.
    pub map_cells_seen: Option<usize>,
}

/// Parses the truth CSV: a header naming the columns (`x`, `y`, `heading` or `heading_rad` or
/// `heading_deg`, and two encoder columns whose names contain `left` and `right`), then rows.
pub fn parse_truth(text: &str) -> Result<Vec<TruthRow>, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
    let (_, header) = lines.next().ok_or("the truth file is empty")?;
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let find = |pred: &dyn Fn(&str) -> bool, what: &str| {
        names
            .iter()
            .position(|n| pred(n))
            .ok_or(format!("the truth header {header:?} has no {what} column"))
    };
    let ix = find(&|n| n == "x" || n == "x_mm", "x")?;
    let iy = find(&|n| n == "y" || n == "y_mm", "y")?;
    let ih = find(
        &|n| n.starts_with("heading") || n.starts_with("theta"),
        "heading",
    )?;
    let degrees = names[ih].ends_with("deg");
    let il = find(&|n| n.contains("left"), "left encoder")?;
    let ir = find(&|n| n.contains("right"), "right encoder")?;
    let mut rows = Vec::new();
    for (n, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |i: usize| -> Result<f64, String> {
            f.get(i)
                .and_then(|s| s.parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or(format!(
                    "truth line {}: column {} is missing or not a number",
                    n + 1,
                    i + 1
                ))
        };
        let h = get(ih)?;
        rows.push(TruthRow {
            x: get(ix)?,
            y: get(iy)?,
            heading: if degrees { h.to_radians() } else { h },
            enc_left: get(il)?.round() as i64,
            enc_right: get(ir)?.round() as i64,
        });
    }
    if rows.is_empty() {
        return Err("the truth file has no rows".into());
    }
    Ok(rows)
}

/// The rigid transform from the start frame into the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alignment {
    /// The start pose in the world `(x, y, heading)`.
    pub origin: (f64, f64, f64),
}

impl Alignment {
    /// A start-frame point in the world frame.
    pub fn point(&self, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = self.origin.2.sin_cos();
        (self.origin.0 + c * x - s * y, self.origin.1 + s * x + c * y)
    }

    /// A start-frame heading in the world frame.
    pub fn heading(&self, h: f64) -> f64 {
        crate::fastslam::wrap_angle(self.origin.2 + h)
    }
}

/// For each trajectory row, the index of its truth row (sequential match on encoder counts).
pub fn match_steps(trajectory: &[TrajectoryRow], truth: &[TruthRow]) -> Vec<Option<usize>> {
    let mut next = 0;
    trajectory
        .iter()
        .map(|row| {
            let found = truth[next.min(truth.len())..]
                .iter()
                .position(|t| t.enc_left == row.enc_left && t.enc_right == row.enc_right)
                .map(|k| k + next);
            if let Some(i) = found {
                next = i;
            }
            found
        })
        .collect()
}

/// The run's start frame in the world: the truth's pose at the first matched step (else the
/// first truth row).
pub fn alignment(matches: &[Option<usize>], truth: &[TruthRow]) -> Alignment {
    let origin = matches
        .first()
        .copied()
        .flatten()
        .map(|i| truth[i])
        .or_else(|| truth.first().copied())
        .map(|t| (t.x, t.y, t.heading))
        .unwrap_or((0.0, 0.0, 0.0));
    Alignment { origin }
}

/// Scores a run: its trajectory and map against the truth and the world (the landmarks; a grid
/// map is scored by [`score_run`], which reads its image).
pub fn score(
    trajectory: &[TrajectoryRow],
    map: &MapFile,
    truth: &[TruthRow],
    world: &World,
) -> Score {
    let matches = match_steps(trajectory, truth);
    let align = alignment(&matches, truth);
    let mut sq = Vec::new();
    let mut hq = Vec::new();
    for (row, m) in trajectory.iter().zip(&matches) {
        if let Some(i) = m {
            let (x, y) = align.point(row.x, row.y);
            let t = truth[*i];
            sq.push((x - t.x).powi(2) + (y - t.y).powi(2));
            hq.push(crate::fastslam::wrap_angle(align.heading(row.heading) - t.heading).powi(2));
        }
    }
    let rms = |v: &[f64]| (!v.is_empty()).then(|| (v.iter().sum::<f64>() / v.len() as f64).sqrt());
    let odometry = dead_reckoning(trajectory, &RobotUnits::KHEPERA_II);
    let oq: Vec<f64> = odometry
        .iter()
        .zip(&matches)
        .filter_map(|(p, m)| {
            let t = truth[(*m)?];
            let (x, y) = align.point(p.0, p.1);
            Some((x - t.x).powi(2) + (y - t.y).powi(2))
        })
        .collect();
    let mut found = vec![false; world.obstacles.len()];
    let (mut errors, mut false_lm, mut wall_lm) = (Vec::new(), 0, 0);
    for lm in &map.landmarks {
        let (x, y) = align.point(lm.x, lm.y);
        let nearest = world
            .obstacles
            .iter()
            .enumerate()
            .map(|(i, o)| (i, o.boundary_distance(x, y)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match nearest {
            Some((i, d)) if d <= BELONG_MM => {
                found[i] = true;
                errors.push(d);
            }
            _ if world.border_distance(x, y) <= BELONG_MM => wall_lm += 1,
            _ => false_lm += 1,
        }
    }
    Score {
        pose_rmse_mm: rms(&sq),
        odometry_rmse_mm: rms(&oq),
        heading_rmse_deg: rms(&hq).map(f64::to_degrees),
        final_pose_error_mm: sq.last().map(|v| v.sqrt()),
        landmark_error_mm: (!errors.is_empty())
            .then(|| errors.iter().sum::<f64>() / errors.len() as f64),
        obstacles_found: found.iter().filter(|f| **f).count(),
        obstacles_total: world.obstacles.len(),
        false_landmarks: false_lm,
        wall_landmarks: wall_lm,
        landmarks: map.landmarks.len(),
        steps_matched: matches.iter().filter(|m| m.is_some()).count(),
        steps_total: trajectory.len(),
        map_precision: None,
        map_recall: None,
        map_iou: None,
        map_iou_1cell: None,
        map_cells_seen: None,
    }
}

/// The poses dead reckoning gives from the trajectory's encoder counts (start frame, one per
/// row): differential-drive odometry with the robot's pulse size and wheel base.
pub fn dead_reckoning(trajectory: &[TrajectoryRow], units: &RobotUnits) -> Vec<(f64, f64, f64)> {
    let drive = DiffDrive {
        wheel_base: units.wheel_base_mm,
        noise_per_mm: 0.0,
        noise_floor_mm: 0.0,
    };
    let mut pose = Pose::new(0.0, 0.0, 0.0);
    let mut prev: Option<(i64, i64)> = None;
    trajectory
        .iter()
        .map(|r| {
            if let Some((l, rr)) = prev {
                let u = WheelTravel {
                    left: (r.enc_left - l) as f64 * units.mm_per_pulse,
                    right: (r.enc_right - rr) as f64 * units.mm_per_pulse,
                };
                pose = drive.predict(&pose, &u);
            }
            prev = Some((r.enc_left, r.enc_right));
            (pose.x, pose.y, pose.theta)
        })
        .collect()
}

/// Scores the run in `run_dir` (its `trajectory.csv` and `map.json`) against a truth file.
pub fn score_run(truth_path: &Path, world: &World, run_dir: &Path) -> Result<Score, String> {
    let truth = parse_truth(&read_bounded(truth_path)?)
        .map_err(|e| format!("{}: {e}", truth_path.display()))?;
    check_world(&truth, world).map_err(|e| {
        format!(
            "{} does not belong to world {}: {e} (pass the --world the emulator ran, or the \
             .obstacles.json written beside the truth file)",
            truth_path.display(),
            world.name
        )
    })?;
    let trajectory = load_trajectory(&run_dir.join("trajectory.csv"))?;
    let map = MapFile::load(&run_dir.join("map.json"))?;
    let mut s = score(&trajectory, &map, &truth, world);
    if let Some(entry) = &map.grid {
        let grid = Cropped::load(run_dir, entry)?;
        let align = alignment(&match_steps(&trajectory, &truth), &truth);
        let m = score_map(&grid, &truth, world, &align);
        s.map_precision = m.precision;
        s.map_recall = m.recall;
        s.map_iou = m.iou;
        s.map_iou_1cell = m.iou_1cell;
        s.map_cells_seen = Some(m.cells_seen);
    }
    Ok(s)
}

/// How far the truth's first pose may lie from the world's start pose, mm.
const START_TOLERANCE_MM: f64 = 2.0;

/// Checks that `truth` was recorded in `world`: every true position inside the arena and, when
/// the world knows its start pose, the first one on it.
pub fn check_world(truth: &[TruthRow], world: &World) -> Result<(), String> {
    if let Some(r) = truth
        .iter()
        .find(|r| !(0.0..=world.width_mm).contains(&r.x) || !(0.0..=world.height_mm).contains(&r.y))
    {
        return Err(format!(
            "the robot is at ({:.1}, {:.1}) mm, outside its {} × {} mm arena",
            r.x, r.y, world.width_mm, world.height_mm
        ));
    }
    if let (Some((x, y, _)), Some(first)) = (world.start, truth.first()) {
        let d = (first.x - x).hypot(first.y - y);
        if d > START_TOLERANCE_MM {
            return Err(format!(
                "it starts at ({:.1}, {:.1}) mm, {d:.1} mm from the world's start ({x:.1}, {y:.1})",
                first.x, first.y
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::output::{MapLandmark, PoseOut, MAP_FORMAT};
    use super::*;

    #[test]
    fn a_truth_from_another_world_is_refused() {
        let fig11 = World::load("fig11").unwrap();
        let fig15 = World::load("fig15").unwrap();
        let at_start = |w: &World| {
            let (x, y, heading) = w.start.unwrap();
            vec![TruthRow {
                x,
                y,
                heading,
                enc_left: 0,
                enc_right: 0,
            }]
        };
        // (truth recorded on, checked against, fragment of the error or None)
        let cases = [
            (&fig11, &fig11, None),
            (&fig15, &fig15, None),
            (&fig15, &fig11, Some("outside its 500 × 500 mm arena")),
            (&fig11, &fig15, Some("from the world's start")),
        ];
        for (recorded, checked, fragment) in cases {
            let result = check_world(&at_start(recorded), checked);
            match fragment {
                None => assert!(
                    result.is_ok(),
                    "{} on {}: {result:?}",
                    recorded.name,
                    checked.name
                ),
                Some(f) => assert!(
                    result.as_ref().is_err_and(|e| e.contains(f)),
                    "{} on {}: {result:?}",
                    recorded.name,
                    checked.name
                ),
            }
        }
    }

    fn traj(rows: &[(i64, i64, f64, f64, f64)]) -> Vec<TrajectoryRow> {
        rows.iter()
            .enumerate()
            .map(|(i, &(l, r, x, y, h))| TrajectoryRow {
                step: i,
                kind: "straight".into(),
                left_mm: 0.0,
                right_mm: 0.0,
                enc_left: l,
                enc_right: r,
                x,
                y,
                heading: h,
                std: [0.0; 3],
                ess: 1.0,
                resampled: false,
                samples: 0,
                measurement: None,
            })
            .collect()
    }

    fn map(landmarks: &[(f64, f64)]) -> MapFile {
        MapFile {
            format: MAP_FORMAT.into(),
            frame: String::new(),
            plan: "t".into(),
            sensor_model: "weighted".into(),
            mapper: "landmarks".into(),
            particles: 1,
            resample: "auto".into(),
            seed: 0,
            steps_planned: 0,
            steps_done: 0,
            ended: "completed".into(),
            measurements: 0,
            resamples: 0,
            pose: PoseOut {
                x: 0.0,
                y: 0.0,
                heading_rad: 0.0,
            },
            landmarks: landmarks
                .iter()
                .enumerate()
                .map(|(id, &(x, y))| MapLandmark {
                    id,
                    x,
                    y,
                    cov: [[1.0, 0.0], [0.0, 1.0]],
                    count: 1,
                    observed: 1,
                })
                .collect(),
            grid: None,
        }
    }

    #[test]
    fn dead_reckoning_integrates_the_encoders() {
        // 125 pulses = 10 mm straight, then a quarter turn right (521 pulses ≈ 41.68 mm a wheel).
        let t = traj(&[
            (0, 0, 0.0, 0.0, 0.0),
            (125, 125, 0.0, 0.0, 0.0),
            (646, -396, 0.0, 0.0, 0.0),
            (771, -271, 0.0, 0.0, 0.0),
        ]);
        let p = dead_reckoning(&t, &RobotUnits::KHEPERA_II);
        let turn: f64 = -2.0 * 521.0 * 0.08 / 53.0;
        let want = [
            (0.0, 0.0, 0.0),
            (10.0, 0.0, 0.0),
            (10.0, 0.0, turn),
            (10.0 + 10.0 * turn.cos(), 10.0 * turn.sin(), turn),
        ];
        for (got, want) in p.iter().zip(want) {
            assert!(
                (got.0 - want.0).abs() < 1e-9
                    && (got.1 - want.1).abs() < 1e-9
                    && (got.2 - want.2).abs() < 1e-9,
                "{got:?} vs {want:?}"
            );
        }
    }

    #[test]
    fn truth_header_variants() {
        let a =
            parse_truth("time_s,x,y,heading_rad,left,right\n0,1,2,0.5,0,0\n0.1,1,2,0.5,10,12\n")
                .unwrap();
        assert_eq!(a.len(), 2);
        assert_eq!((a[1].enc_left, a[1].enc_right), (10, 12));
        let d = parse_truth("t,x_mm,y_mm,heading_deg,enc_left,enc_right\n0,1,2,90,0,0\n").unwrap();
        assert!((d[0].heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        for (bad, fragment) in [
            ("", "empty"),
            ("t,y,heading,l,r\n", "no x"),
            ("x,y,heading,left,right\n", "no rows"),
            ("x,y,heading,left,right\n1,2,x,0,0\n", "line 2"),
        ] {
            assert!(parse_truth(bad).unwrap_err().contains(fragment), "{bad:?}");
        }
    }

    #[test]
    fn scores_an_aligned_run() {
        // The robot starts at (100, 200) facing +y (90°) and drives 10 mm twice; the estimate is in
        // the start frame (x forward), one step 2 mm off sideways.
        let h = std::f64::consts::FRAC_PI_2;
        let truth = [
            TruthRow {
                x: 100.0,
                y: 200.0,
                heading: h,
                enc_left: 0,
                enc_right: 0,
            },
            TruthRow {
                x: 100.0,
                y: 205.0,
                heading: h,
                enc_left: 60,
                enc_right: 60,
            },
            TruthRow {
                x: 100.0,
                y: 210.0,
                heading: h,
                enc_left: 125,
                enc_right: 125,
            },
            TruthRow {
                x: 100.0,
                y: 210.0,
                heading: h,
                enc_left: 125,
                enc_right: 125,
            },
            TruthRow {
                x: 100.0,
                y: 220.0,
                heading: h,
                enc_left: 250,
                enc_right: 250,
            },
        ];
        let t = traj(&[
            (0, 0, 0.0, 0.0, 0.0),
            (125, 125, 10.0, 2.0, 0.0),
            (250, 250, 20.0, 0.0, 0.0),
            (999, 999, 0.0, 0.0, 0.0),
        ]);
        assert_eq!(
            match_steps(&t, &truth),
            vec![Some(0), Some(2), Some(4), None]
        );
        let mut world = World::builtin("empty").unwrap();
        world.obstacles = World::builtin("fig11").unwrap().obstacles; // x 279..300, y 315..336
                                                                      // Landmarks in the start frame: forward = +y world, left = −x world.
                                                                      // (120, -185) → world (285, 320): inside, 5 mm deep. (120, -170) → (270, 320): 9 mm outside.
                                                                      // (0, 100) → (0, 200): at the border wall. (10, 100) → (0, 210)... (300, 0) → (100, 500): nothing.
        let m = map(&[(120.0, -185.0), (120.0, -170.0), (0.0, 95.0), (150.0, 0.0)]);
        let s = score(&t, &m, &truth, &world);
        assert_eq!(s.steps_matched, 3);
        assert!(
            (s.pose_rmse_mm.unwrap() - (4.0f64 / 3.0).sqrt()).abs() < 1e-9,
            "{s:?}"
        );
        assert!((s.landmark_error_mm.unwrap() - 7.0).abs() < 1e-9, "{s:?}");
        assert_eq!(
            (
                s.obstacles_found,
                s.obstacles_total,
                s.false_landmarks,
                s.wall_landmarks
            ),
            (1, 1, 1, 1)
        );
        let none = score(&t, &map(&[]), &truth, &world);
        assert_eq!((none.obstacles_found, none.landmark_error_mm), (0, None));
    }
}
