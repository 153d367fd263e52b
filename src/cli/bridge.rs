//! `khepera bridge`: share one serial robot with several TCP clients.

use std::net::SocketAddr;

use khepera::client::bridge;

use super::common::Connection;

/// Share one serial robot with several TCP clients: each sends protocol lines and gets its own
/// replies; requests are serialized onto the serial line. Listens on loopback unless
/// `--allow-remote` (the protocol has no authentication). Clients connect with
/// `khepera send --port tcp:127.0.0.1:4000 H`, or any program speaking the protocol over TCP.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The connection to the robot.
    #[command(flatten)]
    pub connection: Connection,
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1:4000")]
    pub listen: SocketAddr,
    /// Allow a non-loopback listen address.
    #[arg(long)]
    pub allow_remote: bool,
}

/// Runs the bridge until the serial link fails (or the process is stopped).
pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.listen.ip().is_loopback() && !args.allow_remote {
        anyhow::bail!(
            "{} is not a loopback address: anyone who can reach it could drive the robot; \
             pass --allow-remote if that is what you want",
            args.listen
        );
    }
    let mut client = args.connection.connect()?;
    let (listener, handle) = bridge::bind(args.listen)?;
    println!("bridge listening on {}", handle.addr);
    bridge::serve(&mut client, listener, &handle)?;
    Ok(())
}
