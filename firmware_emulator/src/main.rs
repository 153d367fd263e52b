//! khepera-emu: a Khepera II on a pty (see the crate documentation and `khepera-emu --help`).
//!
//! Exit status: 0 on a clean stop (SIGINT, SIGTERM, SIGHUP), 2 for a bad world file or bad
//! arguments, 1 for any other error.

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = cli::Cli::parse();
    let level = match args.run.verbose {
        0 => log::LevelFilter::Warn,
        1 => log::LevelFilter::Info,
        2 => log::LevelFilter::Debug,
        _ => log::LevelFilter::Trace,
    };
    env_logger::Builder::new()
        .filter_level(level)
        .format_timestamp_millis()
        .init();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("khepera-emu: error: {e}");
            ExitCode::from(e.exit_status())
        }
    }
}
