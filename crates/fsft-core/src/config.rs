//! Every parameter of the tracker, with its unit and default, and the ablation switches of the
//! paper's Table "Ablation" (without Kalman, without direction estimation, without correction,
//! and "Origin": plain FFT matching with none of the three).
//!
//! The paper gives `λ` for the annotator but no number for most tracker thresholds; the defaults
//! here are this project's choices, measured on the synthetic suite (see the closing notes).

use crate::error::ConfigError;

/// The motion model of the Kalman filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum MotionModel {
    /// `[x, y, vx, vy]`, white acceleration noise (the paper's).
    ConstantVelocity,
    /// `[x, y, vx, vy, ax, ay]`, white jerk noise: follows turns and evasive manoeuvres.
    ConstantAcceleration,
}

/// The Kalman filter.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct KalmanConfig {
    /// Initial position standard deviation, px. Default 2.
    pub initial_position_std_px: f32,
    /// Initial velocity standard deviation, px/s. Default 150.
    pub initial_velocity_std_px_per_s: f32,
    /// White-noise acceleration standard deviation, px/s². Default 1500.
    pub acceleration_std_px_per_s2: f32,
    /// Measurement standard deviation, px. Default 2.
    pub measurement_std_px: f32,
    /// Motion model. Default constant velocity.
    pub motion_model: MotionModel,
    /// Constant acceleration only: initial acceleration standard deviation, px/s². Default 500.
    pub initial_acceleration_std_px_per_s2: f32,
    /// Constant acceleration only: white-noise jerk standard deviation, px/s³. Default 5 000.
    pub jerk_std_px_per_s3: f32,
}

impl KalmanConfig {
    /// The initial standard deviations by derivative order (position, velocity, acceleration).
    #[must_use]
    pub fn initial_stds(&self) -> [f32; 3] {
        [
            self.initial_position_std_px,
            self.initial_velocity_std_px_per_s,
            self.initial_acceleration_std_px_per_s2,
        ]
    }

    /// A filter at `position_px` for this configuration.
    #[must_use]
    pub fn filter(&self, position_px: (f32, f32)) -> crate::kalman::MotionFilter {
        use crate::kalman::{ConstantAccelerationKalman, ConstantVelocityKalman, MotionFilter};
        let stds = self.initial_stds();
        match self.motion_model {
            MotionModel::ConstantVelocity => {
                MotionFilter::Velocity(ConstantVelocityKalman::with_stds(
                    position_px,
                    &stds[..2],
                    self.acceleration_std_px_per_s2,
                    self.measurement_std_px,
                ))
            }
            MotionModel::ConstantAcceleration => {
                MotionFilter::Acceleration(ConstantAccelerationKalman::with_stds(
                    position_px,
                    &stds,
                    self.jerk_std_px_per_s3,
                    self.measurement_std_px,
                ))
            }
        }
    }
}

impl Default for KalmanConfig {
    fn default() -> Self {
        Self {
            initial_position_std_px: 2.0,
            initial_velocity_std_px_per_s: 150.0,
            acceleration_std_px_per_s2: 1500.0,
            measurement_std_px: 2.0,
            motion_model: MotionModel::ConstantVelocity,
            initial_acceleration_std_px_per_s2: 500.0,
            jerk_std_px_per_s3: 5_000.0,
        }
    }
}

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

/// Which feature set the slow pathway fuses (the paper's "Weighted Feature Fusion").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum DetectionMode {
    /// Chosen over the first two activations: contour mode at the first, density at the
    /// second, and the one whose detection overlapped the box most wins (one detection per
    /// activation, so no packet pays for both); after repeated failures the other mode takes
    /// over.
    Auto,
    /// Night with the target's lights on: density, direction consistency, compactness, gradient.
    Density,
    /// Day, or night with lights off: edge density, contour coherence, gradient, density.
    Contour,
}

