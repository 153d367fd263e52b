//! The command line (the contract of issue 3, item 9) and what each form runs.

use std::io::Write;
use std::net::{SocketAddr, TcpListener};
use std::path::{Path, PathBuf};

use clap::{Args, Parser, Subcommand, ValueEnum};
use khepera_emulator::clock::ClockMode;
use khepera_emulator::faults::FaultSpec;
use khepera_emulator::firmware::{Firmware, FirmwareConfig};
use khepera_emulator::scene::Scene;
use khepera_emulator::schedule::Fleet;
use khepera_emulator::session::{Session, SessionConfig};
use khepera_emulator::shell::tcp::TcpPolicy;
use khepera_emulator::shell::{self, Pty, ServeOptions, SymLink};
use khepera_emulator::truth::TruthWriter;
use khepera_emulator::{EmuError, World};
use khepera_protocol::FirmwareVersion;

/// A Khepera II robot emulated on a pseudo-terminal, in a KiKS obstacle-matrix world.
#[derive(Debug, Parser)]
#[command(name = "khepera-emu", version, args_conflicts_with_subcommands = true)]
pub struct Cli {
    /// A tool instead of serving a robot.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Serving options.
    #[command(flatten)]
    pub run: RunArgs,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Build the report's proximity look-up table (21 mm square on a 10 mm grid) as JSON.
    Calibrate(CalibrateArgs),
    /// Measure command round trips over a pty (pacing off) and IR evaluation rates.
    Bench(BenchArgs),
    /// Measure the multi-robot scene's cost per tick against the number of robots.
    Scale(ScaleArgs),
}

/// `scale` options.
#[derive(Debug, Args)]
pub struct ScaleArgs {
    /// Robot counts measured.
    #[arg(long, value_delimiter = ',', default_value = "1,2,8,32")]
    pub robots: Vec<usize>,
    /// Balls and cylinders in the arena.
    #[arg(long, default_value_t = 100)]
    pub objects: usize,
    /// Ticks (10 ms of simulated time each) measured per robot count.
    #[arg(long, default_value_t = 3000)]
    pub ticks: usize,
    /// Seed of the robots' commands and noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `bench` options.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Round trips measured per command.
    #[arg(long, default_value_t = 2000)]
    pub count: usize,
    /// World of the measurements.
    #[arg(long, default_value = "fig15")]
    pub world: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// `calibrate` options.
#[derive(Debug, Args)]
pub struct CalibrateArgs {
    /// Output file (JSON).
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Noisy readings averaged per grid cell.
    #[arg(long, default_value_t = 50)]
    pub samples: usize,
    /// Seed of the sensor noise.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The robot model whose sensors are calibrated.
    #[arg(long, value_enum, default_value_t = RobotArg::Khepera2)]
    pub robot: RobotArg,
}

/// The robot models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RobotArg {
    /// Khepera II: 70 mm body, 100 mm proximity range.
    Khepera2,
    /// Khepera (I) as KiKS models it: 58 mm body, 50 mm proximity range.
    Khepera,
}

impl RobotArg {
    fn config(self) -> FirmwareConfig {
        match self {
            RobotArg::Khepera2 => FirmwareConfig::khepera_ii(),
            RobotArg::Khepera => FirmwareConfig::khepera(),
        }
    }
}

/// The clock modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ClockArg {
    /// Real time (times --time-scale).
    Wall,
    /// Deterministic: link time of each exchange plus processing time.
    Link,
}

/// Slowest `--time-scale` accepted.
pub const MIN_TIME_SCALE: f64 = 1e-3;
/// Fastest `--time-scale` accepted (a 10 ms control tick every 10 µs of real time).
pub const MAX_TIME_SCALE: f64 = 1e3;
/// Most robots `--robots` accepts (one pty each).
pub const MAX_ROBOTS: usize = 256;

