//! # khepera
//!
//! Drive a Khepera II mobile robot over its serial line, emulate it when no robot is at hand
//! (`khepera-emu`), and map an unknown arena with FastSLAM.
//!
//! The wire format lives in [`khepera_protocol`] (re-exported as [`protocol`]); this crate holds
//! the client ([`client`], the bridge), the FastSLAM engine ([`fastslam`]), the scenario runners
//! that score it on public data ([`experiments`]), the Khepera SLAM controller ([`slam`]), SVG
//! plots ([`plot`]) and the `khepera` command-line tool.
//!
//! A robot and a filter in a few lines (here the robot is an in-memory script; on a real one,
//! [`client::open_serial`]`("/dev/ttyUSB0", 9600, ClientConfig::default())` gives the same
//! [`client::Client`]):
//!
//! ```
//! use khepera::client::{Client, ClientConfig, ScriptTransport};
//! use khepera::fastslam::{Config, DiffDrive, FastSlam, Pose, RangeBearing, WheelTravel};
//! use khepera::protocol::RobotUnits;
//! use rand::{rngs::StdRng, SeedableRng};
//!
//! let script = ScriptTransport::new()
//!     .reply("C,125,125", "c")
//!     .reply("K", "k,1,1,0,1,1,0")
//!     .reply("H", "h,125,125");
//! let config = ClientConfig { flush_on_open: false, ..ClientConfig::default() };
//! let mut robot = Client::new(script, config)?;
//!
//! // Drive 10 mm (125 pulses of 0.08 mm) and read what the encoders say.
//! let units = RobotUnits::KHEPERA_II;
//! robot.move_to(125, 125)?;
//! assert!(robot.motion_status()?.on_target());
//! let h = robot.read_position()?;
//! let travel = WheelTravel {
//!     left: units.pulses_to_mm(f64::from(h.left)),
//!     right: units.pulses_to_mm(f64::from(h.right)),
//! };
//!
//! // One FastSLAM step with the encoders' travel as the motion input, seeded.
//! let motion = DiffDrive { wheel_base: units.wheel_base_mm, noise_per_mm: 0.03, noise_floor_mm: 0.1 };
//! let sensor = RangeBearing::from_std(5.0, 10f64.to_radians());
//! let mut slam = FastSlam::new(motion, sensor, Config::default(), Pose::new(0.0, 0.0, 0.0)).unwrap();
//! slam.step(&travel, &[], &mut StdRng::seed_from_u64(1));
//! assert!((slam.mean_pose().x - 10.0).abs() < 1.0);
//! # Ok::<(), khepera::client::ClientError>(())
//! ```

pub use khepera_protocol as protocol;

pub mod client;

pub mod experiments;
pub use khepera_fastslam as fastslam;
pub mod input;
pub mod output;
pub mod plot;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod slam;