/// The slow pathway: periodic detection-based drift correction inside a predictive ROI.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct SlowPathConfig {
    /// `N`: the pathway runs every this many packets. Default 6 (20 Hz at 120 Hz packets).
    pub interval_packets: u32,
    /// Events younger than this feed the density map and the time surface, µs. Default 20 000.
    pub accumulation_micros: i64,
    /// Events kept for the pathway (a ring over the events near the target), events. Default
    /// 262 144; when a burst overflows it, the accumulation is shorter than asked.
    pub history_capacity: usize,
    /// Most events inside the ROI one activation accumulates, newest first, events. Default
    /// 32 768; past it (a burst, or a large target in a dense scene) the accumulation is
    /// shorter than `accumulation_micros`, and the activation's cost stays bounded.
    pub max_accumulated_events: usize,
    /// Positions the ROI's linear extrapolation fits. Default 8 (2 to 64).
    pub extrapolation_positions: usize,
    /// ROI side over the box's larger side. Default 3.
    pub roi_scale: f32,
    /// Smallest and largest ROI side, px. Defaults 48 and 256.
    pub roi_px_range: (usize, usize),
    /// Largest ROI side an activation works on at one sample per pixel, px. A wider ROI (a
    /// large target, a fast one, or a lost one searched in the largest ROI) is accumulated into
    /// `b × b` pixel blocks, `b = ⌈side / max_roi_samples⌉`, so that one activation's cost is
    /// bounded; the sizes of its operators below (σ, windows) are then in samples. Default 128.
    pub max_roi_samples: usize,
    /// `σ` of the density map's Gaussian, px. Default 1.5.
    pub density_sigma_px: f32,
    /// Decay constant of the time surface `S = exp(−(now − t)/τ)`, µs. Default 10 000.
    pub time_surface_tau_micros: f32,
    /// `τ_g`: gradient confidence mask threshold on `‖∇S‖` (Scharr units: a unit step of `S`
    /// gives 16). Default 2.
    pub gradient_threshold: f32,
    /// `W`: window of the direction consistency's local average, px. Default 5.
    pub consistency_window_px: usize,
    /// Side of the neighbourhood `N` of the spatial compactness's local maximum, px. Default 9.
    pub compactness_window_px: usize,
    /// `ε` of the spatial compactness (density units: smoothed events per pixel). Default 0.01.
    pub compactness_epsilon: f32,
    /// `σ_e` of the edge density's Gaussian, px. Default 1.5.
    pub edge_sigma_px: f32,
    /// Canny thresholds `τ_l`, `τ_h` as fractions of the Scharr response (16·m) to a step of
    /// the median `m` of the time surface over the pixels with events. Defaults 0.15 and 0.35.
    pub canny_fractions: (f32, f32),
    /// The time surface is binarised at this value for the skeleton. Default 0.3.
    pub binarize_threshold: f32,
    /// `λ_c` of the contour coherence `exp(−λ_c |n_nb − 2|)`. Default 0.7.
    pub coherence_decay: f32,
    /// Density-mode weights: density, direction consistency, compactness, gradient.
    /// Default 0.4, 0.3, 0.2, 0.1.
    pub density_weights: [f32; 4],
    /// Contour-mode weights: edge density, contour coherence, gradient, density.
    /// Default 0.4, 0.3, 0.2, 0.1.
    pub contour_weights: [f32; 4],
    /// The fused score is thresholded at this quantile of its ROI values at least. Default 0.9.
    pub score_quantile: f32,
    /// With an expected box, the quantile is raised so that about this many times the box's
    /// area stays above the threshold. Default 1.5.
    pub score_area_factor: f32,
    /// `σ` of the prior on the distance of a component from the ROI centre, box sides.
    /// Default 1.5.
    pub center_prior_box_sides: f32,
    /// A detection's aspect ratio may differ from the box's by at most this factor. Default 2.
    pub max_aspect_change: f32,
    /// A detection's size may be this fraction of the box's to its inverse. Default 0.67.
    pub min_scale_change: f32,
    /// Least compactness (component area over its bounding box area). Default 0.15.
    pub min_compactness: f32,
    /// Rate at which the box size moves towards a valid detection's. Default 0.15.
    pub scale_learning_rate: f32,
    /// A detection farther than this many box sides from the fast path's estimate is only
    /// taken when the fast path has no match. Default 1.
    pub max_jump_box_sides: f32,
    /// Whether a valid detection also rebuilds the fast path's template at the detected
    /// position (the drift the pathway corrects is the template's too). Default on.
    pub reseed_template: bool,
    /// Feature set. Default auto.
    pub mode: DetectionMode,
    /// In auto mode, after this many activations in a row without an accepted detection the
    /// pathway switches to the other mode (and back after as many more). Default 5.
    pub mode_recheck_after: u32,
}

