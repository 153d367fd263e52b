//! `khepera dataset <victoria-park|bailey|python-robotics|indoor>`: FastSLAM on the public
//! benchmarks and the simulated indoor run.

use std::path::{Path, PathBuf};

use clap::{Args as ClapArgs, Subcommand};

use super::filter::FilterArgs;
use khepera::experiments::{
    bailey, indoor, plot_sim, python_robotics, victoria_park, FilterOptions, SimReport,
};
use khepera::fastslam::{Association, RangeBearing, ResampleMode, Unicycle};

/// The output flags of the experiments.
#[derive(Debug, Clone, ClapArgs)]
pub struct OutputArgs {
    /// Print one JSON object on stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// Directory for the SVG plots [default: out/<scenario>].
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl OutputArgs {
    /// The plot directory.
    pub fn out_dir(&self, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("out").join(name))
    }
}

/// The runner options from the filter flags, with the scenario's particle count and resampling
/// threshold where a flag has no default (Bailey's config.ini).
pub fn options(
    filter: &FilterArgs,
    particles: usize,
    resample: f64,
    association: Association,
) -> anyhow::Result<FilterOptions> {
    Ok(FilterOptions {
        particles: filter.particles_or(particles)?,
        algorithm: filter.algorithm.algorithm(),
        association,
        resample: filter.resample_or(ResampleMode::EffectiveBelow(resample))?,
        seed: filter.seed.unwrap_or(1),
    })
}

/// Checks that each named value is a positive, finite number.
pub fn positive(values: &[(&str, f64)]) -> anyhow::Result<()> {
    for (name, v) in values {
        if !(*v > 0.0 && v.is_finite()) {
            anyhow::bail!("--{name} {v} must be a positive number");
        }
    }
    Ok(())
}

/// The `--data` default: `data/<name>` under the working directory, else under the repository
/// the executable was built in (`target/<profile>/khepera` → the repository root), so that both
/// `cargo run` and `target/release/khepera` from the repository root find the data sets.
pub fn default_data(name: &str) -> PathBuf {
    let relative = Path::new("data").join(name);
    if relative.is_dir() {
        return relative;
    }
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            exe.ancestors()
                .skip(1)
                .map(|dir| dir.join(&relative))
                .find(|candidate| candidate.is_dir())
        })
        .unwrap_or(relative)
}

/// Arguments of `khepera dataset`.
#[derive(Debug, ClapArgs)]
pub struct Args {
    /// The data set.
    #[command(subcommand)]
    pub which: Dataset,
}

/// The data sets.
#[derive(Debug, Subcommand)]
pub enum Dataset {
    /// The ACFR Victoria Park recording (tree detections, odometry, GPS).
    VictoriaPark(VictoriaParkArgs),
    /// Tim Bailey's webmap scenario, simulated with his config.ini.
    Bailey(BaileyArgs),
    /// The PythonRobotics FastSLAM example scenario (no data files).
    PythonRobotics(PythonRoboticsArgs),
    /// Any landmark data set given as CSV files (odometry, sightings, optional truth).
    Csv(super::dataset_csv::CsvArgs),
    /// A simulated indoor run: a room of posts, a corridor with ≈ 45 s without a landmark in
    /// view, back to the room; biased odometry (no data files).
    Indoor(IndoorArgs),
}

/// `khepera dataset indoor`.
#[derive(Debug, ClapArgs)]
#[command(mut_arg("particles", |a| a.default_value("100")))]
pub struct IndoorArgs {
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `khepera dataset victoria-park`.
#[derive(Debug, ClapArgs)]
#[command(
    mut_arg("particles", |a| a.default_value("100")),
    mut_arg("resample", |a| a.default_value("neff:0.75")),
    mut_arg("association", |a| a.help("Data association (the trees carry no ids: ml, sampled or ml-greedy)"))
)]
pub struct VictoriaParkArgs {
    /// Directory with inputs.dat, measurements.dat, gps.dat [default: data/victoria-park in the
    /// working directory or the repository of the executable].
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
    /// Only the first SECONDS of the recording [default: all of it].
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Squared Mahalanobis distance at which a new landmark becomes more likely than a match.
    #[arg(long, default_value_t = victoria_park::VpParams::default().new_landmark_d2)]
    pub new_landmark_d2: f64,
    /// Speed noise density, m/s·√s (RFS-SLAM's variance 0.2 per 0.05 s prediction: √(0.2·0.05)).
    #[arg(long, default_value_t = victoria_park::VpParams::default().sigma_v)]
    pub sigma_v: f64,
    /// Steering noise density, rad·√s (RFS-SLAM's variance 0.025 per 0.05 s prediction).
    #[arg(long, default_value_t = victoria_park::VpParams::default().sigma_steer)]
    pub sigma_steer: f64,
    /// The filter's range noise, standard deviation, m (RFS-SLAM's √0.025 diverges here).
    #[arg(long, default_value_t = victoria_park::VpParams::default().sigma_range)]
    pub sigma_range: f64,
    /// The filter's bearing noise, standard deviation, rad (RFS-SLAM's √0.000025 diverges here).
    #[arg(long, default_value_t = victoria_park::VpParams::default().sigma_bearing)]
    pub sigma_bearing: f64,
    /// Existence counters with negative evidence (landmarks not seen inside 5..70 m, ±90°).
    #[arg(long)]
    pub negative_evidence: bool,
}

