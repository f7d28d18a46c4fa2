//! The observer's camera: a pinhole with the EVK4 HD's pixel array behind a 12 mm lens.
//!
//! Camera frame: x right, y down, z forward (metres). A point `(X, Y, Z)` projects to
//! `u = cx + f·X/Z`, `v = cy + f·Y/Z` in sensor pixels (the sensor space of `fsft-core`, where
//! pixel `(x, y)` covers `[x, x+1) × [y, y+1)`, so the principal point of a 1280×720 sensor is
//! `(640, 360)`). Small camera rotations (yaw ψ, pitch θ, radians) shift the whole image by
//! `(−f·ψ, −f·θ)`.

use fsft_core::SensorGeometry;
use serde::{Deserialize, Serialize};

/// Pixel pitch of the Sony IMX636 (Prophesee EVK4 HD), metres.
pub const IMX636_PIXEL_PITCH_M: f64 = 4.86e-6;

/// Pinhole intrinsics in pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// The pixel array.
    pub sensor: SensorGeometry,
    /// Focal length, pixels.
    pub focal_px: f64,
    /// Principal point, sensor pixels.
    pub principal_px: (f64, f64),
}

impl Camera {
    /// The AE-UAV camera: EVK4 HD (1280×720, 4.86 µm pixels) with a 12 mm lens: f ≈ 2469 px.
    #[must_use]
    pub fn evk4_12mm() -> Self {
        let sensor = SensorGeometry::EVK4_HD;
        Self {
            sensor,
            focal_px: 12e-3 / IMX636_PIXEL_PITCH_M,
            principal_px: (
                f64::from(sensor.width) / 2.0,
                f64::from(sensor.height) / 2.0,
            ),
        }
    }

    /// Projects a camera-frame point (metres) seen through a camera turned by `(yaw, pitch)`
    /// radians, to sensor pixels.
    #[must_use]
    pub fn project(&self, point_m: (f64, f64, f64), yaw_pitch_rad: (f64, f64)) -> (f64, f64) {
        let (x, y, z) = point_m;
        (
            self.principal_px.0 + self.focal_px * (x / z - yaw_pitch_rad.0),
            self.principal_px.1 + self.focal_px * (y / z - yaw_pitch_rad.1),
        )
    }

    /// Pixels per metre at range `z_m`.
    #[must_use]
    pub fn px_per_m(&self, z_m: f64) -> f64 {
        self.focal_px / z_m
    }
}
