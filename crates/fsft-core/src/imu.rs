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

/// How the tracker turns gyro samples into the image motion the observer's rotation induces.
///
/// # Examples
/// ```
/// use fsft_core::{BoundingBox, CameraIntrinsics, ImuCalibration, ImuSample, SensorGeometry, Tracker, TrackerConfig};
///
/// let sensor = SensorGeometry::EVK4_HD;
/// let init = BoundingBox { cx: 640.0, cy: 360.0, w: 40.0, h: 30.0 };
/// let mut tracker = Tracker::new(TrackerConfig::default(), sensor, init)?;
/// tracker.set_imu_calibration(ImuCalibration::new(CameraIntrinsics::EVK4_HD_12MM));
/// tracker.push_imu(&ImuSample {
///     timestamp_micros: 5_000,
///     gyro_rad_per_sec: [0.0, 0.0, 0.1],
///     accel_m_per_sec2: [0.0, 0.0, 9.81],
/// })?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuCalibration {
    /// The camera the image motion is computed for.
    pub camera: crate::CameraIntrinsics,
    /// The IMU's mounting.
    pub camera_from_imu: CameraFromImu,
    /// Added to every sample's time to put it on the events' clock, µs.
    pub time_offset_micros: i64,
}

impl ImuCalibration {
    /// `camera` with the IMU mounted as a FLU body frame ([`CameraFromImu::FLU_BODY`]) on the
    /// events' clock.
    #[must_use]
    pub const fn new(camera: crate::CameraIntrinsics) -> Self {
        Self {
            camera,
            camera_from_imu: CameraFromImu::FLU_BODY,
            time_offset_micros: 0,
        }
    }
}

/// A sample the tracker did not take.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum ImuRejected {
    /// No [`ImuCalibration`] was given (`Tracker::set_imu_calibration`).
    #[error("IMU sample at {timestamp_micros} µs: the tracker has no IMU calibration")]
    NoCalibration {
        /// The sample's time, µs.
        timestamp_micros: i64,
    },
    /// A NaN or infinite gyro value.
    #[error("IMU sample at {timestamp_micros} µs: a gyro value is not finite")]
    NonFinite {
        /// The sample's time, µs.
        timestamp_micros: i64,
    },
    /// A time that does not move forward.
    #[error(
        "IMU sample at {timestamp_micros} µs is not after the previous one at {previous_micros} µs"
    )]
    OutOfOrder {
        /// The sample's time (events' clock), µs.
        timestamp_micros: i64,
        /// The previous sample's, µs.
        previous_micros: i64,
    },
}

/// Samples the gyro ring holds: 1.28 s at 200 Hz, 0.26 s at 1 kHz (a packet needs only the
/// samples of its own span).
pub(crate) const GYRO_RING_CAPACITY: usize = 256;

/// The latest gyro samples in the camera frame, on the events' clock: a fixed ring, filled by
/// `Tracker::push_imu` and read once per packet.
#[derive(Clone, Debug)]
pub(crate) struct GyroRing {
    calibration: Option<ImuCalibration>,
    times: [i64; GYRO_RING_CAPACITY],
    rates: [[f32; 3]; GYRO_RING_CAPACITY],
    /// Index of the next write.
    head: usize,
    len: usize,
}

impl GyroRing {
    pub(crate) fn new() -> Self {
        Self {
            calibration: None,
            times: [0; GYRO_RING_CAPACITY],
            rates: [[0.0; 3]; GYRO_RING_CAPACITY],
            head: 0,
            len: 0,
        }
    }

    pub(crate) fn calibration(&self) -> Option<&ImuCalibration> {
        self.calibration.as_ref()
    }

    /// Sets the calibration and forgets the samples.
    pub(crate) fn set_calibration(&mut self, calibration: ImuCalibration) {
        self.calibration = Some(calibration);
        self.clear();
    }

    pub(crate) fn clear(&mut self) {
        self.head = 0;
        self.len = 0;
    }

    fn latest_micros(&self) -> Option<i64> {
        (self.len > 0)
            .then(|| self.times[(self.head + GYRO_RING_CAPACITY - 1) % GYRO_RING_CAPACITY])
    }

