//! The observer's motion in the orchestration: the IMU the caller gives ([`Tracker::push_imu`])
//! and the background's image velocity the prediction moves with.

use super::Tracker;
use crate::config::EgoMotionSource;
use crate::ego_motion::image_velocity;
use crate::imu::{ImuCalibration, ImuRejected, ImuSample};
use crate::packet::EventPacket;

impl Tracker {
    /// Gives the tracker the observer's IMU: the camera its rotation is seen through, the
    /// IMU's mounting and its clock offset. Forgets the samples pushed before. From then on,
    /// unless `ego_motion.source` is `events`, a packet that [`Self::push_imu`]'s samples cover
    /// takes the background's image motion from the gyro instead of the events.
    pub fn set_imu_calibration(&mut self, calibration: ImuCalibration) {
        self.gyro.set_calibration(calibration);
    }

    /// One IMU sample, in time order; push the samples up to a packet's end before
    /// [`Self::process`] takes it. The tracker keeps the latest 256 in a fixed ring (no
    /// allocation).
    ///
    /// # Errors
    /// Without a calibration ([`Self::set_imu_calibration`]), for a NaN or infinite gyro value,
    /// or a time (after the calibration's offset) that is not after the previous sample's; the
    /// sample is then not taken and the tracker is unchanged.
    pub fn push_imu(&mut self, sample: &ImuSample) -> Result<(), ImuRejected> {
        self.gyro.push(sample)
    }

    /// The IMU calibration [`Self::set_imu_calibration`] gave, if any.
    #[must_use]
    pub fn imu_calibration(&self) -> Option<&ImuCalibration> {
        self.gyro.calibration()
    }

    /// The background's image velocity the prediction moves with, px/s (the one the last
    /// packet's ego-motion test used), when the ego-motion stage runs and
    /// `ego_motion.compensate_prediction` is on.
    pub(super) fn compensation(&self) -> Option<(f32, f32)> {
        let on = self.config.ablation.ego_motion && self.config.ego_motion.compensate_prediction;
        on.then(|| self.ego.last_velocity()).flatten()
    }

    /// The image velocity the observer's rotation gives the background at `at` over the
    /// packet, px/s, from the gyro samples that cover it (`None`: no IMU, a gap, or
    /// `ego_motion.source = events`).
    pub(super) fn imu_velocity(
        &self,
        packet: &EventPacket<'_>,
        at: (f32, f32),
    ) -> Option<(f32, f32)> {
        if self.config.ego_motion.source == EgoMotionSource::Events {
            return None;
        }
        let camera = self.gyro.calibration()?.camera;
        let omega = self.gyro.mean_rate(
            packet.start_micros(),
            packet.end_micros(),
            self.config.ego_motion.imu_max_gap_micros,
        )?;
        Some(image_velocity(
            camera.focal_px as f32,
            (camera.principal_px.0 as f32, camera.principal_px.1 as f32),
            at,
            omega,
        ))
    }
}
