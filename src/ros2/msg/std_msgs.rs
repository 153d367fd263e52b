//! `builtin_interfaces` and `std_msgs`.

use serde_big_array::BigArray;

use super::ros_message;

ros_message! {
    /// `builtin_interfaces/Time`: seconds and nanoseconds since the Unix epoch (ROS time).
    Time in "builtin_interfaces" {
        sec: i32 = "int32",
        nanosec: u32 = "uint32",
    }
}

impl Copy for Time {}

impl Time {
    /// The wall clock now (ROS 2's default clock).
    pub fn now() -> Time {
        Time::from(std::time::SystemTime::now())
    }

    /// Seconds as a float.
    pub fn seconds(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }

    /// Nanoseconds since the epoch (0 for times before it).
    pub fn nanos(&self) -> u64 {
        u64::try_from(self.sec).unwrap_or(0) * 1_000_000_000 + u64::from(self.nanosec)
    }
}

impl From<std::time::SystemTime> for Time {
    fn from(t: std::time::SystemTime) -> Time {
        let d = t.duration_since(std::time::UNIX_EPOCH).unwrap_or_default();
        Time {
            sec: i32::try_from(d.as_secs()).unwrap_or(i32::MAX),
            nanosec: d.subsec_nanos(),
        }
    }
}

ros_message! {
    /// `builtin_interfaces/Duration`.
    Duration in "builtin_interfaces" {
        sec: i32 = "int32",
        nanosec: u32 = "uint32",
    }
}

ros_message! {
    /// `std_msgs/Header`: the stamp and the coordinate frame of the data.
    Header in "std_msgs" {
        stamp: Time = "builtin_interfaces/Time",
        frame_id: String = "string",
    }
}

impl Header {
    /// A header with `stamp` in `frame`.
    pub fn new(stamp: Time, frame: &str) -> Header {
        Header {
            stamp,
            frame_id: frame.to_string(),
        }
    }
}

ros_message! {
    /// `std_msgs/ColorRGBA`, each channel 0..1.
    ColorRGBA in "std_msgs" {
        r: f32 = "float32",
        g: f32 = "float32",
        b: f32 = "float32",
        a: f32 = "float32",
    }
}

ros_message! {
    /// `std_msgs/MultiArrayDimension`.
    MultiArrayDimension in "std_msgs" {
        label: String = "string",
        size: u32 = "uint32",
        stride: u32 = "uint32",
    }
}

ros_message! {
    /// `std_msgs/MultiArrayLayout`.
    MultiArrayLayout in "std_msgs" {
        dim: Vec<MultiArrayDimension> = "std_msgs/MultiArrayDimension[]",
        data_offset: u32 = "uint32",
    }
}

ros_message! {
    /// `std_msgs/UInt16MultiArray`.
    UInt16MultiArray in "std_msgs" {
        layout: MultiArrayLayout = "std_msgs/MultiArrayLayout",
        data: Vec<u16> = "uint16[]",
    }
}

impl UInt16MultiArray {
    /// One dimension named `label` holding `data`.
    pub fn vector(label: &str, data: &[u16]) -> UInt16MultiArray {
        let n = u32::try_from(data.len()).unwrap_or(u32::MAX);
        UInt16MultiArray {
            layout: MultiArrayLayout {
                dim: vec![MultiArrayDimension {
                    label: label.to_string(),
                    size: n,
                    stride: n,
                }],
                data_offset: 0,
            },
            data: data.to_vec(),
        }
    }
}

/// A 6 × 6 row-major covariance over (x, y, z, rotation about x, y, z), `float64[36]` on the wire
/// (a CDR array: no length in front).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Covariance(#[serde(with = "BigArray")] pub [f64; 36]);

impl Default for Covariance {
    fn default() -> Covariance {
        Covariance([0.0; 36])
    }
}

impl Covariance {
    /// A diagonal covariance.
    pub fn diagonal(d: [f64; 6]) -> Covariance {
        let mut c = [0.0; 36];
        for (i, v) in d.iter().enumerate() {
            c[i * 6 + i] = *v;
        }
        Covariance(c)
    }
}