    /// Takes one sample (the oldest goes when the ring is full).
    pub(crate) fn push(&mut self, sample: &ImuSample) -> Result<(), ImuRejected> {
        let Some(calibration) = self.calibration else {
            return Err(ImuRejected::NoCalibration {
                timestamp_micros: sample.timestamp_micros,
            });
        };
        let t = sample
            .timestamp_micros
            .saturating_add(calibration.time_offset_micros);
        if !sample.gyro_rad_per_sec.iter().all(|v| v.is_finite()) {
            return Err(ImuRejected::NonFinite {
                timestamp_micros: t,
            });
        }
        if let Some(previous) = self.latest_micros()
            && t <= previous
        {
            return Err(ImuRejected::OutOfOrder {
                timestamp_micros: t,
                previous_micros: previous,
            });
        }
        self.times[self.head] = t;
        self.rates[self.head] = calibration.camera_from_imu.apply(sample.gyro_rad_per_sec);
        self.head = (self.head + 1) % GYRO_RING_CAPACITY;
        self.len = (self.len + 1).min(GYRO_RING_CAPACITY);
        Ok(())
    }

    /// The camera's mean angular rate over `[start, end]` (µs, events' clock), rad/s in the
    /// camera frame: the mean of the samples inside, else the sample nearest the middle when it
    /// is within `max_gap_micros` of it; `None` without one (a gap, or an IMU on another clock).
    pub(crate) fn mean_rate(&self, start: i64, end: i64, max_gap_micros: i64) -> Option<[f32; 3]> {
        let middle = start + (end - start) / 2;
        let (mut sum, mut n) = ([0f32; 3], 0u32);
        let mut nearest: Option<(i64, usize)> = None;
        for k in 0..self.len {
            let i = (self.head + GYRO_RING_CAPACITY - 1 - k) % GYRO_RING_CAPACITY;
            let t = self.times[i];
            if (start..=end).contains(&t) {
                for (s, r) in sum.iter_mut().zip(self.rates[i]) {
                    *s += r;
                }
                n += 1;
            }
            let distance = (t - middle).abs();
            if nearest.is_none_or(|(d, _)| distance < d) {
                nearest = Some((distance, i));
            }
            if t < start {
                // Older samples are farther from the middle still.
                break;
            }
        }
        if n > 0 {
            return Some(sum.map(|s| s / n as f32));
        }
        nearest
            .filter(|&(d, _)| d <= max_gap_micros)
            .map(|(_, i)| self.rates[i])
    }
}

#[cfg(test)]
mod ring_tests {
    use super::*;
    use crate::CameraIntrinsics;

    fn sample(t: i64, gyro: [f32; 3]) -> ImuSample {
        ImuSample {
            timestamp_micros: t,
            gyro_rad_per_sec: gyro,
            accel_m_per_sec2: [0.0, 0.0, 9.81],
        }
    }

    #[test]
    fn the_ring_averages_the_packet_span_and_refuses_bad_samples() {
        let mut ring = GyroRing::new();
        assert!(matches!(
            ring.push(&sample(0, [0.0; 3])),
            Err(ImuRejected::NoCalibration { .. })
        ));
        let mut calibration = ImuCalibration::new(CameraIntrinsics::EVK4_HD_12MM);
        calibration.camera_from_imu = CameraFromImu::IDENTITY;
        calibration.time_offset_micros = 1_000;
        ring.set_calibration(calibration);
        // 200 Hz for 2 s: more than the ring holds.
        for k in 0..400 {
            ring.push(&sample(k * 5_000, [0.0, (k % 2) as f32, 0.0]))
                .unwrap();
        }
        // Samples at 1_001_000, 1_006_000, 1_011_000, 1_016_000 (events' clock): 0, 1, 0, 1.
        let rate = ring.mean_rate(1_000_000, 1_020_000, 20_000).unwrap();
        assert!((rate[1] - 0.5).abs() < 1e-6, "{rate:?}");
        // A short packet between two samples takes the nearest one.
        assert!(ring.mean_rate(1_002_000, 1_003_000, 20_000).is_some());
        // Long before the ring's span, or after it: nothing.
        assert_eq!(ring.mean_rate(0, 10_000, 20_000), None);
        assert_eq!(ring.mean_rate(5_000_000, 5_010_000, 20_000), None);
        assert!(matches!(
            ring.push(&sample(10, [0.0; 3])),
            Err(ImuRejected::OutOfOrder { .. })
        ));
        assert!(matches!(
            ring.push(&sample(3_000_000, [f32::NAN, 0.0, 0.0])),
            Err(ImuRejected::NonFinite { .. })
        ));
    }
}