impl Default for SlowPathConfig {
    fn default() -> Self {
        Self {
            interval_packets: 6,
            accumulation_micros: 20_000,
            history_capacity: 1 << 18,
            max_accumulated_events: 1 << 15,
            extrapolation_positions: 8,
            roi_scale: 3.0,
            roi_px_range: (48, 256),
            max_roi_samples: 128,
            density_sigma_px: 1.5,
            time_surface_tau_micros: 10_000.0,
            gradient_threshold: 2.0,
            consistency_window_px: 5,
            compactness_window_px: 9,
            compactness_epsilon: 0.01,
            edge_sigma_px: 1.5,
            canny_fractions: (0.15, 0.35),
            binarize_threshold: 0.3,
            coherence_decay: 0.7,
            density_weights: [0.4, 0.3, 0.2, 0.1],
            contour_weights: [0.4, 0.3, 0.2, 0.1],
            score_quantile: 0.9,
            score_area_factor: 1.5,
            center_prior_box_sides: 1.5,
            max_aspect_change: 2.0,
            min_scale_change: 0.67,
            min_compactness: 0.15,
            scale_learning_rate: 0.15,
            max_jump_box_sides: 1.0,
            reseed_template: true,
            mode: DetectionMode::Auto,
            mode_recheck_after: 5,
        }
    }
}

