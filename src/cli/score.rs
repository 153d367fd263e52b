//! `khepera score`: a run's map and trajectory against the emulator's ground truth.

use std::path::PathBuf;

use khepera::slam::score::{score_run, Score};
use khepera::slam::world::World;

/// `khepera score`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The truth CSV `khepera-emu --truth FILE` wrote.
    #[arg(long)]
    pub truth: PathBuf,
    /// The world: `fig11`, `fig15`, `empty`, the obstacles JSON beside the truth file, or an ARENA file.
    #[arg(long)]
    pub world: String,
    /// The run's output directory (map.json and trajectory.csv).
    #[arg(long)]
    pub run: PathBuf,
    /// Print the scores as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The scores as text, one per line.
pub fn text(s: &Score) -> String {
    let mm = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.1} mm"));
    let share = match (s.pose_rmse_mm, s.odometry_rmse_mm) {
        (Some(slam), Some(odo)) if odo > 0.0 => {
            format!(" (SLAM at {:.0} % of it)", 100.0 * slam / odo)
        }
        _ => String::new(),
    };
    let mut text = format!(
        "pose RMSE: SLAM {}, dead reckoning {}{share}; heading RMSE {}, final pose error {}",
        mm(s.pose_rmse_mm),
        mm(s.odometry_rmse_mm),
        s.heading_rmse_deg
            .map_or("n/a".to_string(), |v| format!("{v:.1}°")),
        mm(s.final_pose_error_mm),
    );
    // A grid run has no landmarks to score.
    if s.map_cells_seen.is_none() {
        text += &format!(
            "\nlandmarks: {}, mean distance to their obstacle's boundary {}\nobstacles found {} of {}, false landmarks {}, near the border wall {}",
            s.landmarks,
            mm(s.landmark_error_mm),
            s.obstacles_found,
            s.obstacles_total,
            s.false_landmarks,
            s.wall_landmarks,
        );
    }
    text += &format!(
        "\nsteps matched to truth {} of {}",
        s.steps_matched, s.steps_total
    );
    if let (p, r, Some(iou)) = (s.map_precision, s.map_recall, s.map_iou) {
        let f = |v: Option<f64>| v.map_or("n/a".to_string(), |v| format!("{v:.2}"));
        text += &format!(
            "\ngrid map over the {} cells the robot could have seen: precision {}, recall {}, IoU {iou:.2} (within one cell {})",
            s.map_cells_seen.unwrap_or(0),
            f(p),
            f(r),
            f(s.map_iou_1cell)
        );
    }
    text
}

/// Runs `khepera score`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let world = World::load(&args.world)?;
    let score = score_run(&args.truth, &world, &args.run).map_err(anyhow::Error::msg)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&score)?);
    } else {
        println!("{}", text(&score));
    }
    Ok(())
}
