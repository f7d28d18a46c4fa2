//! Inertial samples of the observer's IMU and the rotation that takes them into the camera frame.
//!
//! An [`ImuSample`] is what a 6-axis IMU (gyroscope and accelerometer, e.g. an MPU-6000 or a
//! BMI088) reports at one instant, in the IMU's own axes and SI units. [`CameraFromImu`] is the
//! fixed mounting rotation that expresses those vectors in the camera frame of this crate
//! (x right, y down, z forward: the frame in which a rotation rate `ω` moves the image by
//! `u̇ ≈ −f·ω_y`, `v̇ ≈ f·ω_x` near the principal point, small angles).
//!
//! Readers (`aeuav-io`: CSV, AEDAT 4.0 `IMUS`, ROS 2 `sensor_msgs/msg/Imu`) and the simulator
//! (`aeuav-sim`) produce these samples; nothing here allocates.
//!
//! # Examples
//! ```
//! use fsft_core::{CameraFromImu, ImuSample};
//!
//! // A level FLU body IMU turning left (yaw rate +0.5 rad/s about its z up axis)...
//! let sample = ImuSample {
//!     timestamp_micros: 5_000,
//!     gyro_rad_per_sec: [0.0, 0.0, 0.5],
//!     accel_m_per_sec2: [0.0, 0.0, 9.81],
//! };
//! let camera_from_imu = CameraFromImu::FLU_BODY;
//! // ...turns the camera about its y (down) axis the other way, and gravity's reaction points up
//! // (−y) in the camera frame.
//! assert_eq!(camera_from_imu.apply(sample.gyro_rad_per_sec), [0.0, -0.5, 0.0]);
//! assert_eq!(camera_from_imu.apply(sample.accel_m_per_sec2), [0.0, -9.81, 0.0]);
//! ```

/// Largest deviation from orthonormality (any entry of `RᵀR − I`) and from a determinant of +1
/// that [`CameraFromImu::from_rows`] accepts (an `f32` rotation written with 6 or 7 significant
/// digits is well inside it).
pub const ROTATION_TOLERANCE: f32 = 1e-4;

/// One sample of a 6-axis IMU, in the IMU's own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct ImuSample {
    /// Sample time on the IMU's clock, µs (the same clock as the events when the recording
    /// shares it; readers report what the file stores).
    pub timestamp_micros: i64,
    /// Angular rate about the IMU's x, y, z axes, rad/s (right-handed).
    pub gyro_rad_per_sec: [f32; 3],
    /// Specific force along the IMU's x, y, z axes, m/s²: the acceleration minus gravity, so an
    /// IMU at rest reads +9.81 along its up axis.
    pub accel_m_per_sec2: [f32; 3],
}

impl ImuSample {
    /// Whether all six values are finite (neither NaN nor infinite).
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.gyro_rad_per_sec
            .iter()
            .chain(&self.accel_m_per_sec2)
            .all(|v| v.is_finite())
    }
}

/// A rotation that is not one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ImuFrameError {
    /// The matrix is not orthonormal with determinant +1 (within [`ROTATION_TOLERANCE`]).
    #[error(
        "camera-from-IMU matrix {rows:?} is not a rotation: orthonormality error {orthonormality_error}, determinant {determinant}"
    )]
    NotARotation {
        /// The rows given.
        rows: [[f32; 3]; 3],
        /// Largest entry of `|RᵀR − I|`.
        orthonormality_error: f32,
        /// Its determinant.
        determinant: f32,
    },
}

/// The fixed rotation from the IMU's axes to the camera's (x right, y down, z forward):
/// `v_camera = R · v_imu`, with `R` stored by rows.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "[[f32; 3]; 3]", into = "[[f32; 3]; 3]")
)]
pub struct CameraFromImu {
    rows: [[f32; 3]; 3],
}

impl CameraFromImu {
    /// The IMU's axes are the camera's.
    pub const IDENTITY: Self = Self {
        rows: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// A body IMU with x forward, y left, z up (ROS REP 103 FLU) behind a camera looking
    /// forward: camera x (right) = −IMU y, camera y (down) = −IMU z, camera z (forward) = IMU x.
    pub const FLU_BODY: Self = Self {
        rows: [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]],
    };

