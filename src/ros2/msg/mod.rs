//! The ROS 2 standard messages this crate publishes and subscribes, as serde structs in the
//! `.msg` field order (CDR is positional), each with its `.msg` definition for MCAP's `ros2msg`
//! schemas.
//!
//! Only standard types: `builtin_interfaces`, `std_msgs`, `geometry_msgs`, `sensor_msgs`,
//! `nav_msgs`, `tf2_msgs`, `visualization_msgs`, `diagnostic_msgs` (Humble/Jazzy layouts).

pub mod diagnostics;
pub mod geometry;
pub mod nav;
pub mod sensor;
pub mod std_msgs;
pub mod viz;

pub use diagnostics::{DiagnosticArray, DiagnosticStatus, KeyValue};
pub use geometry::{
    Point, Pose, PoseArray, PoseWithCovariance, PoseWithCovarianceStamped, Quaternion, Transform,
    TransformStamped, Twist, TwistWithCovariance, Vector3,
};
pub use nav::{MapMetaData, OccupancyGrid, Odometry, TFMessage};
pub use sensor::{CompressedImage, Illuminance, JointState, LaserScan, Range};
pub use std_msgs::{
    ColorRGBA, Covariance, Duration, Header, MultiArrayDimension, MultiArrayLayout, Time,
    UInt16MultiArray,
};
pub use viz::{Marker, MarkerArray, MeshFile, UVCoordinate};

/// A ROS 2 message type: its package, name and `.msg` definition.
pub trait RosMessage: serde::Serialize + std::fmt::Debug {
    /// The package, e.g. `nav_msgs`.
    const PACKAGE: &'static str;
    /// The type's name, e.g. `Odometry`.
    const NAME: &'static str;
    /// `package/Name`.
    const FULL_NAME: &'static str;
    /// The `.msg` definition: one `type name` line per field, dependencies fully qualified.
    const DEFINITION: &'static str;

    /// The `ros2msg` schema text as `ros2 bag record` writes it into MCAP: this type's
    /// definition, then each type it uses (transitively, each once) after a line of `=` and
    /// `MSG: package/Name`.
    fn schema() -> String {
        schema_text(Self::DEFINITION)
    }
}

/// Declares a message struct and its [`RosMessage`] impl from one field list
/// (`field: RustType = "ros_type"`), so the definition cannot drift from the serde layout.
macro_rules! ros_message {
    ($(#[$m:meta])* $name:ident in $pkg:literal { $($(#[$fm:meta])* $field:ident : $ty:ty = $ros:literal),* $(,)? }) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
        pub struct $name {
            $(
                $(#[$fm])*
                #[doc = concat!("`", $ros, " ", stringify!($field), "` of the `.msg`.")]
                pub $field: $ty,
            )*
        }

        impl $crate::ros2::msg::RosMessage for $name {
            const PACKAGE: &'static str = $pkg;
            const NAME: &'static str = stringify!($name);
            const FULL_NAME: &'static str = concat!($pkg, "/", stringify!($name));
            const DEFINITION: &'static str = concat!($($ros, " ", stringify!($field), "\n"),*);
        }
    };
}
pub(crate) use ros_message;

/// Every type's `(package/Name, definition)`, for resolving schema dependencies.
fn definitions() -> Vec<(&'static str, &'static str)> {
    macro_rules! table {
        ($($t:ty),* $(,)?) => { vec![$((<$t>::FULL_NAME, <$t>::DEFINITION)),*] };
    }
    table![
        Time,
        Duration,
        Header,
        ColorRGBA,
        MultiArrayDimension,
        MultiArrayLayout,
        UInt16MultiArray,
        Point,
        Quaternion,
        Pose,
        Vector3,
        Twist,
        Transform,
        TransformStamped,
        PoseWithCovariance,
        TwistWithCovariance,
        PoseWithCovarianceStamped,
        PoseArray,
        Odometry,
        TFMessage,
        MapMetaData,
        OccupancyGrid,
        Range,
        LaserScan,
        Illuminance,
        JointState,
        CompressedImage,
        Marker,
        MarkerArray,
        UVCoordinate,
        MeshFile,
        KeyValue,
        DiagnosticStatus,
        DiagnosticArray,
    ]
}

/// The type names a definition uses that are messages (not primitives), in order.
fn dependencies(definition: &str) -> impl Iterator<Item = &str> {
    definition.lines().filter_map(|line| {
        let ty = line.split_whitespace().next()?;
        let base = ty.split('[').next().unwrap_or(ty);
        base.contains('/').then_some(base)
    })
}

/// The `ros2msg` text for a top-level definition and its dependencies (`r#` field prefixes, for
/// fields named like Rust keywords, dropped).
fn schema_text(definition: &str) -> String {
    let table = definitions();
    let mut seen: Vec<&str> = Vec::new();
    let mut queue: Vec<&str> = dependencies(definition).collect();
    let mut text = definition.to_string();
    while let Some(name) = (!queue.is_empty()).then(|| queue.remove(0)) {
        if seen.contains(&name) {
            continue;
        }
        seen.push(name);
        if let Some((_, def)) = table.iter().find(|(n, _)| *n == name) {
            text.push_str(&"=".repeat(80));
            text.push_str(&format!("\nMSG: {name}\n{def}"));
            queue.extend(dependencies(def));
        }
    }
    text.replace(" r#", " ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_dependency_of_every_type_has_a_definition() {
        let table = definitions();
        for (name, def) in &table {
            for dep in dependencies(def) {
                assert!(
                    table.iter().any(|(n, _)| *n == dep),
                    "{name} uses {dep}, which has no definition"
                );
            }
        }
    }

    #[test]
    fn odometry_schema_lists_its_dependencies_once_each() {
        let s = Odometry::schema();
        assert!(s.starts_with("std_msgs/Header header\nstring child_frame_id\n"));
        for dep in [
            "std_msgs/Header",
            "builtin_interfaces/Time",
            "geometry_msgs/PoseWithCovariance",
            "geometry_msgs/Pose",
            "geometry_msgs/Point",
            "geometry_msgs/Quaternion",
            "geometry_msgs/TwistWithCovariance",
            "geometry_msgs/Twist",
            "geometry_msgs/Vector3",
        ] {
            assert_eq!(s.matches(&format!("MSG: {dep}\n")).count(), 1, "{dep}");
        }
        assert!(s.contains("float64[36] covariance"));
    }

    #[test]
    fn keyword_fields_lose_their_raw_prefix() {
        let s = Marker::schema();
        assert!(s.contains("\nint32 type\n"), "{s}");
        assert!(!s.contains("r#"));
    }
}
