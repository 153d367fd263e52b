//! `khepera demo` (the README's main command): the controller on an emulated robot (the
//! `khepera-emulator` library on a pty, link clock), scored against the emulator's truth. By
//! default grid SLAM explores the walls arena with the 1 % wheel error; `--report fig11|fig15`
//! runs the report's experiment (its arena, its plan, landmark FastSLAM) instead.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

use anyhow::{bail, Context as _};
use khepera::client::{open_serial, ClientConfig};
use khepera::slam::controller::RunRecord;
use khepera::slam::plots::Truth;
use khepera::slam::score::{score_run, Score};
use khepera::slam::session::{save_run, summary};

use khepera_emulator::truth::obstacles_path;

use super::emulator::{calibrate, Emulator, OdometryError};
use super::score::text;
use clap::ValueEnum as _;

use super::slam::{drive, interrupt_flag, load_truth, MapperArg, ModelArg, SlamSettings};

/// The client's timeout on the emulator's link clock: generous, since a reply can only be late
/// because the machine is busy, never because the line is.
const LINK_CLOCK_TIMEOUT: Duration = Duration::from_secs(5);

/// The plan of the default demo: wall following, back to where it met the first wall.
pub const DEMO_PLAN: &str = "explore:90";

/// The report's experiments `--report` runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum ReportArg {
    /// Figures 11–14: one obstacle, the simple sensor model.
    Fig11,
    /// Figures 15–18: three obstacles (the sensor model is --sensor-model's).
    Fig15,
}

impl ReportArg {
    /// The world's and the plan's name.
    pub fn name(self) -> &'static str {
        match self {
            ReportArg::Fig11 => "fig11",
            ReportArg::Fig15 => "fig15",
        }
    }
}

/// `khepera demo`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("seed", |a| a.help("Seed of the filter's random draws (the emulator's is --emu-seed)")),
    mut_arg("plan", |a| a.help("The path: `explore:SECONDS` (wall following), `fig11`, `fig15` (the report's) or a plan file (see docs/slam.md) [default: explore:90 with the grid mapper; with landmarks the world's own plan for fig11 and fig15, else fig11]"))
)]
pub struct Args {
    /// Output directory: map, trajectory, particles, plots, truth, score.json.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// The report's experiment instead of the grid demo: its arena, its plan and the landmark
    /// mapper (each still overridable by --plan, --mapper) [default: none, the grid demo].
    #[arg(long, value_enum, conflicts_with = "world")]
    pub report: Option<ReportArg>,
    /// The emulator's world: walls (walls and obstacles), fig11, fig15 (the report's arenas),
    /// empty or a world file [default: walls, or --report's arena].
    #[arg(long)]
    pub world: Option<String>,
    /// Seed of the emulator (sensor noise, wheel slip); the filter's seed is --seed.
    #[arg(long, default_value_t = 1)]
    pub emu_seed: u64,
    /// The emulated robot's per-wheel odometry gain error `L,R` (khepera-emu --odometry-error):
    /// each wheel travels (1+e) times what its encoder counts, so dead reckoning drifts.
    #[arg(long, default_value = "0.01,-0.01", allow_hyphen_values = true)]
    pub odometry_error: OdometryError,
    /// The SLAM settings.
    #[command(flatten)]
    pub settings: SlamSettings,
}

/// One run on a fresh emulator: the record and its score, everything written into `out`.
pub struct DemoRun {
    /// The controller's record.
    pub record: RunRecord,
    /// The score against the truth.
    pub score: Score,
}

