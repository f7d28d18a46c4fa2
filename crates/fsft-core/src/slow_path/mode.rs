//! The choice between the slow pathway's two feature sets (the paper's density and contour
//! modes). With [`DetectionMode::Auto`] the first two activations probe them (contour at the
//! first, density at the second; the one whose detection overlapped the current box most wins,
//! and no activation runs both), and after `mode_recheck_after` failed activations in a row the
//! other mode gets the lead while it detects. One detection per activation keeps the worst case
//! of a packet to one mode's cost.

use crate::config::{DetectionMode, SlowPathConfig};
use crate::geometry::BoundingBox;
use crate::slow_path::detector::{ActivationStats, Detection, Detector, Expectation};

/// The mode in force and what the choice remembers.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ModeChoice {
    /// The mode, resolved from `Auto` over the first two activations.
    mode: DetectionMode,
    /// While the mode is still [`DetectionMode::Auto`]: the contour detection's overlap with the
    /// box at the first activation, waiting for the density detection of the second.
    contour_probe: Option<f64>,
    /// Activations in a row without an accepted detection.
    failed_activations: u32,
}

impl ModeChoice {
    /// The choice before any activation, starting from the configured mode.
    pub(crate) fn new(mode: DetectionMode) -> Self {
        Self {
            mode,
            contour_probe: None,
            failed_activations: 0,
        }
    }

    /// The mode in force.
    pub(crate) fn current(&self) -> DetectionMode {
        self.mode
    }

    /// Finishes the detector's activation in the mode the choice gives (`current` is the box it
    /// is compared with while probing).
    pub(crate) fn detect(
        &mut self,
        detector: &mut Detector,
        expect: Expectation,
        current: BoundingBox,
        config: &SlowPathConfig,
    ) -> (Option<Detection>, ActivationStats) {
        if self.mode == DetectionMode::Auto {
            return match self.contour_probe {
                None => {
                    let (detection, stats) =
                        detector.finish(DetectionMode::Contour, expect, config);
                    self.contour_probe = Some(detection.map_or(-1.0, |d| d.bbox.iou(&current)));
                    (detection, stats)
                }
                Some(contour) => {
                    let (d, stats) = detector.finish(DetectionMode::Density, expect, config);
                    let density = d.map_or(-1.0, |d| d.bbox.iou(&current));
                    self.contour_probe = None;
                    if density > contour {
                        self.mode = DetectionMode::Density;
                        (d, stats)
                    } else {
                        self.mode = DetectionMode::Contour;
                        (None, stats)
                    }
                }
            };
        }
        let (detection, stats) = detector.finish(self.mode, expect, config);
        if detection.is_none()
            && config.mode == DetectionMode::Auto
            && self.failed_activations + 1 >= config.mode_recheck_after
        {
            // Re-check: the next activations run the other mode (one detection per activation,
            // so the cost stays bounded); it keeps the lead while it detects.
            self.mode = match self.mode {
                DetectionMode::Density => DetectionMode::Contour,
                _ => DetectionMode::Density,
            };
            self.failed_activations = 0;
        }
        (detection, stats)
    }

    /// Records whether the activation's detection was accepted.
    pub(crate) fn record(&mut self, accepted: bool) {
        self.failed_activations = if accepted {
            0
        } else {
            self.failed_activations.saturating_add(1)
        };
    }
}
