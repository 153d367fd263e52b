//! `sensor_msgs`.

use super::ros_message;
use super::std_msgs::Header;

/// `sensor_msgs/Range` `radiation_type` of an infrared sensor.
pub const INFRARED: u8 = 1;

ros_message! {
    /// `sensor_msgs/Range`: one range reading along the frame's x axis, m.
    Range in "sensor_msgs" {
        header: Header = "std_msgs/Header",
        radiation_type: u8 = "uint8",
        field_of_view: f32 = "float32",
        min_range: f32 = "float32",
        max_range: f32 = "float32",
        range: f32 = "float32",
    }
}

ros_message! {
    /// `sensor_msgs/LaserScan`: ranges from `angle_min` counter-clockwise by `angle_increment`.
    LaserScan in "sensor_msgs" {
        header: Header = "std_msgs/Header",
        angle_min: f32 = "float32",
        angle_max: f32 = "float32",
        angle_increment: f32 = "float32",
        time_increment: f32 = "float32",
        scan_time: f32 = "float32",
        range_min: f32 = "float32",
        range_max: f32 = "float32",
        ranges: Vec<f32> = "float32[]",
        intensities: Vec<f32> = "float32[]",
    }
}

ros_message! {
    /// `sensor_msgs/Illuminance`, lux.
    Illuminance in "sensor_msgs" {
        header: Header = "std_msgs/Header",
        illuminance: f64 = "float64",
        variance: f64 = "float64",
    }
}

ros_message! {
    /// `sensor_msgs/JointState`: positions rad, velocities rad/s.
    JointState in "sensor_msgs" {
        header: Header = "std_msgs/Header",
        name: Vec<String> = "string[]",
        position: Vec<f64> = "float64[]",
        velocity: Vec<f64> = "float64[]",
        effort: Vec<f64> = "float64[]",
    }
}

ros_message! {
    /// `sensor_msgs/CompressedImage` (only inside `visualization_msgs/Marker`).
    CompressedImage in "sensor_msgs" {
        header: Header = "std_msgs/Header",
        format: String = "string",
        data: Vec<u8> = "uint8[]",
    }
}
