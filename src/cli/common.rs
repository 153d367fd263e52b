//! The connection flags every robot-facing subcommand shares, and the line handler of `send`,
//! `console` and `bridge`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context as _;
use clap::ValueEnum;
use khepera::client::{
    Client, ClientConfig, LoggingTransport, ReplayTransport, SerialTransport, TcpLink, Transport,
};
use khepera::protocol::{ControlMode, Eol, Response, RobotUnits, WheelStatus};

/// A transport of any kind, chosen at run time.
pub type AnyTransport = Box<dyn Transport + Send>;

/// The command terminator flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum EolArg {
    /// `\n` (the default, what most clients send).
    Lf,
    /// `\r` (what RoadNarrows sends).
    Cr,
}

/// The shared connection flags.
#[derive(Debug, Clone, clap::Args)]
pub struct Connection {
    /// Serial port (`/dev/ttyUSB0`, the emulator's pty or `--link`), `tcp:HOST:PORT` for a bridge
    /// or the emulator's TCP listener, or `replay:FILE` to replay a session log.
    #[arg(short, long, env = "KHEPERA_PORT")]
    pub port: String,
    /// Baud rate: 9600 (mode 1), 19200 (2), 38400 (3), 57600 (8) or 115200 (9).
    #[arg(short, long, default_value_t = 9600)]
    pub baud: u32,
    /// Fixed part of each command's timeout, in ms (the wire time at the baud rate is added).
    #[arg(long, default_value_t = 150)]
    pub timeout_ms: u64,
    /// Extra attempts for idempotent commands after a missing or bad reply.
    #[arg(long, default_value_t = 3)]
    pub retries: u32,
    /// Command terminator.
    #[arg(long, value_enum, default_value_t = EolArg::Lf)]
    pub eol: EolArg,
    /// Record every byte both ways, timestamped, to this session log.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Reopen the port after an I/O error (unplugged cable) and carry on.
    #[arg(long)]
    pub reconnect: bool,
}

/// Largest `--timeout-ms`.
pub const MAX_TIMEOUT_MS: u64 = 60_000;
/// Largest `--retries`.
pub const MAX_RETRIES: u32 = 100;

impl Connection {
    /// Checks the numeric flags (the baud rate of a serial port is checked when it is opened).
    pub fn check(&self) -> anyhow::Result<()> {
        if !khepera::protocol::command::BAUD_RATES.contains(&self.baud) {
            anyhow::bail!(
                "--baud {} is not a Khepera serial-protocol rate: use 9600, 19200, 38400, 57600 or 115200",
                self.baud
            );
        }
        if !(1..=MAX_TIMEOUT_MS).contains(&self.timeout_ms) {
            anyhow::bail!(
                "--timeout-ms {} is not in 1..={MAX_TIMEOUT_MS}",
                self.timeout_ms
            );
        }
        if self.retries > MAX_RETRIES {
            anyhow::bail!("--retries {} is not in 0..={MAX_RETRIES}", self.retries);
        }
        Ok(())
    }

    /// The client configuration these flags describe.
    pub fn config(&self) -> ClientConfig {
        ClientConfig {
            retries: self.retries,
            eol: match self.eol {
                EolArg::Lf => Eol::Lf,
                EolArg::Cr => Eol::Cr,
            },
            baud: self.baud,
            base_timeout: Duration::from_millis(self.timeout_ms),
            reconnect: self.reconnect,
            ..ClientConfig::default()
        }
    }

    fn transport(&self) -> anyhow::Result<AnyTransport> {
        if let Some(addr) = self.port.strip_prefix("tcp:") {
            let link = TcpLink::connect(addr).with_context(|| format!("connecting to {addr}"))?;
            return Ok(Box::new(link));
        }
        if let Some(file) = self.port.strip_prefix("replay:") {
            let replay = ReplayTransport::open(file)
                .with_context(|| format!("reading the session log {file}"))?;
            return Ok(Box::new(replay));
        }
        Ok(Box::new(SerialTransport::open(&self.port, self.baud)?))
    }

    /// Opens the link (and the session log, if asked) and flushes stale input.
    pub fn connect(&self) -> anyhow::Result<Client<AnyTransport>> {
        self.check()?;
        let mut transport = self.transport()?;
        if let Some(path) = &self.log {
            let logged = LoggingTransport::create(transport, path)
                .with_context(|| format!("creating the session log {}", path.display()))?;
            transport = Box::new(logged);
        }
        Client::new(transport, self.config()).with_context(|| format!("opening {}", self.port))
    }
}

/// One wheel's K status in words.
pub fn wheel(w: &WheelStatus) -> String {
    let mode = match w.mode {
        ControlMode::Speed => "speed",
        ControlMode::Position => "position",
        ControlMode::Pwm => "pwm",
    };
    let target = if w.on_target { "on target" } else { "moving" };
    format!("{target}, {mode} mode, error {}", w.error)
}

/// What a reply line means, in words and SI units (for the console), if it says more than "ok".
pub fn explain(line: &str) -> Option<String> {
    let units = RobotUnits::KHEPERA_II;
    Some(match Response::parse(line).ok()? {
        Response::Position { left, right } => format!(
            "counters: left {:.1} mm, right {:.1} mm",
            units.pulses_to_mm(f64::from(left)),
            units.pulses_to_mm(f64::from(right))
        ),
        Response::Speed { left, right } => format!(
            "speeds: left {:.0} mm/s, right {:.0} mm/s",
            units.speed_to_mm_s(f64::from(left)),
            units.speed_to_mm_s(f64::from(right))
        ),
        Response::MotionStatus { left, right } => {
            format!("left {} | right {}", wheel(&left), wheel(&right))
        }
        Response::Proximity(_) => {
            "proximity 0..1023 (0 = nothing), sensors left 90° clockwise to back left".into()
        }
        Response::Ambient(_) => "ambient light, high = dark (≈500 in darkness)".into(),
        Response::Version { bios, protocol } => format!("BIOS {bios}, protocol {protocol}"),
        _ => return None,
    })
}
