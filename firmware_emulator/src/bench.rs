//! Measurements behind `khepera-emu bench` and the criterion benches: command round trips over
//! a real pty (pacing off) and IR sensor evaluation rates, each with a baseline in the same run.

use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::os::fd::AsFd;
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::{Duration, Instant};

use khepera_protocol::LineDecoder;
use nix::poll::{poll, PollFd, PollFlags, PollTimeout};
use nix::sys::termios::{cfmakeraw, tcgetattr, tcsetattr, SetArg};
use serde::Serialize;

use crate::clock::ClockMode;
use crate::error::{EmuError, Result};
use crate::firmware::{Firmware, FirmwareConfig};
use crate::pose::Pose;
use crate::sensors::Sensors;
use crate::session::{Session, SessionConfig};
use crate::shell::{self, Pty, ServeOptions};
use crate::world::World;

/// How long one reply may take before the measurement gives up.
pub const REPLY_TIMEOUT: Duration = Duration::from_secs(5);

/// Latency figures of one command.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LatencyStats {
    /// The command measured.
    pub command: String,
    /// Round trips measured.
    pub count: usize,
    /// Median round trip, µs.
    pub p50_us: f64,
    /// 99th percentile, µs.
    pub p99_us: f64,
    /// Mean, µs.
    pub mean_us: f64,
    /// Sequential commands per second (1 / mean).
    pub per_second: f64,
}

impl LatencyStats {
    /// Figures from measured durations.
    pub fn from_samples(command: &str, samples: &mut [Duration]) -> LatencyStats {
        samples.sort();
        let us = |d: Duration| d.as_secs_f64() * 1e6;
        let n = samples.len().max(1);
        let pick = |q: f64| {
            samples
                .get(((n as f64 - 1.0) * q).round() as usize)
                .map_or(0.0, |d| us(*d))
        };
        let mean = samples.iter().map(|d| us(*d)).sum::<f64>() / n as f64;
        LatencyStats {
            command: command.to_string(),
            count: samples.len(),
            p50_us: pick(0.5),
            p99_us: pick(0.99),
            mean_us: mean,
            per_second: if mean > 0.0 { 1e6 / mean } else { 0.0 },
        }
    }
}

/// A raw client on a pty slave, for measurements.
#[derive(Debug)]
pub struct PtyClient {
    file: File,
    decoder: LineDecoder,
}

impl PtyClient {
    /// Opens `path` raw and non-blocking.
    pub fn open(path: &Path) -> Result<PtyClient> {
        let file = OpenOptions::new()
            .read(true)
            .write(true)
            .custom_flags(nix::libc::O_NOCTTY | nix::libc::O_NONBLOCK)
            .open(path)
            .map_err(|e| EmuError::io(format!("opening {}", path.display()), e))?;
        let mut t = tcgetattr(&file).map_err(|e| EmuError::sys("tcgetattr", e))?;
        cfmakeraw(&mut t);
        tcsetattr(&file, SetArg::TCSANOW, &t).map_err(|e| EmuError::sys("tcsetattr", e))?;
        Ok(PtyClient {
            file,
            decoder: LineDecoder::default(),
        })
    }

    /// Sends `line` + LF and waits for one reply line.
    pub fn ask(&mut self, line: &str) -> Result<String> {
        let bytes = format!("{line}\n");
        (&self.file)
            .write_all(bytes.as_bytes())
            .map_err(|e| EmuError::io("writing the pty", e))?;
        self.next_line()
    }

    /// The next reply line, waiting at most [`REPLY_TIMEOUT`].
    pub fn next_line(&mut self) -> Result<String> {
        let deadline = Instant::now() + REPLY_TIMEOUT;
        let mut buf = [0u8; 1024];
        loop {
            if let Some(l) = self.decoder.next_line() {
                return Ok(l.unwrap_or_default());
            }
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(EmuError::io(
                    "waiting for a reply",
                    std::io::ErrorKind::TimedOut.into(),
                ));
            }
            let mut fds = [PollFd::new(self.file.as_fd(), PollFlags::POLLIN)];
            let ms = left.as_millis().min(1000) as u16;
            if poll(&mut fds, PollTimeout::from(ms)).unwrap_or(0) > 0 {
                match (&self.file).read(&mut buf) {
                    Ok(n) => self.decoder.push(&buf[..n]),
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
                    Err(e) => return Err(EmuError::io("reading the pty", e)),
                }
            }
        }
    }

    /// Sends `B` once and reads lines until its `b,` reply (drops the banner).
    pub fn sync(&mut self) -> Result<()> {
        let mut line = self.ask("B")?;
        for _ in 0..20 {
            if line.starts_with("b,") {
                return Ok(());
            }
            line = self.next_line()?;
        }
        Err(EmuError::io(
            "syncing",
            std::io::ErrorKind::InvalidData.into(),
        ))
    }
}

/// A fresh link-clock, unpaced emulator of `world` served on a pty in a background thread:
/// the pty's path and the server (stopped by [`shell::request_stop`]).
pub fn serve_in_background(
    world: World,
) -> Result<(std::path::PathBuf, std::thread::JoinHandle<Result<()>>)> {
    let fw = Firmware::new(world, FirmwareConfig::default(), 1);
    let config = SessionConfig {
        clock: ClockMode::Link,
        ..SessionConfig::default()
    };
    let mut session = Session::new(fw, &config);
    let pty = Pty::open(config.baud)?;
    let path = pty.path().to_path_buf();
    let options = ServeOptions {
        pacing: false,
        ..ServeOptions::default()
    };
    let server = std::thread::spawn(move || shell::serve_session(&mut session, pty, None, options));
    Ok((path, server))
}

/// Serves a fresh link-clock, unpaced emulator of `world` on a pty in a background thread and
/// measures `count` sequential round trips of each command. Stops the server afterwards (the
/// process-wide stop flag is set: call this last in a process).
pub fn pty_round_trips(world: World, commands: &[&str], count: usize) -> Result<Vec<LatencyStats>> {
    let (path, server) = serve_in_background(world)?;
    let result = (|| {
        let mut client = PtyClient::open(&path)?;
        client.sync()?;
        let mut all = Vec::new();
        for command in commands {
            for _ in 0..count.min(50) {
                client.ask(command)?;
            }
            let mut samples = Vec::with_capacity(count);
            for _ in 0..count {
                let t = Instant::now();
                client.ask(command)?;
                samples.push(t.elapsed());
            }
            all.push(LatencyStats::from_samples(command, &mut samples));
        }
        Ok(all)
    })();
    shell::request_stop();
    let _ = server.join();
    result
}

/// IR proximity evaluations (one sensor, noise-free) per second with `rays` rays per sensor,
/// for a robot in `world` at `pose`, over about `budget` of time.
pub fn ir_evaluations_per_second(world: &World, pose: Pose, rays: usize, budget: Duration) -> f64 {
    let mut sensors = Sensors::default();
    sensors.proximity.rays = rays;
    let start = Instant::now();
    let mut n = 0u64;
    let mut sink = 0.0;
    while start.elapsed() < budget {
        for _ in 0..100 {
            sink += sensors.proximity_expected(world, pose)[2];
            n += 8;
        }
    }
    std::hint::black_box(sink);
    n as f64 / start.elapsed().as_secs_f64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles() {
        let mut s: Vec<Duration> = (1..=100).map(Duration::from_micros).collect();
        let st = LatencyStats::from_samples("B", &mut s);
        assert_eq!(
            (st.count, st.p50_us.round(), st.p99_us.round()),
            (100, 51.0, 99.0)
        );
        assert!((st.mean_us - 50.5).abs() < 1e-9);
    }
}
