//! The `khepera` subcommands, one module each. Every module has an `Args` struct and a
//! `run(args) -> anyhow::Result<()>`; errors are printed once, in `main`.

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

mod bench;
mod bridge;
mod calibrate;
mod common;
#[cfg(feature = "emulator")]
mod compare;
mod conformance;
mod console;
mod dataset;
mod dataset_csv;
#[cfg(feature = "emulator")]
mod demo;
#[cfg(feature = "emulator")]
mod emulator;
mod filter;
mod monitor;
mod ports;
#[cfg(feature = "ros2")]
mod ros2;
mod score;
mod send;
mod slam;
mod synthetic;

/// Drive, emulate and map with a Khepera II robot.
#[derive(Debug, Parser)]
#[command(name = "khepera", version, about)]
pub struct Cli {
    /// More log output (-v info, -vv debug, -vvv trace).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    pub verbose: u8,
    /// Only errors.
    #[arg(short, long, global = true)]
    pub quiet: bool,
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// List serial ports (ptys such as the emulator's are not listed).
    Ports(ports::Args),
    /// Send command lines to the robot and print each reply.
    Send(send::Args),
    /// Interactive protocol console with history.
    Console(console::Args),
    /// Live view of encoders, speeds, proximity, ambient light and motion status.
    Monitor(monitor::Args),
    /// Run the conformance suite against a port (emulator or real robot).
    Conformance(conformance::Args),
    /// Share one serial robot with several TCP clients.
    Bridge(bridge::Args),
    /// FastSLAM on the report's synthetic data (report §5.1).
    Synthetic(synthetic::Args),
    /// FastSLAM on a public data set: victoria-park, bailey, python-robotics.
    #[command(subcommand_value_name = "DATASET")]
    Dataset(dataset::Args),
    /// The engine's speed on the peers' workloads (filter time, best of several runs).
    Bench(bench::Args),
    /// FastSLAM on the robot: drive a plan, map the arena (the report's system).
    Slam(slam::Args),
    /// Build the look-up table on a real robot, guided (place the obstacle, press Enter).
    Calibrate(calibrate::Args),
    /// Score a SLAM run against the emulator's ground truth.
    Score(score::Args),
    /// The demo: an emulated robot explores an arena of walls and obstacles, grid SLAM maps it;
    /// scores, plots and the map against dead reckoning (--report fig11: the report's experiment).
    #[cfg(feature = "emulator")]
    Demo(demo::Args),
    /// The report's comparisons: worlds × sensor models × resampling, scored, as a table.
    #[cfg(feature = "emulator")]
    SlamCompare(compare::Args),
    /// The robot as a ROS 2 node: odom, tf, joint_states, ps0..ps7, scan, ls0..ls7; cmd_vel.
    #[cfg(feature = "ros2")]
    Ros2(ros2::Args),
}

/// `-1` is a value, not an unknown flag, in every subcommand (clap's default would say
/// "unexpected argument '-1'" for `--x -1`).
fn allow_negative_numbers(command: clap::Command) -> clap::Command {
    command
        .allow_negative_numbers(true)
        .mut_subcommands(allow_negative_numbers)
}

impl Cli {
    /// Parses the process's arguments (exits with clap's message on an error).
    pub fn parse_args() -> Cli {
        let matches = allow_negative_numbers(Cli::command()).get_matches();
        Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit())
    }
}

/// Sets up `env_logger` from the verbosity flags (`RUST_LOG` still wins when set).
pub fn init_logging(verbose: u8, quiet: bool) {
    let level = if quiet {
        "error"
    } else {
        match verbose {
            0 => "warn",
            1 => "info",
            2 => "debug",
            _ => "trace",
        }
    };
    // ros2-client warns on every start that ROS_DISTRO is unset: not our users' concern.
    let filter = format!("{level},ros2_client::distributions=error");
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or(filter)).init();
}

/// Runs one subcommand.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Ports(args) => ports::run(args),
        Command::Send(args) => send::run(args),
        Command::Console(args) => console::run(args),
        Command::Monitor(args) => monitor::run(args),
        Command::Conformance(args) => conformance::run(args),
        Command::Bridge(args) => bridge::run(args),
        Command::Synthetic(args) => synthetic::run(args),
        Command::Dataset(args) => dataset::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Slam(args) => slam::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::Score(args) => score::run(args),
        #[cfg(feature = "emulator")]
        Command::Demo(args) => demo::run(args),
        #[cfg(feature = "emulator")]
        Command::SlamCompare(args) => compare::run(args),
        #[cfg(feature = "ros2")]
        Command::Ros2(args) => ros2::run(args),
    }
}
