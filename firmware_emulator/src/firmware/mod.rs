//! The firmware: a pure handler. A command line in, the reply bytes out, the state changed;
//! simulated time only moves when the caller says so ([`Firmware::advance_to`]).
//!
//! ```
//! use khepera_emulator::firmware::{Firmware, FirmwareConfig};
//! use khepera_emulator::world::World;
//!
//! let mut fw = Firmware::new(World::load("empty").unwrap(), FirmwareConfig::default(), 1);
//! assert_eq!(fw.handle_line("D,5,-5"), b"d\r\n");
//! assert_eq!(fw.handle_line("D,5"), b"z,Protocol error\r\n");
//! assert_eq!(fw.handle_line("X"), b"Command not found\r\n");
//! fw.advance_to(1_000_000_000); // one simulated second
//! assert_eq!(fw.handle_line("H"), b"h,497,-497\r\n"); // E lags D: a little under 500
//! ```

pub mod analog;
mod handler;
pub mod text;

use std::sync::Arc;

use khepera_protocol::FirmwareVersion;
use rand::rngs::StdRng;
use rand::SeedableRng;

use crate::pose::Pose;
use crate::robot::{Robot, RobotParams};
use crate::sensors::Sensors;
use crate::time::{SimTime, MS};
use crate::world::{Surroundings, World};

/// The motor control period (spec 3: 10 ms).
pub const TICK: SimTime = 10 * MS;
/// The IR sensor refresh period (spec 3: a full cycle every 20 ms).
pub const SENSOR_PERIOD: SimTime = 20 * MS;
/// Time to sample one IR sensor (spec 3: 2.5 ms; the I channels 1/2 follow it).
pub const SENSOR_SLOT: SimTime = 2_500_000;

/// The firmware's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct FirmwareConfig {
    /// The robot's physical parameters.
    pub robot: RobotParams,
    /// The sensor models.
    pub sensors: Sensors,
    /// The BIOS version `B` reports and the banner shows (6.01, the manual's Khepera II).
    pub bios: FirmwareVersion,
    /// The protocol version `B` reports.
    pub protocol: FirmwareVersion,
}

impl Default for FirmwareConfig {
    fn default() -> Self {
        FirmwareConfig {
            robot: RobotParams::default(),
            sensors: Sensors::default(),
            bios: FirmwareVersion::KHEPERA_II_BIOS,
            protocol: FirmwareVersion::KHEPERA_II_PROTOCOL,
        }
    }
}

impl FirmwareConfig {
    /// A Khepera II (the default): 70 mm body, 100 mm proximity range.
    pub fn khepera_ii() -> FirmwareConfig {
        FirmwareConfig::default()
    }

    /// A Khepera (I) as KiKS models it (`robots/Khepera.m`): 58 mm body, 50 mm proximity range,
    /// the same 53 mm wheel base and 0.08 mm a pulse.
    pub fn khepera() -> FirmwareConfig {
        let mut c = FirmwareConfig::default();
        c.robot.units.body_diameter_mm = 58.0;
        c.sensors = Sensors::for_body(58.0);
        c.sensors.proximity.range_mm = 50.0;
        c
    }
}

/// The controller gains (stored and reported nowhere, as on the robot: they only tune it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Gains {
    /// Speed PID (A), reset 3800, 800, 100.
    pub speed: [i32; 3],
    /// Position PID (F), reset 3000, 20, 4000.
    pub position: [i32; 3],
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            speed: [3800, 800, 100],
            position: [3000, 20, 4000],
        }
    }
}

/// The emulated Khepera II.
#[derive(Debug)]
pub struct Firmware {
    world: Arc<World>,
    config: FirmwareConfig,
    robot: Robot,
    rng: StdRng,
    now: SimTime,
    next_tick: SimTime,
    proximity: [u16; 8],
    ambient: [u16; 8],
    sensed_at: Option<SimTime>,
    leds: [bool; 2],
    bus: [u8; 64],
    gains: Gains,
    baud_request: Option<u32>,
}

impl Firmware {
    /// A robot at the world's start pose, powered on at time 0, its noise seeded by `seed`.
    pub fn new(world: World, config: FirmwareConfig, seed: u64) -> Firmware {
        Firmware::with_world(Arc::new(world), config, seed)
    }

    /// Like [`Firmware::new`] with a shared world.
    pub fn with_world(world: Arc<World>, config: FirmwareConfig, seed: u64) -> Firmware {
        let start = world.start();
        let mut fw = Firmware::unsensed(world, start, config, seed);
        fw.sense();
        fw
    }

