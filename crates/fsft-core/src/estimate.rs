//! What the tracker says after each packet: the [`Estimate`] (time, box, velocity, confidence,
//! [`TrackStatus`]) and the [`PacketDiagnostics`] of how it got there.

use crate::ego_motion::EgoMotionDiagnostics;
use crate::fast_path::event_filter::FilterStats;
use crate::geometry::{BoundingBox, Velocity};
use crate::slow_path::CorrectionDiagnostics;

/// What the tracker knows about the target after a packet.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
#[non_exhaustive]
pub enum TrackStatus {
    /// Waiting for enough events at the initial box to build the template.
    Initializing,
    /// The packet's best match passed `τ_match`.
    Tracking,
    /// No match this packet; the estimate is the prediction.
    Coasting,
    /// No match for `lost_after_packets` packets.
    Lost,
}

impl TrackStatus {
    /// Lower-case name, as written in track files.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Initializing => "initializing",
            Self::Tracking => "tracking",
            Self::Coasting => "coasting",
            Self::Lost => "lost",
        }
    }

    /// Every status, in the order a track passes through them.
    pub const ALL: [Self; 4] = [
        Self::Initializing,
        Self::Tracking,
        Self::Coasting,
        Self::Lost,
    ];
}

/// A name that is not a [`TrackStatus`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown status {name:?} (expected initializing, tracking, coasting or lost)")]
pub struct UnknownStatus {
    /// The name given.
    pub name: String,
}

impl std::str::FromStr for TrackStatus {
    type Err = UnknownStatus;

    /// The status of its [`name`](Self::name) (exactly, as track files write it).
    ///
    /// # Examples
    ///
    /// ```
    /// use fsft_core::TrackStatus;
    /// assert_eq!("coasting".parse(), Ok(TrackStatus::Coasting));
    /// assert!("Tracking!".parse::<TrackStatus>().is_err());
    /// ```
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Self::ALL
            .into_iter()
            .find(|s| s.name() == name)
            .ok_or_else(|| UnknownStatus {
                name: name.to_owned(),
            })
    }
}

/// The tracker's output for one packet.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate {
    /// End of the packet's window, µs: the time the estimate stands for.
    pub timestamp_micros: i64,
    /// The target box, sensor pixels.
    pub bbox: BoundingBox,
    /// Velocity of the box centre, px/s (zero without the Kalman filter).
    pub velocity_px_per_sec: Velocity,
    /// How far the box is to be trusted, `[0, 1]`: with drift awareness (the default) the
    /// calibrated probability that the box overlaps the target (from the measurement's contrast
    /// and `ρ`), else the best spectral correlation `ρ`; 0 without a measurement.
    pub confidence: f32,
    /// Tracking state.
    pub status: TrackStatus,
}

/// What the drift awareness saw of the packet's measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EvidenceDiagnostics {
    /// The best candidate's spectral correlation `ρ` (0 without a candidate above `τ_match`).
    pub rho: f32,
    /// The measurement's contrast: on-pixel density in the box over the ring's (0 without a
    /// measurement).
    pub contrast: f32,
    /// Whether the measurement was refused for its contrast (or, until the track is
    /// established, for its density ratio: `evidence.establishing_min_density_ratio`).
    pub refused: bool,
    /// Whether the box took its centre and size from the extent of its events.
    pub extent: bool,
}

/// What the identity gate made of the packet's measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IdentityDiagnostics {
    /// The measurement's distance from the prediction, standard deviations of the innovation
    /// (0 without a measurement or without the gate).
    pub innovation_sigmas: f32,
    /// Whether it lay outside the gate and the target was sought again from the prediction,
    /// within the gate.
    pub reseeked: bool,
    /// Whether it lay outside the gate and so did the second look: the packet coasts.
    pub refused: bool,
}

/// Per-packet diagnostics (for benches, tests and the CLI's summary).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PacketDiagnostics {
    /// Event filter counts.
    pub filter: FilterStats,
    /// Candidates correlated.
    pub candidates: usize,
    /// Search radius used, px.
    pub search_radius_px: f32,
    /// The event window's length this packet, µs (shorter than `fast_path.window_micros` for
    /// a fast target, see the `speed` section).
    pub window_micros: i64,
    /// The speed of the events near the target on the packet before (the slope of their
    /// positions on their times), px/s (0 with too few).
    pub event_speed_px_per_sec: f32,
    /// Whether the direction estimate (plane or local gradient) gave the cone, rather than the
    /// Kalman velocity.
    pub direction_measured: bool,
    /// The slow pathway's activation this packet, if it ran.
    pub correction: Option<CorrectionDiagnostics>,
    /// The ego-motion stage's share of the packet.
    pub ego_motion: EgoMotionDiagnostics,
    /// The drift awareness's view of the measurement.
    pub evidence: EvidenceDiagnostics,
    /// The identity gate's view of the measurement.
    pub identity: IdentityDiagnostics,
}
