//! `khepera synthetic`: the report's synthetic-data experiment (report §5.1) over seeded runs.

use clap::Args as ClapArgs;

use super::dataset::{options, OutputArgs};
use super::filter::FilterArgs;
use khepera::experiments::synthetic::{self, SensorNoise};

/// The filter's measurement model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SensorNoiseArg {
    /// R = diag(0.5, 5·π/180) as in the report, no bias correction.
    Report,
    /// R and a bias correction from the generator's actual noise (uniform: its variances as R,
    /// its mean subtracted from the measurements).
    Matched,
}

/// Arguments of `khepera synthetic`.
#[derive(Debug, ClapArgs)]
#[command(
    mut_arg("particles", |a| a.default_value("100")),
    mut_arg("resample", |a| a.default_value("neff:0.75")),
    mut_arg("seed", |a| a.help("Seed of the first run (run k uses seed + k), printed"))
)]
pub struct Args {
    /// Number of runs (seeds `seed`, `seed+1`, …); figures are means over runs.
    #[arg(long, default_value_t = 100)]
    pub runs: usize,
    /// The filter's measurement model: the report's R, or matched to the generator's noise.
    #[arg(long, value_enum, default_value_t = SensorNoiseArg::Report)]
    pub sensor_noise: SensorNoiseArg,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// Most `--runs`.
pub const MAX_RUNS: usize = 100_000;

/// Runs `khepera synthetic`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let assoc = args.filter.association.association();
    let opts = options(&args.filter, 100, 0.75, assoc)?;
    if !(1..=MAX_RUNS).contains(&args.runs) {
        anyhow::bail!("--runs {} is not in 1..={MAX_RUNS}", args.runs);
    }
    let noise = match args.sensor_noise {
        SensorNoiseArg::Report => SensorNoise::Report,
        SensorNoiseArg::Matched => SensorNoise::Matched,
    };
    let (report, trace) = synthetic::run(&opts, args.runs, noise)?;
    let out = args.output.out_dir("synthetic");
    synthetic::plot(&trace, &out)?;
    if args.output.json {
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    let r = &report;
    println!(
        "synthetic (report §5.1): {} runs, seeds {}..{}, {} particles, sensor noise {}",
        r.runs,
        r.seed,
        r.seed.wrapping_add(r.runs as u64 - 1),
        r.particles,
        r.sensor_noise
    );
    println!("  position MSE    = mean over the 30 steps of |estimated − true position|² (estimate: weighted mean)");
    println!("  orientation MSE = mean over the 30 steps of (estimated − true heading, wrapped)², in degrees²");
    println!("                          ours (mean)   report");
    println!(
        "  position MSE filtered    {:>10.4}   {:.4}",
        r.position_mse_filtered, r.report[0]
    );
    println!(
        "  position MSE dead reck.  {:>10.4}   {:.4}",
        r.position_mse_dead_reckoning, r.report[1]
    );
    println!(
        "  orient. MSE filtered     {:>10.4}   {:.4}",
        r.orientation_mse_filtered, r.report[2]
    );
    println!(
        "  orient. MSE dead reck.   {:>10.4}   {:.4}",
        r.orientation_mse_dead_reckoning, r.report[3]
    );
    println!(
        "  MSE ratio filtered / dead reckoning: position {:.3}, orientation {:.3}",
        r.position_mse_ratio, r.orientation_mse_ratio
    );
    println!(
        "  landmarks found {:.2} on average; exactly 3 in {}/{} runs",
        r.landmarks_found, r.runs_with_three_landmarks, r.runs
    );
    println!("  plots in {}", out.display());
    Ok(())
}
