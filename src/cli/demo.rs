//! `khepera demo` (the README's main command) and `khepera slam-compare`: the controller on
//! `khepera-emu` started on a pty with the link clock, scored against the emulator's truth.

use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::AtomicBool;
use std::sync::mpsc;
use std::time::Duration;

use anyhow::{anyhow, bail, Context as _};
use khepera::client::{open_serial, ClientConfig};
use khepera::slam::controller::RunRecord;
use khepera::slam::plots::Truth;
use khepera::slam::score::{score_run, Score};
use khepera::slam::session::{save_run, summary};

use super::score::text;
use clap::ValueEnum;

use super::filter::FilterArgs;
use super::slam::{
    drive, interrupt_flag, load_truth, ModelArg, ModelArgs, SlamSettings, ASSOCIATION_HELP,
};

/// How long the emulator may take to print its pty path.
const START_TIMEOUT: Duration = Duration::from_secs(20);
/// The client's timeout on the emulator's link clock: generous, since a reply can only be late
/// because the machine is busy, never because the line is.
const LINK_CLOCK_TIMEOUT: Duration = Duration::from_secs(5);
/// How long a stopped emulator gets to remove its link and exit before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(2);

/// `khepera demo`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("seed", |a| a.help("Seed of the filter's random draws (the emulator's is --emu-seed)")),
    mut_arg("plan", |a| a.help("The path: `fig11`, `fig15` (the report's) or a plan file (see docs/slam.md) [default: the world's own plan for fig11 and fig15, else fig11]"))
)]
pub struct Args {
    /// Output directory: map, trajectory, particles, plots, truth, score.json.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// The emulator's world: fig11, fig15 (the report's arenas), empty or a world file.
    #[arg(long, default_value = "fig11")]
    pub world: String,
    /// Seed of the emulator (sensor noise, wheel slip); the filter's seed is --seed.
    #[arg(long, default_value_t = 1)]
    pub emu_seed: u64,
    /// The emulated robot's per-wheel odometry gain error `L,R` (khepera-emu --odometry-error):
    /// each wheel travels (1+e) times what its encoder counts, so dead reckoning drifts.
    #[arg(long, default_value = "0.01,-0.01")]
    pub odometry_error: String,
    /// The SLAM settings.
    #[command(flatten)]
    pub settings: SlamSettings,
}

/// The `khepera-emu` binary: built or brought up to date with `$CARGO` (same profile) when run
/// by cargo, else the one next to this executable.
pub fn emulator_binary() -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("locating the khepera executable")?;
    let dir = exe
        .parent()
        .ok_or_else(|| anyhow!("the executable {} has no directory", exe.display()))?;
    let dir = if dir.ends_with("deps") {
        dir.parent().unwrap_or(dir)
    } else {
        dir
    };
    let path = dir.join("khepera-emu");
    // Under `cargo run` (CARGO is set) let cargo bring the emulator up to date: a no-op when it
    // is, and never a stale emulator after the sources changed. Otherwise use the one beside us.
    let cargo = std::env::var_os("CARGO");
    if cargo.is_none() && path.exists() {
        return Ok(path);
    }
    let Some(cargo) = cargo else {
        bail!(
            "khepera-emu is not next to {} and CARGO is not set: build it with `cargo build --release -p khepera-emulator --bin khepera-emu` (or run the demo with `cargo run --release -- demo`)",
            exe.display()
        );
    };
    let mut build = Command::new(cargo);
    build.args([
        "build",
        "-q",
        "-p",
        "khepera-emulator",
        "--bin",
        "khepera-emu",
    ]);
    if dir.file_name().is_some_and(|n| n == "release") {
        build.arg("--release");
    }
    if !path.exists() {
        eprintln!("building khepera-emu ...");
    }
    let status = build
        .status()
        .context("running cargo to build khepera-emu")?;
    if !status.success() || !path.exists() {
        bail!(
            "building khepera-emu failed ({status}); expected it at {}",
            path.display()
        );
    }
    Ok(path)
}

/// A running emulator; killed when dropped.
pub struct Emulator {
    child: Child,
    /// The pty slave path it printed.
    pub pty: PathBuf,
}