    /// The rotation with these rows.
    ///
    /// # Errors
    /// [`ImuFrameError::NotARotation`] when the rows are not orthonormal with determinant +1
    /// within [`ROTATION_TOLERANCE`] (a reflection, a scaled or a sheared matrix, NaN).
    pub fn from_rows(rows: [[f32; 3]; 3]) -> Result<Self, ImuFrameError> {
        let mut orthonormality_error = 0f32;
        for i in 0..3 {
            for j in 0..3 {
                let dot: f32 = (0..3).map(|k| rows[k][i] * rows[k][j]).sum();
                let expected = if i == j { 1.0 } else { 0.0 };
                orthonormality_error = orthonormality_error.max((dot - expected).abs());
            }
        }
        let [a, b, c] = rows;
        let determinant = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
            + a[2] * (b[0] * c[1] - b[1] * c[0]);
        // Written so that NaN fails.
        let is_rotation = orthonormality_error <= ROTATION_TOLERANCE
            && (determinant - 1.0).abs() <= ROTATION_TOLERANCE;
        if is_rotation {
            Ok(Self { rows })
        } else {
            Err(ImuFrameError::NotARotation {
                rows,
                orthonormality_error,
                determinant,
            })
        }
    }

    /// The rows of `R`.
    #[must_use]
    pub const fn rows(&self) -> [[f32; 3]; 3] {
        self.rows
    }

    /// `R · v`: an IMU-frame vector in the camera frame.
    #[must_use]
    pub fn apply(&self, v_imu: [f32; 3]) -> [f32; 3] {
        self.rows
            .map(|r| r[0] * v_imu[0] + r[1] * v_imu[1] + r[2] * v_imu[2])
    }

    /// `Rᵀ · v`: a camera-frame vector in the IMU frame.
    #[must_use]
    pub fn apply_inverse(&self, v_camera: [f32; 3]) -> [f32; 3] {
        let r = &self.rows;
        [0, 1, 2].map(|j| r[0][j] * v_camera[0] + r[1][j] * v_camera[1] + r[2][j] * v_camera[2])
    }
}

impl Default for CameraFromImu {
    /// [`CameraFromImu::FLU_BODY`].
    fn default() -> Self {
        Self::FLU_BODY
    }
}

impl TryFrom<[[f32; 3]; 3]> for CameraFromImu {
    type Error = ImuFrameError;

    fn try_from(rows: [[f32; 3]; 3]) -> Result<Self, ImuFrameError> {
        Self::from_rows(rows)
    }
}

impl From<CameraFromImu> for [[f32; 3]; 3] {
    fn from(r: CameraFromImu) -> Self {
        r.rows
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // axis permutations are exact
mod tests {
    use super::*;

    #[test]
    fn flu_body_maps_the_axes_and_inverts() {
        let r = CameraFromImu::FLU_BODY;
        assert_eq!(r.apply([1.0, 0.0, 0.0]), [0.0, 0.0, 1.0], "forward");
        assert_eq!(r.apply([0.0, 1.0, 0.0]), [-1.0, 0.0, 0.0], "left");
        assert_eq!(r.apply([0.0, 0.0, 1.0]), [0.0, -1.0, 0.0], "up");
        let v = [0.3, -1.2, 2.5];
        assert_eq!(r.apply_inverse(r.apply(v)), v);
        assert_eq!(CameraFromImu::from_rows(r.rows()), Ok(r));
    }

    #[test]
    fn reflections_scalings_and_nan_are_not_rotations() {
        let reflection = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let scaled = [[1.01, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let nan = [[f32::NAN, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for rows in [reflection, scaled, nan] {
            assert!(
                matches!(
                    CameraFromImu::from_rows(rows),
                    Err(ImuFrameError::NotARotation { .. })
                ),
                "{rows:?}"
            );
        }
        // A small rotation about x written with 7 digits passes.
        let (s, c) = 0.1f32.sin_cos();
        assert!(CameraFromImu::from_rows([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]]).is_ok());
    }

    #[test]
    fn non_finite_samples_are_flagged() {
        let mut sample = ImuSample {
            timestamp_micros: 0,
            gyro_rad_per_sec: [0.0; 3],
            accel_m_per_sec2: [0.0, 0.0, 9.81],
        };
        assert!(sample.is_finite());
        sample.accel_m_per_sec2[1] = f32::INFINITY;
        assert!(!sample.is_finite());
    }
}