/// `khepera dataset bailey`.
#[derive(Debug, ClapArgs)]
#[command(
    mut_arg("particles", |a| a
        .default_value(None::<&str>)
        .help("Number of particles [default: config.ini's NPARTICLES]")),
    mut_arg("resample", |a| a
        .default_value(None::<&str>)
        .help("Resampling: `always`, `never` or `neff:F` [default: neff:F with F = config.ini's NEFFECTIVE / NPARTICLES]")),
    mut_arg("association", |a| a.default_value("known"))
)]
pub struct BaileyArgs {
    /// Directory with config.ini and example_webmap.txt [default: data/bailey-webmap in the
    /// working directory or the repository of the executable].
    #[arg(long)]
    pub data: Option<PathBuf>,
    /// Do not hand the particles the true heading even if config.ini says SWITCH_HEADING_KNOWN.
    #[arg(long)]
    pub no_heading_known: bool,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

/// `khepera dataset python-robotics`.
#[derive(Debug, ClapArgs)]
#[command(
    mut_arg("particles", |a| a.default_value("100")),
    mut_arg("resample", |a| a.default_value("neff:0.6666666666666666")),
    mut_arg("association", |a| a.default_value("known"))
)]
pub struct PythonRoboticsArgs {
    /// The filter's range noise, standard deviation, m (the example's; the simulator's truth: 0.3).
    #[arg(long, default_value_t = python_robotics::FILTER_SIGMA_RANGE)]
    pub sigma_range: f64,
    /// The filter's bearing noise, standard deviation, rad (the example's 10°; the simulator's
    /// truth: 2° = 0.0349).
    #[arg(long, default_value_t = python_robotics::FILTER_SIGMA_BEARING)]
    pub sigma_bearing: f64,
    /// The filter's speed noise density, m/s·√s (the example's 1.0 m/s per 0.1 s step).
    #[arg(long, default_value_t = python_robotics::FILTER_SIGMA_V)]
    pub sigma_v: f64,
    /// The filter's yaw-rate noise density, rad/s·√s (the example's 20°/s per 0.1 s step).
    #[arg(long, default_value_t = python_robotics::FILTER_SIGMA_OMEGA)]
    pub sigma_omega: f64,
    /// Write the simulated scenario as `dataset csv` files (controls.csv, observations.csv,
    /// truth.csv, landmarks.csv) into DIR, then run as usual [default: no export].
    #[arg(long, value_name = "DIR")]
    pub export: Option<PathBuf>,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Output options.
    #[command(flatten)]
    pub output: OutputArgs,
}

fn print_sim(r: &SimReport, json: bool, out: &Path, extra: &str) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string(r)?);
        return Ok(());
    }
    println!(
        "{}: {} with {} particles, {} association, seed {}{extra}",
        r.scenario, r.algorithm, r.particles, r.association, r.seed
    );
    println!(
        "  steps {}, observations {}, resamplings {}",
        r.steps, r.observations, r.resamples
    );
    println!(
        "  pose RMSE       {:.3} m (dead reckoning {:.3} m)",
        r.pose_rmse_m, r.dead_reckoning_rmse_m
    );
    println!(
        "  landmark RMSE   {:.3} m ({} landmarks mapped, {} of {} true ones found, {} false, {} tentative)",
        r.landmark_rmse_m,
        r.landmarks,
        r.landmarks_found,
        r.true_landmarks,
        r.false_landmarks,
        r.tentative_landmarks
    );
    println!(
        "  NEES            position {:.2}, landmarks {:.2} (means, 2 dof: ≈ 2 when consistent)",
        r.nees_mean, r.landmark_nees_mean
    );
    println!("  filter time     {:.3} s", r.wall_time_s);
    println!("  plots in        {}", out.display());
    Ok(())
}

