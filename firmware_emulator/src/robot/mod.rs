//! The robot model: two wheels with their controllers, differential-drive kinematics and the
//! body colliding with walls (spec 4.1, 6.7 and 7).

pub(crate) mod body;
pub mod motor;

use khepera_protocol::RobotUnits;
use rand::rngs::StdRng;

pub use motor::{Drive, MotorParams, Wheel};

use crate::pose::Pose;
use crate::world::Surroundings;

/// The robot's physical parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotParams {
    /// Protocol units, wheel base and body diameter.
    pub units: RobotUnits,
    /// Motor dynamics.
    pub motor: MotorParams,
    /// Per-wheel odometry gain error (left, right): a wheel really travels `(1 + e)` times what
    /// its encoder counts, so dead reckoning drifts. 0 = perfect wheels.
    pub gain_error: [f64; 2],
    /// Random odometry error: each tick, each moving wheel's real travel is multiplied by
    /// `1 + N(0, σ)` (the encoder count is not), σ given here. 0 = none (no random draws).
    pub travel_noise: f64,
    /// Fraction of a blocked translation the encoders still count, drawn uniformly from this
    /// range (KiKS: 10–20 %).
    pub slip: (f64, f64),
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            units: RobotUnits::KHEPERA_II,
            motor: MotorParams::default(),
            gain_error: [0.0, 0.0],
            travel_noise: 0.0,
            slip: (0.1, 0.2),
        }
    }
}

/// The robot: true pose and wheels.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    /// The true pose in the world frame.
    pub pose: Pose,
    /// Left and right wheels.
    pub wheels: [Wheel; 2],
    /// Physical parameters.
    pub params: RobotParams,
    /// True when the last tick's translation was blocked by a wall.
    pub collided: bool,
    /// The last fully blocked translation: (x, y, dx, dy). The same push from the same place is
    /// blocked again without a new geometric test (a robot pushing a wall for a long time).
    pub(crate) blocked: Option<[f64; 4]>,
}

impl Robot {
    /// A robot at rest at `pose`.
    pub fn new(pose: Pose, params: RobotParams) -> Robot {
        Robot {
            pose,
            wheels: [Wheel::default(), Wheel::default()],
            params,
            collided: false,
            blocked: None,
        }
    }

    /// True when nothing will move until the next command.
    pub fn at_rest(&self) -> bool {
        self.wheels.iter().all(Wheel::at_rest)
    }

    /// One 10 ms control tick: controllers, kinematics, collisions, encoders.
    pub fn tick(&mut self, around: &impl Surroundings, rng: &mut StdRng) {
        let planned = self.plan();
        let counted = body::drive(self, around, planned, rng);
        self.count(counted);
    }

    /// The controllers' wheel rotations for this tick, pulses (left, right).
    pub(crate) fn plan(&mut self) -> [f64; 2] {
        let motor = self.params.motor;
        [self.wheels[0].plan(&motor), self.wheels[1].plan(&motor)]
    }

    /// The encoders count this tick's rotations (pulses).
    pub(crate) fn count(&mut self, counted: [f64; 2]) {
        self.wheels[0].apply(counted[0]);
        self.wheels[1].apply(counted[1]);
    }

    /// The body's radius, mm.
    pub fn radius(&self) -> f64 {
        self.params.units.body_diameter_mm / 2.0
    }
}
