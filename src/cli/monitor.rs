//! `khepera monitor`: a live, refreshing view of encoders, speeds, proximity, ambient light and
//! motion status.

use std::fmt::Write as _;
use std::io::{IsTerminal, Write as _};
use std::time::Duration;

use khepera::client::{ClientError, ErrorKind};
use khepera::protocol::{Command, Response, RobotUnits};

use super::common::{wheel, Connection};

/// Live view of H, E, N, O and K, refreshed every `--interval-ms` (pipelined: one round trip).
/// On a terminal the screen is redrawn; otherwise (or with `--plain`) one block is printed per
/// refresh, which is what scripts and tests read.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The connection.
    #[command(flatten)]
    pub connection: Connection,
    /// Stop after this many refreshes [default: until Ctrl-C].
    #[arg(long)]
    pub count: Option<u64>,
    /// Time between refreshes, ms.
    #[arg(long, default_value_t = 200)]
    pub interval_ms: u64,
    /// Never redraw the screen; print one block per refresh.
    #[arg(long)]
    pub plain: bool,
}

const QUERIES: [Command; 5] = [
    Command::ReadPosition,
    Command::ReadSpeed,
    Command::ReadProximity,
    Command::ReadAmbient,
    Command::ReadMotionStatus,
];

fn readings(values: &[u16; 8]) -> String {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| format!("{i}:{v:>4}"))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Renders one refresh.
fn render(results: &[Result<Response, ClientError>], refresh: u64) -> String {
    let units = RobotUnits::KHEPERA_II;
    let mut out = String::new();
    let _ = writeln!(out, "refresh {refresh}");
    for (query, result) in QUERIES.iter().zip(results) {
        let (name, text) = match result {
            Ok(Response::Position { left, right }) => (
                "position  H",
                format!(
                    "left {left} right {right} pulses ({:.1} mm, {:.1} mm)",
                    units.pulses_to_mm(f64::from(*left)),
                    units.pulses_to_mm(f64::from(*right))
                ),
            ),
            Ok(Response::Speed { left, right }) => (
                "speed     E",
                format!(
                    "left {left} right {right} ({:.0} mm/s, {:.0} mm/s)",
                    units.speed_to_mm_s(f64::from(*left)),
                    units.speed_to_mm_s(f64::from(*right))
                ),
            ),
            Ok(Response::Proximity(v)) => ("proximity N", readings(v)),
            Ok(Response::Ambient(v)) => ("ambient   O", readings(v)),
            Ok(Response::MotionStatus { left, right }) => (
                "status    K",
                format!("left {} | right {}", wheel(left), wheel(right)),
            ),
            Ok(other) => ("?", format!("{other:?}")),
            Err(e) => (
                match query {
                    Command::ReadPosition => "position  H",
                    Command::ReadSpeed => "speed     E",
                    Command::ReadProximity => "proximity N",
                    Command::ReadAmbient => "ambient   O",
                    _ => "status    K",
                },
                format!("error: {e}"),
            ),
        };
        let _ = writeln!(out, "{name}  {text}");
    }
    out
}

/// Runs the monitor; an I/O error (unplugged) ends it with that error.
pub fn run(args: Args) -> anyhow::Result<()> {
    if args.interval_ms > 60_000 {
        anyhow::bail!("--interval-ms {} is not in 0..=60000", args.interval_ms);
    }
    if args.count == Some(0) {
        anyhow::bail!("--count 0: give at least one refresh (or leave --count out)");
    }
    let mut client = args.connection.connect()?;
    let redraw = !args.plain && std::io::stdout().is_terminal();
    let mut refresh = 0u64;
    loop {
        refresh += 1;
        let results = client.pipeline(&QUERIES);
        let view = render(&results, refresh);
        let mut stdout = std::io::stdout().lock();
        if redraw {
            write!(stdout, "\x1b[2J\x1b[H{view}")?;
        } else {
            writeln!(stdout, "{view}")?;
        }
        stdout.flush()?;
        drop(stdout);
        if let Some(Err(e)) = results.into_iter().find(|r| {
            r.as_ref()
                .is_err_and(|e| matches!(e.kind(), ErrorKind::Io | ErrorKind::Stalled))
        }) {
            return Err(e.into());
        }
        if args.count.is_some_and(|n| refresh >= n) {
            return Ok(());
        }
        std::thread::sleep(Duration::from_millis(args.interval_ms));
    }
}