/// Runs `khepera dataset ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.which {
        Dataset::Csv(a) => super::dataset_csv::run(a),
        Dataset::PythonRobotics(a) => {
            let opts = options(
                &a.filter,
                100,
                1.0 / 1.5,
                a.filter.association.association(),
            )?;
            positive(&[
                ("sigma-range", a.sigma_range),
                ("sigma-bearing", a.sigma_bearing),
                ("sigma-v", a.sigma_v),
                ("sigma-omega", a.sigma_omega),
            ])?;
            if let Some(dir) = &a.export {
                python_robotics::export(dir, opts.seed)?;
            }
            let motion = Unicycle::new(a.sigma_v, a.sigma_omega);
            let sensor = RangeBearing::from_std(a.sigma_range, a.sigma_bearing);
            let trace = python_robotics::run_with(&opts, motion, sensor)?;
            let out = a.output.out_dir("python-robotics");
            plot_sim(&trace, &out)?;
            print_sim(&trace.report, a.output.json, &out, "")
        }
        Dataset::Indoor(a) => {
            let opts = options(&a.filter, 100, 0.5, a.filter.association.association())?;
            let trace = indoor::run(&opts)?;
            let out = a.output.out_dir("indoor");
            plot_sim(&trace, &out)?;
            print_sim(&trace.report, a.output.json, &out, "")
        }
        Dataset::Bailey(a) => {
            let data = a.data.unwrap_or_else(|| default_data("bailey-webmap"));
            let sc = bailey::Scenario::load(&data)?;
            let frac = (sc.params.n_effective / sc.params.particles as f64).clamp(0.0, 1.0);
            let opts = options(
                &a.filter,
                sc.params.particles,
                frac,
                a.filter.association.association(),
            )?;
            let heading_known = sc.params.heading_known && !a.no_heading_known;
            let trace = bailey::run(&sc, &opts, heading_known)?;
            let out = a.output.out_dir("bailey");
            plot_sim(&trace, &out)?;
            let extra = if heading_known {
                ", heading known (SWITCH_HEADING_KNOWN)"
            } else {
                ", heading estimated"
            };
            print_sim(&trace.report, a.output.json, &out, extra)
        }
        Dataset::VictoriaPark(a) => {
            let association = a.filter.unknown_association("Victoria Park's trees")?;
            let opts = options(&a.filter, 100, 0.75, association)?;
            positive(&[
                ("sigma-range", a.sigma_range),
                ("sigma-bearing", a.sigma_bearing),
                ("sigma-v", a.sigma_v),
                ("sigma-steer", a.sigma_steer),
                ("new-landmark-d2", a.new_landmark_d2),
                ("max-time", a.max_time.unwrap_or(1.0)),
            ])?;
            let data = a.data.unwrap_or_else(|| default_data("victoria-park"));
            let data = victoria_park::Data::load(&data)?;
            let params = victoria_park::VpParams {
                sigma_v: a.sigma_v,
                sigma_steer: a.sigma_steer,
                sigma_range: a.sigma_range,
                sigma_bearing: a.sigma_bearing,
                new_landmark_d2: a.new_landmark_d2,
                negative_evidence: a.negative_evidence,
                max_time: a.max_time,
                ..victoria_park::VpParams::default()
            };
            let trace = victoria_park::run(&data, &opts, &params)?;
            let out = a.output.out_dir("victoria-park");
            victoria_park::plot(&trace, &out)?;
            let r = &trace.report;
            if a.output.json {
                println!("{}", serde_json::to_string(r)?);
                return Ok(());
            }
            println!(
                "victoria-park: {} with {} particles, {} association, seed {}",
                r.algorithm, r.particles, r.association, r.seed
            );
            println!(
                "  {:.0} s of recording, {} scans, {} detections, {} resamplings",
                r.duration_s, r.scans, r.observations, r.resamples
            );
            println!(
                "  RMSE vs GPS     {:.2} m at {} fixes (after a least-squares rigid fit of the estimate onto GPS)",
                r.rmse_gps_m, r.gps_fixes
            );
            println!(
                "                  {:.2} m when the fit also estimates the antenna's offset from the laser \
                 ({:.2} m forward, {:.2} m left)",
                r.rmse_gps_antenna_fit_m, r.antenna_offset_m[0], r.antenna_offset_m[1]
            );
            println!(
                "  landmarks       {} confirmed, {} tentative ({} seen at least twice)",
                r.landmarks, r.tentative_landmarks, r.landmarks_confirmed
            );
            println!(
                "  position NEES   {:.2} against GPS (2 dof; no landmark ground truth)",
                r.nees_mean
            );
            println!(
                "  filter time     {:.1} s, {:.1}× real time",
                r.wall_time_s, r.real_time_factor
            );
            println!("  plots in        {}", out.display());
            Ok(())
        }
    }
}
