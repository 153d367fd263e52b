//! `khepera send`: send commands, print each reply.

use khepera::client::ErrorKind;

use super::common::Connection;

/// Send commands and print each reply, e.g. `khepera send --port /dev/ttyUSB0 'D,10,10' H`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The connection.
    #[command(flatten)]
    pub connection: Connection,
    /// Command lines, without terminator (`H`, `D,10,10`, `help`, anything).
    #[arg(required = true)]
    pub commands: Vec<String>,
}

/// Sends each command in turn; prints each reply line (`(no reply)` when a raw line got none)
/// and each error on stderr; fails if any command failed. A protocol-level error (a bad or
/// missing reply, `z,…`) lets the next command go; a link-level one (the link is gone, the robot
/// stalled) ends the run there.
pub fn run(args: Args) -> anyhow::Result<()> {
    let mut client = args.connection.connect()?;
    let mut failures = 0;
    for (n, command) in args.commands.iter().enumerate() {
        match client.request_line(command) {
            Ok(lines) if lines.is_empty() => println!("(no reply)"),
            Ok(lines) => lines.iter().for_each(|l| println!("{l}")),
            Err(e) if matches!(e.kind(), ErrorKind::Io | ErrorKind::Stalled) => {
                anyhow::bail!(
                    "{e}\nstopped after {n} of {} command(s): the link failed",
                    args.commands.len()
                );
            }
            Err(e) => {
                eprintln!("khepera: {e}");
                failures += 1;
            }
        }
    }
    if failures > 0 {
        anyhow::bail!("{failures} of {} command(s) failed", args.commands.len());
    }
    Ok(())
}
