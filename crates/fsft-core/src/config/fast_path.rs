//! The fast pathway's parameters (the paper's "Per-Packet Frequency-Domain Localization").

use super::check::{count_in, in_range, non_negative, positive};
use crate::error::ConfigError;

/// Apodisation of patches before the FFT.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum SpectralWindow {
    /// No window: the magnitude spectrum is blind to where the target sits in the patch, so
    /// candidates differ only by what enters and leaves the patch.
    None,
    /// Separable Hann window: content at the patch centre weighs most, so the candidate centred on
    /// the target correlates best (this project's choice; the paper names no window).
    Hann,
}

/// How the best candidate's position is refined into the measurement.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum Refinement {
    /// The best candidate's centre is the measurement (the paper as written). Magnitude spectra
    /// carry no position, so the measurement is only as fine as the candidate grid and drifts.
    None,
    /// Mean shift from the best candidate: the centroid of the window's on pixels inside a
    /// box-sized window, re-centred a few times. This project's addition; it keeps the fast path
    /// locked. The centroid stands for the middle of the sliding window, so it lags the target by
    /// about `speed × window / 2` (moving it forward by the Kalman velocity was tried: the lead
    /// feeds back into the velocity and overshoots).
    EventCentroid,
}

/// How the fast pathway estimates the motion direction (step 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum DirectionMethod {
    /// One plane `t = a·x + b·y + c` over the packet's events near the prediction (the paper's
    /// Eq. `plane_fitting` as written).
    Plane,
    /// Local planes: the gradient of the window's latest times over neighbouring on pixels
    /// near the prediction, pooled. The edges of a closed target fire at the same times in
    /// different places, so one plane over all of them has almost no slope; the local gradient
    /// at each edge points along the motion.
    LocalGradient,
}

/// The fast pathway (per-packet frequency-domain localization).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct FastPathConfig {
    /// `r0` of `r = r0 + α·tr(P_xy)`, px. Default 4.
    pub search_radius_base_px: f32,
    /// `α`, px per px² of position variance. Default 0.05.
    pub search_radius_gain_per_px: f32,
    /// Largest search radius, px. Default 32.
    pub max_search_radius_px: f32,
    /// Search radius without the Kalman filter (its variance is unknown), px. Default 10.
    pub fixed_search_radius_px: f32,
    /// Cone half-angle `θ` around the motion direction, degrees (90: the forward half disc).
    /// Default 45 (30, 45 and 60 scored alike on the synthetic suite, 90 lower).
    pub cone_half_angle_deg: f32,
    /// Candidate grid spacing, px (coarsened when the disc would hold more than
    /// `max_candidates`). Default 2.
    pub candidate_step_px: f32,
    /// Most candidates per packet. Default 48.
    pub max_candidates: usize,
    /// Direction confidence below which the Kalman velocity (or no direction) is used. Default
    /// 0.3.
    pub min_direction_confidence: f32,
    /// How the direction is estimated. Default local gradient.
    pub direction_method: DirectionMethod,
    /// Sliding window of the event representation, µs. Default 12 000.
    pub window_micros: i64,
    /// Patch side over the box's larger side (the patch is then rounded up to a fast FFT size).
    /// Default 1.5.
    pub patch_scale: f32,
    /// Smallest and largest patch side, px. Defaults 16 and 96.
    pub patch_px_range: (usize, usize),
    /// Largest FFT side, samples. A patch wider than this is sampled on a coarser grid: every
    /// `b` px, each sample the mean of a `b × b` block, with `b = ⌈patch side / max_fft_size⌉`,
    /// so the cost of a candidate stays bounded whatever the target's size (a 70 px target's
    /// 96 px patch becomes 48 samples of 2 px instead of 96² spectra). Default 64.
    pub max_fft_size: usize,
    /// Most events near the target one packet feeds to the window, the plane fit and the slow
    /// pathway's history, events. A packet with more inside their regions keeps one in `s`,
    /// `s = ⌈inside / max⌉` (an even subsample in time order, counted in the filter statistics
    /// as skipped), so a burst costs a bounded time. Default 32 768 (about 4 Mev/s near the
    /// target at 120 Hz).
    pub max_events_near_target: usize,
    /// Apodisation. Default Hann.
    pub spectral_window: SpectralWindow,
    /// Measurement refinement. Default event centroid.
    pub refinement: Refinement,
    /// `τ_match`: the best correlation must reach this to count as a measurement. Default 0.3.
    pub match_threshold: f32,
    /// `τ_conf`: above this the template is updated. Default 0.6.
    pub confidence_threshold: f32,
    /// `η`: template learning rate. Default 0.1.
    pub learning_rate: f32,
    /// Events the initial template needs before tracking starts. Default 8.
    pub min_template_events: usize,
    /// Packets without a match after which the target is reported lost. Default 60.
    pub lost_after_packets: u32,
    /// While coasting, the Kalman velocity decays as `exp(−dt/τ)` with this `τ`, µs, so an
    /// unobserved target stops instead of flying off at its last velocity. Default 50 000.
    pub coast_velocity_tau_micros: f32,
}

