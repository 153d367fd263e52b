//! # khepera
//!
//! Drive a Khepera II mobile robot over its serial line, emulate it when no robot is at hand
//! (`khepera-emu`), and map an unknown arena with FastSLAM.
//!
//! The wire format lives in [`khepera_protocol`]; this crate holds the client (the bridge),
//! the FastSLAM engine, the SLAM controller and the `khepera` command-line tool.

pub use khepera_protocol as protocol;

pub mod client;

pub mod experiments;
pub mod fastslam;
pub mod plot;
pub mod slam;
