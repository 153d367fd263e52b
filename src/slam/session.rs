//! Saving a run and summarising it: the part of `khepera slam` and `khepera demo` after the robot
//! has stopped.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::controller::RunRecord;
use super::grid::export::crop;
use super::output::{save_particles, save_trajectory};
use super::plots::{save_plots, Truth};

/// Writes `map.json`, `trajectory.csv`, `particles.csv` and the plots into `dir` (created if
/// needed), and for the grid mapper `map.pgm`, `map.yaml` and `map.png`; returns the files
/// written.
pub fn save_run(
    dir: &Path,
    record: &RunRecord,
    truth: Option<Truth<'_>>,
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let io = |p: &Path, e: std::io::Error| format!("cannot write {}: {e}", p.display());
    let mut files = Vec::new();
    let mut map_file = record.map.clone();
    if let Some(grid) = &record.grid {
        map_file.grid = Some(crop(grid).save(dir, record.map_bytes_peak)?);
        files.extend(["map.pgm", "map.yaml", "map.png"].map(|f| dir.join(f)));
    }
    let map = dir.join("map.json");
    map_file.save(&map).map_err(|e| io(&map, e))?;
    files.push(map);
    let traj = dir.join("trajectory.csv");
    save_trajectory(&traj, &record.trajectory).map_err(|e| io(&traj, e))?;
    files.push(traj);
    let parts = dir.join("particles.csv");
    save_particles(&parts, &record.particles).map_err(|e| io(&parts, e))?;
    files.push(parts);
    let title = format!(
        "{} / {} / resample {}",
        record.map.plan, record.map.sensor_model, record.map.resample
    );
    files.extend(save_plots(dir, record, truth, &title).map_err(|e| e.to_string())?);
    Ok(files)
}

/// A few lines for the terminal.
pub fn summary(record: &RunRecord) -> String {
    let m = &record.map;
    let mut s = String::new();
    // An exploration decides its steps as it goes: there is no planned count to compare with.
    let steps = if m.plan.starts_with("explore:") {
        format!("{} steps ({}, decided as it went)", m.steps_done, m.plan)
    } else {
        format!("{} steps of {} ({})", m.steps_done, m.steps_planned, m.plan)
    };
    let _ = writeln!(
        s,
        "{steps}, {} with a measurement ({} model), {} resamplings, {} particles, seed {}",
        m.measurements, m.sensor_model, m.resamples, m.particles, m.seed
    );
    let map = match &record.grid {
        Some(g) => format!(
            "a grid of {} × {} cells of {} mm in the best particle's map ({:.1} MB of cells at most)",
            g.geometry().width,
            g.geometry().height,
            g.geometry().resolution,
            record.map_bytes_peak as f64 / 1e6
        ),
        None => format!("{} landmarks in the best particle's map", m.landmarks.len()),
    };
    let _ = writeln!(
        s,
        "final pose (start frame): x {:.1} mm, y {:.1} mm, heading {:.1}°; {map}",
        m.pose.x,
        m.pose.y,
        m.pose.heading_rad.to_degrees(),
    );
    let _ = write!(
        s,
        "ended: {}; robot stop (D,0,0): {}",
        m.ended,
        match &record.stop {
            Ok(()) => "sent".to_string(),
            Err(e) => format!("FAILED: {e}"),
        }
    );
    s
}
