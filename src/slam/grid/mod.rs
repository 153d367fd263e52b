//! Grid SLAM on the Khepera: the IR sensors as a [`crate::fastslam::grid::GridSensor`]
//! ([`ir`]), the map's files ([`export`]) and its score against the world ([`score`]).

pub mod export;
pub mod ir;
pub mod score;