impl Emulator {
    /// Starts `khepera-emu --world W --link DIR/robot --clock link --no-pacing --truth TRUTH --seed S`.
    pub fn start(
        world: &str,
        dir: &Path,
        truth: &Path,
        seed: u64,
        odometry_error: &str,
    ) -> anyhow::Result<Emulator> {
        let binary = emulator_binary()?;
        let stderr =
            std::fs::File::create(dir.join("emu.stderr")).context("creating emu.stderr")?;
        let mut child = Command::new(&binary)
            .arg("--world")
            .arg(world)
            .arg("--link")
            .arg(dir.join("robot"))
            .args(["--clock", "link", "--no-pacing"])
            .arg("--truth")
            .arg(truth)
            .arg("--seed")
            .arg(seed.to_string())
            .arg("--odometry-error")
            .arg(odometry_error)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::from(stderr))
            .spawn()
            .with_context(|| format!("starting {}", binary.display()))?;
        let stdout = child
            .stdout
            .take()
            .ok_or_else(|| anyhow!("no stdout from khepera-emu"))?;
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut reader = BufReader::new(stdout);
            let mut first = String::new();
            let _ = reader.read_line(&mut first);
            let _ = tx.send(first);
            let mut sink = Vec::new();
            let _ = reader.read_to_end(&mut sink);
        });
        let mut emu = Emulator {
            child,
            pty: PathBuf::new(),
        };
        match rx.recv_timeout(START_TIMEOUT) {
            Ok(line) if !line.trim().is_empty() => emu.pty = PathBuf::from(line.trim()),
            _ => {
                emu.stop();
                let err = khepera::input::read_text(&dir.join("emu.stderr"), 1 << 20, "logs")
                    .unwrap_or_default();
                bail!(
                    "khepera-emu printed no pty path within {START_TIMEOUT:?}: {}",
                    err.trim()
                );
            }
        }
        Ok(emu)
    }

    /// Asks it to exit (SIGTERM, so that it removes its link), kills it if it has not exited
    /// within [`STOP_GRACE`], and waits for it.
    pub fn stop(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let pid = nix::unistd::Pid::from_raw(self.child.id() as i32);
            let _ = nix::sys::signal::kill(pid, nix::sys::signal::Signal::SIGTERM);
            let deadline = std::time::Instant::now() + STOP_GRACE;
            while std::time::Instant::now() < deadline {
                if let Ok(Some(_)) = self.child.try_wait() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        self.stop();
    }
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
    odometry_error: &str,
    settings: &SlamSettings,
    out: &Path,
    interrupt: &AtomicBool,
) -> anyhow::Result<DemoRun> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut settings = settings.clone();
    if settings.plan.is_none() && matches!(world, "fig11" | "fig15") {
        settings.plan = Some(world.to_string());
    }
    if settings.table.is_none() && settings.sensor_model != ModelArg::Weighted {
        let table = out.join("table.json");
        let status = Command::new(emulator_binary()?)
            .args(["calibrate", "--out"])
            .arg(&table)
            .args(["--seed", &emu_seed.to_string()])
            .stdout(Stdio::null())
            .status()
            .context("running khepera-emu calibrate")?;
        if !status.success() {
            bail!("khepera-emu calibrate failed ({status})");
        }
        settings.table = Some(table);
    }
    // The emulator runs on its link clock: time passes only with the exchanges.
    settings.poll_interval_ms = 0;
    let prepared = settings.prepare()?;
    let truth_path = out.join("truth.csv");
    let mut emu = Emulator::start(world, out, &truth_path, emu_seed, odometry_error)?;
    // On the link clock a retry changes the simulated time and so the run: a loaded machine must
    // not turn a slow reply into a timeout, or the same seeds would give another map.
    let config = ClientConfig {
        base_timeout: LINK_CLOCK_TIMEOUT,
        ..ClientConfig::default()
    };
    let mut client = open_serial(&emu.pty, 9600, config)
        .with_context(|| format!("opening the emulator's pty {}", emu.pty.display()))?;
    let record = drive(&mut client, &prepared, interrupt)?;
    drop(client);
    emu.stop();
    let obstacles = out.join("truth.obstacles.json");
    let world_spec = if obstacles.exists() {
        obstacles.display().to_string()
    } else {
        world.to_string()
    };
    let (rows, w) = load_truth(&truth_path, &world_spec)?;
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

/// Runs `khepera demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let interrupt = interrupt_flag();
    let started = std::time::Instant::now();
    eprintln!(
        "khepera demo: khepera-emu on {} (seed {}), the controller on its pty ...",
        args.world, args.emu_seed
    );
    let demo = run_on_emulator(
        &args.world,
        args.emu_seed,
        &args.odometry_error,
        &args.settings,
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
    for f in [
        "score.json",
        "map.json",
        "trajectory.csv",
        "particles.csv",
        "truth.svg",
        "particles.svg",
        "estimate.svg",
        "truth.csv",
    ] {
        println!("  {}", args.out.join(f).display());
    }
    if let Some(e) = &demo.record.error {
        bail!("{e} (the map so far is saved in {})", args.out.display());
    }
    Ok(())
}

/// `khepera slam-compare`.
#[derive(Debug, clap::Args)]
#[command(
    mut_arg("resample", |a| a
        .default_values(["always", "never", "neff:0.5"])
        .help("Resampling modes to compare, comma-separated: each `always`, `never` or `neff:F`")),
    mut_arg("seed", |a| a.help("The first seed: run k of a configuration uses filter seed = emulator seed = seed + k")),
    mut_arg("association", |a| a.help(ASSOCIATION_HELP))
)]
pub struct CompareArgs {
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
    #[arg(long, default_value = "0.01,-0.01")]
    pub odometry_error: String,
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
pub fn compare(args: CompareArgs) -> anyhow::Result<()> {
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
                        &args.odometry_error,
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
    let note = format!(
        "Means over {} seeds (filter seed = emulator seed = {first_seed}..={}), {} particles, {algorithm}, slip {}, p0 {}, wheel noise {}/mm, negative evidence {}, own covariance {}, {r}, emulator odometry error {}.\n\n",
        args.seeds,
        first_seed.saturating_add(args.seeds - 1),
        args.filter.particles_or(50)?,
        m.slip,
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
