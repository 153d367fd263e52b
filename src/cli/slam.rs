//! `khepera slam`: FastSLAM on a robot (or the emulator) through its serial line.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context as _};
use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressStyle};
use khepera::client::{Client, Transport};
use khepera::fastslam::ResampleMode;
use khepera::slam::controller::{self, ControllerConfig, RunRecord, StepView};
use khepera::slam::mapper::{GridSettings, MapperConfig};
use khepera::slam::plan::Plan;
use khepera::slam::plots::Truth;
use khepera::slam::score::parse_truth;
use khepera::slam::sensor::{LikelihoodModel, LookupModel, LookupTable, SensorModel, Weighted};
use khepera::slam::session::{save_run, summary};
use khepera::slam::world::World;

use super::common::Connection;
use super::filter::FilterArgs;

/// The sensor model flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ModelArg {
    /// The report's weighted average of the active front sensors (figures 11–14).
    Weighted,
    /// The report's look-up table (figures 15–18); needs --table (demo and slam-compare
    /// calibrate the emulator into one when it is not given).
    Lookup,
    /// All sensors scored against the calibrated table, interpolated; needs --table (demo and
    /// slam-compare calibrate the emulator into one when it is not given).
    Likelihood,
}

/// The mapper flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MapperArg {
    /// The report's landmark FastSLAM: one range-bearing sighting per step from --sensor-model.
    Landmarks,
    /// Grid FastSLAM: an occupancy grid per particle, all eight IR readings per step.
    Grid,
}

/// The Khepera filter's model flags, shared by `slam`, `demo` and `slam-compare`.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// New-landmark likelihood p0 (the report's).
    #[arg(long, default_value_t = 1e-3)]
    pub p0: f64,
    /// Wheel-travel noise of the motion model, standard deviation per mm travelled.
    #[arg(long, default_value_t = 0.03)]
    pub noise_per_mm: f64,
    /// The filter's range noise, standard deviation in mm, instead of the sensor model's (the
    /// report's R: 1 mm); needs --sigma-bearing-deg [default: the sensor model's].
    #[arg(long, requires = "sigma_bearing_deg")]
    pub sigma_range_mm: Option<f64>,
    /// The filter's bearing noise, standard deviation in degrees (the report's R: 24°); needs
    /// --sigma-range-mm [default: the sensor model's].
    #[arg(long, requires = "sigma_range_mm")]
    pub sigma_bearing_deg: Option<f64>,
    /// Negative evidence: landmarks in front of the robot that a step does not see lose existence
    /// and are removed (off by default, as in the report's code).
    #[arg(long)]
    pub negative_evidence: bool,
    /// With `--sensor-model likelihood`: give the filter each measurement's own covariance
    /// (never below the filter's R) instead of the fixed R (off: measured slightly worse on
    /// average, see docs/results.md).
    #[arg(long)]
    pub own_covariance: bool,
    /// Probability per step that the robot was blocked (its body moved less than its wheels)
    /// [default: 0.1 with the landmark mapper, 0 with the grid mapper].
    #[arg(long)]
    pub slip: Option<f64>,
}

impl ModelArgs {
    /// `--slip`, or its default for `mapper`: the landmark mapper's blocked particles explain a
    /// landmark seen at a constant relative position; the grid mapper's would only shorten the
    /// travel along walls, a bias nothing corrects (docs/results.md, "Grid SLAM on the emulator").
    pub fn slip_for(&self, mapper: MapperArg) -> f64 {
        self.slip.unwrap_or(match mapper {
            MapperArg::Landmarks => 0.1,
            MapperArg::Grid => 0.0,
        })
    }
}

/// The help of `--association` on the Khepera, whose landmarks carry no ids.
pub const ASSOCIATION_HELP: &str =
    "Data association (the IR landmarks carry no ids, so `known` is refused): `ml-greedy` (the report's) picks per measurement the most likely landmark or a new one; `ml` the joint assignment with tentative landmarks; `sampled` draws it";