impl SlowPathConfig {
    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter out of range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        count_in(
            "slow_path.interval_packets",
            self.interval_packets as usize,
            1,
            1 << 20,
        )?;
        if self.accumulation_micros <= 0 {
            return Err(ConfigError::OutOfRange {
                name: "slow_path.accumulation_micros",
                value: self.accumulation_micros as f64,
                min: 1.0,
                max: f64::INFINITY,
            });
        }
        count_in(
            "slow_path.history_capacity",
            self.history_capacity,
            1024,
            1 << 26,
        )?;
        count_in(
            "slow_path.max_accumulated_events",
            self.max_accumulated_events,
            256,
            1 << 26,
        )?;
        count_in(
            "slow_path.extrapolation_positions",
            self.extrapolation_positions,
            2,
            crate::slow_path::MAX_EXTRAPOLATION_POSITIONS,
        )?;
        positive("slow_path.roi_scale", self.roi_scale)?;
        let (lo, hi) = self.roi_px_range;
        if lo < 16 || hi < lo || hi > 1024 {
            return Err(ConfigError::Inconsistent {
                detail: "slow_path.roi_px_range must satisfy 16 <= min <= max <= 1024",
            });
        }
        count_in("slow_path.max_roi_samples", self.max_roi_samples, 16, 1024)?;
        self.validate_features()
    }

    fn validate_features(&self) -> Result<(), ConfigError> {
        let max_sigma = crate::imgproc::gaussian::MAX_RADIUS as f64 / 3.0;
        in_range(
            "slow_path.density_sigma_px",
            self.density_sigma_px,
            0.0,
            max_sigma,
        )?;
        in_range(
            "slow_path.edge_sigma_px",
            self.edge_sigma_px,
            0.0,
            max_sigma,
        )?;
        positive(
            "slow_path.time_surface_tau_micros",
            self.time_surface_tau_micros,
        )?;
        non_negative("slow_path.gradient_threshold", self.gradient_threshold)?;
        count_in(
            "slow_path.consistency_window_px",
            self.consistency_window_px,
            1,
            63,
        )?;
        count_in(
            "slow_path.compactness_window_px",
            self.compactness_window_px,
            1,
            63,
        )?;
        positive("slow_path.compactness_epsilon", self.compactness_epsilon)?;
        let (low, high) = self.canny_fractions;
        in_range("slow_path.canny_fractions.0", low, 0.0, 1.0)?;
        in_range("slow_path.canny_fractions.1", high, f64::from(low), 1.0)?;
        in_range(
            "slow_path.binarize_threshold",
            self.binarize_threshold,
            0.0,
            1.0,
        )?;
        non_negative("slow_path.coherence_decay", self.coherence_decay)?;
        for (name, weights) in [
            ("slow_path.density_weights", self.density_weights),
            ("slow_path.contour_weights", self.contour_weights),
        ] {
            if weights.iter().any(|w| !w.is_finite() || *w < 0.0)
                || weights.iter().sum::<f32>() <= 0.0
            {
                return Err(ConfigError::Inconsistent {
                    detail: if name.contains("density") {
                        "slow_path.density_weights must be finite, non-negative, not all zero"
                    } else {
                        "slow_path.contour_weights must be finite, non-negative, not all zero"
                    },
                });
            }
        }
        self.validate_selection()
    }

    fn validate_selection(&self) -> Result<(), ConfigError> {
        in_range("slow_path.score_quantile", self.score_quantile, 0.0, 1.0)?;
        positive("slow_path.score_area_factor", self.score_area_factor)?;
        positive(
            "slow_path.center_prior_box_sides",
            self.center_prior_box_sides,
        )?;
        in_range(
            "slow_path.max_aspect_change",
            self.max_aspect_change,
            1.0,
            100.0,
        )?;
        in_range(
            "slow_path.min_scale_change",
            self.min_scale_change,
            0.01,
            1.0,
        )?;
        in_range("slow_path.min_compactness", self.min_compactness, 0.0, 1.0)?;
        in_range(
            "slow_path.scale_learning_rate",
            self.scale_learning_rate,
            0.0,
            1.0,
        )?;
        positive("slow_path.max_jump_box_sides", self.max_jump_box_sides)?;
        count_in(
            "slow_path.mode_recheck_after",
            self.mode_recheck_after as usize,
            1,
            u32::MAX as usize,
        )?;
        Ok(())
    }
}

/// Which components run (the paper's ablation).
#[allow(clippy::struct_excessive_bools)] // independent switches, one per component the paper ablates
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct Ablation {
    /// Kalman prediction and the adaptive radius. Default on.
    pub kalman: bool,
    /// Normal-flow direction and the forward cone. Default on.
    pub direction: bool,
    /// Periodic detection-based correction (the slow pathway). Default on.
    pub correction: bool,
    /// Event filtering (repeated and reactivated events). Default on.
    pub event_filter: bool,
}

impl Default for Ablation {
    fn default() -> Self {
        Self {
            kalman: true,
            direction: true,
            correction: true,
            event_filter: true,
        }
    }
}

/// The whole configuration.
#[derive(Clone, Debug, Default, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
pub struct TrackerConfig {
    /// The Kalman filter.
    pub kalman: KalmanConfig,
    /// The fast pathway.
    pub fast_path: FastPathConfig,
    /// The slow pathway.
    pub slow_path: SlowPathConfig,
    /// Component switches.
    pub ablation: Ablation,
}

