//! The run's SVG plots, after the report's figures 11–18 (drawn with [`crate::plot`]):
//!
//! * `truth.svg` (figures 11, 15): the true path and the obstacles — only with ground truth;
//! * `particles.svg` (figures 12, 14, 17, 18): every particle at every step and every particle's
//!   landmarks at the end (a run with `--resample never` gives figures 14 and 18);
//! * `estimate.svg` (figures 13, 16): the weighted-average path and the map's landmarks with their
//!   2σ ellipses, over the true path and obstacles when ground truth is given.
//!
//! With ground truth everything is drawn in the world frame (the run's start-frame estimates
//! moved by the true start pose, see [`super::score`]); without, in the start frame.

use std::path::{Path, PathBuf};

use nalgebra::Matrix2;

use crate::plot::{Color, Figure, PlotError};

use super::controller::RunRecord;
use super::score::{match_steps, Alignment, TruthRow};
use super::world::World;

/// Ground truth for the plots.
#[derive(Debug, Clone, Copy)]
pub struct Truth<'a> {
    /// The true poses.
    pub rows: &'a [TruthRow],
    /// The world.
    pub world: &'a World,
}

fn obstacles(mut fig: Figure, world: &World) -> Figure {
    for o in &world.obstacles {
        for r in &o.rects {
            fig = fig.rect((r.x_min, r.y_min), (r.x_max, r.y_max), Color::GREY);
        }
        for &(x, y, rad) in &o.discs {
            fig = fig.ellipse((x, y), &(Matrix2::identity() * rad * rad), 1.0, Color::GREY);
        }
    }
    fig
}

/// Writes the plots into `dir`; returns the files written.
pub fn save_plots(
    dir: &Path,
    record: &RunRecord,
    truth: Option<Truth<'_>>,
    title: &str,
) -> Result<Vec<PathBuf>, PlotError> {
    let align = truth.map(|t| {
        let m = match_steps(&record.trajectory, t.rows);
        let i = m.first().copied().flatten().unwrap_or(0);
        let o = t.rows[i.min(t.rows.len() - 1)];
        Alignment {
            origin: (o.x, o.y, o.heading),
        }
    });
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
    let true_path: Vec<(f64, f64)> =
        truth.map_or(Vec::new(), |t| t.rows.iter().map(|r| (r.x, r.y)).collect());
    let mut written = Vec::new();
    if let Some(t) = truth {
        let fig = obstacles(
            Figure::new(&format!("{title}: true path and obstacles")),
            t.world,
        )
        .path("true path", &true_path, Color::BLACK);
        let p = dir.join("truth.svg");
        fig.save_svg(&p)?;
        written.push(p);
    }
    let particles: Vec<(f64, f64)> = record.particles.iter().map(|p| tf(p.x, p.y)).collect();
    let all_lm: Vec<(f64, f64)> = record
        .all_landmarks
        .iter()
        .map(|&(x, y)| tf(x, y))
        .collect();
    let mut fig = Figure::new(&format!("{title}: all particles, every step"));
    if let Some(t) = truth {
        fig = obstacles(fig, t.world);
    }
    fig = fig.points("particles", &particles, Color::RED, 1).points(
        "landmarks (all particles)",
        &all_lm,
        Color::BLUE,
        2,
    );
    let p = dir.join("particles.svg");
    fig.save_svg(&p)?;
    written.push(p);
    let mean_path: Vec<(f64, f64)> = record.trajectory.iter().map(|r| tf(r.x, r.y)).collect();
    let landmarks: Vec<(f64, f64)> = record.map.landmarks.iter().map(|l| tf(l.x, l.y)).collect();
    let mut fig = Figure::new(&format!("{title}: weighted-average path and landmarks"));
    if let Some(t) = truth {
        fig = obstacles(fig, t.world).path("true path", &true_path, Color::BLACK);
    }
    fig = fig
        .path("estimated path", &mean_path, Color::RED)
        .points("", &mean_path, Color::RED, 2)
        .points("landmarks", &landmarks, Color::BLUE, 4);
    for l in &record.map.landmarks {
        fig = fig.ellipse(tf(l.x, l.y), &rot(l.cov), 2.0, Color::BLUE);
    }
    let p = dir.join("estimate.svg");
    fig.save_svg(&p)?;
    written.push(p);
    Ok(written)
}
