//! `khepera`: the command-line tool. Each subcommand lives in its own module under `src/cli/`.

mod cli;

use clap::Parser;

fn main() {
    let args = cli::Cli::parse();
    cli::init_logging(args.verbose, args.quiet);
    if let Err(err) = cli::run(args.command) {
        eprintln!("khepera: error: {err:#}");
        std::process::exit(1);
    }
}
