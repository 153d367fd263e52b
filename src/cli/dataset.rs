//! `khepera dataset <victoria-park|bailey|python-robotics>`: FastSLAM on the public benchmarks.

use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::{Args as ClapArgs, Subcommand, ValueEnum};

use khepera::experiments::{
    bailey, plot_sim, python_robotics, victoria_park, FilterOptions, SimReport,
};
use khepera::fastslam::{Algorithm, Association, RangeBearing, ResampleMode};

/// Which FastSLAM.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AlgorithmArg {
    /// FastSLAM 1.0.
    Fastslam1,
    /// FastSLAM 2.0.
    Fastslam2,
}

/// Which data association.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AssociationArg {
    /// The simulator's landmark ids.
    Known,
    /// Maximum likelihood with a new-landmark likelihood (unknown association).
    Ml,
}

/// Filter options shared by the experiments.
#[derive(Debug, Clone, ClapArgs)]
pub struct FilterArgs {
    /// Number of particles (default: the scenario's).
    #[arg(long)]
    pub particles: Option<usize>,
    /// FastSLAM variant.
    #[arg(long, value_enum, default_value_t = AlgorithmArg::Fastslam1)]
    pub algorithm: AlgorithmArg,
    /// Resampling: `always`, `never` or `neff:F` (when the effective sample size < F·M;
    /// default: the scenario's threshold).
    #[arg(long)]
    pub resample: Option<String>,
    /// Seed of all random draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print one JSON object on stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// Directory for the SVG plots (default `out/<scenario>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Parses `always`, `never`, `neff:F`.
pub fn parse_resample(s: &str) -> anyhow::Result<ResampleMode> {
    match s {
        "always" => Ok(ResampleMode::Always),
        "never" => Ok(ResampleMode::Never),
        _ => {
            let f = s
                .strip_prefix("neff:")
                .and_then(|f| f.parse::<f64>().ok())
                .filter(|f| (0.0..=1.0).contains(f))
                .with_context(|| {
                    format!("--resample {s:?}: want always, never or neff:F with F in 0..=1")
                })?;
            Ok(ResampleMode::EffectiveBelow(f))
        }
    }
}

impl FilterArgs {
    /// The runner options with the scenario's defaults filled in.
    pub fn options(
        &self,
        particles: usize,
        resample: f64,
        association: Association,
    ) -> anyhow::Result<FilterOptions> {
        let resample = match &self.resample {
            Some(s) => parse_resample(s)?,
            None => ResampleMode::EffectiveBelow(resample),
        };
        Ok(FilterOptions {
            particles: self.particles.unwrap_or(particles),
            algorithm: match self.algorithm {
                AlgorithmArg::Fastslam1 => Algorithm::FastSlam1,
                AlgorithmArg::Fastslam2 => Algorithm::FastSlam2,
            },
            association,
            resample,
            seed: self.seed,
        })
    }

    /// The plot directory.
    pub fn out_dir(&self, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("out").join(name))
    }
}

fn default_data(name: &str) -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/data")).join(name)
}

fn association(a: AssociationArg) -> Association {
    match a {
        AssociationArg::Known => Association::Known,
        AssociationArg::Ml => Association::MaximumLikelihood,
    }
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
}

/// `khepera dataset victoria-park`.
#[derive(Debug, ClapArgs)]
pub struct VictoriaParkArgs {
    /// Directory with inputs.dat, measurements.dat, gps.dat.
    #[arg(long, default_value_os_t = default_data("victoria-park"))]
    pub data: PathBuf,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// Only the first SECONDS of the recording.
    #[arg(long)]
    pub max_time: Option<f64>,
    /// Squared Mahalanobis distance at which a new landmark becomes more likely than a match.
    #[arg(long, default_value_t = 16.0)]
    pub new_landmark_d2: f64,
    /// Speed noise std, m/s (default √0.2).
    #[arg(long)]
    pub sigma_v: Option<f64>,
    /// Steering noise std, rad (default √0.025).
    #[arg(long)]
    pub sigma_steer: Option<f64>,
    /// Range noise std, m (default 0.5; RFS-SLAM's √0.025 diverges here).
    #[arg(long)]
    pub sigma_range: Option<f64>,
    /// Bearing noise std, rad (default 0.03; RFS-SLAM's √0.000025 diverges here).
    #[arg(long)]
    pub sigma_bearing: Option<f64>,
    /// Existence counters with negative evidence (landmarks not seen inside 5..70 m, ±90°).
    #[arg(long)]
    pub negative_evidence: bool,
}

