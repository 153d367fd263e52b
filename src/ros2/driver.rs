//! The robot node's loop: read the robot on the [`Schedule`], publish, obey `cmd_vel` with a
//! watchdog, report link trouble on stderr and `/diagnostics`, stop the wheels on the way out.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::client::{Client, ClientError, ErrorKind, Transport};

use super::body::{DriveModel, RangeModel, SENSORS};
use super::error::Result;
use super::msg::{
    diagnostics, DiagnosticArray, DiagnosticStatus, Header, KeyValue, Time, UInt16MultiArray,
};
use super::odometry::Odometry;
use super::readings::{self, Frames};
use super::schedule::{Query, Schedule};
use super::topics::RobotTopics;

/// Settings of the robot node.
#[derive(Debug, Clone)]
pub struct DriverConfig {
    /// Cycles per second (H every cycle).
    pub rate_hz: f64,
    /// The link's baud rate (for the schedule).
    pub baud: u32,
    /// No `cmd_vel` for this long while moving → `D,0,0`.
    pub watchdog: Duration,
    /// Proximity → range.
    pub range: RangeModel,
    /// Twist → wheel speeds.
    pub drive: DriveModel,
    /// Frame names.
    pub frames: Frames,
    /// `hardware_id` in the diagnostics (the port).
    pub hardware_id: String,
    /// This many failed exchanges in a row end the node (the link is gone).
    pub max_consecutive_errors: u32,
}

impl Default for DriverConfig {
    fn default() -> DriverConfig {
        DriverConfig {
            rate_hz: 20.0,
            baud: 9600,
            watchdog: Duration::from_millis(500),
            range: RangeModel::default(),
            drive: DriveModel::default(),
            frames: Frames::default(),
            hardware_id: String::new(),
            max_consecutive_errors: 20,
        }
    }
}

/// What a run did, for the closing line and the docs' rate table.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriverStats {
    /// Seconds run.
    pub seconds: f64,
    /// `odom` messages published.
    pub odom: u64,
    /// Proximity sets published (`ps*`, `scan`, `proximity/raw`).
    pub proximity: u64,
    /// Ambient sets published (`ls*`, `ambient/raw`).
    pub ambient: u64,
    /// `cmd_vel` messages received.
    pub commands: u64,
    /// `D` commands sent for them.
    pub speed_commands: u64,
    /// Twists clamped to the firmware's range.
    pub clamped: u64,
    /// Watchdog stops.
    pub watchdog_stops: u64,
    /// Failed exchanges.
    pub errors: u64,
    /// The last failure.
    pub last_error: Option<String>,
    /// For each `D` sent for a `cmd_vel`: ms from the writer's source timestamp to the robot's
    /// acknowledgement (the first 10 000).
    pub command_latency_ms: Vec<f64>,
}

impl DriverStats {
    fn rate(&self, n: u64) -> f64 {
        if self.seconds > 0.0 {
            n as f64 / self.seconds
        } else {
            0.0
        }
    }

    /// Median and largest `cmd_vel` → `D` acknowledged latency, ms.
    pub fn command_latency(&self) -> Option<(f64, f64)> {
        let mut v = self.command_latency_ms.clone();
        v.sort_by(f64::total_cmp);
        Some((*v.get(v.len() / 2)?, *v.last()?))
    }

    /// The one-line summary: rates and counts.
    pub fn summary(&self) -> String {
        let latency = self
            .command_latency()
            .map_or(String::new(), |(median, max)| {
                format!("; cmd_vel → D acknowledged: median {median:.1} ms, max {max:.1} ms")
            });
        format!(
            "{:.1} s: odom {:.1} Hz, proximity {:.1} Hz, ambient {:.1} Hz; {} cmd_vel, {} D sent, {} clamped, {} watchdog stop(s), {} link error(s){latency}",
            self.seconds,
            self.rate(self.odom),
            self.rate(self.proximity),
            self.rate(self.ambient),
            self.commands,
            self.speed_commands,
            self.clamped,
            self.watchdog_stops,
            self.errors
        )
    }
}

/// The loop's state.
struct Driver<'a, T: Transport> {
    client: &'a mut Client<T>,
    topics: &'a RobotTopics,
    cfg: &'a DriverConfig,
    start: Instant,
    odometry: Odometry,
    counters: (i32, i32),
    wheels: (i32, i32),
    last_command: Option<Instant>,
    consecutive_errors: u32,
    stats: DriverStats,
    last_diagnostics: Instant,
}