/// Options of the robot server.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Built-in world (empty, fig11, fig15, walls) or a file: ARENA text matrix, PNG, TIFF or PGM.
    #[arg(long, value_name = "NAME|FILE", default_value = "empty")]
    pub world: String,
    /// Publish a symlink to the pty slave here (replaced atomically, removed on exit). A link
    /// another live emulator serves is refused; one whose target is gone is taken over. With
    /// several robots, robot k's link is PATH-k (k from 1).
    #[arg(long, value_name = "PATH")]
    pub link: Option<PathBuf>,
    /// Robots in the world, one pty each: the first on the world's ARENA start cells in
    /// row-major order, the others on an 80 mm lattice [default: one per start cell, at least
    /// one].
    #[arg(long, value_name = "N")]
    pub robots: Option<usize>,
    /// With several robots and --clock link, a robot's line counts as idle after this long
    /// without traffic (the ordering rule of docs/emulator.md; 1..=60000).
    #[arg(long, value_name = "MS", default_value_t = 50)]
    pub quiet_ms: u64,
    /// Take --link over even when another live emulator serves it.
    #[arg(long)]
    pub force: bool,
    /// Seed of all randomness (sensor noise, wheel slip, faults) [default: chosen at random and
    /// printed on stderr].
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// How simulated time advances.
    #[arg(long, value_enum, default_value_t = ClockArg::Wall)]
    pub clock: ClockArg,
    /// Simulated seconds per real second with --clock wall (0.001..=1000).
    #[arg(long, value_name = "X", default_value_t = 1.0)]
    pub time_scale: f64,
    /// Line speed: link time in --clock link and reply pacing.
    #[arg(long, value_name = "N", default_value_t = 9600)]
    pub baud: u32,
    /// Reply at once instead of streaming replies at the baud rate.
    #[arg(long)]
    pub no_pacing: bool,
    /// Ignore the speed the host set on its port (by default a host at another speed than
    /// --baud reads garbled bytes, as from a real robot).
    #[arg(long)]
    pub no_baud_check: bool,
    /// The BIOS version B reports and the banner shows (d.dd).
    #[arg(long, value_name = "D.DD", default_value = "6.01")]
    pub bios: FirmwareVersion,
    /// The protocol version B reports (d.dd).
    #[arg(long, value_name = "D.DD", default_value = "6.00")]
    pub protocol_version: FirmwareVersion,
    /// Write the true pose at every command to FILE (CSV) and the obstacles beside it.
    #[arg(long, value_name = "FILE")]
    pub truth: Option<PathBuf>,
    /// Faults on the line, e.g. corrupt=0.01,garble=0.001,drop=0.005,delay=0.01,stall=200,restart=0.0001
    #[arg(long, value_name = "SPEC")]
    pub faults: Option<String>,
    /// Also serve the firmware over TCP at ADDR (a bare port means 127.0.0.1:PORT; loopback
    /// only unless --allow-remote); with several robots, robot k at PORT + k − 1.
    #[arg(long, value_name = "ADDR")]
    pub tcp: Option<String>,
    /// Let --tcp listen on an address beyond loopback (anyone who reaches it drives the robot).
    #[arg(long)]
    pub allow_remote: bool,
    /// Most TCP clients at once; the next one reads `refused: <reason>` and is closed.
    #[arg(long, value_name = "N", default_value_t = shell::tcp::DEFAULT_MAX_CLIENTS)]
    pub max_clients: usize,
    /// Disconnect a TCP client that sends nothing for this long (0: never).
    #[arg(long, value_name = "SECONDS", default_value_t = shell::tcp::DEFAULT_IDLE_TIMEOUT_S)]
    pub idle_timeout: u64,
    /// The robot model.
    #[arg(long, value_enum, default_value_t = RobotArg::Khepera2)]
    pub robot: RobotArg,
    /// Random odometry error: each tick each wheel really travels (1 + N(0, SIGMA)) times its
    /// count, e.g. 0.02.
    #[arg(long, value_name = "SIGMA", default_value_t = 0.0)]
    pub odometry_noise: f64,
    /// Per-wheel odometry gain error, e.g. 0.01,-0.01 (each wheel travels (1+e) times its count)
    /// [default: 0,0, an exact robot].
    #[arg(long, value_name = "L,R", allow_hyphen_values = true)]
    pub odometry_error: Option<String>,
    /// More logs on stderr (-v info, -vv debug: every line in and out).
    #[arg(short, long, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