/// The paper's ablation variants, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum Variant {
    /// Everything on.
    Full,
    /// No Kalman filter.
    WithoutKalman,
    /// No direction estimation.
    WithoutDirection,
    /// No correction.
    WithoutCorrection,
    /// Plain FFT matching: none of the three.
    Origin,
}

impl Variant {
    /// Every variant, in the paper's table order.
    pub const ALL: [Self; 5] = [
        Self::Full,
        Self::WithoutDirection,
        Self::WithoutKalman,
        Self::WithoutCorrection,
        Self::Origin,
    ];

    /// Kebab-case name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Full => "full",
            Self::WithoutKalman => "without-kalman",
            Self::WithoutDirection => "without-direction",
            Self::WithoutCorrection => "without-correction",
            Self::Origin => "origin",
        }
    }
}

impl TrackerConfig {
    /// The defaults with the components of `variant` switched off.
    #[must_use]
    pub fn variant(variant: Variant) -> Self {
        let mut config = Self::default();
        let a = &mut config.ablation;
        match variant {
            Variant::Full => {}
            Variant::WithoutKalman => a.kalman = false,
            Variant::WithoutDirection => a.direction = false,
            Variant::WithoutCorrection => a.correction = false,
            Variant::Origin => (a.kalman, a.direction, a.correction) = (false, false, false),
        }
        config
    }

    /// This configuration with `variant`'s ablation switches (`Full` keeps this one's own).
    #[must_use]
    pub fn with_variant(mut self, variant: Variant) -> Self {
        if variant != Variant::Full {
            self.ablation = Self::variant(variant).ablation;
        }
        self
    }

    /// Checks every number.
    ///
    /// # Errors
    /// The first parameter that is not finite or out of its range, named.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let k = &self.kalman;
        let f = &self.fast_path;
        positive("kalman.initial_position_std_px", k.initial_position_std_px)?;
        positive(
            "kalman.initial_velocity_std_px_per_s",
            k.initial_velocity_std_px_per_s,
        )?;
        positive(
            "kalman.acceleration_std_px_per_s2",
            k.acceleration_std_px_per_s2,
        )?;
        positive("kalman.measurement_std_px", k.measurement_std_px)?;
        positive(
            "kalman.initial_acceleration_std_px_per_s2",
            k.initial_acceleration_std_px_per_s2,
        )?;
        positive("kalman.jerk_std_px_per_s3", k.jerk_std_px_per_s3)?;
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
        self.slow_path.validate()
    }
}

fn count_in(name: &'static str, value: usize, min: usize, max: usize) -> Result<(), ConfigError> {
    if (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: value as f64,
            min: min as f64,
            max: max as f64,
        })
    }
}

fn positive(name: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: f64::from(value),
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

fn non_negative(name: &'static str, value: f32) -> Result<(), ConfigError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: f64::from(value),
            min: 0.0,
            max: f64::INFINITY,
        })
    }
}

fn in_range(name: &'static str, value: f32, min: f64, max: f64) -> Result<(), ConfigError> {
    let v = f64::from(value);
    if value.is_finite() && v >= min && v <= max {
        Ok(())
    } else {
        Err(ConfigError::OutOfRange {
            name,
            value: v,
            min,
            max,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_nan_is_refused() {
        assert!(TrackerConfig::default().validate().is_ok());
        let mut c = TrackerConfig::default();
        c.fast_path.match_threshold = f32::NAN;
        let err = c.validate().unwrap_err();
        assert!(
            err.to_string().contains("fast_path.match_threshold"),
            "{err}"
        );
        let mut c = TrackerConfig::default();
        c.fast_path.max_search_radius_px = 1.0;
        assert!(matches!(
            c.validate(),
            Err(ConfigError::Inconsistent { .. })
        ));
    }

    #[test]
    fn origin_switches_off_the_three_components() {
        let a = TrackerConfig::variant(Variant::Origin).ablation;
        assert!(!a.kalman && !a.direction && !a.correction && a.event_filter);
    }
}
