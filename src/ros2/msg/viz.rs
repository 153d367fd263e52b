//! `visualization_msgs` (Humble and later layout).

use super::geometry::{Point, Pose, Vector3};
use super::ros_message;
use super::sensor::CompressedImage;
use super::std_msgs::{ColorRGBA, Duration, Header};

/// `Marker.type`: a sphere (scaled per axis: an ellipse when flat).
pub const SPHERE: i32 = 2;
/// `Marker.type`: a cube.
pub const CUBE: i32 = 1;
/// `Marker.type`: a cylinder.
pub const CYLINDER: i32 = 3;
/// `Marker.type`: a line strip through `points`.
pub const LINE_STRIP: i32 = 4;
/// `Marker.action`: add or modify.
pub const ADD: i32 = 0;
/// `Marker.action`: delete every marker of this namespace (3 = DELETEALL).
pub const DELETEALL: i32 = 3;

ros_message! {
    /// `visualization_msgs/UVCoordinate`.
    UVCoordinate in "visualization_msgs" {
        u: f32 = "float32",
        v: f32 = "float32",
    }
}

ros_message! {
    /// `visualization_msgs/MeshFile`.
    MeshFile in "visualization_msgs" {
        filename: String = "string",
        data: Vec<u8> = "uint8[]",
    }
}

ros_message! {
    /// `visualization_msgs/Marker`.
    Marker in "visualization_msgs" {
        header: Header = "std_msgs/Header",
        ns: String = "string",
        id: i32 = "int32",
        r#type: i32 = "int32",
        action: i32 = "int32",
        pose: Pose = "geometry_msgs/Pose",
        scale: Vector3 = "geometry_msgs/Vector3",
        color: ColorRGBA = "std_msgs/ColorRGBA",
        lifetime: Duration = "builtin_interfaces/Duration",
        frame_locked: bool = "bool",
        points: Vec<Point> = "geometry_msgs/Point[]",
        colors: Vec<ColorRGBA> = "std_msgs/ColorRGBA[]",
        texture_resource: String = "string",
        texture: CompressedImage = "sensor_msgs/CompressedImage",
        uv_coordinates: Vec<UVCoordinate> = "visualization_msgs/UVCoordinate[]",
        text: String = "string",
        mesh_resource: String = "string",
        mesh_file: MeshFile = "visualization_msgs/MeshFile",
        mesh_use_embedded_materials: bool = "bool",
    }
}

ros_message! {
    /// `visualization_msgs/MarkerArray`.
    MarkerArray in "visualization_msgs" {
        markers: Vec<Marker> = "visualization_msgs/Marker[]",
    }
}
