//! `khepera calibrate`: builds the look-up table (`table.json`) on a real robot by a guided
//! procedure. For every position of the report's grid (ahead −30..70 mm × lateral −70..80 mm,
//! 10 mm apart, the calibration obstacle's centre in the robot frame) it asks the user to place
//! the obstacle there and press Enter, then reads N `--samples` times and stores the mean of all 8
//! sensors. Positions where the obstacle would overlap the robot are skipped (`null`).
//!
//! Answers on stdin: Enter = measure, `s` = skip this position, `q` = stop and save what was
//! measured. If stdin ends before the grid is done, nothing is written. (Piping newlines measures
//! every position: that is how the procedure is tested on the emulator.)

use std::io::{BufRead, Read as _};
use std::path::PathBuf;

use anyhow::{bail, Context as _};
use khepera::slam::sensor::{LookupTable, SENSORS, TABLE_FORMAT};

use super::common::Connection;

/// Longest answer line read from stdin, bytes.
const MAX_ANSWER: u64 = 1024;

/// `khepera calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The link to the robot.
    #[command(flatten)]
    pub connection: Connection,
    /// Where to write the table.
    #[arg(long)]
    pub out: PathBuf,
    /// N readings averaged per position.
    #[arg(long, default_value_t = 20)]
    pub samples: usize,
    /// The calibration obstacle's side, mm (the report: a 21 mm square).
    #[arg(long, default_value_t = 21.0)]
    pub obstacle_mm: f64,
    /// The robot's radius, mm: positions where the obstacle would touch the body are skipped.
    #[arg(long, default_value_t = 35.0)]
    pub robot_radius_mm: f64,
}

/// Whether a square of side `side` centred at `(ahead, lateral)` clears a disc of `radius`.
pub fn clears_body(ahead: f64, lateral: f64, side: f64, radius: f64) -> bool {
    let h = side / 2.0;
    let dx = (ahead.abs() - h).max(0.0);
    let dy = (lateral.abs() - h).max(0.0);
    dx.hypot(dy) > radius
}

/// Runs `khepera calibrate`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(1..=10_000).contains(&args.samples) {
        bail!("--samples {} is not in 1..=10000", args.samples);
    }
    let sizes = (0.0..500.0).contains(&args.obstacle_mm)
        && args.obstacle_mm > 0.0
        && (0.0..500.0).contains(&args.robot_radius_mm);
    if !sizes {
        bail!(
            "--obstacle-mm {} and --robot-radius-mm {} must be in (0, 500) and [0, 500) mm",
            args.obstacle_mm,
            args.robot_radius_mm
        );
    }
    // The table is written after a long session: check now that it can be.
    if args.out.is_dir() {
        bail!(
            "--out {} is a directory: give a file name",
            args.out.display()
        );
    }
    let parent = args.out.parent().filter(|p| !p.as_os_str().is_empty());
    super::slam::check_writable(parent.unwrap_or(std::path::Path::new(".")))?;
    let (ahead, lateral) = LookupTable::report_grid();
    let positions: Vec<(usize, usize)> = (0..ahead.len())
        .flat_map(|i| (0..lateral.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| clears_body(ahead[i], lateral[j], args.obstacle_mm, args.robot_radius_mm))
        .collect();
    let mut robot = args.connection.connect()?;
    robot
        .stop()
        .context("stopping the robot before calibrating")?;
    let mut means: Vec<Vec<Option<Vec<f64>>>> = vec![vec![None; lateral.len()]; ahead.len()];
    let stdin = std::io::stdin();
    let mut input = stdin.lock();
    eprintln!(
        "Calibration: {} positions of a {} mm obstacle (centre given in the robot frame: ahead = in front of the robot's centre, left = to its left). Enter = measure, s = skip, q = stop and save.",
        positions.len(),
        args.obstacle_mm
    );
    let mut measured = 0;
    for (k, &(i, j)) in positions.iter().enumerate() {
        eprint!(
            "[{}/{}] place the obstacle's centre {} mm ahead, {} mm to the left, then Enter: ",
            k + 1,
            positions.len(),
            ahead[i],
            lateral[j]
        );
        let mut answer = String::new();
        let n = (&mut input)
            .take(MAX_ANSWER)
            .read_line(&mut answer)
            .context("reading stdin")?;
        if n == 0 {
            bail!("stdin ended at position {} of {}: nothing written (answer q to save a partial table)", k + 1, positions.len());
        }
        match answer.trim() {
            "" => {}
            "s" | "S" => continue,
            "q" | "Q" => break,
            other => bail!("unknown answer {other:?} (Enter, s or q): nothing written"),
        }
        let mut sum = [0.0; SENSORS];
        for _ in 0..args.samples {
            let r = robot
                .read_proximity()
                .with_context(|| format!("reading the sensors at position {}", k + 1))?;
            for (s, v) in sum.iter_mut().zip(r) {
                *s += f64::from(v);
            }
        }
        let mean: Vec<f64> = sum
            .iter()
            .map(|s| (s / args.samples as f64 * 10.0).round() / 10.0)
            .collect();
        eprintln!("{mean:?}");
        means[i][j] = Some(mean);
        measured += 1;
    }
    if measured == 0 {
        bail!("no position was measured: nothing written");
    }
    let table = LookupTable {
        format: TABLE_FORMAT.into(),
        description: format!(
            "khepera calibrate on {} ({} samples per position)",
            args.connection.port, args.samples
        ),
        obstacle_mm: Some([args.obstacle_mm, args.obstacle_mm]),
        samples: Some(args.samples),
        sensors: (0..SENSORS).collect(),
        ahead_mm: ahead,
        lateral_mm: lateral,
        means,
    };
    table.validate().map_err(anyhow::Error::msg)?;
    table.save(&args.out)?;
    eprintln!("wrote {measured} positions to {}", args.out.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_clearance() {
        // (ahead, lateral, clears a 35 mm disc with a 21 mm square)
        let cases = [
            (70.0, 0.0, true),
            (40.0, 0.0, false),
            (50.0, 0.0, true),
            (30.0, 30.0, false),
            (45.0, 30.0, true),
            (20.0, 30.0, false),
            (-30.0, 50.0, true),
            (0.0, -40.0, false),
        ];
        for (a, l, want) in cases {
            assert_eq!(clears_body(a, l, 21.0, 35.0), want, "({a}, {l})");
        }
    }
}
