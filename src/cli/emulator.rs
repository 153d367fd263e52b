//! The emulated robot of `khepera demo` and `khepera slam-compare`: the `khepera-emulator`
//! library serving its firmware on a pty from a thread of this process (link clock, no pacing,
//! ground truth), so that the demo needs no second binary and no second build.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use anyhow::{anyhow, bail, Context as _};
use khepera_emulator::clock::ClockMode;
use khepera_emulator::session::{Session, SessionConfig};
use khepera_emulator::shell::{self, Pty, ServeOptions};
use khepera_emulator::truth::TruthWriter;
use khepera_emulator::{Firmware, FirmwareConfig, World};

/// Noisy readings averaged per cell of a calibration table (`khepera-emu calibrate`'s default).
const CALIBRATION_SAMPLES: usize = 50;

/// The emulated robot's per-wheel odometry gain error `L,R`: each wheel really travels (1 + e)
/// times what its encoder counts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OdometryError(pub [f64; 2]);

impl std::str::FromStr for OdometryError {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let parts: Vec<&str> = text.split(',').collect();
        let values: Vec<f64> = parts.iter().filter_map(|p| p.trim().parse().ok()).collect();
        match values.as_slice() {
            [l, r] if parts.len() == 2 && l.abs() < 0.5 && r.abs() < 0.5 => {
                Ok(OdometryError([*l, *r]))
            }
            _ => Err(format!(
                "{text:?}: expected two numbers L,R in (-0.5, 0.5), e.g. 0.01,-0.01"
            )),
        }
    }
}

impl std::fmt::Display for OdometryError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.0[0], self.0[1])
    }
}

/// A Khepera II emulated on a pty by a thread of this process; stopped when dropped.
pub struct Emulator {
    pty: PathBuf,
    running: Arc<AtomicBool>,
    thread: Option<JoinHandle<khepera_emulator::Result<()>>>,
}

impl Emulator {
    /// Loads `world` (a name or a file; its error is the emulator's own), opens a pty and serves
    /// the firmware on it with the link clock and no pacing, writing the ground truth to `truth`
    /// (and the obstacles beside it).
    pub fn start(
        world: &str,
        truth: &Path,
        seed: u64,
        odometry_error: OdometryError,
    ) -> anyhow::Result<Emulator> {
        let world = World::load(world)?;
        let truth = TruthWriter::create(truth, &world)?;
        let mut config = FirmwareConfig::khepera_ii();
        config.robot.gain_error = odometry_error.0;
        let session_config = SessionConfig {
            clock: ClockMode::Link,
            fault_seed: seed ^ 0x9e37_79b9_7f4a_7c15,
            ..SessionConfig::default()
        };
        let mut session =
            Session::new(Firmware::new(world, config, seed), &session_config).with_truth(truth);
        let pty = Pty::open(session_config.baud)?;
        let path = pty.path().to_path_buf();
        let running = Arc::new(AtomicBool::new(true));
        let flag = running.clone();
        let thread = std::thread::Builder::new()
            .name("khepera-emulator".into())
            .spawn(move || {
                let options = ServeOptions {
                    pacing: false,
                    ..ServeOptions::default()
                };
                let links = vec![shell::Link { pty, tcp: None }];
                shell::serve_while(&mut session, links, options, || flag.load(Ordering::SeqCst))
            })
            .context("starting the emulator's thread")?;
        Ok(Emulator {
            pty: path,
            running,
            thread: Some(thread),
        })
    }

    /// The pty slave a client opens, as it would open a real robot's serial port.
    pub fn pty(&self) -> &Path {
        &self.pty
    }

    /// Stops the serve loop (within its 100 ms poll period) and waits for it, which also closes
    /// the truth file. An error of the loop (the pty failed) is returned.
    pub fn stop(&mut self) -> anyhow::Result<()> {
        self.running.store(false, Ordering::SeqCst);
        match self.thread.take().map(JoinHandle::join) {
            None | Some(Ok(Ok(()))) => Ok(()),
            Some(Ok(Err(e))) => Err(anyhow!("the emulator stopped with an error: {e}")),
            Some(Err(_)) => bail!("the emulator's thread panicked"),
        }
    }
}

impl Drop for Emulator {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

/// Writes the Khepera II's calibration table (the report's look-up grid, as
/// `khepera-emu calibrate --seed SEED` would) to `out`.
pub fn calibrate(out: &Path, seed: u64) -> anyhow::Result<()> {
    let sensors = FirmwareConfig::khepera_ii().sensors;
    let table = khepera_emulator::calibrate::lookup_table(&sensors, CALIBRATION_SAMPLES, seed)?;
    let json = serde_json::to_string_pretty(&table)?;
    std::fs::write(out, json + "\n").with_context(|| format!("writing {}", out.display()))
}