    /// A robot at `pose`, powered on at time 0, before its first sensor reading.
    pub(crate) fn unsensed(
        world: Arc<World>,
        pose: Pose,
        config: FirmwareConfig,
        seed: u64,
    ) -> Firmware {
        let robot = Robot::new(pose, config.robot);
        Firmware {
            world,
            config,
            robot,
            rng: StdRng::seed_from_u64(seed),
            now: 0,
            next_tick: 0,
            proximity: [0; 8],
            ambient: [0; 8],
            sensed_at: None,
            leds: [false; 2],
            bus: [0; 64],
            gains: Gains::default(),
            baud_request: None,
        }
    }

    /// The banner's bytes (what power-on and `restart` print).
    pub fn banner(&self) -> Vec<u8> {
        text::banner(self.config.bios).into_bytes()
    }

    /// A reset, as `restart` or a spontaneous reboot: controllers, counters, LEDs, gains and
    /// the bus memory return to their power-on values; the robot stays where it is.
    pub fn reset(&mut self) {
        let pose = self.robot.pose;
        self.robot = Robot::new(pose, self.config.robot);
        self.leds = [false; 2];
        self.bus = [0; 64];
        self.gains = Gains::default();
    }

    /// Runs the control loop and the sensors up to simulated time `t` (never backwards).
    pub fn advance_to(&mut self, t: SimTime) {
        if t <= self.now && self.sensed_at.is_some() {
            return;
        }
        let t = t.max(self.now);
        let boundary = t - t % SENSOR_PERIOD;
        while self.next_tick <= t {
            if self.robot.at_rest() {
                self.next_tick = t - t % TICK + TICK;
                break;
            }
            self.robot.tick(&*self.world, &mut self.rng);
            let at = self.next_tick;
            self.next_tick += TICK;
            if at == boundary {
                self.now = at;
                self.sense();
            }
        }
        self.now = t;
        if self.sensed_at != Some(boundary) {
            self.sensed_at = Some(boundary);
            self.sense_at(boundary);
        }
    }

    fn sense(&mut self) {
        let b = self.now - self.now % SENSOR_PERIOD;
        self.sense_at(b);
    }

    fn sense_at(&mut self, boundary: SimTime) {
        let world = Arc::clone(&self.world);
        self.sense_with(boundary, &*world, &*world);
    }

    /// Takes the sensor reading of `boundary`: proximity among `around`, ambient light past
    /// `sight`.
    pub(crate) fn sense_with(
        &mut self,
        boundary: SimTime,
        around: &impl Surroundings,
        sight: &impl Surroundings,
    ) {
        let s = &self.config.sensors;
        let pose = self.robot.pose;
        self.proximity = s.proximity(around, pose, &mut self.rng);
        self.ambient = s.ambient_with(self.world.lights(), sight, pose, &mut self.rng);
        self.sensed_at = Some(boundary);
    }

    /// The boundary of the last sensor reading taken.
    pub(crate) fn sensed_at(&self) -> Option<SimTime> {
        self.sensed_at
    }

    /// Sets simulated time to `t` (never backwards) without running anything: a
    /// [`Scene`](crate::scene::Scene) runs the robot.
    pub(crate) fn set_now(&mut self, t: SimTime) {
        self.now = self.now.max(t);
    }

    /// The shared world.
    pub(crate) fn shared_world(&self) -> Arc<World> {
        Arc::clone(&self.world)
    }

    /// When the next control tick is due.
    pub(crate) fn next_tick(&self) -> SimTime {
        self.next_tick
    }

    /// The configuration.
    pub fn config(&self) -> &FirmwareConfig {
        &self.config
    }

    /// The robot and the firmware's random source, for a scene to run them.
    pub(crate) fn parts(&mut self) -> (&mut Robot, &mut StdRng) {
        (&mut self.robot, &mut self.rng)
    }

    /// Simulated time now.
    pub fn now(&self) -> SimTime {
        self.now
    }

    /// The robot's true pose.
    pub fn pose(&self) -> Pose {
        self.robot.pose
    }

    /// The robot (pose, wheels, parameters).
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The position counters as `H` reports them.
    pub fn counters(&self) -> [i32; 2] {
        [
            self.robot.wheels[0].reported_counter(),
            self.robot.wheels[1].reported_counter(),
        ]
    }

    /// The last completed proximity reading.
    pub fn proximity(&self) -> [u16; 8] {
        self.proximity
    }

    /// The LEDs (0 lateral, 1 frontal).
    pub fn leds(&self) -> [bool; 2] {
        self.leds
    }

    /// The controller gains set by A and F.
    pub fn gains(&self) -> Gains {
        self.gains
    }

    /// The baud rate asked for by the last `serial` tool command, taken (the shell applies it).
    pub fn take_baud_request(&mut self) -> Option<u32> {
        self.baud_request.take()
    }
}
