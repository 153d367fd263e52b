//! `khepera conformance`: the conformance suite against any port, emulator or real robot.

use khepera::client::conformance::{self, Options};

use super::common::Connection;

/// Run the protocol vectors and the behaviour checks; one line per check; exit 0 only if all
/// pass. `--safe` skips what moves the robot (and restarts, baud changes, extension bus).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The connection.
    #[command(flatten)]
    pub connection: Connection,
    /// Skip checks that move the robot, restart it, change its baud rate or touch the bus.
    #[arg(long)]
    pub safe: bool,
    /// One JSON object per line instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs the suite and prints each result as it comes.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut client = args.connection.connect()?;
    let options = Options {
        safe: args.safe,
        attempts: args.connection.retries.saturating_add(1),
        ..Options::default()
    };
    let json = args.json;
    let results = conformance::run(&mut client, &options, |r| {
        if json {
            println!("{}", r.json());
        } else {
            println!("{}", r.line());
        }
    });
    let failed = results.iter().filter(|r| !r.passed).count();
    if !json {
        println!(
            "{} checks, {} passed, {failed} failed",
            results.len(),
            results.len() - failed
        );
    }
    if failed > 0 {
        anyhow::bail!("{failed} conformance check(s) failed");
    }
    Ok(())
}