/// The SLAM settings shared by `slam` and `demo`.
#[derive(Debug, Clone, clap::Args)]
#[command(
    mut_arg("association", |a| a.help(ASSOCIATION_HELP).default_value("ml-greedy")),
    mut_arg("particles", |a| a
        .default_value(None::<&str>)
        .help("Number of particles [default: 100 with the grid mapper, 50 with landmarks]"))
)]
pub struct SlamSettings {
    /// The path: `fig11`, `fig15` (the report's), `explore:SECONDS` (wall following for SECONDS
    /// of motion, then back to where it met the wall) or a plan file (see docs/slam.md)
    /// [default: fig11].
    #[arg(long)]
    pub plan: Option<String>,
    /// What the filter maps: landmarks (the report's system) or an occupancy grid [default:
    /// landmarks; `khepera demo`: grid, landmarks with --report].
    #[arg(long, value_enum)]
    pub mapper: Option<MapperArg>,
    /// The grid mapper's cell size, mm.
    #[arg(long, default_value_t = 10.0)]
    pub grid_resolution_mm: f64,
    /// The grid mapper's exponent on the IR likelihood, in (0, 1] (below 1 tempers eight
    /// overlapping, correlated cones).
    #[arg(long, default_value_t = GridSettings::default().likelihood_exponent)]
    pub grid_likelihood_exponent: f64,
    /// The grid mapper's particles assume differential wheel-gain errors spread over ±this
    /// (a fraction, 0.02 = 2 %), so a return to mapped ground can find the robot's.
    #[arg(long, default_value_t = GridSettings::default().gain_spread)]
    pub grid_gain_spread: f64,
    /// The grid mapper's particles' wheel-gain errors take a random walk of this standard
    /// deviation per √mm of travel, so resampling does not thin them out to a few values before
    /// a return to mapped ground (0: constant).
    #[arg(long, default_value_t = GridSettings::default().gain_walk)]
    pub grid_gain_walk: f64,
    /// How proximity readings become range-bearing measurements.
    #[arg(long, value_enum, default_value_t = ModelArg::Weighted)]
    pub sensor_model: ModelArg,
    /// The calibrated look-up table (table.json from `khepera calibrate` or `khepera-emu calibrate`).
    #[arg(long)]
    pub table: Option<PathBuf>,
    /// The filter flags.
    #[command(flatten)]
    pub filter: FilterArgs,
    /// The model flags.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Longest a single move may take, seconds [default: from the move: 1.5 × its time with the
    /// J profile + 2 s].
    #[arg(long)]
    pub step_timeout_s: Option<f64>,
    /// Shortest time between two K/N polls while the robot moves, ms (0: back to back, for the
    /// emulator's link clock, where time passes only with the exchanges).
    #[arg(long, default_value_t = 20)]
    pub poll_interval_ms: u64,
}

/// `khepera slam`.
#[derive(Debug, clap::Args)]
#[command(mut_arg("seed", |a| a
    .default_value(None::<&str>)
    .help("Seed of the filter's random draws [default: from the clock, printed]")))]
pub struct Args {
    /// The link to the robot.
    #[command(flatten)]
    pub connection: Connection,
    /// The SLAM settings.
    #[command(flatten)]
    pub settings: SlamSettings,
    /// Output directory (map.json, trajectory.csv, particles.csv, plots).
    #[arg(long, default_value = "out/slam")]
    pub out: PathBuf,
    /// Ground truth for the plots: the truth CSV `khepera-emu --truth` wrote.
    #[arg(long, requires = "world")]
    pub truth: Option<PathBuf>,
    /// The world of the ground truth (a name, an obstacles JSON or an ARENA file).
    #[arg(long)]
    pub world: Option<String>,
    /// Publish the run on ROS 2 (and record it).
    #[cfg(feature = "ros2")]
    #[command(flatten)]
    pub ros2: super::ros2::SlamRos2,
}

/// Everything loaded from the settings before the port is opened (so bad flags fail first).
pub struct Prepared {
    /// The plan.
    pub plan: Plan,
    /// The sensor model.
    pub model: SensorModel,
    /// The controller configuration.
    pub config: ControllerConfig,
}

impl SlamSettings {
    /// The mapper asked for (`khepera slam`'s default: landmarks, the report's system).
    pub fn mapper(&self) -> MapperArg {
        self.mapper.unwrap_or(MapperArg::Landmarks)
    }

