//! The one pinhole camera of the workspace: the pixel array, the focal length and the principal
//! point. The streaming front turns estimates into bearings with it; the simulator projects
//! its scenes with it.
//!
//! Camera frame: x right, y down, z forward (metres). A point `(X, Y, Z)` projects to
//! `u = u0 + f·X/Z`, `v = v0 + f·Y/Z` in sensor pixels (the sensor space of this crate, where
//! pixel `(x, y)` covers `[x, x+1) × [y, y+1)`, so the principal point of a 1280×720 sensor at
//! its centre is `(640, 360)`). Small camera rotations (yaw ψ, pitch θ, radians) shift the whole
//! image by `(−f·ψ, −f·θ)`. Everything is in f64: projections are exact to well under a
//! thousandth of a pixel.

use crate::geometry::SensorGeometry;

/// Pixel pitch of the Sony IMX636 (Prophesee EVK4 HD), metres.
pub const IMX636_PIXEL_PITCH_M: f64 = 4.86e-6;

/// A pinhole camera: the pixel array, the focal length and the principal point, px.
///
/// # Examples
/// ```
/// use fsft_core::CameraIntrinsics;
///
/// let camera = CameraIntrinsics::EVK4_HD_12MM;
/// // A point 1 m right of the axis at 100 m lands f/100 px right of the centre.
/// let (u, v) = camera.project((1.0, 0.0, 100.0), (0.0, 0.0));
/// assert!((u - (640.0 + camera.focal_px / 100.0)).abs() < 1e-9 && v == 360.0);
/// // And its bearing is atan(1/100) to the right.
/// let (azimuth, elevation) = camera.bearing(u, v);
/// assert!((azimuth - 0.01f64.atan()).abs() < 1e-12 && elevation == 0.0);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CameraIntrinsics {
    /// The pixel array.
    pub sensor: SensorGeometry,
    /// Focal length, px (focal length / pixel pitch).
    pub focal_px: f64,
    /// Principal point `(u0, v0)`, sensor px.
    pub principal_px: (f64, f64),
}

impl CameraIntrinsics {
    /// A camera of focal length `focal_px` (px) over `sensor` with the principal point at the
    /// sensor's centre, what a calibration-free caller assumes.
    #[must_use]
    pub fn centred(sensor: SensorGeometry, focal_px: f64) -> Self {
        Self {
            sensor,
            focal_px,
            principal_px: (
                f64::from(sensor.width) / 2.0,
                f64::from(sensor.height) / 2.0,
            ),
        }
    }

    /// The AE-UAV camera: Prophesee EVK4 HD (IMX636, 4.86 µm pixels, 1280 × 720) behind a
    /// 12 mm lens: `f = 12 mm / 4.86 µm ≈ 2469 px`, principal point at the sensor centre.
    pub const EVK4_HD_12MM: Self = Self {
        sensor: SensorGeometry::EVK4_HD,
        focal_px: 12.0e-3 / IMX636_PIXEL_PITCH_M,
        principal_px: (640.0, 360.0),
    };

    /// Bearing of pixel `(u, v)` in the camera frame, rad: azimuth positive to the right,
    /// elevation positive up.
    #[must_use]
    pub fn bearing(&self, u: f64, v: f64) -> (f64, f64) {
        (
            ((u - self.principal_px.0) / self.focal_px).atan(),
            ((self.principal_px.1 - v) / self.focal_px).atan(),
        )
    }

    /// Rates of the bearing of a point at `(u, v)` moving at `(du, dv)` px/s, rad/s.
    #[must_use]
    pub fn bearing_rate(&self, (u, v): (f64, f64), (du, dv): (f64, f64)) -> (f64, f64) {
        let (a, b) = (
            (u - self.principal_px.0) / self.focal_px,
            (self.principal_px.1 - v) / self.focal_px,
        );
        (
            du / self.focal_px / (1.0 + a * a),
            -dv / self.focal_px / (1.0 + b * b),
        )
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

impl Default for CameraIntrinsics {
    fn default() -> Self {
        Self::EVK4_HD_12MM
    }
}

#[cfg(test)]
mod tests {
    use super::CameraIntrinsics;

    #[test]
    fn bearings_follow_the_pinhole_model() {
        let c = CameraIntrinsics::EVK4_HD_12MM;
        assert_eq!(c.bearing(640.0, 360.0), (0.0, 0.0));
        let (az, el) = c.bearing(640.0 + c.focal_px, 360.0 - c.focal_px);
        assert!((az - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        assert!((el - std::f64::consts::FRAC_PI_4).abs() < 1e-12);
        // At the centre, 1 focal length per second is 1 rad/s.
        let (daz, del) = c.bearing_rate((640.0, 360.0), (c.focal_px, c.focal_px));
        assert!((daz - 1.0).abs() < 1e-12 && (del + 1.0).abs() < 1e-12);
    }

    #[test]
    fn the_evk4_camera_is_centred_on_its_sensor() {
        let c = CameraIntrinsics::EVK4_HD_12MM;
        let (w, h) = (f64::from(c.sensor.width), f64::from(c.sensor.height));
        assert_eq!(c.principal_px, (w / 2.0, h / 2.0));
        assert!((c.focal_px - 2469.1).abs() < 0.1);
    }
}
