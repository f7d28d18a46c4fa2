//! The slow pathway (the paper's "Periodic Detection-Based Correction"): every `N` packets a
//! detector runs inside a predictive ROI over the events of the last `accumulation_micros`;
//! a valid detection resets the shared Kalman state and updates the target scale.
//!
//! [`SlowPath`] owns its state (the event history, the recent positions, the detector and the
//! mode choice) and the tracker drives it: [`SlowPath::begin_scan`] (its share of the one packet
//! scan), [`SlowPath::record`] (the packet's position), [`SlowPath::count_packet`] (is an
//! activation due), then the activation's two halves, [`SlowPath::begin`] and
//! [`SlowPath::finish`], which the tracker may run in later calls (the deferred halves).
//!
//! Pipeline stages, each in its own file, over the stateless operators of [`crate::imgproc`]:
//! - [`history`]: the events kept for the pathway (a fixed ring);
//! - [`roi`]: recent positions, their linear extrapolation and the ROI;
//! - [`detector`]: features, fusion, components, validation;
//! - `mode`: the choice between the density and contour modes;
//! - [`acquire`]: the detector over the whole view, to start without a given box.

pub(crate) mod acquire;
pub(crate) mod detector;
pub(crate) mod history;
mod mode;
pub(crate) mod roi;

pub use acquire::Acquirer;
pub use detector::{ActivationStats, Detection};

use crate::config::{DetectionMode, SlowPathConfig};
use crate::geometry::{BoundingBox, SensorGeometry};
use crate::packet::EventPacket;
use crate::region::{PixelRegion, SCAN_BLOCK, select};
use detector::{Detector, Expectation};
use history::EventHistory;
use mode::ModeChoice;
use roi::{PositionHistory, roi_side, square_roi};

/// What the slow pathway reads of the shared target state.
#[derive(Clone, Copy, Debug)]
pub(crate) struct TargetState {
    /// The current box (the last estimate's position and the box size), sensor px.
    pub bbox: BoundingBox,
    /// The Kalman speed, px/s (0 without the filter).
    pub speed_px_per_sec: f32,
    /// Whether the target is lost (the ROI is then the largest).
    pub lost: bool,
    /// What the ROI's side grows by while the target is not observed, px (drift awareness).
    pub search_growth_px: f32,
    /// The events an activation accumulates span this far back, µs (`accumulation_micros`
    /// scaled with the fast pathway's window under the speed adaptation, `time_surface_tau_micros`
    /// with it). The ROI covers the target's motion over this span, not over
    /// `accumulation_micros`: a fast target's ROI sized for 20 ms of motion is capped at the
    /// largest and sampled in blocks, and its few-pixel box measured in them.
    pub accumulation_micros: i64,
}

/// What one activation did (for the packet's diagnostics).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorrectionDiagnostics {
    /// The mode it ran in.
    pub mode: DetectionMode,
    /// The ROI side, px.
    pub roi_side_px: usize,
    /// Accumulation, components and valid components.
    pub stats: ActivationStats,
    /// Whether a detection reset the state.
    pub accepted: bool,
}

/// The slow pathway: every buffer it works in, allocated by [`SlowPath::new`].
#[derive(Debug)]
pub(crate) struct SlowPath {
    config: SlowPathConfig,
    /// Whether the pathway runs at all (the `correction` ablation).
    enabled: bool,
    sensor: SensorGeometry,
    history: EventHistory,
    positions: PositionHistory,
    detector: Detector,
    mode: ModeChoice,
    packets_since_correction: u32,
}

impl SlowPath {
    /// Allocates the history ring, the positions and the detector's planes for the largest ROI.
    /// `config` is valid.
    pub(crate) fn new(config: SlowPathConfig, enabled: bool, sensor: SensorGeometry) -> Self {
        Self {
            history: EventHistory::new(config.history_capacity),
            positions: PositionHistory::new(config.extrapolation_positions),
            detector: Detector::new(config.roi_px_range.1, config.roi_px_range.1)
                .with_max_samples(config.max_roi_samples),
            mode: ModeChoice::new(config.mode),
            packets_since_correction: 0,
            config,
            enabled,
            sensor,
        }
    }

    /// Forgets the events, the positions and the mode choice (reuses every buffer).
    pub(crate) fn reset(&mut self) {
        self.history.clear();
        self.positions.clear();
        self.mode = ModeChoice::new(self.config.mode);
        self.packets_since_correction = 0;
    }

