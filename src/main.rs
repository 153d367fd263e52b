//! `khepera`: the command-line tool. Each subcommand lives in its own module under `src/cli/`.

mod cli;

fn main() {
    let args = cli::Cli::parse_args();
    cli::init_logging(args.verbose, args.quiet);
    if let Err(err) = cli::run(args.command) {
        eprintln!("khepera: error: {err:#}");
        std::process::exit(1);
    }
}