/// A CLI failure: the message and the exit status.
#[derive(Debug)]
pub struct Failure {
    message: String,
    status: u8,
}

impl Failure {
    /// The process exit status (2 for bad worlds and arguments).
    pub fn exit_status(&self) -> u8 {
        self.status
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl From<EmuError> for Failure {
    fn from(e: EmuError) -> Failure {
        let status = if e.is_world_error() || matches!(e, EmuError::FaultSpec { .. }) {
            2
        } else {
            1
        };
        Failure {
            message: e.to_string(),
            status,
        }
    }
}

fn usage(message: String) -> Failure {
    Failure { message, status: 2 }
}

fn parse_pair(text: &str) -> Result<[f64; 2], Failure> {
    let parts: Vec<&str> = text.split(',').collect();
    let values: Vec<f64> = parts.iter().filter_map(|p| p.trim().parse().ok()).collect();
    match values.as_slice() {
        [l, r] if parts.len() == 2 && l.abs() < 0.5 && r.abs() < 0.5 => Ok([*l, *r]),
        _ => Err(usage(format!(
            "--odometry-error {text:?}: expected two numbers L,R in (-0.5, 0.5)"
        ))),
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Some(Command::Calibrate(args)) => calibrate(&args),
        Some(Command::Bench(args)) => bench(&args),
        Some(Command::Scale(args)) => scale(&args),
        None => serve(cli.run),
    }
}

/// `value` of `flag` when it is in `range`, else a usage error naming it.
fn in_range(
    flag: &str,
    value: usize,
    range: std::ops::RangeInclusive<usize>,
) -> Result<usize, Failure> {
    if range.contains(&value) {
        Ok(value)
    } else {
        Err(usage(format!(
            "{flag} {value} is not in {}..={}",
            range.start(),
            range.end()
        )))
    }
}

fn calibrate(args: &CalibrateArgs) -> Result<(), Failure> {
    let samples = in_range("--samples", args.samples, 1..=10_000)?;
    let table = khepera_emulator::calibrate::lookup_table(
        &args.robot.config().sensors,
        samples,
        args.seed,
    )?;
    let json = serde_json::to_string_pretty(&table).unwrap_or_default();
    std::fs::write(&args.out, json + "\n")
        .map_err(|e| Failure::from(EmuError::io(format!("writing {}", args.out.display()), e)))?;
    eprintln!(
        "khepera-emu: wrote {} cells to {}",
        table.cells.len(),
        args.out.display()
    );
    Ok(())
}

fn bench(args: &BenchArgs) -> Result<(), Failure> {
    use khepera_emulator::bench;
    let count = in_range("--count", args.count, 10..=1_000_000)?;
    let world = World::load(&args.world)?;
    let pose = world.start();
    let budget = std::time::Duration::from_millis(500);
    let rates: Vec<(usize, f64)> = [1, 7]
        .into_iter()
        .map(|rays| {
            (
                rays,
                bench::ir_evaluations_per_second(&world, pose, rays, budget),
            )
        })
        .collect();
    let trips = bench::pty_round_trips(world, &["B", "H", "N"], count)?;
    if args.json {
        let json = serde_json::json!({
            "round_trips": trips,
            "ir_evaluations_per_second": rates.iter().map(|(r, v)| serde_json::json!({"rays": r, "per_second": v})).collect::<Vec<_>>(),
        });
        println!(
            "{}",
            serde_json::to_string_pretty(&json).unwrap_or_default()
        );
        return Ok(());
    }
    println!(
        "command round trips over a pty, pacing off, link clock ({} each):",
        args.count
    );
    println!(
        "{:>8} {:>10} {:>10} {:>10} {:>12} {:>8}",
        "command", "p50 µs", "p99 µs", "mean µs", "commands/s", "vs B"
    );
    let base = trips.first().map_or(1.0, |t| t.mean_us);
    for t in &trips {
        println!(
            "{:>8} {:>10.1} {:>10.1} {:>10.1} {:>12.0} {:>8.2}",
            t.command,
            t.p50_us,
            t.p99_us,
            t.mean_us,
            t.per_second,
            t.mean_us / base
        );
    }
    println!("IR proximity evaluations (one sensor, noise-free):");
    let base = rates.first().map_or(1.0, |r| r.1);
    for (rays, rate) in &rates {
        println!(
            "{rays:>3} ray(s): {rate:>12.0} /s  ({:.2} × the 1-ray rate)",
            rate / base
        );
    }
    Ok(())
}

fn scale(args: &ScaleArgs) -> Result<(), Failure> {
    use khepera_emulator::scale;
    let ticks = in_range("--ticks", args.ticks, 1..=10_000_000)?;
    let mut costs = Vec::new();
    for &n in &args.robots {
        let robots = in_range("--robots", n, 1..=1000)?;
        costs.push(scale::scene_cost(robots, args.objects, ticks, args.seed)?);
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&costs).unwrap_or_default()
        );
    } else {
        println!(
            "scene cost per tick, {0} × {0} mm arena, seed {1}:",
            scale::ARENA_MM,
            args.seed
        );
        print!("{}", scale::table(&costs));
    }
    Ok(())
}

