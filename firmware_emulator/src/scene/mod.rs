//! [`Scene`]: one world in motion, holding several robots and the balls and cylinders they
//! push (KiKS's multi-robot arena, `kiks_spawn_robot`, `kiks_spawn_object`).
//!
//! Every robot has its own [`Firmware`]: its own controllers, counters, LEDs, sensor readings
//! and random source (robot 1 uses the run's seed, robot k a seed derived from it by
//! [`robot_seed`]), so its odometry error and sensor noise are its own. The scene runs them in
//! lock step: at each 10 ms tick all controllers plan, then the bodies move together (robots
//! and objects as discs, see [`contact`](self) below), then every encoder counts; at each
//! 20 ms boundary every robot reads its sensors, seeing the walls, the other robots' bodies
//! (70 mm discs, grey [`ROBOT_GREY`]) and the objects where they are now. Ambient light sees
//! the walls only. Robots are visited in index order, so a run is a function of the commands
//! and the seed alone.
//!
//! A robot that nothing can reach within the tick moves exactly as a lone robot does (the same
//! arithmetic and random draws); bodies that may touch go through the contact solver:
//! position-based, 1 mm substeps, mass-weighted pushes, walls stop everything.
//!
//! ```
//! use khepera_emulator::firmware::FirmwareConfig;
//! use khepera_emulator::scene::Scene;
//! use khepera_emulator::World;
//!
//! let mut scene = Scene::new(World::load("empty").unwrap(), FirmwareConfig::default(), 2, 7).unwrap();
//! assert_eq!(scene.handle_line(0, "D,5,5"), b"d\r\n");
//! scene.advance_to(1_000_000_000);
//! assert_eq!(scene.handle_line(1, "H"), b"h,0,0\r\n"); // robot 2 was not told to move
//! assert!(scene.firmware(0).counters()[0] > 400);
//! ```

mod bodies;
mod contact;
pub mod placement;

use std::sync::Arc;

use khepera_protocol::LineError;

pub use bodies::{Among, BodyParams, Disc, MovingObject, ObjectKind, ROBOT_GREY};

use crate::error::Result;
use crate::firmware::{Firmware, FirmwareConfig, SENSOR_PERIOD, TICK};
use crate::robot::body::{count_blocked, intend};
use crate::time::SimTime;
use crate::world::World;
use contact::Mover;

/// The farthest a robot's centre can travel in one tick, mm (127 pulses of 0.08 mm, with room
/// for odometry gain and travel errors).
const ROBOT_REACH_MM: f64 = 20.0;
/// Seconds per tick.
const TICK_S: f64 = TICK as f64 / 1e9;

