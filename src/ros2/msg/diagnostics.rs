//! `diagnostic_msgs`.

use super::ros_message;
use super::std_msgs::Header;

/// `DiagnosticStatus.level`: OK.
pub const OK: u8 = 0;
/// `DiagnosticStatus.level`: warning.
pub const WARN: u8 = 1;
/// `DiagnosticStatus.level`: error.
pub const ERROR: u8 = 2;

ros_message! {
    /// `diagnostic_msgs/KeyValue`.
    KeyValue in "diagnostic_msgs" {
        key: String = "string",
        value: String = "string",
    }
}

ros_message! {
    /// `diagnostic_msgs/DiagnosticStatus`.
    DiagnosticStatus in "diagnostic_msgs" {
        level: u8 = "byte",
        name: String = "string",
        message: String = "string",
        hardware_id: String = "string",
        values: Vec<KeyValue> = "diagnostic_msgs/KeyValue[]",
    }
}

ros_message! {
    /// `diagnostic_msgs/DiagnosticArray`: what `/diagnostics` carries.
    DiagnosticArray in "diagnostic_msgs" {
        header: Header = "std_msgs/Header",
        status: Vec<DiagnosticStatus> = "diagnostic_msgs/DiagnosticStatus[]",
    }
}