fn serve(args: RunArgs) -> Result<(), Failure> {
    let world = World::load(&args.world)?;
    if !(MIN_TIME_SCALE..=MAX_TIME_SCALE).contains(&args.time_scale) {
        return Err(usage(format!(
            "--time-scale {}: must be in {MIN_TIME_SCALE}..={MAX_TIME_SCALE}",
            args.time_scale
        )));
    }
    if args.baud == 0 {
        return Err(usage("--baud 0: must be positive".into()));
    }
    let seed = args.seed.unwrap_or_else(|| {
        let s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        eprintln!("khepera-emu: seed {s}");
        s
    });
    let faults = args.faults.as_deref().map(FaultSpec::parse).transpose()?;
    let mut config = args.robot.config();
    config.bios = args.bios;
    config.protocol = args.protocol_version;
    if let Some(text) = &args.odometry_error {
        config.robot.gain_error = parse_pair(text)?;
    }
    if !(0.0..0.5).contains(&args.odometry_noise) {
        return Err(usage(format!(
            "--odometry-noise {}: expected a standard deviation in [0, 0.5)",
            args.odometry_noise
        )));
    }
    config.robot.travel_noise = args.odometry_noise;
    let clock = match args.clock {
        ClockArg::Link => ClockMode::Link,
        ClockArg::Wall => ClockMode::Wall {
            scale: args.time_scale,
        },
    };
    let session_config = SessionConfig {
        baud: args.baud,
        clock,
        faults,
        fault_seed: seed ^ 0x9e37_79b9_7f4a_7c15,
        ..SessionConfig::default()
    };
    log::info!(
        "world {} ({} × {} mm), seed {seed}",
        world.name(),
        world.width_mm(),
        world.height_mm()
    );
    let count = args.robots.unwrap_or(world.starts().len().max(1));
    if !(1..=MAX_ROBOTS).contains(&count) {
        return Err(usage(format!(
            "--robots {count} is not in 1..={MAX_ROBOTS}"
        )));
    }
    if !(1..=60_000).contains(&args.quiet_ms) {
        return Err(usage(format!(
            "--quiet-ms {} is not in 1..=60000",
            args.quiet_ms
        )));
    }
    let truth = args
        .truth
        .as_deref()
        .map(|p| TruthWriter::for_robots(p, &world, count))
        .transpose()?;
    let mut session = if count == 1 {
        Session::new(Firmware::new(world, config, seed), &session_config)
    } else {
        Session::with_scene(Scene::new(world, config, count, seed)?, &session_config)
    };
    if let Some(t) = truth {
        session = session.with_truth(t);
    }
    let addr = args
        .tcp
        .as_deref()
        .map(|a| shell::tcp::parse_addr(a, args.allow_remote))
        .transpose()
        .map_err(|e| usage(e.to_string()))?;
    if !(1..=1024).contains(&args.max_clients) {
        return Err(usage(format!(
            "--max-clients {} is not in 1..=1024",
            args.max_clients
        )));
    }
    if args.idle_timeout > 86_400 {
        return Err(usage(format!(
            "--idle-timeout {} is more than a day (86400 s)",
            args.idle_timeout
        )));
    }
    let listeners = match addr {
        Some(a) => tcp_listeners(a, count)?,
        None => Vec::new(),
    };
    shell::install_stop_handlers()?;
    let ptys = (0..count)
        .map(|_| Pty::open(args.baud))
        .collect::<Result<Vec<_>, _>>()?;
    let links = ptys
        .iter()
        .enumerate()
        .filter_map(|(k, pty)| {
            let path = link_path(args.link.as_deref()?, k, count);
            Some(SymLink::publish(&path, pty.path(), args.force))
        })
        .collect::<Result<Vec<_>, _>>()?;
    print_ports(&ptys, &links, &listeners);
    for (l, pty) in links.iter().zip(&ptys) {
        log::info!("link {} -> {}", l.path().display(), pty.path().display());
    }
    let options = ServeOptions {
        pacing: !args.no_pacing,
        baud_check: !args.no_baud_check,
        seed: seed ^ 0x5851_f42d_4c95_7f2d,
        tcp: TcpPolicy {
            max_clients: args.max_clients,
            idle_timeout: (args.idle_timeout > 0)
                .then(|| std::time::Duration::from_secs(args.idle_timeout)),
        },
    };
    let mut listeners = listeners.into_iter();
    let ports = ptys
        .into_iter()
        .map(|pty| shell::Link {
            pty,
            tcp: listeners.next(),
        })
        .collect();
    let quiet = std::time::Duration::from_millis(args.quiet_ms);
    let result = shell::serve(&mut Fleet::new(session, quiet), ports, options);
    drop(links);
    result.map_err(Failure::from)
}