/// The seed of robot `k` (0-based) in a run seeded `seed`: robot 1 (k = 0) gets `seed` itself,
/// so a one-robot scene draws exactly what a lone firmware does; the others a SplitMix64 mix.
pub fn robot_seed(seed: u64, k: usize) -> u64 {
    if k == 0 {
        return seed;
    }
    let mut z = seed.wrapping_add((k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// One world, several robots and the objects they push.
#[derive(Debug)]
pub struct Scene {
    world: Arc<World>,
    robots: Vec<Firmware>,
    objects: Vec<MovingObject>,
    params: BodyParams,
    now: SimTime,
    next_tick: SimTime,
    contacts: usize,
}

impl Scene {
    /// `robots` robots with `config` in `world`, placed by [`placement::start_poses`], robot k
    /// seeded with [`robot_seed`]`(seed, k)`; the world's balls and cylinders become movable.
    pub fn new(world: World, config: FirmwareConfig, robots: usize, seed: u64) -> Result<Scene> {
        let radius = config.robot.units.body_diameter_mm / 2.0;
        let poses = placement::start_poses(&world, robots, radius)?;
        let world = Arc::new(world);
        let firmwares = poses
            .into_iter()
            .enumerate()
            .map(|(k, pose)| {
                Firmware::unsensed(
                    Arc::clone(&world),
                    pose,
                    config.clone(),
                    robot_seed(seed, k),
                )
            })
            .collect();
        let mut scene = Scene::assemble(world, firmwares);
        for k in 0..scene.robots.len() {
            scene.sense_robot(k, 0);
        }
        Ok(scene)
    }

    /// A scene of one robot: `firmware`, with its world's objects made movable.
    pub fn single(firmware: Firmware) -> Scene {
        let world = firmware.shared_world();
        let mut scene = Scene::assemble(world, vec![firmware]);
        scene.now = scene.robots[0].now();
        scene.next_tick = scene.robots[0].next_tick();
        scene
    }

    fn assemble(world: Arc<World>, robots: Vec<Firmware>) -> Scene {
        let params = BodyParams::default();
        let objects = world
            .objects()
            .iter()
            .map(|o| MovingObject::from_round(o, &params))
            .collect();
        Scene {
            world,
            robots,
            objects,
            params,
            now: 0,
            next_tick: 0,
            contacts: 0,
        }
    }

    /// The number of robots.
    pub fn robot_count(&self) -> usize {
        self.robots.len()
    }

    /// Robot `k`'s firmware (0-based).
    ///
    /// # Panics
    /// When `k` is not below [`Scene::robot_count`].
    pub fn firmware(&self, k: usize) -> &Firmware {
        &self.robots[k]
    }

    /// The objects, where they are now.
    pub fn objects(&self) -> &[MovingObject] {
        &self.objects
    }

    /// The world (walls, lights, the objects' ARENA places).
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Simulated time now.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// Handles one command line on robot `k` at the current time (see
    /// [`Firmware::handle_line`]).
    pub fn handle_line(&mut self, k: usize, line: &str) -> Vec<u8> {
        self.robots[k].handle_line(line)
    }

    /// Handles one decoded line on robot `k` (see [`Firmware::handle_decoded`]).
    pub fn handle_decoded(&mut self, k: usize, line: Result<&str, &LineError>) -> Vec<u8> {
        self.robots[k].handle_decoded(line)
    }

    /// Resets robot `k`'s firmware (a `restart` or a spontaneous reboot); it stays where it is.
    pub fn reset(&mut self, k: usize) {
        self.robots[k].reset();
    }

    /// The baud rate robot `k`'s last `serial` command asked for, taken.
    pub fn take_baud_request(&mut self, k: usize) -> Option<u32> {
        self.robots[k].take_baud_request()
    }

    fn at_rest(&self) -> bool {
        self.robots.iter().all(|f| f.robot().at_rest()) && self.objects.iter().all(|o| o.at_rest())
    }

    /// Runs every robot and object up to simulated time `t` (never backwards).
    pub fn advance_to(&mut self, t: SimTime) {
        let t = t.max(self.now);
        let boundary = t - t % SENSOR_PERIOD;
        while self.next_tick <= t {
            if self.at_rest() {
                self.next_tick = t - t % TICK + TICK;
                break;
            }
            self.tick();
            let at = self.next_tick;
            self.next_tick += TICK;
            if at == boundary {
                self.sense_all(at);
            }
        }
        self.now = t;
        for f in &mut self.robots {
            f.set_now(t);
        }
        if self.robots.iter().any(|f| f.sensed_at() != Some(boundary)) {
            self.sense_all(boundary);
        }
    }

    /// True when bodies touched each other or a wall in the last tick.
    pub fn any_contact(&self) -> bool {
        self.contacts > 0
    }

    /// Every robot reads its sensors at `boundary`.
    pub(crate) fn sense_all(&mut self, boundary: SimTime) {
        for k in 0..self.robots.len() {
            self.robots[k].set_now(boundary);
            self.sense_robot(k, boundary);
        }
    }

    /// Every body but robot `skip` (if any), as discs.
    fn discs(&self, skip: Option<usize>) -> Vec<Disc> {
        let robots = self
            .robots
            .iter()
            .enumerate()
            .filter(|(j, _)| Some(*j) != skip)
            .map(|(_, f)| {
                let p = f.pose();
                Disc {
                    x: p.x,
                    y: p.y,
                    radius: f.robot().radius(),
                    grey: ROBOT_GREY,
                }
            });
        let objects = self.objects.iter().map(|o| Disc {
            x: o.x,
            y: o.y,
            radius: o.radius,
            grey: o.grey,
        });
        robots.chain(objects).collect()
    }

    /// Robot `k` reads its sensors among the other bodies as they are now.
    fn sense_robot(&mut self, k: usize, boundary: SimTime) {
        let f = &self.robots[k];
        let p = f.pose();
        let reach = f.robot().radius() + 1.0 + f.config().sensors.proximity.range_mm;
        let world = Arc::clone(&self.world);
        let among = Among::near(world.walls(), self.discs(Some(k)), (p.x, p.y), reach);
        self.robots[k].sense_with(boundary, &among, &world.walls());
    }

    /// Which bodies (robots, then objects) nothing else can reach within this tick.
    fn isolated(&self) -> Vec<bool> {
        let reach: Vec<(f64, f64, f64)> = self
            .robots
            .iter()
            .map(|f| {
                let p = f.pose();
                (p.x, p.y, f.robot().radius() + ROBOT_REACH_MM)
            })
            .chain(
                self.objects
                    .iter()
                    .map(|o| (o.x, o.y, o.radius + o.vx.hypot(o.vy) * TICK_S + 1.0)),
            )
            .collect();
        let mut alone = vec![true; reach.len()];
        for i in 0..reach.len() {
            for j in i + 1..reach.len() {
                let (a, b) = (reach[i], reach[j]);
                let r = a.2 + b.2;
                if (a.0 - b.0).powi(2) + (a.1 - b.1).powi(2) <= r * r {
                    alone[i] = false;
                    alone[j] = false;
                }
            }
        }
        alone
    }

    /// One 10 ms tick of every robot and object.
    pub(crate) fn tick(&mut self) {
        let world = Arc::clone(&self.world);
        let walls = world.walls();
        let alone = self.isolated();
        let n = self.robots.len();
        let mut movers = Vec::new();
        let mut plans = Vec::new();
        for (k, f) in self.robots.iter_mut().enumerate() {
            let (robot, rng) = f.parts();
            if alone[k] {
                robot.tick(&walls, rng);
                continue;
            }
            let planned = robot.plan();
            let intent = intend(robot, planned, rng);
            robot.pose.theta += intent.dtheta;
            movers.push(Mover {
                x: robot.pose.x,
                y: robot.pose.y,
                dx: intent.dx,
                dy: intent.dy,
                radius: robot.radius(),
                mass: self.params.robot_mass_g,
                contact: false,
            });
            plans.push((k, planned, intent));
        }
        let mut moving_objects = Vec::new();
        for (i, o) in self.objects.iter_mut().enumerate() {
            if alone[n + i] {
                slide_alone(o, walls);
                continue;
            }
            movers.push(Mover {
                x: o.x,
                y: o.y,
                dx: o.vx * TICK_S,
                dy: o.vy * TICK_S,
                radius: o.radius,
                mass: o.mass_g,
                contact: false,
            });
            moving_objects.push(i);
        }
        contact::solve(walls, &mut movers);
        self.contacts = movers.iter().filter(|m| m.contact).count();
        for (m, &(k, planned, intent)) in movers.iter().zip(&plans) {
            let (robot, rng) = self.robots[k].parts();
            let (x0, y0) = (robot.pose.x, robot.pose.y);
            robot.pose.x = m.x;
            robot.pose.y = m.y;
            robot.blocked = None;
            robot.collided = m.contact && intent.ds != 0.0;
            let counted = if robot.collided {
                let along = (m.x - x0) * intent.dx + (m.y - y0) * intent.dy;
                let moved = (along / (intent.ds * intent.ds)).clamp(0.0, 1.0);
                count_blocked(robot, planned, moved, rng)
            } else {
                planned
            };
            robot.count(counted);
        }
        for (m, &i) in movers[plans.len()..].iter().zip(&moving_objects) {
            let o = &mut self.objects[i];
            o.vx = (m.x - o.x) / TICK_S;
            o.vy = (m.y - o.y) / TICK_S;
            o.x = m.x;
            o.y = m.y;
        }
        for o in &mut self.objects {
            o.apply_friction(TICK_S, self.params.max_speed);
        }
        self.contacts += self.robots.iter().filter(|f| f.robot().collided).count();
    }
}

/// An object nothing touches: it coasts, stopped (and slid) by walls.
fn slide_alone(o: &mut MovingObject, walls: crate::world::Walls<'_>) {
    if o.at_rest() {
        return;
    }
    let (dx, dy) = (o.vx * TICK_S, o.vy * TICK_S);
    let mut m = [Mover {
        x: o.x,
        y: o.y,
        dx,
        dy,
        radius: o.radius,
        mass: o.mass_g,
        contact: false,
    }];
    contact::solve(walls, &mut m);
    o.vx = (m[0].x - o.x) / TICK_S;
    o.vy = (m[0].y - o.y) / TICK_S;
    o.x = m[0].x;
    o.y = m[0].y;
}

#[cfg(test)]
mod tests;
