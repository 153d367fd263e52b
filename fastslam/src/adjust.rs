//! Changing a running filter: models and noise between steps, an initial pose uncertainty.

use nalgebra::Matrix3;
use rand::Rng;

use super::config::Algorithm;
use super::filter::FastSlam;
use super::geometry::sample_gaussian3;
use super::measurement::RangeBearing;
use super::motion::MotionModel;
use super::FastSlamError;

impl<M: MotionModel> FastSlam<M> {
    /// The motion model, to change its noise (or anything else) between steps.
    pub fn motion_mut(&mut self) -> &mut M {
        &mut self.motion
    }

    /// Replaces the sensor model between steps (for example a new measurement noise); its
    /// covariance must be positive definite.
    pub fn set_sensor(&mut self, sensor: RangeBearing) -> Result<(), FastSlamError> {
        check_sensor(&sensor)?;
        self.sensor = sensor;
        Ok(())
    }

    /// Spreads the particles by an initial pose uncertainty `cov` (x, y, θ): FastSLAM 1.0 draws
    /// each particle's pose from `N(pose, cov)`; FastSLAM 2.0 adds `cov` to each particle's
    /// pending pose covariance, which its proposal combines with the next update's measurements
    /// (and which [`pose_covariance`](Self::pose_covariance) includes until then). Call it before
    /// the first step; a `cov` that is not finite and positive semi-definite is an error.
    pub fn add_pose_uncertainty<R: Rng + ?Sized>(
        &mut self,
        cov: &Matrix3<f64>,
        rng: &mut R,
    ) -> Result<(), FastSlamError> {
        let sym = (cov + cov.transpose()) * 0.5;
        let psd = sym.symmetric_eigenvalues().iter().all(|&e| e >= -1e-12);
        if !sym.iter().all(|v| v.is_finite()) || !psd {
            return Err(FastSlamError::InvalidConfig(format!(
                "the initial pose covariance must be finite and positive semi-definite, got {cov:?}"
            )));
        }
        match self.config.algorithm {
            Algorithm::FastSlam1 => {
                for p in &mut self.particles {
                    p.pose = sample_gaussian3(&p.pose, &sym, rng);
                }
            }
            Algorithm::FastSlam2 => {
                for p in &mut self.particles {
                    p.pose_cov += sym;
                }
            }
        }
        Ok(())
    }
}

/// Checks that a sensor's covariance is positive definite and its field of view and occlusion
/// radius are sane.
pub(crate) fn check_sensor(sensor: &RangeBearing) -> Result<(), FastSlamError> {
    if sensor.r.cholesky().is_none() {
        return Err(FastSlamError::InvalidConfig(format!(
            "the measurement covariance R must be positive definite, got {:?}",
            sensor.r
        )));
    }
    if let Some(fov) = &sensor.field_of_view {
        fov.validate()?;
    }
    if !(sensor.occlusion_radius >= 0.0 && sensor.occlusion_radius.is_finite()) {
        return Err(FastSlamError::InvalidConfig(format!(
            "the sensor's occlusion radius must be finite and >= 0, got {}",
            sensor.occlusion_radius
        )));
    }
    Ok(())
}
