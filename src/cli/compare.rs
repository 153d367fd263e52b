//! `khepera slam-compare`: the report's comparisons, every world × sensor model × resampling
//! mode on fresh emulated robots, scored and tabulated.

use std::path::PathBuf;

use anyhow::bail;
use clap::ValueEnum;

use super::demo::run_on_emulator;
use super::emulator::OdometryError;
use super::filter::FilterArgs;
use khepera::slam::mapper::GridSettings;

use super::slam::{interrupt_flag, MapperArg, ModelArg, ModelArgs, SlamSettings, ASSOCIATION_HELP};

/// `khepera slam-compare`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("resample", |a| a
        .default_values(["always", "never", "neff:0.5"])
        .help("Resampling modes to compare, comma-separated: each `always`, `never` or `neff:F`")),
    mut_arg("seed", |a| a.help("The first seed: run k of a configuration uses filter seed = emulator seed = seed + k")),
    mut_arg("association", |a| a.help(ASSOCIATION_HELP).default_value("ml-greedy"))
)]
pub struct Args {
    /// Output directory: one folder per run and results.md.
    #[arg(long, default_value = "out/compare")]
    pub out: PathBuf,
    /// Worlds (each with its own plan).
    #[arg(long, value_delimiter = ',', default_value = "fig11,fig15")]
    pub worlds: Vec<String>,
    /// Sensor models (the table models run on a table calibrated on the emulator).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "weighted,lookup,likelihood"
    )]
    pub models: Vec<ModelArg>,
    /// Runs per configuration (seeds seed..seed+N-1).
    #[arg(long, default_value_t = 3)]
    pub seeds: u64,
    /// The emulated robot's per-wheel odometry gain error `L,R`.
    #[arg(long, default_value = "0.01,-0.01", allow_hyphen_values = true)]
    pub odometry_error: OdometryError,
    /// The filter flags.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// The model flags.
    #[command(flatten)]
    pub model: ModelArgs,
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// Runs `khepera slam-compare`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.seeds == 0 || args.seeds > 100 {
        bail!("--seeds {} is not in 1..=100", args.seeds);
    }
    let interrupt = interrupt_flag();
    let first_seed = args.filter.seed.unwrap_or(1);
    let modes = args.filter.resample.clone();
    if modes.is_empty() {
        bail!("--resample: give at least one mode");
    }
    let mut table = String::from("| world | sensor model | resampling | pose RMSE mm | dead reckoning mm | landmark error mm | obstacles found | false landmarks | landmarks |\n|---|---|---|---|---|---|---|---|---|\n");
    for world in &args.worlds {
        for model in &args.models {
            let model_name = model
                .to_possible_value()
                .map_or_else(|| format!("{model:?}"), |v| v.get_name().to_string());
            for resample in &modes {
                let (mut rmse, mut odo, mut lerr, mut found, mut falses, mut lms) =
                    (vec![], vec![], vec![], vec![], vec![], vec![]);
                let mut total = 0;
                for seed in first_seed..first_seed.saturating_add(args.seeds) {
                    let name = format!("{world}-{model_name}-{resample}-{seed}").replace(':', "");
                    let settings = SlamSettings {
                        plan: None,
                        mapper: Some(MapperArg::Landmarks),
                        grid_resolution_mm: 10.0,
                        grid_likelihood_exponent: GridSettings::default().likelihood_exponent,
                        grid_gain_spread: GridSettings::default().gain_spread,
                        grid_gain_walk: GridSettings::default().gain_walk,
                        sensor_model: *model,
                        table: None,
                        filter: FilterArgs {
                            resample: vec![*resample],
                            seed: Some(seed),
                            ..args.filter.clone()
                        },
                        model: args.model.clone(),
                        step_timeout_s: None,
                        poll_interval_ms: 0,
                    };
                    let run = run_on_emulator(
                        world,
                        seed,
                        args.odometry_error,
                        &settings,
                        &args.out.join(&name),
                        &interrupt,
                    )?;
                    if let Some(e) = &run.record.error {
                        bail!("{name}: {e}");
                    }
                    let s = run.score;
                    let mm = |v: Option<f64>| v.map_or("n/a".into(), |v| format!("{v:.0} mm"));
                    eprintln!(
                        "{name}: pose RMSE {}, landmark error {}, found {}/{}, false {}",
                        mm(s.pose_rmse_mm),
                        mm(s.landmark_error_mm),
                        s.obstacles_found,
                        s.obstacles_total,
                        s.false_landmarks
                    );
                    rmse.extend(s.pose_rmse_mm);
                    odo.extend(s.odometry_rmse_mm);
                    lerr.extend(s.landmark_error_mm);
                    found.push(s.obstacles_found as f64);
                    falses.push(s.false_landmarks as f64);
                    lms.push(s.landmarks as f64);
                    total = s.obstacles_total;
                }
                let f = |v: Option<f64>| v.map_or("n/a".into(), |v| format!("{v:.1}"));
                table.push_str(&format!(
                    "| {world} | {model_name} | {resample} | {} | {} | {} | {} of {total} | {} | {} |\n",
                    f(mean(&rmse)),
                    f(mean(&odo)),
                    f(mean(&lerr)),
                    f(mean(&found)),
                    f(mean(&falses)),
                    f(mean(&lms))
                ));
            }
        }
    }
    let m = &args.model;
    let r = match m.sigma_range_mm.zip(m.sigma_bearing_deg) {
        Some((range, bearing)) => {
            format!("filter R from --sigma-range-mm {range} --sigma-bearing-deg {bearing}")
        }
        None => "filter R: each sensor model's".to_string(),
    };
    let algorithm = args
        .filter
        .algorithm
        .to_possible_value()
        .map_or_else(String::new, |v| v.get_name().to_string());
    let association = args
        .filter
        .association
        .to_possible_value()
        .map_or_else(String::new, |v| v.get_name().to_string());
    let note = format!(
        "Means over {} seeds (filter seed = emulator seed = {first_seed}..={}), {} particles, {algorithm}, association {association}, slip {}, p0 {}, wheel noise {}/mm, negative evidence {}, own covariance {}, {r}, emulator odometry error {}.\n\n",
        args.seeds,
        first_seed.saturating_add(args.seeds - 1),
        args.filter.particles_or(50)?,
        m.slip_for(MapperArg::Landmarks),
        m.p0,
        m.noise_per_mm,
        if m.negative_evidence { "on" } else { "off" },
        if m.own_covariance { "on" } else { "off" },
        args.odometry_error
    );
    std::fs::create_dir_all(&args.out)?;
    std::fs::write(args.out.join("results.md"), format!("{note}{table}"))?;
    println!("{note}{table}");
    println!("wrote {}", args.out.join("results.md").display());
    Ok(())
}
