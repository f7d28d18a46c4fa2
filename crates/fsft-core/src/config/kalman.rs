//! The Kalman filter's parameters (the motion model shared by both pathways).

use super::check::positive;
use crate::error::ConfigError;

/// The motion model of the Kalman filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum MotionModel {
    /// `[x, y, vx, vy]`, white acceleration noise (the paper's).
    ConstantVelocity,
    /// `[x, y, vx, vy, ax, ay]`, white jerk noise: follows turns and evasive manoeuvres.
    ConstantAcceleration,
}

/// The Kalman filter.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct KalmanConfig {
    /// Initial position standard deviation, px. Default 2.
    pub initial_position_std_px: f32,
    /// Initial velocity standard deviation, px/s. Default 150.
    pub initial_velocity_std_px_per_s: f32,
    /// White-noise acceleration standard deviation, px/s². Default 1500.
    pub acceleration_std_px_per_s2: f32,
    /// Measurement standard deviation, px. Default 2.
    pub measurement_std_px: f32,
    /// Motion model. Default constant velocity.
    pub motion_model: MotionModel,
    /// Constant acceleration only: initial acceleration standard deviation, px/s². Default 500.
    pub initial_acceleration_std_px_per_s2: f32,
    /// Constant acceleration only: white-noise jerk standard deviation, px/s³. Default 5 000.
    pub jerk_std_px_per_s3: f32,
}

impl KalmanConfig {
    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter that is not finite or out of its range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = self;
        positive("kalman.initial_position_std_px", k.initial_position_std_px)?;
        positive(
            "kalman.initial_velocity_std_px_per_s",
            k.initial_velocity_std_px_per_s,
        )?;
        positive(
            "kalman.acceleration_std_px_per_s2",
            k.acceleration_std_px_per_s2,
        )?;
        positive("kalman.measurement_std_px", k.measurement_std_px)?;
        positive(
            "kalman.initial_acceleration_std_px_per_s2",
            k.initial_acceleration_std_px_per_s2,
        )?;
        positive("kalman.jerk_std_px_per_s3", k.jerk_std_px_per_s3)?;
        Ok(())
    }

    /// The initial standard deviations by derivative order (position, velocity, acceleration).
    #[must_use]
    pub fn initial_stds(&self) -> [f32; 3] {
        [
            self.initial_position_std_px,
            self.initial_velocity_std_px_per_s,
            self.initial_acceleration_std_px_per_s2,
        ]
    }

    /// A filter at `position_px` for this configuration.
    #[must_use]
    pub(crate) fn filter(&self, position_px: (f32, f32)) -> crate::kalman::MotionFilter {
        use crate::kalman::{ConstantAccelerationKalman, ConstantVelocityKalman, MotionFilter};
        let stds = self.initial_stds();
        match self.motion_model {
            MotionModel::ConstantVelocity => {
                MotionFilter::Velocity(ConstantVelocityKalman::with_stds(
                    position_px,
                    &stds[..2],
                    self.acceleration_std_px_per_s2,
                    self.measurement_std_px,
                ))
            }
            MotionModel::ConstantAcceleration => {
                MotionFilter::Acceleration(ConstantAccelerationKalman::with_stds(
                    position_px,
                    &stds,
                    self.jerk_std_px_per_s3,
                    self.measurement_std_px,
                ))
            }
        }
    }
}

impl Default for KalmanConfig {
    fn default() -> Self {
        Self {
            initial_position_std_px: 2.0,
            initial_velocity_std_px_per_s: 150.0,
            acceleration_std_px_per_s2: 1500.0,
            measurement_std_px: 2.0,
            motion_model: MotionModel::ConstantVelocity,
            initial_acceleration_std_px_per_s2: 500.0,
            jerk_std_px_per_s3: 5_000.0,
        }
    }
}
