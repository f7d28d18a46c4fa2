//! `aeuav-mavlink`: the tracker in the autopilot's own language. Estimates become
//! `CAMERA_TRACKING_IMAGE_STATUS` (message 275: the tracked rectangle in normalised image
//! coordinates, NaN when unknown); `MAV_CMD_CAMERA_TRACK_RECTANGLE` (2005) starts tracking a
//! rectangle and `MAV_CMD_CAMERA_STOP_TRACKING` (2010) stops it, in `COMMAND_LONG` or
//! `COMMAND_INT`. `fsft-core` does not depend on this crate (nor on `mavlink`).
//!
//! [`MavlinkTracker`] puts a [`StreamingTracker`] behind those messages; `examples/autopilot.rs`
//! flies it.

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

use fsft_core::{
    BoundingBox, ConfigError, ControlEstimate, EventPacket, SensorGeometry, StreamConfig,
    StreamingTracker, TrackStatus, TrackerConfig,
};
use mavlink::dialects::common::{
    CAMERA_TRACKING_IMAGE_STATUS_DATA, COMMAND_INT_DATA, COMMAND_LONG_DATA, CameraTrackingMode,
    CameraTrackingStatusFlags, CameraTrackingTargetData, MavCmd, MavMessage,
};

/// What the ground station asked for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrackCommand {
    /// Track this rectangle (sensor pixels).
    Start(BoundingBox),
    /// Stop tracking.
    Stop,
}

/// A command that cannot be obeyed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CommandError {
    /// The rectangle's corners are not normalised image coordinates with top-left before
    /// bottom-right.
    #[error(
        "MAV_CMD_CAMERA_TRACK_RECTANGLE: corners ({0}, {1}) – ({2}, {3}) are not a rectangle in [0, 1]²"
    )]
    BadRectangle(f32, f32, f32, f32),
    /// The tracker refused the box.
    #[error("the tracker refused the rectangle: {0}")]
    Refused(#[from] ConfigError),
}

/// The rectangle of a `MAV_CMD_CAMERA_TRACK_RECTANGLE` (params 1–4: top-left x, y, bottom-right
/// x, y, normalised) in `sensor` pixels.
pub fn rectangle(params: [f32; 4], sensor: SensorGeometry) -> Result<BoundingBox, CommandError> {
    let [x0, y0, x1, y1] = params;
    let ok = params
        .iter()
        .all(|v| v.is_finite() && (0.0..=1.0).contains(v))
        && x0 < x1
        && y0 < y1;
    if !ok {
        return Err(CommandError::BadRectangle(x0, y0, x1, y1));
    }
    let (w, h) = (f32::from(sensor.width), f32::from(sensor.height));
    Ok(BoundingBox {
        cx: (x0 + x1) * 0.5 * w,
        cy: (y0 + y1) * 0.5 * h,
        w: (x1 - x0) * w,
        h: (y1 - y0) * h,
    })
}

/// The tracking command a message carries, if any.
pub fn track_command(
    message: &MavMessage,
    sensor: SensorGeometry,
) -> Result<Option<TrackCommand>, CommandError> {
    let (command, params) = match message {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            command,
            param1,
            param2,
            param3,
            param4,
            ..
        })
        | MavMessage::COMMAND_INT(COMMAND_INT_DATA {
            command,
            param1,
            param2,
            param3,
            param4,
            ..
        }) => (*command, [*param1, *param2, *param3, *param4]),
        _ => return Ok(None),
    };
    match command {
        MavCmd::MAV_CMD_CAMERA_TRACK_RECTANGLE => {
            Ok(Some(TrackCommand::Start(rectangle(params, sensor)?)))
        }
        MavCmd::MAV_CMD_CAMERA_STOP_TRACKING => Ok(Some(TrackCommand::Stop)),
        _ => Ok(None),
    }
}

