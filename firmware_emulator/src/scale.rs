//! The scene's cost against the number of robots (`khepera-emu scale`): wall time per 10 ms
//! tick of motion and contacts, and per 20 ms round of IR readings for every robot, in a
//! 2 × 2 m arena with balls and cylinders, the robots driving about and bumping into each
//! other and into the objects.
//!
//! Times are the measuring thread's CPU time (`CLOCK_THREAD_CPUTIME_ID`), not wall time, so
//! that other processes on a shared machine do not inflate them.

use std::time::Duration;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;

use crate::error::Result;
use crate::firmware::{FirmwareConfig, SENSOR_PERIOD, TICK};
use crate::scene::Scene;
use crate::world::{
    RoundObject, World, BALL_GREY, BALL_RADIUS_MM, CYLINDER_GREY, CYLINDER_RADIUS_MM,
};

/// Side of the measurement arena, mm.
pub const ARENA_MM: usize = 2000;
/// Ticks between two new random speed commands to every robot.
const COMMAND_EVERY: usize = 50;

/// The calling thread's CPU time so far.
pub fn thread_cpu_time() -> Duration {
    let mut ts = nix::libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant Linux defines.
    let rc = unsafe { nix::libc::clock_gettime(nix::libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return Duration::ZERO;
    }
    Duration::new(
        ts.tv_sec.max(0) as u64,
        ts.tv_nsec.clamp(0, 999_999_999) as u32,
    )
}

/// One robot count's figures.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SceneCost {
    /// Robots in the scene.
    pub robots: usize,
    /// Balls and cylinders in the scene.
    pub objects: usize,
    /// Ticks measured.
    pub ticks: usize,
    /// Mean CPU time of one tick's motion and contacts, µs.
    pub tick_us: f64,
    /// Mean CPU time of one round of sensor readings (8 IR proximity and 8 ambient values for
    /// every robot), µs.
    pub sensing_us: f64,
    /// Simulated time over CPU time for the whole simulation (ticks and readings).
    pub realtime_factor: f64,
    /// Simulated time over CPU time for the sensor readings alone.
    pub ir_realtime_factor: f64,
    /// Ticks in which at least one pair of bodies was in contact.
    pub contact_ticks: usize,
}

/// The measurement arena: `objects` balls and cylinders (alternating) on a lattice of rows
/// 110 mm apart from the bottom, the top 400 mm left to the robots, which are placed by the
/// scene's placement rule from the top left.
pub fn arena(objects: usize) -> Result<World> {
    let side = ARENA_MM;
    let per_row = (side - 160) / 160;
    let rows = (side - 400 - 120) / 110 + 1;
    if objects > per_row * rows {
        return Err(crate::EmuError::World(format!(
            "at most {} objects fit the measurement arena, {objects} asked for",
            per_row * rows
        )));
    }
    let mut round = Vec::with_capacity(objects);
    for i in 0..objects {
        let (row, col) = (i / per_row, i % per_row);
        let ball = i % 2 == 0;
        round.push(RoundObject {
            x: 160.0 + col as f64 * 160.0 + if row % 2 == 0 { 0.0 } else { 80.0 },
            y: 120.0 + row as f64 * 110.0,
            radius: if ball {
                BALL_RADIUS_MM
            } else {
                CYLINDER_RADIUS_MM
            },
            grey: if ball { BALL_GREY } else { CYLINDER_GREY },
        });
    }
    let start = crate::pose::Pose::new(80.0, side as f64 - 80.0, -std::f64::consts::FRAC_PI_2);
    World::from_cells(
        "scale",
        side,
        side,
        &vec![0; side * side],
        vec![],
        round,
        start,
    )
}

/// Measures `ticks` ticks of a scene of `robots` robots among `objects` objects, seeded `seed`.
pub fn scene_cost(robots: usize, objects: usize, ticks: usize, seed: u64) -> Result<SceneCost> {
    let world = arena(objects)?;
    world.walls().clearance(0.0, 0.0); // the distance transform, built once, outside the timing
    let mut scene = Scene::new(world, FirmwareConfig::default(), robots, seed)?;
    let mut rng = StdRng::seed_from_u64(seed);
    let (mut ticking, mut sensing) = (Duration::ZERO, Duration::ZERO);
    let mut contact_ticks = 0;
    let mut rounds = 0usize;
    for i in 0..ticks {
        if i % COMMAND_EVERY == 0 {
            for k in 0..robots {
                let (l, r): (i32, i32) = (rng.random_range(-4..=12), rng.random_range(-4..=12));
                scene.handle_line(k, &format!("D,{l},{r}"));
            }
        }
        let t = thread_cpu_time();
        scene.tick();
        ticking += thread_cpu_time().saturating_sub(t);
        let now = (i as u64 + 1) * TICK;
        if now.is_multiple_of(SENSOR_PERIOD) {
            let t = thread_cpu_time();
            scene.sense_all(now);
            sensing += thread_cpu_time().saturating_sub(t);
            rounds += 1;
        }
        contact_ticks += usize::from(scene.any_contact());
    }
    let simulated = ticks as f64 * TICK as f64 / 1e9;
    let per = |d: Duration, n: usize| d.as_secs_f64() * 1e6 / n.max(1) as f64;
    let total = (ticking + sensing).as_secs_f64();
    Ok(SceneCost {
        robots,
        objects,
        ticks,
        tick_us: per(ticking, ticks),
        sensing_us: per(sensing, rounds),
        realtime_factor: simulated / total.max(1e-12),
        ir_realtime_factor: rounds as f64 * SENSOR_PERIOD as f64
            / 1e9
            / sensing.as_secs_f64().max(1e-12),
        contact_ticks,
    })
}

/// The figures as a table, one row per robot count.
pub fn table(costs: &[SceneCost]) -> String {
    let mut out = format!(
        "{:>6} {:>7} {:>6} {:>9} {:>12} {:>10} {:>11} {:>8}\n",
        "robots", "objects", "ticks", "tick µs", "sensing µs", "× real", "IR × real", "contact"
    );
    for c in costs {
        out.push_str(&format!(
            "{:>6} {:>7} {:>6} {:>9.1} {:>12.1} {:>10.0} {:>11.0} {:>7.0}%\n",
            c.robots,
            c.objects,
            c.ticks,
            c.tick_us,
            c.sensing_us,
            c.realtime_factor,
            c.ir_realtime_factor,
            100.0 * c.contact_ticks as f64 / c.ticks.max(1) as f64
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_measurement_scene_builds_and_its_bodies_meet() {
        let world = arena(100).unwrap();
        assert_eq!(world.objects().len(), 100);
        let cost = scene_cost(8, 100, 300, 1).unwrap();
        assert_eq!((cost.robots, cost.objects, cost.ticks), (8, 100, 300));
        assert!(cost.contact_ticks > 0, "{cost:?}");
    }
}
