//! `nav_msgs` and `tf2_msgs`.

use super::geometry::{PoseWithCovariance, TransformStamped, TwistWithCovariance};
use super::std_msgs::{Header, Time};
use super::{ros_message, Pose};

ros_message! {
    /// `nav_msgs/Odometry`: the pose in `header.frame_id` (`odom`), the twist in
    /// `child_frame_id` (`base_link`).
    Odometry in "nav_msgs" {
        header: Header = "std_msgs/Header",
        child_frame_id: String = "string",
        pose: PoseWithCovariance = "geometry_msgs/PoseWithCovariance",
        twist: TwistWithCovariance = "geometry_msgs/TwistWithCovariance",
    }
}

ros_message! {
    /// `tf2_msgs/TFMessage`: what `/tf` and `/tf_static` carry.
    TFMessage in "tf2_msgs" {
        transforms: Vec<TransformStamped> = "geometry_msgs/TransformStamped[]",
    }
}

ros_message! {
    /// `nav_msgs/MapMetaData`.
    MapMetaData in "nav_msgs" {
        map_load_time: Time = "builtin_interfaces/Time",
        resolution: f32 = "float32",
        width: u32 = "uint32",
        height: u32 = "uint32",
        origin: Pose = "geometry_msgs/Pose",
    }
}

ros_message! {
    /// `nav_msgs/OccupancyGrid`: row-major cells from `info.origin`, −1 unknown, 0..100 occupied.
    OccupancyGrid in "nav_msgs" {
        header: Header = "std_msgs/Header",
        info: MapMetaData = "nav_msgs/MapMetaData",
        data: Vec<i8> = "int8[]",
    }
}