    /// Starts this packet's share of the scan: when the packet can hold events of the next
    /// activation's accumulation, the history keeps those of a region twice the ROI around the
    /// prediction (so the activation finds them wherever the extrapolation puts its ROI).
    pub(crate) fn begin_scan(
        &mut self,
        packet: &EventPacket<'_>,
        initialized: bool,
        predicted: (f32, f32),
        target: &TargetState,
    ) -> SlowIngest<'_> {
        let region = (self.enabled && self.gathers(packet, initialized)).then(|| {
            let side = (2 * self.roi_side(target)).min(self.config.roi_px_range.1);
            square_roi(predicted, side, self.sensor)
        });
        SlowIngest {
            history: &mut self.history,
            region,
        }
    }

    /// Records the packet's position (for the ROI's extrapolation).
    pub(crate) fn record(&mut self, now: i64, position: (f32, f32)) {
        self.positions.push(now, position.0, position.1);
    }

    /// Counts a tracked packet; returns whether an activation is due after it.
    pub(crate) fn count_packet(&mut self) -> bool {
        if !self.enabled {
            return false;
        }
        self.packets_since_correction += 1;
        let due = self.packets_since_correction >= self.config.interval_packets;
        if due {
            self.packets_since_correction = 0;
        }
        due
    }

    /// The first half of an activation at `now`: the ROI (centred on the positions'
    /// extrapolation), the accumulation and the features every mode shares. Returns the ROI side.
    pub(crate) fn begin(&mut self, now: i64, target: &TargetState) -> usize {
        let position = (target.bbox.cx, target.bbox.cy);
        let (center, _) = self
            .positions
            .extrapolate(now)
            .unwrap_or((position, (0.0, 0.0)));
        let side = self.roi_side(target);
        let region = square_roi(center, side, self.sensor);
        let mut config = self.config;
        if target.accumulation_micros < config.accumulation_micros {
            let scale = target.accumulation_micros as f32 / config.accumulation_micros as f32;
            config.accumulation_micros = target.accumulation_micros.max(1);
            config.time_surface_tau_micros *= scale;
        }
        self.detector.begin(&self.history, region, now, &config);
        side
    }

    /// The second half of the activation [`Self::begin`] started (ROI side `side`): the mode's
    /// features, the segmentation and the choice. Returns the detection to correct with, when
    /// one is valid and `accept` takes it, and while `tracking` within `max_jump_box_sides` of
    /// the current box; the positions then restart from it.
    pub(crate) fn finish(
        &mut self,
        now: i64,
        target: &TargetState,
        side: usize,
        accept: impl Fn(&BoundingBox) -> bool,
        tracking: bool,
    ) -> (Option<BoundingBox>, CorrectionDiagnostics) {
        let current = target.bbox;
        let (detection, activation) = self.mode.detect(
            &mut self.detector,
            Expectation::like(current),
            current,
            &self.config,
        );
        let mut diagnostics = CorrectionDiagnostics {
            mode: self.mode.current(),
            roi_side_px: side,
            stats: activation,
            accepted: false,
        };
        let accepted = detection.filter(|d| {
            let box_side = current.w.max(current.h);
            let jump = (d.bbox.cx - current.cx).hypot(d.bbox.cy - current.cy) / box_side;
            (!tracking || jump <= self.config.max_jump_box_sides) && accept(&d.bbox)
        });
        self.mode.record(accepted.is_some());
        let Some(detection) = accepted else {
            return (None, diagnostics);
        };
        diagnostics.accepted = true;
        let d = detection.bbox;
        self.positions.clear();
        self.positions.push(now, d.cx, d.cy);
        (Some(d), diagnostics)
    }

    /// Whether `packet` can hold events of the next activation's accumulation: the packets after
    /// it until the activation span less than `accumulation_micros` (at this packet's length).
    fn gathers(&self, packet: &EventPacket<'_>, initialized: bool) -> bool {
        if !initialized {
            return true;
        }
        let slow = &self.config;
        let after = slow
            .interval_packets
            .saturating_sub(self.packets_since_correction + 1);
        let length = packet.end_micros() - packet.start_micros();
        i64::from(after) * length < slow.accumulation_micros
    }

    /// The ROI side for the current box and speed; lost targets search the largest ROI.
    fn roi_side(&self, target: &TargetState) -> usize {
        let slow = &self.config;
        let (lo, hi) = slow.roi_px_range;
        if target.lost {
            return hi;
        }
        let side = roi_side(
            target.bbox.w.max(target.bbox.h),
            target.speed_px_per_sec,
            target.accumulation_micros as f32 * 1e-6,
            slow.roi_scale,
            (lo, hi),
        );
        (side + target.search_growth_px.max(0.0) as usize).min(hi)
    }
}

/// The slow pathway's share of the packet scan: the history keeps the events of its region.
#[derive(Debug)]
pub(crate) struct SlowIngest<'a> {
    history: &'a mut EventHistory,
    region: Option<PixelRegion>,
}

impl SlowIngest<'_> {
    /// The pixels this share needs scanned (none when the packet is not gathered).
    pub(crate) fn region(&self) -> PixelRegion {
        self.region.unwrap_or(PixelRegion::EMPTY)
    }

    /// Keeps the events at offsets `inside` of one scan block that lie in the region.
    #[inline]
    pub(crate) fn take(
        &mut self,
        (xs, ys, ts): (&[u16], &[u16], &[i64]),
        inside: &[u16],
        spare: &mut [u16; SCAN_BLOCK],
    ) {
        if let Some(g) = self.region {
            for &k in select(inside, |k| g.contains(xs[k], ys[k]), spare) {
                let k = usize::from(k);
                self.history.push(xs[k], ys[k], ts[k]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{SlowPath, TargetState};
    use crate::config::SlowPathConfig;
    use crate::geometry::{BoundingBox, SensorGeometry};

    #[test]
    fn a_fast_targets_roi_covers_its_motion_over_the_shortened_accumulation() {
        // A 15 × 5 px target at 7,000 px/s, its accumulation shortened to 2 ms: 20 ms of
        // motion (280 px) would cap the ROI at 256 px, sampled in blocks coarser than its
        // height; 2 ms of it (14 px each way) leave the ROI at one sample per pixel.
        let config = SlowPathConfig::default();
        let slow = SlowPath::new(config, true, SensorGeometry::EVK4_HD);
        let target = |accumulation_micros| TargetState {
            bbox: BoundingBox {
                cx: 640.0,
                cy: 360.0,
                w: 15.0,
                h: 5.0,
            },
            speed_px_per_sec: 7000.0,
            lost: false,
            search_growth_px: 0.0,
            accumulation_micros,
        };
        let short = slow.roi_side(&target(2000));
        assert_eq!(short, 73, "3 × 15 px + 2 × 7,000 px/s × 2 ms");
        assert!(short <= config.max_roi_samples);
        // At the configured accumulation, the motion over it.
        assert_eq!(slow.roi_side(&target(20_000)), config.roi_px_range.1);
    }
}