impl Default for FastPathConfig {
    fn default() -> Self {
        Self {
            search_radius_base_px: 4.0,
            search_radius_gain_per_px: 0.05,
            max_search_radius_px: 32.0,
            fixed_search_radius_px: 10.0,
            cone_half_angle_deg: 45.0,
            candidate_step_px: 2.0,
            max_candidates: 48,
            min_direction_confidence: 0.3,
            direction_method: DirectionMethod::LocalGradient,
            window_micros: 12_000,
            patch_scale: 1.5,
            patch_px_range: (16, 96),
            max_fft_size: 64,
            max_events_near_target: 1 << 15,
            spectral_window: SpectralWindow::Hann,
            refinement: Refinement::EventCentroid,
            match_threshold: 0.3,
            confidence_threshold: 0.6,
            learning_rate: 0.1,
            min_template_events: 8,
            lost_after_packets: 60,
            coast_velocity_tau_micros: 50_000.0,
        }
    }
}

impl FastPathConfig {
    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter that is not finite or out of its range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let f = self;
        positive("fast_path.search_radius_base_px", f.search_radius_base_px)?;
        non_negative(
            "fast_path.search_radius_gain_per_px",
            f.search_radius_gain_per_px,
        )?;
        positive("fast_path.max_search_radius_px", f.max_search_radius_px)?;
        positive("fast_path.fixed_search_radius_px", f.fixed_search_radius_px)?;
        positive("fast_path.candidate_step_px", f.candidate_step_px)?;
        positive("fast_path.patch_scale", f.patch_scale)?;
        positive(
            "fast_path.coast_velocity_tau_micros",
            f.coast_velocity_tau_micros,
        )?;
        in_range(
            "fast_path.cone_half_angle_deg",
            f.cone_half_angle_deg,
            0.0,
            180.0,
        )?;
        in_range(
            "fast_path.min_direction_confidence",
            f.min_direction_confidence,
            0.0,
            1.0,
        )?;
        in_range("fast_path.match_threshold", f.match_threshold, -1.0, 1.0)?;
        in_range(
            "fast_path.confidence_threshold",
            f.confidence_threshold,
            -1.0,
            1.0,
        )?;
        if !(f.learning_rate.is_finite() && f.learning_rate > 0.0 && f.learning_rate <= 1.0) {
            return Err(ConfigError::OutOfRange {
                name: "fast_path.learning_rate",
                value: f64::from(f.learning_rate),
                min: 0.0,
                max: 1.0,
            });
        }
        if f.max_search_radius_px < f.search_radius_base_px {
            return Err(ConfigError::Inconsistent {
                detail: "fast_path.max_search_radius_px is below fast_path.search_radius_base_px",
            });
        }
        if f.max_candidates == 0 || f.max_candidates > 4096 {
            return Err(ConfigError::OutOfRange {
                name: "fast_path.max_candidates",
                value: f.max_candidates as f64,
                min: 1.0,
                max: 4096.0,
            });
        }
        if f.window_micros <= 0 {
            return Err(ConfigError::OutOfRange {
                name: "fast_path.window_micros",
                value: f.window_micros as f64,
                min: 1.0,
                max: f64::INFINITY,
            });
        }
        let (lo, hi) = f.patch_px_range;
        if lo < 4 || hi < lo || hi > 512 {
            return Err(ConfigError::Inconsistent {
                detail: "fast_path.patch_px_range must satisfy 4 <= min <= max <= 512",
            });
        }
        count_in("fast_path.max_fft_size", f.max_fft_size, 4, 512)?;
        count_in(
            "fast_path.max_events_near_target",
            f.max_events_near_target,
            256,
            1 << 26,
        )?;
        Ok(())
    }
}
