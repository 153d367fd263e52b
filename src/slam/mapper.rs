//! Which filter the controller runs (`--mapper landmarks|grid`): the report's landmark FastSLAM
//! on one range-bearing sighting per step, or grid FastSLAM on all eight IR readings.

use nalgebra::Matrix3;
use rand::Rng;

use crate::fastslam::grid::{GridConfig, GridGeometry, GridSlam, OccupancyGrid};
use crate::fastslam::{FastSlam, Pose, StepInfo, WheelTravel};

use super::grid::ir::IrBeams;
use super::motion::SlipDrive;
use super::sensor::AveragedReading;

/// The grid mapper's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSettings {
    /// Cell side, mm.
    pub resolution_mm: f64,
    /// The map covers ±this around the start, mm.
    pub extent_mm: f64,
    /// Exponent on the IR likelihood (the eight readings are not independent: their cones
    /// overlap and share the pose error), 0..1.
    pub likelihood_exponent: f64,
    /// Extra N readings taken at rest after each move (averaged with the one that saw the move
    /// end), so the map is built from where the robot stopped, not from along the move.
    pub rest_samples: usize,
    /// The particles' assumed differential wheel-gain errors are spread over ±this
    /// ([`GridConfig::gain_spread`]).
    pub gain_spread: f64,
    /// Their random walk per √mm of travel ([`GridConfig::gain_walk`]).
    pub gain_walk: f64,
}

impl Default for GridSettings {
    fn default() -> Self {
        GridSettings {
            resolution_mm: 10.0,
            extent_mm: 2000.0,
            likelihood_exponent: 0.2,
            rest_samples: 2,
            gain_spread: 0.03,
            gain_walk: 1e-4,
        }
    }
}

/// The mapper chosen for a run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum MapperConfig {
    /// The report's landmark FastSLAM (range-bearing sightings from a sensor model).
    #[default]
    Landmarks,
    /// Grid FastSLAM on the eight IR readings.
    Grid(GridSettings),
}

impl MapperConfig {
    /// The name as on the command line.
    pub fn name(&self) -> &'static str {
        match self {
            MapperConfig::Landmarks => "landmarks",
            MapperConfig::Grid(_) => "grid",
        }
    }
}

/// The grid filter the controller runs.
pub type IrGridSlam = GridSlam<SlipDrive, IrBeams>;

/// The running filter.
#[derive(Debug)]
pub enum Mapper {
    /// Landmark FastSLAM.
    Landmarks(Box<FastSlam<SlipDrive>>),
    /// Grid FastSLAM.
    Grid(Box<IrGridSlam>),
}

/// The grid filter for `settings`, with `particles` and `resample`, starting at the origin.
pub fn grid_filter(
    motion: SlipDrive,
    settings: &GridSettings,
    particles: usize,
    resample: crate::fastslam::ResampleMode,
) -> Result<IrGridSlam, String> {
    if !(settings.resolution_mm >= 1.0 && settings.resolution_mm <= 100.0) {
        return Err(format!(
            "grid resolution {} mm is not in 1..=100",
            settings.resolution_mm
        ));
    }
    if !(settings.extent_mm >= 100.0 && settings.extent_mm <= 20_000.0) {
        return Err(format!(
            "grid extent {} mm is not in 100..=20000",
            settings.extent_mm
        ));
    }
    let config = GridConfig {
        particles,
        resample,
        geometry: GridGeometry::centred(0.0, 0.0, settings.extent_mm, settings.resolution_mm),
        likelihood_exponent: settings.likelihood_exponent,
        gain_spread: settings.gain_spread,
        gain_walk: settings.gain_walk,
    };
    GridSlam::new(motion, IrBeams::default(), config, Pose::new(0.0, 0.0, 0.0))
        .map_err(|e| e.to_string())
}

impl Mapper {
    /// The weighted-mean pose.
    pub fn mean_pose(&self) -> Pose {
        match self {
            Mapper::Landmarks(s) => s.mean_pose(),
            Mapper::Grid(s) => s.mean_pose(),
        }
    }

    /// The particles' pose covariance.
    pub fn pose_covariance(&self) -> Matrix3<f64> {
        match self {
            Mapper::Landmarks(s) => s.pose_covariance(),
            Mapper::Grid(s) => s.pose_covariance(),
        }
    }

    /// Every particle's pose with its normalised weight.
    pub fn poses(&self) -> Vec<(Pose, f64)> {
        match self {
            Mapper::Landmarks(s) => s
                .particles()
                .iter()
                .zip(s.weights())
                .map(|(p, w)| (p.pose, w))
                .collect(),
            Mapper::Grid(s) => s
                .particles()
                .iter()
                .map(|p| (p.pose, p.log_weight.exp()))
                .collect(),
        }
    }

    /// A grid step on the reading taken at rest; `None` for the landmark mapper.
    pub fn grid_step<R: Rng + ?Sized>(
        &mut self,
        travel: &WheelTravel,
        reading: &AveragedReading,
        rng: &mut R,
    ) -> Option<StepInfo> {
        match self {
            Mapper::Grid(s) => Some(s.step(travel, (reading.samples > 0).then_some(reading), rng)),
            Mapper::Landmarks(_) => None,
        }
    }

    /// The most likely map (the best particle's grid), for the grid mapper.
    pub fn best_grid(&self) -> Option<&OccupancyGrid> {
        match self {
            Mapper::Grid(s) => Some(&s.best_particle().map),
            Mapper::Landmarks(_) => None,
        }
    }

    /// Bytes the grid particles' cells take (0 for landmarks).
    pub fn map_bytes(&self) -> usize {
        match self {
            Mapper::Grid(s) => s.map_bytes(),
            Mapper::Landmarks(_) => 0,
        }
    }
}
