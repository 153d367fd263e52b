//! The QoS profiles, as ROS 2 drivers use them (rclcpp's named profiles).
//!
//! A reliable reader never matches a best-effort writer and nothing reports the mismatch, so the
//! choices matter: sensor streams are best effort (any subscriber matches), state that consumers
//! must not miss (`odom`, `tf`, `joint_states`, `diagnostics`) is reliable (best-effort and
//! reliable subscribers both match), and `cmd_vel` is read best effort so that reliable and
//! best-effort writers are both accepted.

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;

/// `rclcpp::SensorDataQoS`: best effort, volatile, keep last 5.
pub fn sensor_data() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 5 })
}

/// The default publisher QoS (`rclcpp::QoS(10)`): reliable, volatile, keep last 10. A full send
/// window fails at once instead of blocking the robot loop.
pub fn reliable() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 10 })
}

/// `tf2_ros::DynamicBroadcasterQoS`: reliable, volatile, keep last 100.
pub fn tf() -> QosProfile {
    reliable().history(History::KeepLast { depth: 100 })
}

/// `tf2_ros::StaticBroadcasterQoS` (and latched topics such as a map or the world's obstacles):
/// reliable, transient local, keep last 1.
pub fn latched() -> QosProfile {
    reliable()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// The `cmd_vel` reader: best effort (matches reliable and best-effort writers), keep last 1.
pub fn command() -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 1 })
}
