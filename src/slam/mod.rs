//! # The SLAM controller
//!
//! FastSLAM on a Khepera through its serial line: the same code drives `khepera-emu`'s pty or a
//! robot on `/dev/ttyUSB0`. Per step of a [`plan`] the controller commands the move (C with the
//! report's J profile), polls K and reads N while the robot moves, averages the readings, turns
//! them into a range-bearing measurement with a [`sensor`] model and runs a FastSLAM step whose
//! motion input is the encoder increments (H), not the plan.
//!
//! Modules: [`plan`] (the report's paths and plan files), [`sensor`] (weighted, look-up table,
//! likelihood), [`world`] and [`score`] (ground truth and scores).

pub mod controller;
pub mod explore;
pub mod grid;
mod link;
pub mod mapper;
pub mod motion;
mod moves;
pub mod output;
pub mod plan;
pub mod plots;
pub mod score;
pub mod sensor;
pub mod session;
pub mod timing;
pub mod world;
