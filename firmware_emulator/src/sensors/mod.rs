//! The 8 IR sensors: proximity (reflected light) and ambient light, as KiKS models them
//! (spec 4.2, 4.3, 6.4–6.6). Callable without a firmware: world + pose → readings.
//!
//! ```
//! use khepera_emulator::{sensors::Sensors, world::World};
//! use rand::SeedableRng;
//!
//! let world = World::load("fig11").unwrap();
//! let sensors = Sensors::default();
//! let mut rng = rand::rngs::StdRng::seed_from_u64(7);
//! let readings = sensors.proximity(&world, world.start(), &mut rng);
//! assert!(readings.iter().all(|&v| v <= 1023));
//! ```

mod ambient;
mod proximity;
mod response;

pub use ambient::AmbientParams;
pub use proximity::ProximityParams;
pub use response::{ambient_curve, proximity_curve};

use khepera_protocol::units::ir_mounts;
use rand::rngs::StdRng;

use crate::pose::Pose;
use crate::world::{Light, Surroundings, World};

/// One sensor's mounting in the robot frame (the protocol crate's, shared with every side).
pub use khepera_protocol::units::IrMount as Mount;

/// The sensor array: mounts and both models.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    /// The 8 mounts, in N/O order.
    pub mounts: [Mount; 8],
    /// Proximity model parameters.
    pub proximity: ProximityParams,
    /// Ambient model parameters.
    pub ambient: AmbientParams,
}

impl Default for Sensors {
    fn default() -> Self {
        Sensors::for_body(70.0)
    }
}

impl Sensors {
    /// Sensors on the circle of a body of `diameter` mm (1 mm outside it, as KiKS; spec 4.2).
    pub fn for_body(diameter: f64) -> Sensors {
        let mounts = ir_mounts(diameter);
        Sensors {
            mounts,
            proximity: ProximityParams::default(),
            ambient: AmbientParams::default(),
        }
    }

    /// Noise-free proximity values (0..1023, fractional) of the 8 sensors at `pose`.
    pub fn proximity_expected(&self, around: &impl Surroundings, pose: Pose) -> [f64; 8] {
        std::array::from_fn(|i| self.proximity.expected(around, pose, &self.mounts[i]))
    }

    /// One noisy proximity reading of the 8 sensors (the N reply).
    pub fn proximity(&self, around: &impl Surroundings, pose: Pose, rng: &mut StdRng) -> [u16; 8] {
        std::array::from_fn(|i| {
            let v = self.proximity.expected(around, pose, &self.mounts[i]);
            self.proximity.noisy(v, rng)
        })
    }

    /// One noisy ambient reading of the 8 sensors (the O reply; ≈ 500 in the dark), the world's
    /// walls and objects casting shadows.
    pub fn ambient(&self, world: &World, pose: Pose, rng: &mut StdRng) -> [u16; 8] {
        self.ambient_with(world.lights(), world, pose, rng)
    }

    /// Like [`Sensors::ambient`], with `lights` seen past whatever `sight` holds.
    pub fn ambient_with(
        &self,
        lights: &[Light],
        sight: &impl Surroundings,
        pose: Pose,
        rng: &mut StdRng,
    ) -> [u16; 8] {
        std::array::from_fn(|i| {
            self.ambient
                .reading(lights, sight, pose, &self.mounts[i], rng)
        })
    }
}
