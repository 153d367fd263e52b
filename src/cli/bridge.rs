//! `khepera bridge`: share one serial robot with several TCP clients.

use std::net::SocketAddr;
use std::time::Duration;

use khepera::client::bridge::{self, BridgeConfig, BridgeHandle};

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
    /// Most TCP clients served at once; one more gets `refused: too many clients (N)`.
    #[arg(long, value_name = "N", default_value_t = bridge::MAX_CLIENTS)]
    pub max_clients: usize,
    /// Disconnect a client that sends nothing for this long, seconds (it gets `refused: idle …`;
    /// 0: never).
    #[arg(long, value_name = "SECONDS", default_value_t = bridge::IDLE_TIMEOUT.as_secs())]
    pub idle_timeout: u64,
    /// While the robot moves, stop it (D,0,0) when no client has sent a line for this long,
    /// seconds (0: never).
    #[arg(long, value_name = "SECONDS", default_value_t = bridge::WATCHDOG.as_secs())]
    pub watchdog: u64,
    /// Leave the robot moving when the last client disconnects (default: stop it with D,0,0).
    #[arg(long)]
    pub keep_moving: bool,
}

impl Args {
    /// The bridge configuration these flags describe, checked.
    pub fn config(&self) -> anyhow::Result<BridgeConfig> {
        if !(1..=1024).contains(&self.max_clients) {
            anyhow::bail!("--max-clients {} is not in 1..=1024", self.max_clients);
        }
        if self.idle_timeout > 86_400 {
            anyhow::bail!(
                "--idle-timeout {} is not in 0..=86400 seconds",
                self.idle_timeout
            );
        }
        if self.watchdog > 86_400 {
            anyhow::bail!("--watchdog {} is not in 0..=86400 seconds", self.watchdog);
        }
        Ok(BridgeConfig {
            max_clients: self.max_clients,
            idle_timeout: (self.idle_timeout > 0).then(|| Duration::from_secs(self.idle_timeout)),
            stop_when_alone: !self.keep_moving,
            watchdog: (self.watchdog > 0).then(|| Duration::from_secs(self.watchdog)),
        })
    }
}

/// Stops the bridge on SIGINT or SIGTERM (it then sends D,0,0 and exits).
fn stop_on_signals(handle: BridgeHandle) {
    std::thread::spawn(move || {
        let Ok(rt) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        rt.block_on(async {
            use tokio::signal::unix::{signal, SignalKind};
            let Ok(mut term) = signal(SignalKind::terminate()) else {
                return;
            };
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
        });
        eprintln!("khepera bridge: stopping the robot and exiting");
        handle.stop();
    });
}

/// Runs the bridge until the serial link fails, SIGINT or SIGTERM; the robot is stopped on exit.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !args.listen.ip().is_loopback() && !args.allow_remote {
        anyhow::bail!(
            "{} is not a loopback address: anyone who can reach it could drive the robot; \
             pass --allow-remote if that is what you want",
            args.listen
        );
    }
    let config = args.config()?;
    let mut client = args.connection.connect()?;
    let (listener, handle) = bridge::bind(args.listen)?;
    stop_on_signals(handle.clone());
    println!("bridge listening on {}", handle.addr);
    bridge::serve(&mut client, listener, &handle, &config)?;
    Ok(())
}
