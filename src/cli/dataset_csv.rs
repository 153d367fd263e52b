//! `khepera dataset csv`: the engine on a landmark data set given as CSV files.

use std::path::PathBuf;

use clap::Args as ClapArgs;

use super::dataset::{options, positive, OutputArgs};
use super::filter::FilterArgs;
use khepera::experiments::landmark_csv::{self, CsvData, CsvFiles, CsvParams};
use khepera::fastslam::Pose;

/// `khepera dataset csv`.
#[derive(Debug, ClapArgs)]
#[command(
    mut_arg("particles", |a| a.default_value("100")),
    mut_arg("resample", |a| a.default_value("neff:0.75")),
    mut_arg("association", |a| a.default_value("known"))
)]
pub struct CsvArgs {
    /// Odometry: CSV with header `t,v,omega` (s, m/s, rad/s); each row holds until the next.
    #[arg(long)]
    pub controls: PathBuf,
    /// Sightings: CSV with header `t,range,bearing[,id]` (s, m, rad, landmark id; the id is
    /// needed with --association known); rows with the same t are one scan.
    #[arg(long)]
    pub observations: PathBuf,
    /// Ground truth: CSV with header `t,x,y,theta` (s, m, m, rad); scored at each of its times
    /// inside the controls' span, and the start pose where it covers the first control time
    /// [default: none: no pose figures].
    #[arg(long)]
    pub truth: Option<PathBuf>,
    /// True landmarks: CSV with header `id,x,y` (m) [default: none: no landmark figures].
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Start pose `x,y,theta` (m, m, rad) when the truth does not cover the first control time.
    #[arg(long, default_value = "0,0,0", value_parser = parse_pose)]
    pub initial_pose: Pose,
    /// Estimated and true landmarks closer than this many metres can be matched.
    #[arg(long, default_value_t = 0.5)]
    pub match_radius: f64,
    /// Speed noise density, m/s·√s (per step of dt: std σ/√dt).
    #[arg(long, default_value_t = 0.3)]
    pub sigma_v: f64,
    /// Turn-rate noise density, rad/s·√s (per step of dt: std σ/√dt).
    #[arg(long, default_value_t = 0.1)]
    pub sigma_omega: f64,
    /// The filter's range noise, standard deviation, m.
    #[arg(long, default_value_t = 0.5)]
    pub sigma_range: f64,
    /// The filter's bearing noise, standard deviation, rad.
    #[arg(long, default_value_t = 0.05)]
    pub sigma_bearing: f64,
    /// Squared Mahalanobis distance at which a new landmark becomes more likely than a match.
    #[arg(long, default_value_t = 16.0)]
    pub new_landmark_d2: f64,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

fn parse_pose(s: &str) -> Result<Pose, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|e| format!("{s:?}: {e} (want x,y,theta)"))?;
    match v[..] {
        [x, y, theta] if v.iter().all(|x| x.is_finite()) => Ok(Pose::new(x, y, theta)),
        _ => Err(format!("{s:?}: want three finite numbers x,y,theta")),
    }
}

/// Runs `khepera dataset csv`.
pub fn run(a: CsvArgs) -> anyhow::Result<()> {
    let association = a.filter.association.association();
    let opts = options(&a.filter, 100, 0.75, association)?;
    positive(&[
        ("sigma-v", a.sigma_v),
        ("sigma-omega", a.sigma_omega),
        ("sigma-range", a.sigma_range),
        ("sigma-bearing", a.sigma_bearing),
        ("match-radius", a.match_radius),
        ("new-landmark-d2", a.new_landmark_d2),
    ])?;
    let files = CsvFiles {
        controls: a.controls,
        observations: a.observations,
        truth: a.truth,
        landmarks: a.landmarks,
    };
    let data = CsvData::load(&files, landmark_csv::needs_ids(association))?;
    let params = CsvParams {
        sigma_v: a.sigma_v,
        sigma_omega: a.sigma_omega,
        sigma_range: a.sigma_range,
        sigma_bearing: a.sigma_bearing,
        new_landmark_d2: a.new_landmark_d2,
        initial_pose: a.initial_pose,
        match_radius: a.match_radius,
    };
    let trace = landmark_csv::run(&data, &opts, &params)?;
    let out = a.output.out_dir("csv");
    landmark_csv::write_outputs(&trace, &out)?;
    let r = &trace.report;
    if a.output.json {
        println!("{}", serde_json::to_string(r)?);
        return Ok(());
    }
    let opt = |v: Option<f64>, unit: &str| v.map_or("-".to_string(), |v| format!("{v:.3} {unit}"));
    println!(
        "dataset csv: {} particles, seed {}, {} steps, {} observations",
        opts.particles, r.seed, r.steps, r.observations
    );
    println!(
        "  pose RMSE       {} (dead reckoning {}), heading RMSE {}",
        opt(r.pose_rmse_m, "m"),
        opt(r.dead_reckoning_pose_rmse_m, "m"),
        opt(r.heading_rmse_rad, "rad")
    );
    println!(
        "  landmarks       {} mapped, {} matched, {} false, RMSE {}",
        r.landmarks,
        r.matched_landmarks.map_or("-".into(), |v| v.to_string()),
        r.false_landmarks.map_or("-".into(), |v| v.to_string()),
        opt(r.landmark_rmse_m, "m")
    );
    println!("  position NEES   {}", opt(r.nees_mean, ""));
    println!(
        "  filter time     {:.3} s, {:.0}× real time",
        r.wall_time_s, r.real_time_factor
    );
    println!("  outputs in      {}", out.display());
    Ok(())
}
