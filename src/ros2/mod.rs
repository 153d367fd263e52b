//! # ROS 2: the robot as a node, SLAM runs live, runs recorded as MCAP bags
//!
//! Pure Rust (`ros2-client` on RustDDS, wire-compatible with ROS 2's DDS middlewares such as
//! Cyclone DDS and Fast DDS); no ROS installation needed. The domain is `ROS_DOMAIN_ID`'s, names
//! and messages are ROS 2's standard ones with REP 103/105 conventions (metres, radians, x
//! forward, `odom` → `base_link`). Behind the `ros2` cargo feature (on by default).
//!
//! * [`driver`]: `khepera ros2`, the robot (real, emulated, over TCP or replayed) as a node;
//! * [`slam`]: `khepera slam --ros2`, the filter's pose, particles and landmarks;
//! * [`Ros2Node`]: the node and its publishers, the API other subsystems publish through
//!   (e.g. a `nav_msgs/OccupancyGrid` map);
//! * [`record`]: every published message into an MCAP file, as `ros2 bag record` writes.
//!
//! See docs/ros2.md for the topic table, QoS, rates and how to view it in RViz or Foxglove.

pub mod body;
pub mod driver;
mod error;
pub mod msg;
pub mod node;
pub mod odometry;
pub mod qos;
pub mod readings;
pub mod record;
pub mod schedule;
pub mod slam;
pub mod topics;

pub use error::{Result, Ros2Error};
pub use node::{domain_from_env, Ros2Node, TopicPublisher};