    /// Loads the plan and the table, checks the flags.
    pub fn prepare(&self) -> anyhow::Result<Prepared> {
        let plan = Plan::load(self.plan.as_deref().unwrap_or("fig11"))?;
        let table = |model: &str| -> anyhow::Result<LookupTable> {
            let Some(path) = &self.table else {
                bail!("--sensor-model {model} needs --table FILE (make one with `khepera calibrate` on a robot or `khepera-emu calibrate`)");
            };
            Ok(LookupTable::load(path)?.mirrored())
        };
        let model = match self.sensor_model {
            ModelArg::Weighted => SensorModel::Weighted(Weighted::report()),
            ModelArg::Lookup => SensorModel::Lookup(LookupModel::report(table("lookup")?)),
            ModelArg::Likelihood => {
                let m = LikelihoodModel::new(&table("likelihood")?, 2.0);
                if m.hypotheses() == 0 {
                    bail!("the table has no 2 × 2 block of measured cells to interpolate between");
                }
                SensorModel::Likelihood(Box::new(m))
            }
        };
        let particles = self.filter.particles_or(match self.mapper() {
            MapperArg::Grid => 100,
            MapperArg::Landmarks => 50,
        })?;
        let resample = self.filter.resample_or(ResampleMode::EffectiveBelow(0.5))?;
        let association = self
            .filter
            .unknown_association("the Khepera's IR landmarks")?;
        let m = &self.model;
        if !(m.p0 > 0.0 && m.p0.is_finite()) {
            bail!("--p0 {} must be a positive number", m.p0);
        }
        if !(0.0..=1.0).contains(&m.noise_per_mm) {
            bail!("--noise-per-mm {} is not in 0..=1", m.noise_per_mm);
        }
        let slip = m.slip_for(self.mapper());
        if !(0.0..=1.0).contains(&slip) {
            bail!("--slip {slip} is not a probability in 0..=1");
        }
        if let Some(r) = m.sigma_range_mm.filter(|r| !(*r > 0.0 && *r <= 1000.0)) {
            bail!("--sigma-range-mm {r} is not in (0, 1000]");
        }
        if let Some(b) = m.sigma_bearing_deg.filter(|b| !(*b > 0.0 && *b <= 180.0)) {
            bail!("--sigma-bearing-deg {b} is not in (0, 180]");
        }
        if let Some(t) = self.step_timeout_s.filter(|t| !(*t > 0.0 && *t <= 3600.0)) {
            bail!("--step-timeout-s {t} is not in (0, 3600]");
        }
        if self.poll_interval_ms > 1000 {
            bail!(
                "--poll-interval-ms {} is not in 0..=1000",
                self.poll_interval_ms
            );
        }
        if let (ModelArg::Weighted, Some(table)) = (self.sensor_model, &self.table) {
            bail!(
                "--table {} is not used by --sensor-model weighted (use lookup or likelihood)",
                table.display()
            );
        }
        let seed = self.filter.seed.unwrap_or_else(|| {
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(1, |d| d.as_nanos() as u64)
        });
        let mapper = match self.mapper() {
            MapperArg::Landmarks => MapperConfig::Landmarks,
            MapperArg::Grid => {
                if !(1.0..=100.0).contains(&self.grid_resolution_mm) {
                    bail!(
                        "--grid-resolution-mm {} is not in 1..=100",
                        self.grid_resolution_mm
                    );
                }
                if !(self.grid_likelihood_exponent > 0.0 && self.grid_likelihood_exponent <= 1.0) {
                    bail!(
                        "--grid-likelihood-exponent {} is not in (0, 1]",
                        self.grid_likelihood_exponent
                    );
                }
                if !(0.0..0.5).contains(&self.grid_gain_spread) {
                    bail!(
                        "--grid-gain-spread {} is not in 0..0.5",
                        self.grid_gain_spread
                    );
                }
                if !(0.0..0.01).contains(&self.grid_gain_walk) {
                    bail!("--grid-gain-walk {} is not in 0..0.01", self.grid_gain_walk);
                }
                MapperConfig::Grid(GridSettings {
                    resolution_mm: self.grid_resolution_mm,
                    likelihood_exponent: self.grid_likelihood_exponent,
                    gain_spread: self.grid_gain_spread,
                    gain_walk: self.grid_gain_walk,
                    ..GridSettings::default()
                })
            }
        };
        let config = ControllerConfig {
            mapper,
            particles,
            resample,
            seed,
            step_timeout: self.step_timeout_s.map(Duration::from_secs_f64),
            poll_interval: Duration::from_millis(self.poll_interval_ms),
            slip,
            algorithm: self.filter.algorithm.algorithm(),
            new_landmark_likelihood: m.p0,
            noise_per_mm: m.noise_per_mm,
            negative_evidence: m.negative_evidence,
            observation_covariance: m.own_covariance,
            association,
            measurement_std: m
                .sigma_range_mm
                .zip(m.sigma_bearing_deg.map(f64::to_radians)),
            ..ControllerConfig::default()
        };
        Ok(Prepared {
            plan,
            model,
            config,
        })
    }
}

/// A flag raised by Ctrl-C (SIGINT) or SIGTERM, through tokio's signal handling on a small
/// thread.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    let flag = Arc::new(AtomicBool::new(false));
    let f = flag.clone();
    std::thread::spawn(move || {
        if let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        {
            rt.block_on(async {
                use tokio::signal::unix::{signal, SignalKind};
                let Ok(mut term) = signal(SignalKind::terminate()) else {
                    return;
                };
                tokio::select! {
                    r = tokio::signal::ctrl_c() => if r.is_err() { return },
                    _ = term.recv() => {}
                }
                f.store(true, Ordering::SeqCst);
            });
        }
    });
    flag
}

