//! The ROS 2 layer's errors.

/// What can go wrong creating the node, publishing or recording.
#[derive(Debug, thiserror::Error)]
pub enum Ros2Error {
    /// `ROS_DOMAIN_ID` is not a domain number.
    #[error("ROS_DOMAIN_ID={0:?} is not a domain id (0..=232)")]
    Domain(String),
    /// A node, topic or namespace name ROS 2 does not accept.
    #[error("bad ROS 2 name {name:?}: {problem}")]
    Name {
        /// The name.
        name: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The DDS participant, a topic, a publisher or a subscription could not be created.
    #[error("creating {what}: {problem}")]
    Create {
        /// What was being created.
        what: String,
        /// The middleware's error.
        problem: String,
    },
    /// A message could not be CDR-encoded.
    #[error("encoding a {type_name} as CDR: {problem}")]
    Encode {
        /// The message type.
        type_name: String,
        /// The encoder's error.
        problem: String,
    },
    /// The link to the robot failed for good (the robot node stops).
    #[error("the robot link failed: {0}")]
    Link(#[from] crate::client::ClientError),
    /// The MCAP file could not be written.
    #[error("recording to {path}: {problem}")]
    Record {
        /// The file.
        path: String,
        /// The writer's error.
        problem: String,
    },
}

/// The ROS 2 layer's result.
pub type Result<T> = std::result::Result<T, Ros2Error>;
