//! `geometry_msgs`.

use super::ros_message;
use super::std_msgs::{Covariance, Header};

ros_message! {
    /// `geometry_msgs/Point`, m.
    Point in "geometry_msgs" {
        x: f64 = "float64",
        y: f64 = "float64",
        z: f64 = "float64",
    }
}

ros_message! {
    /// `geometry_msgs/Quaternion` (`Default` is all zeros: use [`Quaternion::from_yaw`]).
    Quaternion in "geometry_msgs" {
        x: f64 = "float64",
        y: f64 = "float64",
        z: f64 = "float64",
        w: f64 = "float64",
    }
}

impl Quaternion {
    /// A rotation of `yaw` rad about z (counter-clockwise seen from above, REP 103).
    pub fn from_yaw(yaw: f64) -> Quaternion {
        let (s, c) = (yaw / 2.0).sin_cos();
        Quaternion {
            x: 0.0,
            y: 0.0,
            z: s,
            w: c,
        }
    }

    /// The rotation about z of a (planar) quaternion, rad.
    pub fn yaw(&self) -> f64 {
        2.0 * self.z.atan2(self.w)
    }
}

ros_message! {
    /// `geometry_msgs/Pose`.
    Pose in "geometry_msgs" {
        position: Point = "geometry_msgs/Point",
        orientation: Quaternion = "geometry_msgs/Quaternion",
    }
}

impl Pose {
    /// A planar pose: `(x, y)` m, heading `yaw` rad.
    pub fn planar(x: f64, y: f64, yaw: f64) -> Pose {
        Pose {
            position: Point { x, y, z: 0.0 },
            orientation: Quaternion::from_yaw(yaw),
        }
    }
}

ros_message! {
    /// `geometry_msgs/Vector3`.
    Vector3 in "geometry_msgs" {
        x: f64 = "float64",
        y: f64 = "float64",
        z: f64 = "float64",
    }
}

ros_message! {
    /// `geometry_msgs/Twist`: `linear` m/s, `angular` rad/s.
    Twist in "geometry_msgs" {
        linear: Vector3 = "geometry_msgs/Vector3",
        angular: Vector3 = "geometry_msgs/Vector3",
    }
}

ros_message! {
    /// `geometry_msgs/Transform`.
    Transform in "geometry_msgs" {
        translation: Vector3 = "geometry_msgs/Vector3",
        rotation: Quaternion = "geometry_msgs/Quaternion",
    }
}

impl Transform {
    /// A planar transform: `(x, y)` m, rotation `yaw` rad.
    pub fn planar(x: f64, y: f64, yaw: f64) -> Transform {
        Transform {
            translation: Vector3 { x, y, z: 0.0 },
            rotation: Quaternion::from_yaw(yaw),
        }
    }
}

ros_message! {
    /// `geometry_msgs/TransformStamped`: `header.frame_id` → `child_frame_id`.
    TransformStamped in "geometry_msgs" {
        header: Header = "std_msgs/Header",
        child_frame_id: String = "string",
        transform: Transform = "geometry_msgs/Transform",
    }
}

ros_message! {
    /// `geometry_msgs/PoseWithCovariance`.
    PoseWithCovariance in "geometry_msgs" {
        pose: Pose = "geometry_msgs/Pose",
        covariance: Covariance = "float64[36]",
    }
}

ros_message! {
    /// `geometry_msgs/TwistWithCovariance`.
    TwistWithCovariance in "geometry_msgs" {
        twist: Twist = "geometry_msgs/Twist",
        covariance: Covariance = "float64[36]",
    }
}

ros_message! {
    /// `geometry_msgs/PoseWithCovarianceStamped`.
    PoseWithCovarianceStamped in "geometry_msgs" {
        header: Header = "std_msgs/Header",
        pose: PoseWithCovariance = "geometry_msgs/PoseWithCovariance",
    }
}

ros_message! {
    /// `geometry_msgs/PoseArray`.
    PoseArray in "geometry_msgs" {
        header: Header = "std_msgs/Header",
        poses: Vec<Pose> = "geometry_msgs/Pose[]",
    }
}
