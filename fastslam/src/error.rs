//! The engine's error type.

/// Errors from building or running a filter.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FastSlamError {
    /// A configuration value is out of range; the message names it.
    #[error("invalid FastSLAM configuration: {0}")]
    InvalidConfig(String),
}
