//! The run's plots, after the report's figures 11–18, each written as SVG and PNG (drawn with
//! [`crate::plot`]: 1:1 aspect, axes in mm, legend outside the data):
//!
//! * `truth` (figures 11, 15): the arena's walls, the obstacles and the true path, with the start
//!   and end poses — only with ground truth;
//! * `particles` (figures 12, 14, 17, 18): every particle at every step coloured by the step
//!   (pale first, dark last) and every particle's landmarks at the end (a run with
//!   `--resample never` gives figures 14 and 18);
//! * `estimate` (figures 13, 16): the weighted-average path, dead reckoning from the encoders and
//!   the true path on one map, start and end poses with their heading, the map's landmarks with
//!   their 2σ ellipses.
//!
//! With ground truth everything is drawn in the world frame (the run's start-frame estimates
//! moved by the true start pose, see [`super::score`]), and every map has beside it the pose
//! error of SLAM and of dead reckoning against the step; without, in the start frame.

use std::path::{Path, PathBuf};

use khepera_protocol::RobotUnits;
use nalgebra::Matrix2;

use crate::plot::{Color, Figure, LineChart, Marker, PlotError};

use super::controller::RunRecord;
use super::score::{dead_reckoning, match_steps, Alignment, TruthRow};
use super::world::World;

/// Thickness drawn for the arena's border wall, mm.
const WALL_MM: f64 = 12.0;
/// The estimate's colour.
const ESTIMATE: Color = Color::BLUE;
/// Dead reckoning's colour.
const DEAD_RECKONING: Color = Color::ORANGE;
/// Line widths, px: the true path under dead reckoning under the estimate, each wider than the
/// next so that all three show where they coincide (an exact robot).
const TRUTH_WIDTH: u32 = 6;
/// See [`TRUTH_WIDTH`].
const DEAD_RECKONING_WIDTH: u32 = 4;
/// The landmarks' colour.
const LANDMARKS: Color = Color::MAGENTA;

/// Ground truth for the plots.
#[derive(Debug, Clone, Copy)]
pub struct Truth<'a> {
    /// The true poses.
    pub rows: &'a [TruthRow],
    /// The world.
    pub world: &'a World,
}

/// The arena's border wall and its obstacles.
fn arena(mut fig: Figure, world: &World) -> Figure {
    let (w, h, t) = (world.width_mm, world.height_mm, WALL_MM);
    for (min, max) in [
        ((-t, -t), (w + t, 0.0)),
        ((-t, h), (w + t, h + t)),
        ((-t, 0.0), (0.0, h)),
        ((w, 0.0), (w + t, h)),
    ] {
        fig = fig.rect("arena wall", min, max, Color::DARK_GREY);
    }
    for o in &world.obstacles {
        for r in &o.rects {
            fig = fig.rect(
                "obstacle",
                (r.x_min, r.y_min),
                (r.x_max, r.y_max),
                Color::GREY,
            );
        }
        for &(x, y, rad) in &o.discs {
            fig = fig.labelled_ellipse(
                "obstacle",
                (x, y),
                &(Matrix2::identity() * rad * rad),
                1.0,
                Color::GREY,
            );
        }
    }
    fig
}

/// A path's start and end markers (`name` says whose).
fn ends(fig: Figure, name: &str, poses: &[(f64, f64, f64)], color: Color) -> Figure {
    match (poses.first(), poses.last()) {
        (Some(&first), Some(&last)) => fig
            .pose(&format!("{name}: start"), first, color, Marker::Start)
            .pose(&format!("{name}: end"), last, color, Marker::End),
        _ => fig,
    }
}

fn xy(poses: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
    poses.iter().map(|p| (p.0, p.1)).collect()
}

/// Everything the maps draw, in the frame they are drawn in.
struct Frame<'a> {
    truth: Option<Truth<'a>>,
    true_path: Vec<(f64, f64, f64)>,
    estimate: Vec<(f64, f64, f64)>,
    odometry: Vec<(f64, f64, f64)>,
    errors: Option<LineChart>,
}