/// Runs the node until `stop` is raised or the link fails for good; sends `D,0,0` on the way
/// out either way. Returns the stats, or the link error that ended it (after reporting it).
pub fn run<T: Transport>(
    client: &mut Client<T>,
    topics: &RobotTopics,
    cfg: &DriverConfig,
    stop: &AtomicBool,
) -> (DriverStats, Result<()>) {
    let units = cfg.drive.units;
    let mut d = Driver {
        client,
        topics,
        cfg,
        start: Instant::now(),
        odometry: Odometry::new(units),
        counters: (0, 0),
        wheels: (0, 0),
        last_command: None,
        consecutive_errors: 0,
        stats: DriverStats::default(),
        last_diagnostics: Instant::now(),
    };
    let result = d.publish_static().and_then(|()| d.run_loop(stop));
    let stopped = d.client.stop();
    if let Err(e) = &stopped {
        eprintln!("khepera ros2: D,0,0 on exit failed: {e}");
    }
    d.stats.seconds = d.start.elapsed().as_secs_f64();
    let result = result.and(stopped.map_err(Into::into));
    (d.stats, result)
}

impl<T: Transport> Driver<'_, T> {
    fn publish_static(&mut self) -> Result<()> {
        self.topics
            .tf_static
            .publish(readings::sensor_tfs(Time::now(), &self.cfg.frames))
    }

    fn run_loop(&mut self, stop: &AtomicBool) -> Result<()> {
        let mut schedule = Schedule::new(self.cfg.rate_hz, self.cfg.baud);
        let period = schedule.period();
        let mut tick = Instant::now();
        while !stop.load(Ordering::SeqCst) {
            for q in schedule.next_cycle() {
                self.commands()?;
                self.query(q)?;
            }
            if self.last_diagnostics.elapsed() >= Duration::from_secs(1) {
                self.diagnose(diagnostics::OK, "running")?;
            }
            tick += period;
            let now = Instant::now();
            if tick < now {
                tick = now;
            }
            // Sleep to the next tick in slices, answering cmd_vel in between.
            while Instant::now() < tick && !stop.load(Ordering::SeqCst) {
                self.commands()?;
                std::thread::sleep((tick - Instant::now()).min(Duration::from_millis(5)));
            }
        }
        Ok(())
    }

    /// Handles the link's answer to one exchange: counts, reports and decides whether to go on.
    fn check<V>(
        &mut self,
        what: &str,
        r: std::result::Result<V, ClientError>,
    ) -> Result<Option<V>> {
        match r {
            Ok(v) => {
                self.consecutive_errors = 0;
                Ok(Some(v))
            }
            Err(e) => {
                self.stats.errors += 1;
                self.consecutive_errors += 1;
                let text = format!("{what}: {e}");
                eprintln!("khepera ros2: link error: {text}");
                self.stats.last_error = Some(text.clone());
                self.diagnose(diagnostics::ERROR, &text)?;
                let fatal = matches!(e.kind(), ErrorKind::Io)
                    || self.consecutive_errors >= self.cfg.max_consecutive_errors;
                if fatal {
                    return Err(e.into());
                }
                Ok(None)
            }
        }
    }

    fn query(&mut self, q: Query) -> Result<()> {
        let now = Time::now();
        match q {
            Query::Odometry => {
                let r = self.client.read_position();
                if let Some(w) = self.check("H", r)? {
                    self.counters = (w.left, w.right);
                    self.odometry
                        .update(w.left, w.right, self.start.elapsed().as_secs_f64());
                    self.publish_odometry(now)?;
                }
            }
            Query::Proximity => {
                let r = self.client.read_proximity();
                if let Some(v) = self.check("N", r)? {
                    self.publish_proximity(&v, now)?;
                }
            }
            Query::Ambient => {
                let r = self.client.read_ambient();
                if let Some(v) = self.check("O", r)? {
                    self.publish_ambient(&v, now)?;
                }
            }
        }
        Ok(())
    }

    fn publish_odometry(&mut self, stamp: Time) -> Result<()> {
        let frames = &self.cfg.frames;
        let t = &self.topics;
        t.odom
            .publish(readings::odometry(&self.odometry, stamp, frames))?;
        t.tf.publish(readings::odom_tf(&self.odometry, stamp, frames))?;
        t.joints.publish(readings::joint_state(
            self.counters,
            &self.odometry,
            stamp,
            self.cfg.drive.units.mm_per_pulse,
        ))?;
        self.stats.odom += 1;
        Ok(())
    }

    fn publish_proximity(&mut self, v: &[u16; SENSORS], stamp: Time) -> Result<()> {
        let t = &self.topics;
        let model = &self.cfg.range;
        for (i, (p, reading)) in t.ranges.iter().zip(v).enumerate() {
            p.publish(readings::range(i, *reading, model, stamp))?;
        }
        let scan_time = (1.0 / self.cfg.rate_hz) as f32;
        t.scan
            .publish(readings::scan(v, model, stamp, &self.cfg.frames, scan_time))?;
        t.proximity_raw
            .publish(UInt16MultiArray::vector("proximity", v))?;
        self.stats.proximity += 1;
        Ok(())
    }

    fn publish_ambient(&mut self, v: &[u16; SENSORS], stamp: Time) -> Result<()> {
        let t = &self.topics;
        for (i, (p, raw)) in t.light.iter().zip(v).enumerate() {
            p.publish(readings::illuminance(i, *raw, stamp))?;
        }
        t.ambient_raw
            .publish(UInt16MultiArray::vector("ambient", v))?;
        self.stats.ambient += 1;
        Ok(())
    }

    /// Takes every waiting `cmd_vel`, sends the latest as `D` when it changes the wheels, and
    /// stops the robot when none came within the watchdog's time.
    fn commands(&mut self) -> Result<()> {
        let mut latest = None;
        while let Ok(Some((twist, info))) = self.topics.cmd_vel.take() {
            self.stats.commands += 1;
            latest = Some((twist, info.source_timestamp().map(|t| t.to_nanos())));
        }
        if let Some((twist, sent_ns)) = latest {
            self.last_command = Some(Instant::now());
            let w = self.cfg.drive.wheels(twist.linear.x, twist.angular.z);
            if w.clamped {
                self.stats.clamped += 1;
                log::warn!(
                    "cmd_vel linear.x {} m/s, angular.z {} rad/s is beyond the firmware's ±{} speed units: clamped to D,{},{}",
                    twist.linear.x,
                    twist.angular.z,
                    self.cfg.drive.max_speed,
                    w.left,
                    w.right
                );
            }
            if (w.left, w.right) != self.wheels && self.set_speed(w.left, w.right)? {
                if let Some(sent) = sent_ns {
                    let ms = (Time::now().nanos() as i64 - sent) as f64 / 1e6;
                    log::info!(
                        "cmd_vel → D,{},{} acknowledged {ms:.1} ms after it was published",
                        w.left,
                        w.right
                    );
                    if self.stats.command_latency_ms.len() < 10_000 {
                        self.stats.command_latency_ms.push(ms);
                    }
                }
            }
        } else if self.wheels != (0, 0)
            && self
                .last_command
                .is_none_or(|t| t.elapsed() >= self.cfg.watchdog)
        {
            log::warn!(
                "no cmd_vel for {:?}: stopping the wheels (D,0,0)",
                self.cfg.watchdog
            );
            self.stats.watchdog_stops += 1;
            self.set_speed(0, 0)?;
        }
        Ok(())
    }

    /// Sends `D`; true when the robot acknowledged it.
    fn set_speed(&mut self, left: i32, right: i32) -> Result<bool> {
        let r = self.client.set_speed(left, right);
        let done = self.check("D", r)?.is_some();
        if done {
            self.wheels = (left, right);
            self.stats.speed_commands += 1;
        }
        Ok(done)
    }

    fn diagnose(&mut self, level: u8, message: &str) -> Result<()> {
        self.last_diagnostics = Instant::now();
        self.stats.seconds = self.start.elapsed().as_secs_f64();
        let s = &self.stats;
        let kv = |key: &str, value: String| KeyValue {
            key: key.into(),
            value,
        };
        let status = DiagnosticStatus {
            level,
            name: format!(
                "khepera: {}",
                self.topics.odom.topic().trim_end_matches("/odom")
            ),
            message: message.into(),
            hardware_id: self.cfg.hardware_id.clone(),
            values: vec![
                kv("odom rate (Hz)", format!("{:.2}", s.rate(s.odom))),
                kv("proximity rate (Hz)", format!("{:.2}", s.rate(s.proximity))),
                kv("ambient rate (Hz)", format!("{:.2}", s.rate(s.ambient))),
                kv("link errors", s.errors.to_string()),
                kv("last error", s.last_error.clone().unwrap_or_default()),
                kv("cmd_vel received", s.commands.to_string()),
                kv("watchdog stops", s.watchdog_stops.to_string()),
            ],
        };
        self.topics.diagnostics.publish(DiagnosticArray {
            header: Header::new(Time::now(), ""),
            status: vec![status],
        })
    }
}
