//! One move on the robot: the C target commanded, K and N polled until both wheels are on it,
//! and the readings taken at rest after it.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use crate::client::{Client, ClientError, Transport};

use super::controller::{ControllerConfig, ControllerError};
use super::link::{transient, MAX_POLL_FAILURES};
use super::sensor::SENSORS;
use super::timing::move_time_bound;

/// Commands the absolute target `target` (`pulses` from where the wheels are) and polls K and N
/// until the robot is on it; returns the N readings taken on the way (the last one after K
/// reported the target reached).
pub(crate) fn execute_move<T: Transport>(
    robot: &mut Client<T>,
    cfg: &ControllerConfig,
    n: usize,
    pulses: (i64, i64),
    target: (i64, i64),
    interrupt: &AtomicBool,
) -> Result<Vec<[u16; SENSORS]>, ControllerError> {
    let at = |source: ClientError| ControllerError::Robot { step: n, source };
    robot
        .move_to(target.0 as i32, target.1 as i32)
        .map_err(at)?;
    let started = Instant::now();
    let bound = cfg
        .step_timeout
        .unwrap_or_else(|| move_time_bound(pulses.0, pulses.1, cfg.profile));
    let mut readings = Vec::new();
    let mut polls: u32 = 0;
    let mut failures = 0;
    loop {
        if interrupt.load(Ordering::SeqCst) {
            return Err(ControllerError::Interrupted(n));
        }
        // Steady polling: poll k starts no earlier than k poll intervals after the move.
        let slot = started + cfg.poll_interval * polls;
        if let Some(wait) = slot.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        // A garbled or missing K or N reply (after the client's own retries) costs one poll,
        // not the run; only a run of them, or a dead link, ends it.
        let status = match robot.motion_status() {
            Ok(s) => Some(s),
            Err(e) if transient(&e) && failures < MAX_POLL_FAILURES => {
                failures += 1;
                log::warn!("step {n}: K failed ({e}); polling on");
                None
            }
            Err(e) => return Err(at(e)),
        };
        match robot.read_proximity() {
            Ok(r) => {
                readings.push(r);
                if status.is_some() {
                    failures = 0;
                }
            }
            Err(e) if transient(&e) && failures < MAX_POLL_FAILURES => {
                failures += 1;
                log::warn!("step {n}: N failed ({e}); sample skipped");
            }
            Err(e) => return Err(at(e)),
        }
        polls += 1;
        if status.is_some_and(|s| s.on_target()) {
            return Ok(readings);
        }
        if started.elapsed() > bound {
            return Err(ControllerError::StepTimeout {
                step: n,
                timeout: bound,
                polls: polls as usize,
            });
        }
    }
}

/// `count` more N readings with the robot at rest (a garbled reply is skipped, a dead link ends
/// the run).
pub(crate) fn rest_readings<T: Transport>(
    robot: &mut Client<T>,
    n: usize,
    count: usize,
) -> Result<Vec<[u16; SENSORS]>, ControllerError> {
    let mut out = Vec::with_capacity(count + 1);
    for _ in 0..count {
        match robot.read_proximity() {
            Ok(r) => out.push(r),
            Err(e) if transient(&e) => log::warn!("step {n}: N at rest failed ({e}); skipped"),
            Err(source) => return Err(ControllerError::Robot { step: n, source }),
        }
    }
    Ok(out)
}