/// `khepera dataset bailey`.
#[derive(Debug, ClapArgs)]
pub struct BaileyArgs {
    /// Directory with config.ini and example_webmap.txt.
    #[arg(long, default_value_os_t = default_data("bailey-webmap"))]
    pub data: PathBuf,
    /// Data association.
    #[arg(long, value_enum, default_value_t = AssociationArg::Known)]
    pub association: AssociationArg,
    /// Do not hand the particles the true heading even if config.ini says SWITCH_HEADING_KNOWN.
    #[arg(long)]
    pub no_heading_known: bool,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
}

/// `khepera dataset python-robotics`.
#[derive(Debug, ClapArgs)]
pub struct PythonRoboticsArgs {
    /// Data association.
    #[arg(long, value_enum, default_value_t = AssociationArg::Known)]
    pub association: AssociationArg,
    /// The filter's range noise std, m (the example's: 3.0; the simulator's truth: 0.3).
    #[arg(long, default_value_t = 3.0)]
    pub range_std: f64,
    /// The filter's bearing noise std, degrees (the example's: 10; the simulator's truth: 2).
    #[arg(long, default_value_t = 10.0)]
    pub bearing_std_deg: f64,
    /// Filter options.
    #[command(flatten)]
    pub filter: FilterArgs,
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
        "  landmark RMSE   {:.3} m ({} landmarks mapped, {} true)",
        r.landmark_rmse_m, r.landmarks, r.true_landmarks
    );
    println!(
        "  position NEES   {:.2} (mean, 2 dof: ≈ 2 when consistent)",
        r.nees_mean
    );
    println!("  filter time     {:.3} s", r.wall_time_s);
    println!("  plots in        {}", out.display());
    Ok(())
}

/// Runs `khepera dataset ...`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.which {
        Dataset::PythonRobotics(a) => {
            let opts = a
                .filter
                .options(100, 1.0 / 1.5, association(a.association))?;
            if !(a.range_std > 0.0 && a.bearing_std_deg > 0.0) {
                anyhow::bail!("--range-std and --bearing-std-deg must be positive");
            }
            let sensor = RangeBearing::from_std(a.range_std, a.bearing_std_deg.to_radians());
            let trace = python_robotics::run_with_sensor(&opts, sensor)?;
            let out = a.filter.out_dir("python-robotics");
            plot_sim(&trace, &out)?;
            print_sim(&trace.report, a.filter.json, &out, "")
        }
        Dataset::Bailey(a) => {
            let sc = bailey::Scenario::load(&a.data)?;
            let frac = (sc.params.n_effective / sc.params.particles as f64).clamp(0.0, 1.0);
            let opts = a
                .filter
                .options(sc.params.particles, frac, association(a.association))?;
            let heading_known = sc.params.heading_known && !a.no_heading_known;
            let trace = bailey::run(&sc, &opts, heading_known)?;
            let out = a.filter.out_dir("bailey");
            plot_sim(&trace, &out)?;
            let extra = if heading_known {
                ", heading known (SWITCH_HEADING_KNOWN)"
            } else {
                ", heading estimated"
            };
            print_sim(&trace.report, a.filter.json, &out, extra)
        }
        Dataset::VictoriaPark(a) => {
            let data = victoria_park::Data::load(&a.data)?;
            let opts = a
                .filter
                .options(100, 0.75, Association::MaximumLikelihood)?;
            let d = victoria_park::VpParams::default();
            let params = victoria_park::VpParams {
                sigma_v: a.sigma_v.unwrap_or(d.sigma_v),
                sigma_steer: a.sigma_steer.unwrap_or(d.sigma_steer),
                sigma_range: a.sigma_range.unwrap_or(d.sigma_range),
                sigma_bearing: a.sigma_bearing.unwrap_or(d.sigma_bearing),
                new_landmark_d2: a.new_landmark_d2,
                negative_evidence: a.negative_evidence,
                max_time: a.max_time,
                ..d
            };
            let trace = victoria_park::run(&data, &opts, &params)?;
            let out = a.filter.out_dir("victoria-park");
            victoria_park::plot(&trace, &out)?;
            let r = &trace.report;
            if a.filter.json {
                println!("{}", serde_json::to_string(r)?);
                return Ok(());
            }
            println!(
                "victoria-park: {} with {} particles, ML association, seed {}",
                r.algorithm, r.particles, r.seed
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
                "  landmarks       {} ({} seen at least twice)",
                r.landmarks, r.landmarks_confirmed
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