/// `CAMERA_TRACKING_IMAGE_STATUS` of an estimate: rectangle mode, the box as normalised
/// corners (clamped to the image), status active (with the coasting flag while coasting) or
/// error when lost; NaN where unknown (the point and radius of point mode, the box when lost).
#[must_use]
pub fn tracking_status(
    estimate: Option<&ControlEstimate>,
    sensor: SensorGeometry,
) -> CAMERA_TRACKING_IMAGE_STATUS_DATA {
    let nan = f32::NAN;
    let mut status = CAMERA_TRACKING_IMAGE_STATUS_DATA {
        point_x: nan,
        point_y: nan,
        radius: nan,
        rec_top_x: nan,
        rec_top_y: nan,
        rec_bottom_x: nan,
        rec_bottom_y: nan,
        tracking_status: CameraTrackingStatusFlags::CAMERA_TRACKING_STATUS_FLAGS_IDLE,
        tracking_mode: CameraTrackingMode::CAMERA_TRACKING_MODE_NONE,
        target_data: CameraTrackingTargetData::CAMERA_TRACKING_TARGET_DATA_IN_STATUS,
    };
    let Some(e) = estimate else {
        return status;
    };
    status.tracking_mode = CameraTrackingMode::CAMERA_TRACKING_MODE_RECTANGLE;
    status.tracking_status = match e.estimate.status {
        TrackStatus::Lost => CameraTrackingStatusFlags::CAMERA_TRACKING_STATUS_FLAGS_ERROR,
        TrackStatus::Coasting => {
            CameraTrackingStatusFlags::CAMERA_TRACKING_STATUS_FLAGS_ACTIVE
                | CameraTrackingStatusFlags::CAMERA_TRACKING_STATUS_FLAGS_COASTING
        }
        _ => CameraTrackingStatusFlags::CAMERA_TRACKING_STATUS_FLAGS_ACTIVE,
    };
    if e.estimate.status != TrackStatus::Lost && e.estimate.bbox.is_valid() {
        let b = e.estimate.bbox;
        let (w, h) = (f32::from(sensor.width), f32::from(sensor.height));
        let norm = |v: f32, side: f32| (v / side).clamp(0.0, 1.0);
        status.rec_top_x = norm(b.cx - b.w / 2.0, w);
        status.rec_top_y = norm(b.cy - b.h / 2.0, h);
        status.rec_bottom_x = norm(b.cx + b.w / 2.0, w);
        status.rec_bottom_y = norm(b.cy + b.h / 2.0, h);
    }
    status
}

/// A streaming tracker driven by MAVLink commands.
pub struct MavlinkTracker {
    stream: StreamingTracker,
    sensor: SensorGeometry,
    active: bool,
}

impl MavlinkTracker {
    /// Idle until a `MAV_CMD_CAMERA_TRACK_RECTANGLE` arrives (allocates everything now).
    pub fn new(
        config: TrackerConfig,
        stream: StreamConfig,
        sensor: SensorGeometry,
    ) -> Result<Self, ConfigError> {
        let placeholder = BoundingBox {
            cx: f32::from(sensor.width) / 2.0,
            cy: f32::from(sensor.height) / 2.0,
            w: 16.0,
            h: 16.0,
        };
        Ok(Self {
            stream: StreamingTracker::new(config, stream, sensor, placeholder)?,
            sensor,
            active: false,
        })
    }

    /// Applies a message: starts, restarts or stops tracking when it is a camera tracking
    /// command; returns what it did.
    pub fn handle(&mut self, message: &MavMessage) -> Result<Option<TrackCommand>, CommandError> {
        let command = track_command(message, self.sensor)?;
        match command {
            Some(TrackCommand::Start(b)) => {
                self.stream.reset(b)?;
                self.active = true;
            }
            Some(TrackCommand::Stop) => self.active = false,
            None => {}
        }
        Ok(command)
    }

    /// Whether a target is being tracked.
    #[must_use]
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// Feeds events (see [`StreamingTracker::push`]); estimates are emitted only while active.
    pub fn push(
        &mut self,
        chunk: &EventPacket<'_>,
        mut emit: impl FnMut(&ControlEstimate),
    ) -> usize {
        let active = self.active;
        self.stream.push(chunk, |e| {
            if active {
                emit(e);
            }
        })
    }

    /// Closes the packet periods up to `now_micros` (see [`StreamingTracker::poll`]).
    pub fn poll(&mut self, now_micros: i64, mut emit: impl FnMut(&ControlEstimate)) -> usize {
        let active = self.active;
        self.stream.poll(now_micros, |e| {
            if active {
                emit(e);
            }
        })
    }

