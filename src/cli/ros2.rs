//! `khepera ros2` (the robot as a ROS 2 node) and the `--ros2` flags of `khepera slam`.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use anyhow::{bail, Context as _};
use khepera::ros2::body::RangeModel;
use khepera::ros2::driver::{self, DriverConfig};
use khepera::ros2::slam::SlamPublisher;
use khepera::ros2::topics::RobotTopics;
use khepera::ros2::Ros2Node;
use khepera::slam::controller::StepView;
use khepera::slam::world::World;

use super::common::Connection;
use super::slam::interrupt_flag;

/// `khepera ros2`: publishes odom, tf, tf_static, joint_states, ps0..ps7, scan, ls0..ls7,
/// proximity/raw, ambient/raw and /diagnostics; obeys cmd_vel (0.5 s watchdog). The DDS domain
/// is `ROS_DOMAIN_ID`'s. Stops the wheels (D,0,0) on exit, Ctrl-C and SIGTERM.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The link to the robot.
    #[command(flatten)]
    pub connection: Connection,
    /// The node's namespace: topics become /NS/odom, /NS/cmd_vel, ... (a fleet: k1, k2, ...).
    #[arg(long, default_value = "")]
    pub namespace: String,
    /// Read cycles per second (odom each cycle; IR and light interleaved when the link is slow).
    #[arg(long, default_value_t = 20.0)]
    pub rate: f64,
    /// Record every published message into this MCAP file (CDR, ros2msg schemas).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
    /// Stop the wheels when no cmd_vel came for this long, ms.
    #[arg(long, default_value_t = 500)]
    pub watchdog_ms: u64,
    /// Proximity reading with nothing in range (the emulator's residual; a robot's is below 100).
    #[arg(long, default_value_t = 30.0)]
    pub ir_residual: f64,
    /// Proximity readings at or below this mean nothing seen (range = max_range).
    #[arg(long, default_value_t = 100.0)]
    pub ir_threshold: f64,
    /// Stop after this many seconds (default: until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
}

/// Longest `--duration`, seconds (a year).
pub const MAX_DURATION_S: f64 = 365.0 * 86_400.0;

/// Stops `flag` after `seconds`, on a small thread.
fn stop_after(flag: &Arc<AtomicBool>, seconds: Option<f64>) {
    if let Some(s) = seconds {
        let f = flag.clone();
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_secs_f64(s));
            f.store(true, Ordering::SeqCst);
        });
    }
}

/// Runs `khepera ros2`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.rate > 0.0 && args.rate <= 200.0) {
        bail!("--rate {} is not in (0, 200] Hz", args.rate);
    }
    if let Some(d) = args
        .duration
        .filter(|d| !(*d > 0.0 && *d <= MAX_DURATION_S))
    {
        bail!("--duration {d:?} is not in (0, {MAX_DURATION_S}] seconds");
    }
    if !(1..=60_000).contains(&args.watchdog_ms) {
        bail!("--watchdog-ms {} is not in 1..=60000", args.watchdog_ms);
    }
    if !(0.0..1023.0).contains(&args.ir_residual) {
        bail!("--ir-residual {} is not in [0, 1023)", args.ir_residual);
    }
    if !(args.ir_threshold >= args.ir_residual && args.ir_threshold < 1023.0) {
        bail!(
            "--ir-threshold {} is not in [--ir-residual {}, 1023)",
            args.ir_threshold,
            args.ir_residual
        );
    }
    let stop = interrupt_flag();
    stop_after(&stop, args.duration);
    let mut node = Ros2Node::new("khepera", &args.namespace, args.record.as_deref())?;
    let topics = RobotTopics::create(&mut node)?;
    let mut client = args.connection.connect()?;
    let cfg = DriverConfig {
        rate_hz: args.rate,
        baud: args.connection.baud,
        watchdog: Duration::from_millis(args.watchdog_ms),
        range: RangeModel {
            residual: args.ir_residual,
            threshold: args.ir_threshold,
        },
        hardware_id: args.connection.port.clone(),
        ..DriverConfig::default()
    };
    eprintln!(
        "khepera ros2: node {}/khepera on domain {}, {} at {} baud, {} Hz",
        node.namespace().trim_end_matches('/'),
        khepera::ros2::domain_from_env()?,
        args.connection.port,
        args.connection.baud,
        args.rate
    );
    let (stats, result) = driver::run(&mut client, &topics, &cfg, &stop);
    eprintln!("khepera ros2: {}", stats.summary());
    drop(topics);
    let recorded = node.finish()?;
    if let Some(path) = &args.record {
        eprintln!(
            "khepera ros2: recorded {recorded} messages into {}",
            path.display()
        );
    }
    result.context("khepera ros2 stopped")
}

/// The `--ros2` flags of `khepera slam`.
#[derive(Debug, Clone, clap::Args)]
pub struct SlamRos2 {
    /// Publish the run on ROS 2: map → odom → base_link on tf, slam/pose, slam/particles,
    /// slam/landmarks, and the --world's obstacles on slam/obstacles.
    #[arg(long)]
    pub ros2: bool,
    /// The node's namespace (with --ros2).
    #[arg(long = "ros2-namespace", default_value = "")]
    pub namespace: String,
    /// Record the published run into this MCAP file (implies --ros2).
    #[arg(long, value_name = "FILE.mcap")]
    pub record: Option<PathBuf>,
}

/// A live SLAM run on ROS 2.
pub struct LiveSlam {
    node: Ros2Node,
    publisher: SlamPublisher,
    failed: Option<anyhow::Error>,
}

impl SlamRos2 {
    /// The node and its publishers (`None` without --ros2 or --record), with `map` when `grid`;
    /// the world's obstacles are published at once (latched).
    pub fn start(&self, world: Option<&str>, grid: bool) -> anyhow::Result<Option<LiveSlam>> {
        if !self.ros2 && self.record.is_none() {
            return Ok(None);
        }
        let mut node = Ros2Node::new("khepera_slam", &self.namespace, self.record.as_deref())?;
        let publisher = SlamPublisher::create(&mut node, grid)?;
        if let Some(w) = world {
            let world = World::load(w)?;
            publisher.publish_world(&world)?;
        }
        Ok(Some(LiveSlam {
            node,
            publisher,
            failed: None,
        }))
    }
}

impl LiveSlam {
    /// Publishes one step; the first failure is kept for [`LiveSlam::finish`] (the run goes on).
    pub fn step(&mut self, view: &StepView<'_>) {
        if self.failed.is_none() {
            if let Err(e) = self.publisher.publish_step(view) {
                eprintln!("khepera slam: ROS 2 publishing stopped: {e}");
                self.failed = Some(e.into());
            }
        }
    }

    /// Closes the recording; the first publishing failure, if any.
    pub fn finish(self) -> anyhow::Result<()> {
        drop(self.publisher);
        let n = self.node.finish()?;
        if n > 0 {
            eprintln!("khepera slam: recorded {n} messages");
        }
        match self.failed {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
