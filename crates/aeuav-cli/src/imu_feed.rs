//! The observer's IMU for `track` and `bench`: which stream goes with an event file, its
//! calibration, and the samples handed to the tracker ahead of each packet.

use std::fmt::Write as _;
use std::path::Path;

use aeuav_io::imu::{CAMERA_FROM_IMU_METADATA_KEY, ImuReadOptions, ImuSource};
use anyhow::{Context, bail};
use fsft_core::{
    CameraFromImu, CameraIntrinsics, ImuCalibration, ImuRejected, ImuSample, SensorGeometry,
};

use crate::cli::ImuInputArgs;
use crate::values::{ImuChoice, parse_camera_from_imu};

/// An IMU stream feeding a tracker.
pub struct ImuFeed {
    source: Box<dyn ImuSource>,
    /// Decoded samples not yet handed over, from `next`.
    buffer: Vec<ImuSample>,
    next: usize,
    exhausted: bool,
    calibration: ImuCalibration,
    /// Samples the tracker took.
    pub pushed: u64,
    /// Samples it refused (out of order after the offset, non-finite), and the first reason.
    pub refused: u64,
    pub first_refusal: Option<ImuRejected>,
}

impl ImuFeed {
    /// The IMU stream `args` names for the event file `events` (`None`: `--imu none`, or
    /// `auto` and there is none), with its calibration for `sensor`.
    pub fn open(
        events: &Path,
        sensor: SensorGeometry,
        args: &ImuInputArgs,
    ) -> anyhow::Result<Option<Self>> {
        let options = ImuReadOptions::default();
        let source = match &args.imu {
            ImuChoice::None => return Ok(None),
            // A stream has no sidecar and is read once: only `--imu FILE` gives it an IMU.
            ImuChoice::Auto if crate::stdio::is_dash(events) => return Ok(None),
            ImuChoice::Auto => aeuav_io::imu::find_imu(events, &options)
                .with_context(|| format!("looking for the IMU stream of {}", events.display()))?,
            ImuChoice::File(path) => {
                let source = aeuav_io::open_imu(path, &options)?;
                if source.is_none() {
                    bail!(
                        "--imu {}: no IMU samples in it (an IMU CSV, AEDAT4 with IMUS, or MCAP with sensor_msgs/msg/Imu)",
                        path.display()
                    );
                }
                source
            }
        };
        let Some(source) = source else {
            return Ok(None);
        };
        let camera_from_imu = camera_from_imu(args, source.as_ref())?;
        let camera = camera(sensor, args.focal_px)?;
        Ok(Some(Self {
            source,
            buffer: Vec::new(),
            next: 0,
            exhausted: false,
            calibration: ImuCalibration {
                camera,
                camera_from_imu,
                time_offset_micros: args
                    .imu_time_offset_us
                    .checked_neg()
                    .with_context(|| format!("--imu-time-offset-us {}", args.imu_time_offset_us))?,
            },
            pushed: 0,
            refused: 0,
            first_refusal: None,
        }))
    }

    /// The calibration the tracker is given.
    pub fn calibration(&self) -> ImuCalibration {
        self.calibration
    }

    /// Where the samples come from, for the summary.
    pub fn describe(&self) -> String {
        let info = self.source.info();
        let path = info
            .path
            .as_ref()
            .map_or_else(|| "the stream".to_string(), |p| p.display().to_string());
        match &info.stream {
            Some(stream) => format!("{path} ({stream})"),
            None => path,
        }
    }

    /// Hands `push` (the tracker's `push_imu`) every sample up to `end_micros` (events' clock).
    ///
    /// # Errors
    /// A malformed IMU file (with its location).
    pub fn feed_until(
        &mut self,
        end_micros: i64,
        mut push: impl FnMut(&ImuSample) -> Result<(), ImuRejected>,
    ) -> anyhow::Result<()> {
        let limit = end_micros.saturating_sub(self.calibration.time_offset_micros);
        loop {
            while let Some(sample) = self.buffer.get(self.next) {
                if sample.timestamp_micros > limit {
                    return Ok(());
                }
                match push(sample) {
                    Ok(()) => self.pushed += 1,
                    Err(refusal) => {
                        self.refused += 1;
                        self.first_refusal.get_or_insert(refusal);
                    }
                }
                self.next += 1;
            }
            if self.exhausted {
                return Ok(());
            }
            self.buffer.clear();
            self.next = 0;
            self.exhausted = !self
                .source
                .read_chunk(&mut self.buffer)
                .context("reading the IMU stream")?;
        }
    }

    /// One line for the summary: the samples taken, refused and skipped by the reader.
    pub fn summary(&self, packets_with_imu: usize, packets: usize) -> String {
        let checks = self.source.checks();
        let skipped = checks.non_finite.count + checks.out_of_order.count;
        let mut line = format!(
            "IMU {}: {} samples to the tracker, {packets_with_imu} of {packets} packets used its rotation",
            self.describe(),
            self.pushed
        );
        if skipped > 0 {
            let _ = write!(
                line,
                "; {skipped} skipped by the reader (non-finite or not moving forward)"
            );
        }
        if let Some(refusal) = &self.first_refusal {
            let _ = write!(
                line,
                "; {} refused by the tracker, the first: {refusal}",
                self.refused
            );
        }
        line
    }
}

/// The mounting: the flag, else what the file states, else FLU body.
fn camera_from_imu(args: &ImuInputArgs, source: &dyn ImuSource) -> anyhow::Result<CameraFromImu> {
    if let Some(flag) = args.camera_from_imu {
        return Ok(flag.0);
    }
    let stated = source
        .info()
        .header
        .iter()
        .find(|(k, _)| k == CAMERA_FROM_IMU_METADATA_KEY)
        .map(|(_, v)| v.as_str());
    match stated {
        Some(stated) => parse_camera_from_imu(stated)
            .map_err(anyhow::Error::msg)
            .context(CAMERA_FROM_IMU_METADATA_KEY),
        None => Ok(CameraFromImu::FLU_BODY),
    }
}

fn camera(sensor: SensorGeometry, focal_px: Option<f64>) -> anyhow::Result<CameraIntrinsics> {
    let focal_px = focal_px.unwrap_or(CameraIntrinsics::EVK4_HD_12MM.focal_px);
    if !(focal_px.is_finite() && focal_px > 0.0) {
        bail!("--focal-px {focal_px}: a focal length must be a positive number of pixels");
    }
    Ok(CameraIntrinsics::centred(sensor, focal_px))
}

impl aeuav_eval::run::ImuInput<anyhow::Error> for ImuFeed {
    fn feed_until(
        &mut self,
        end_micros: i64,
        push: &mut dyn FnMut(&ImuSample) -> Result<(), ImuRejected>,
    ) -> anyhow::Result<()> {
        ImuFeed::feed_until(self, end_micros, push)
    }
}