    /// The status message to send now.
    #[must_use]
    pub fn status(&self) -> MavMessage {
        let estimate = if self.active {
            self.stream.last()
        } else {
            None
        };
        MavMessage::CAMERA_TRACKING_IMAGE_STATUS(tracking_status(estimate, self.sensor))
    }

    /// The streaming tracker.
    #[must_use]
    pub fn stream(&self) -> &StreamingTracker {
        &self.stream
    }
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // normalised corners of exact boxes
mod tests {
    use super::*;

    const SENSOR: SensorGeometry = SensorGeometry::EVK4_HD;

    fn command(cmd: MavCmd, params: [f32; 4]) -> MavMessage {
        MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
            param1: params[0],
            param2: params[1],
            param3: params[2],
            param4: params[3],
            command: cmd,
            ..COMMAND_LONG_DATA::default()
        })
    }

    #[test]
    fn commands_round_trip_through_the_wire() {
        let message = command(
            MavCmd::MAV_CMD_CAMERA_TRACK_RECTANGLE,
            [0.25, 0.5, 0.375, 0.625],
        );
        let mut wire = Vec::new();
        mavlink::write_v2_msg(&mut wire, mavlink::MavHeader::default(), &message)
            .expect("serialises");
        let mut reader = mavlink::MavlinkReader::new(wire.as_slice());
        let (_, parsed): (_, MavMessage) = reader.read_any_message().expect("parses");
        let Some(TrackCommand::Start(b)) = track_command(&parsed, SENSOR).expect("valid") else {
            panic!("not a start command");
        };
        assert_eq!((b.cx, b.cy, b.w, b.h), (400.0, 405.0, 160.0, 90.0));
        let stop = command(MavCmd::MAV_CMD_CAMERA_STOP_TRACKING, [0.0; 4]);
        assert_eq!(track_command(&stop, SENSOR), Ok(Some(TrackCommand::Stop)));
        for bad in [
            [0.5, 0.5, 0.4, 0.6],
            [f32::NAN, 0.0, 0.5, 0.5],
            [0.0, 0.0, 1.5, 0.5],
        ] {
            let message = command(MavCmd::MAV_CMD_CAMERA_TRACK_RECTANGLE, bad);
            assert!(
                matches!(
                    track_command(&message, SENSOR),
                    Err(CommandError::BadRectangle(..))
                ),
                "{bad:?}"
            );
        }
    }

    #[test]
    fn status_is_idle_nan_until_tracking_then_the_normalised_box() {
        let mut tracker =
            MavlinkTracker::new(TrackerConfig::default(), StreamConfig::default(), SENSOR)
                .expect("valid");
        let MavMessage::CAMERA_TRACKING_IMAGE_STATUS(idle) = tracker.status() else {
            panic!("status message")
        };
        assert_eq!(
            idle.tracking_status,
            CameraTrackingStatusFlags::CAMERA_TRACKING_STATUS_FLAGS_IDLE
        );
        assert!(idle.rec_top_x.is_nan() && idle.point_x.is_nan());
        tracker
            .handle(&command(
                MavCmd::MAV_CMD_CAMERA_TRACK_RECTANGLE,
                [0.5, 0.5, 0.5625, 0.6],
            ))
            .expect("valid");
        assert!(tracker.is_active());
        let (x, y, t, p) = ([680u16], [380u16], [1_000i64], [1u8]);
        tracker.push(
            &EventPacket::spanning(&x, &y, &t, &p).expect("one event"),
            |_| {},
        );
        let mut seen = 0;
        tracker.poll(1_000 + 50_000, |_| seen += 1);
        assert_eq!(seen, 6);
        let MavMessage::CAMERA_TRACKING_IMAGE_STATUS(s) = tracker.status() else {
            panic!("status message")
        };
        assert_eq!(
            s.tracking_mode,
            CameraTrackingMode::CAMERA_TRACKING_MODE_RECTANGLE
        );
        assert!(s.rec_top_x.is_finite() && s.rec_top_x < s.rec_bottom_x && s.point_x.is_nan());
        tracker
            .handle(&command(MavCmd::MAV_CMD_CAMERA_STOP_TRACKING, [0.0; 4]))
            .expect("valid");
        let mut after = 0;
        tracker.poll(1_000 + 100_000, |_| after += 1);
        assert_eq!(after, 0, "no estimates while stopped");
    }
}
