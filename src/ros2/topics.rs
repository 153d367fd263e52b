//! The robot node's topics: what `khepera ros2` publishes and subscribes, with their QoS.

use ros2_client::dds::Subscription;

use super::error::Result;
use super::msg::{
    DiagnosticArray, Illuminance, JointState, LaserScan, Odometry, Range, TFMessage, Twist,
    UInt16MultiArray,
};
use super::node::{Ros2Node, TopicPublisher};
use super::qos;

/// Topic names, relative to the node's namespace (the table in docs/ros2.md).
pub mod names {
    /// `nav_msgs/Odometry`.
    pub const ODOM: &str = "odom";
    /// `tf2_msgs/TFMessage`, odom → base_link.
    pub const TF: &str = "tf";
    /// `tf2_msgs/TFMessage`, base_link → ps0..ps7 (latched).
    pub const TF_STATIC: &str = "tf_static";
    /// `sensor_msgs/JointState`.
    pub const JOINT_STATES: &str = "joint_states";
    /// `sensor_msgs/LaserScan`.
    pub const SCAN: &str = "scan";
    /// `std_msgs/UInt16MultiArray`, the 8 proximity readings.
    pub const PROXIMITY_RAW: &str = "proximity/raw";
    /// `std_msgs/UInt16MultiArray`, the 8 ambient readings.
    pub const AMBIENT_RAW: &str = "ambient/raw";
    /// `diagnostic_msgs/DiagnosticArray` (absolute, where the aggregator listens).
    pub const DIAGNOSTICS: &str = "/diagnostics";
    /// `geometry_msgs/Twist`, subscribed.
    pub const CMD_VEL: &str = "cmd_vel";
}

/// Every publisher and the `cmd_vel` subscription of one robot.
pub struct RobotTopics {
    /// `odom`.
    pub odom: TopicPublisher<Odometry>,
    /// `tf`.
    pub tf: TopicPublisher<TFMessage>,
    /// `tf_static`.
    pub tf_static: TopicPublisher<TFMessage>,
    /// `joint_states`.
    pub joints: TopicPublisher<JointState>,
    /// `ps0`..`ps7`.
    pub ranges: Vec<TopicPublisher<Range>>,
    /// `scan`.
    pub scan: TopicPublisher<LaserScan>,
    /// `ls0`..`ls7`.
    pub light: Vec<TopicPublisher<Illuminance>>,
    /// `proximity/raw`.
    pub proximity_raw: TopicPublisher<UInt16MultiArray>,
    /// `ambient/raw`.
    pub ambient_raw: TopicPublisher<UInt16MultiArray>,
    /// `/diagnostics`.
    pub diagnostics: TopicPublisher<DiagnosticArray>,
    /// `cmd_vel`.
    pub cmd_vel: Subscription<Twist>,
}

impl RobotTopics {
    /// Creates them all on `node`.
    pub fn create(node: &mut Ros2Node) -> Result<RobotTopics> {
        let sensor = qos::sensor_data();
        let reliable = qos::reliable();
        Ok(RobotTopics {
            odom: node.publisher(names::ODOM, &reliable)?,
            tf: node.publisher(names::TF, &qos::tf())?,
            tf_static: node.publisher(names::TF_STATIC, &qos::latched())?,
            joints: node.publisher(names::JOINT_STATES, &reliable)?,
            ranges: (0..8)
                .map(|i| node.publisher(&format!("ps{i}"), &sensor))
                .collect::<Result<_>>()?,
            scan: node.publisher(names::SCAN, &sensor)?,
            light: (0..8)
                .map(|i| node.publisher(&format!("ls{i}"), &sensor))
                .collect::<Result<_>>()?,
            proximity_raw: node.publisher(names::PROXIMITY_RAW, &sensor)?,
            ambient_raw: node.publisher(names::AMBIENT_RAW, &sensor)?,
            diagnostics: node.publisher(names::DIAGNOSTICS, &reliable)?,
            cmd_vel: node.subscription(names::CMD_VEL, &qos::command())?,
        })
    }
}