/// Runs the controller on an open client with a progress bar on stderr.
pub fn drive<T: Transport>(
    client: &mut Client<T>,
    prepared: &Prepared,
    interrupt: &AtomicBool,
) -> anyhow::Result<RunRecord> {
    drive_observed(client, prepared, interrupt, |_| {})
}

/// [`drive`], showing every step to `on_step` too.
pub fn drive_observed<T: Transport>(
    client: &mut Client<T>,
    prepared: &Prepared,
    interrupt: &AtomicBool,
    mut on_step: impl FnMut(&StepView<'_>),
) -> anyhow::Result<RunRecord> {
    let bar = ProgressBar::new(controller::planned_steps(&prepared.plan, &prepared.config) as u64);
    if let Ok(style) =
        ProgressStyle::with_template("{spinner} slam {bar:40} {pos}/{len} steps {elapsed}")
    {
        bar.set_style(style);
    }
    let record = controller::run_observed(
        client,
        &prepared.plan,
        &prepared.model,
        &prepared.config,
        interrupt,
        |view| {
            bar.set_length(view.steps as u64);
            bar.set_position(view.step as u64);
            on_step(view);
        },
    )?;
    bar.finish_and_clear();
    Ok(record)
}

/// Loads ground truth for plots.
pub fn load_truth(
    truth: &Path,
    world: &str,
) -> anyhow::Result<(Vec<khepera::slam::score::TruthRow>, World)> {
    let text = khepera::slam::output::read_bounded(truth).map_err(anyhow::Error::msg)?;
    let rows = parse_truth(&text).map_err(|e| anyhow::anyhow!("{}: {e}", truth.display()))?;
    let world = World::load(world)?;
    Ok((rows, world))
}

/// Saves the record and prints the summary; an error if the run did not complete.
pub fn finish(record: &RunRecord, out: &Path, truth: Option<Truth<'_>>) -> anyhow::Result<()> {
    let files = save_run(out, record, truth).map_err(anyhow::Error::msg)?;
    eprintln!("{}", summary(record));
    eprintln!("wrote {} files into {}", files.len(), out.display());
    if let Some(e) = &record.error {
        bail!("{e} (the map so far is saved in {})", out.display());
    }
    Ok(())
}

/// Creates `out` and checks that a file can be written there.
pub fn check_writable(out: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(out).map_err(|e| {
        anyhow::anyhow!("cannot create the output directory {}: {e}", out.display())
    })?;
    let probe = out.join(".khepera-write-check");
    std::fs::write(&probe, b"").map_err(|e| {
        anyhow::anyhow!(
            "cannot write into the output directory {}: {e}",
            out.display()
        )
    })?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// Runs `khepera slam`: everything it needs (plan, table, truth, world, a writable output
/// directory) is loaded and checked before the port is opened; the run, complete or not, is saved.
pub fn run(args: Args) -> anyhow::Result<()> {
    let prepared = args.settings.prepare()?;
    if let (Some(t), Some(w)) = (&args.truth, &args.world) {
        load_truth(t, w)?;
    } else if let Some(w) = &args.world {
        World::load(w)?;
    }
    check_writable(&args.out)?;
    eprintln!(
        "khepera slam: plan {}, {} model, {} particles, seed {}",
        prepared.plan,
        prepared.model.name(),
        prepared.config.particles,
        prepared.config.seed
    );
    let interrupt = interrupt_flag();
    #[cfg(feature = "ros2")]
    let mut live = args.ros2.start(
        args.world.as_deref(),
        matches!(prepared.config.mapper, MapperConfig::Grid(_)),
    )?;
    let mut client = args.connection.connect()?;
    #[cfg(feature = "ros2")]
    let record = drive_observed(&mut client, &prepared, &interrupt, |v| {
        if let Some(live) = &mut live {
            live.step(v);
        }
    })?;
    #[cfg(not(feature = "ros2"))]
    let record = drive(&mut client, &prepared, &interrupt)?;
    // A failed recording is reported after the run is saved.
    #[cfg(feature = "ros2")]
    let published = live.map_or(Ok(()), super::ros2::LiveSlam::finish);
    #[cfg(not(feature = "ros2"))]
    let published: anyhow::Result<()> = Ok(());
    // The truth file grows while the emulator runs: read it again now, and save the run
    // without it if it has gone bad meanwhile.
    let truth = match (&args.truth, &args.world) {
        (Some(t), Some(w)) => match load_truth(t, w) {
            Ok(truth) => Some(truth),
            Err(e) => {
                finish(&record, &args.out, None)?;
                bail!(
                    "{e} (the run is saved in {} without the truth)",
                    args.out.display()
                );
            }
        },
        _ => None,
    };
    finish(
        &record,
        &args.out,
        truth.as_ref().map(|(rows, world)| Truth { rows, world }),
    )?;
    published.with_context(|| format!("the run is saved in {}", args.out.display()))
}