/// Robot `k`'s (0-based) link: `path` itself for a lone robot, else `path-(k + 1)`.
fn link_path(path: &Path, k: usize, count: usize) -> PathBuf {
    if count == 1 {
        return path.to_path_buf();
    }
    let mut name = path.as_os_str().to_owned();
    name.push(format!("-{}", k + 1));
    PathBuf::from(name)
}

/// One listener per robot: robot k at `addr`'s port + k (each at a free port of its own when
/// the port is 0).
fn tcp_listeners(addr: SocketAddr, count: usize) -> Result<Vec<TcpListener>, Failure> {
    let first = addr.port();
    if first != 0 && usize::from(first) + count - 1 > usize::from(u16::MAX) {
        return Err(usage(format!(
            "--tcp {addr}: {count} robots need ports {first}..={}, beyond 65535",
            usize::from(first) + count - 1
        )));
    }
    (0..count)
        .map(|k| {
            let port = if first == 0 { 0 } else { first + k as u16 };
            shell::tcp::listen(SocketAddr::new(addr.ip(), port)).map_err(Failure::from)
        })
        .collect()
}

/// Stdout: a lone robot's pty path (and `tcp ADDR`); with several robots one line
/// `robot K PTY [LINK]` each, then `tcp K ADDR` each.
fn print_ports(ptys: &[Pty], links: &[SymLink], listeners: &[TcpListener]) {
    let mut out = std::io::stdout().lock();
    let addr = |l: &TcpListener| l.local_addr().map(|a| a.to_string()).unwrap_or_default();
    if ptys.len() == 1 {
        let _ = writeln!(out, "{}", ptys[0].path().display());
        for l in listeners {
            let _ = writeln!(out, "tcp {}", addr(l));
        }
    } else {
        for (k, pty) in ptys.iter().enumerate() {
            let link = links
                .get(k)
                .map(|l| format!(" {}", l.path().display()))
                .unwrap_or_default();
            let _ = writeln!(out, "robot {} {}{link}", k + 1, pty.path().display());
        }
        for (k, l) in listeners.iter().enumerate() {
            let _ = writeln!(out, "tcp {} {}", k + 1, addr(l));
        }
    }
    let _ = out.flush();
}