/// Runs the controller on a fresh emulator on `world` and scores it; writes into `out`.
pub fn run_on_emulator(
    world: &str,
    emu_seed: u64,
    odometry_error: OdometryError,
    settings: &SlamSettings,
    out: &Path,
    interrupt: &AtomicBool,
) -> anyhow::Result<DemoRun> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let truth_path = out.join("truth.csv");
    let mut emu = Emulator::start(world, &truth_path, emu_seed, odometry_error)?;
    let mut settings = settings.clone();
    if settings.plan.is_none() && matches!(world, "fig11" | "fig15") {
        settings.plan = Some(world.to_string());
    }
    if settings.table.is_none() && settings.sensor_model != ModelArg::Weighted {
        let table = out.join("table.json");
        calibrate(&table, emu_seed)?;
        settings.table = Some(table);
    }
    // The emulator runs on its link clock: time passes only with the exchanges.
    settings.poll_interval_ms = 0;
    let prepared = settings.prepare()?;
    // On the link clock a retry changes the simulated time and so the run: a loaded machine must
    // not turn a slow reply into a timeout, or the same seeds would give another map.
    let config = ClientConfig {
        base_timeout: LINK_CLOCK_TIMEOUT,
        ..ClientConfig::default()
    };
    let mut client = open_serial(emu.pty(), 9600, config)
        .with_context(|| format!("opening the emulator's pty {}", emu.pty().display()))?;
    let record = drive(&mut client, &prepared, interrupt)?;
    drop(client);
    emu.stop()?;
    let (rows, w) = load_truth(
        &truth_path,
        &obstacles_path(&truth_path).display().to_string(),
    )?;
    save_run(
        out,
        &record,
        Some(Truth {
            rows: &rows,
            world: &w,
        }),
    )
    .map_err(anyhow::Error::msg)?;
    let score = score_run(&truth_path, &w, out).map_err(anyhow::Error::msg)?;
    std::fs::write(
        out.join("score.json"),
        serde_json::to_string_pretty(&score)?,
    )
    .context("writing score.json")?;
    Ok(DemoRun { record, score })
}

/// The world and the settings `args` ask for, the demo's defaults filled in: grid SLAM
/// exploring walls, or with `--report` the report's arena, plan and landmark mapper.
pub fn resolve(args: &Args) -> (String, SlamSettings) {
    let report = args.report.map(ReportArg::name);
    let world = args
        .world
        .clone()
        .or(report.map(String::from))
        .unwrap_or_else(|| "walls".into());
    let mut settings = args.settings.clone();
    let mapper = settings.mapper.unwrap_or(if report.is_some() {
        MapperArg::Landmarks
    } else {
        MapperArg::Grid
    });
    settings.mapper = Some(mapper);
    if settings.plan.is_none() {
        // Otherwise run_on_emulator picks the world's own plan for fig11 and fig15.
        settings.plan = match (report, mapper) {
            (Some(r), _) => Some(r.into()),
            (None, MapperArg::Grid) => Some(DEMO_PLAN.into()),
            (None, MapperArg::Landmarks) => None,
        };
    }
    (world, settings)
}

/// The files in `dir` written at or after `since`, by name.
fn written_since(dir: &Path, since: std::time::SystemTime) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut written: Vec<PathBuf> = entries
        .flatten()
        .filter(|e| {
            e.metadata()
                .and_then(|m| m.modified())
                .is_ok_and(|t| t >= since)
        })
        .map(|e| e.path())
        .collect();
    written.sort();
    written
}

/// Runs `khepera demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let interrupt = interrupt_flag();
    let started = std::time::Instant::now();
    // File times come from a coarser clock than SystemTime::now (a file written just after this
    // line can carry an earlier time), hence the second's margin.
    let began = std::time::SystemTime::now() - Duration::from_secs(1);
    let (world, settings) = resolve(&args);
    // Checked before anything starts, so that a wrong --world is the only thing printed.
    khepera::slam::world::World::load(&world)?;
    eprintln!(
        "khepera demo: the emulated robot on {world} (seed {}), {} SLAM on its pty ...",
        args.emu_seed,
        settings
            .mapper()
            .to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_string()),
    );
    let demo = run_on_emulator(
        &world,
        args.emu_seed,
        args.odometry_error,
        &settings,
        &args.out,
        &interrupt,
    )?;
    eprintln!("{}", summary(&demo.record));
    println!("{}", text(&demo.score));
    println!(
        "took {:.1} s; wrote into {}:",
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    for path in written_since(&args.out, began) {
        println!("  {}", path.display());
    }
    if let Some(e) = &demo.record.error {
        bail!("{e} (the map so far is saved in {})", args.out.display());
    }
    Ok(())
}
