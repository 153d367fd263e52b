//! # khepera-emulator
//!
//! The Khepera II firmware emulated in a KiKS obstacle-matrix world, served on a pty (and
//! optionally TCP) by the `khepera-emu` binary. The parts are usable in-process:
//!
//! * [`world`]: the arena (KiKS ARENA matrices, images, built-ins) and its coordinate frame;
//! * [`robot`]: kinematics, motor controllers, encoders, collisions with wheel slip;
//! * [`sensors`]: the IR proximity and ambient models (world + pose → readings);
//! * [`firmware`]: the pure command handler;
//! * [`scene`]: one world in motion: several robots, pushable balls and cylinders;
//! * [`session`]: the robots plus their lines' clocks, faults and a truth log, fed with lines;
//!   [`schedule`]: the order in which several robots' commands reach the world;
//! * [`shell`]: the pty and TCP servers;
//! * [`truth`] and [`faults`]: ground-truth files and seeded line faults;
//! * [`calibrate`]: the report's proximity look-up table; [`bench`](mod@bench): the measurements behind
//!   `khepera-emu bench`; [`scale`]: the scene's cost per tick behind `khepera-emu scale`.
//!
//! ```
//! use khepera_emulator::firmware::{Firmware, FirmwareConfig};
//! use khepera_emulator::world::World;
//!
//! let mut fw = Firmware::new(World::load("empty").unwrap(), FirmwareConfig::default(), 7);
//! assert_eq!(fw.handle_line("C,1000,1000"), b"c\r\n");
//! fw.advance_to(5_000_000_000);
//! assert_eq!(fw.handle_line("H"), b"h,1000,1000\r\n");
//! ```

pub mod bench;
pub mod calibrate;
pub mod clock;
pub mod error;
pub mod faults;
pub mod firmware;
pub mod pose;
pub mod robot;
pub mod scale;
pub mod scene;
pub mod schedule;
pub mod sensors;
pub mod session;
pub mod shell;
pub mod time;
pub mod truth;
pub mod world;

pub use error::{EmuError, Result};
pub use firmware::{Firmware, FirmwareConfig};
pub use pose::Pose;
pub use world::World;