fn frame<'a>(record: &RunRecord, truth: Option<Truth<'a>>) -> (Frame<'a>, Option<Alignment>) {
    let matches = truth.map(|t| match_steps(&record.trajectory, t.rows));
    let align = truth.zip(matches.as_ref()).map(|(t, m)| {
        let i = m.first().copied().flatten().unwrap_or(0);
        let o = t.rows[i.min(t.rows.len() - 1)];
        Alignment {
            origin: (o.x, o.y, o.heading),
        }
    });
    let place = |(x, y, h): (f64, f64, f64)| match align {
        Some(a) => {
            let (x, y) = a.point(x, y);
            (x, y, a.heading(h))
        }
        None => (x, y, h),
    };
    let estimate: Vec<_> = record
        .trajectory
        .iter()
        .map(|r| place((r.x, r.y, r.heading)))
        .collect();
    let odometry: Vec<_> = dead_reckoning(&record.trajectory, &RobotUnits::KHEPERA_II)
        .into_iter()
        .map(place)
        .collect();
    let true_path = truth.map_or(Vec::new(), |t| {
        t.rows.iter().map(|r| (r.x, r.y, r.heading)).collect()
    });
    let errors = truth.zip(matches.as_ref()).map(|(t, m)| {
        let error = |path: &[(f64, f64, f64)]| -> Vec<(f64, f64)> {
            path.iter()
                .zip(m)
                .enumerate()
                .filter_map(|(k, (p, i))| {
                    let r = t.rows[(*i)?];
                    Some((k as f64, (p.0 - r.x).hypot(p.1 - r.y)))
                })
                .collect()
        };
        LineChart::new("position error against the truth", "step", "error (mm)")
            .series("SLAM estimate", &error(&estimate), ESTIMATE)
            .series("dead reckoning", &error(&odometry), DEAD_RECKONING)
    });
    (
        Frame {
            truth,
            true_path,
            estimate,
            odometry,
            errors,
        },
        align,
    )
}

impl Frame<'_> {
    /// A map with the arena, the true path and the error chart when there is ground truth.
    fn map(&self, title: &str) -> Figure {
        let axes = if self.truth.is_some() {
            ("x, world frame (mm)", "y, world frame (mm)")
        } else {
            ("x, start frame (mm)", "y, start frame (mm)")
        };
        let mut fig = Figure::new(title).axes(axes.0, axes.1);
        if let Some(t) = self.truth {
            fig = arena(fig, t.world).line(
                "true path",
                &xy(&self.true_path),
                Color::BLACK,
                TRUTH_WIDTH,
            );
            fig = ends(fig, "truth", &self.true_path, Color::BLACK);
        }
        if let Some(chart) = &self.errors {
            fig = fig.panel(chart.clone());
        }
        fig
    }
}

/// Writes the plots into `dir` (SVG and PNG each); returns the files written. `title` names the
/// run's settings, `world` the arena.
pub fn save_plots(
    dir: &Path,
    record: &RunRecord,
    truth: Option<Truth<'_>>,
    title: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let (frame, align) = frame(record, truth);
    let tf = |x: f64, y: f64| align.map_or((x, y), |a| a.point(x, y));
    let rot = |c: [[f64; 2]; 2]| {
        let m = Matrix2::new(c[0][0], c[0][1], c[1][0], c[1][1]);
        match align {
            Some(a) => {
                let (s, co) = a.origin.2.sin_cos();
                let r = Matrix2::new(co, -s, s, co);
                r * m * r.transpose()
            }
            None => m,
        }
    };
    let mut written = Vec::new();
    if let Some(t) = truth {
        let fig = frame.map(&format!("{}: the true path", t.world.name));
        written.extend(fig.save(dir.join("truth"))?);
    }
    let last_step = record
        .particles
        .iter()
        .map(|p| p.step)
        .max()
        .unwrap_or(0)
        .max(1);
    let cloud: Vec<_> = record
        .particles
        .iter()
        .map(|p| (tf(p.x, p.y), Color::ramp(p.step as f64 / last_step as f64)))
        .collect();
    let all_lm: Vec<(f64, f64)> = record
        .all_landmarks
        .iter()
        .map(|&(x, y)| tf(x, y))
        .collect();
    let fig = frame
        .map(&format!("{title}: every particle at every step"))
        .cloud("particles, by step (pale: first, dark: last)", &cloud, 1)
        .points("landmarks of every particle", &all_lm, LANDMARKS, 2);
    written.extend(fig.save(dir.join("particles"))?);
    let landmarks: Vec<(f64, f64)> = record.map.landmarks.iter().map(|l| tf(l.x, l.y)).collect();
    let mut fig = frame
        .map(&format!("{title}: estimate, dead reckoning and truth"))
        .line(
            "dead reckoning (encoders)",
            &xy(&frame.odometry),
            DEAD_RECKONING,
            DEAD_RECKONING_WIDTH,
        )
        .path(
            "SLAM estimate (weighted mean)",
            &xy(&frame.estimate),
            ESTIMATE,
        );
    fig = ends(fig, "dead reckoning", &frame.odometry, DEAD_RECKONING);
    fig = ends(fig, "estimate", &frame.estimate, ESTIMATE);
    fig = fig.points("landmarks (best particle)", &landmarks, LANDMARKS, 4);
    for l in &record.map.landmarks {
        fig = fig.labelled_ellipse(
            "landmark 2σ ellipse",
            tf(l.x, l.y),
            &rot(l.cov),
            2.0,
            LANDMARKS,
        );
    }
    written.extend(fig.save(dir.join("estimate"))?);
    Ok(written)
}
