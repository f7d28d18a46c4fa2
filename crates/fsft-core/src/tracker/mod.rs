//! The FSFT tracker: the orchestration of the two pathways over the shared motion state.
//!
//! Per packet (the paper's Fig. "Overview of FSFT"):
//! 1. **predict** the Kalman state over the packet's real `dt`; search radius
//!    `r = r0 + α·tr(P_xy)`;
//! 2. **scan** the packet once: a [`RegionScan`] over the union of the regions the pathways
//!    need finds the events near the prediction without a branch per event, and feeds each
//!    pathway's share ([`FastPath::begin_scan`], [`SlowPath::begin_scan`]): the sliding window
//!    (repeated and reactivated events removed), the plane fit, the slow pathway's history;
//! 3. **fast step** ([`FastPath::locate`]): the direction, the candidates in the forward cone,
//!    their spectral correlation with the template, the mean-shift refinement; the best
//!    candidate above `τ_match` is the measurement (Kalman update), and above `τ_conf` the
//!    template moves towards it ([`FastPath::learn`]);
//! 4. **maybe correct**: every `N` packets the slow pathway's activation ([`SlowPath::begin`],
//!    [`SlowPath::finish`]) detects the target in the ROI extrapolated from recent positions;
//!    a valid detection resets the Kalman position, moves the box size towards the detection's
//!    and, for a fast target (`slow_path.reseed_template`), rebuilds the template there;
//! 5. **estimate**: the box, velocity, confidence and status at the packet's end.
//!
//! The activation's two halves can run later than the packet that made it due (the *deferred*
//! halves, one small mechanism below): the streaming front spreads them over the calls after the
//! packet, and whatever is left runs first when the next packet comes, so the state every packet
//! starts from is the one [`Tracker::process`] leaves.
//!
//! Allocation contract: [`Tracker::new`] allocates every buffer (the pathways' own: the window
//! planes, the FFT plan and its scratch, the patches, the candidate list at its capacity, the
//! event history and the detector's planes; and the scan's index blocks); [`Tracker::process`]
//! allocates nothing, whatever the packet (proven by `tests/no_alloc` in `aeuav-tests`).

use crate::config::{TemplateReseed, TrackerConfig, deblurred};
use crate::ego_motion::EgoMotion;
use crate::error::ConfigError;
use crate::estimate::{Estimate, PacketDiagnostics, TrackStatus};
use crate::fast_path::{FastPath, LocateStats, Prior};
use crate::geometry::{BoundingBox, SensorGeometry, Velocity};
use crate::imu::GyroRing;
use crate::kalman::MotionFilter;
use crate::packet::EventPacket;
use crate::region::RegionScan;
use crate::slow_path::{SlowPath, TargetState};
use deferred::Deferred;
use speed::Start;

/// Measurements after which a start at the events' velocity is no longer undone.
const ESTABLISHED_AFTER_UPDATES: u32 = 3;

mod deferred;
mod ego;
mod identity;
mod judge;
mod scan;
mod speed;

/// The tracker: one target, one sensor, every buffer allocated by [`Tracker::new`].
///
/// # Examples
/// Track the synthetic moving square from its true first box:
/// ```
/// use fsft_core::synthetic::MovingSquare;
/// use fsft_core::{EventBuffer, SensorGeometry, TrackStatus, Tracker, TrackerConfig};
///
/// let scene = MovingSquare::default();
/// let mut events = EventBuffer::default();
/// scene.render(500_000, &mut events);
/// let mut tracker = Tracker::new(TrackerConfig::default(), scene.sensor, scene.truth_at(0))?;
/// let mut last = None;
/// for packet in events.packets_at_rate(120.0, 0, 500_000) {
///     last = Some(tracker.process(&packet));
/// }
/// let last = last.expect("60 packets");
/// assert_eq!(last.status, TrackStatus::Tracking);
/// assert!(last.bbox.iou(&scene.truth_at(last.timestamp_micros)) > 0.5);
///
/// // The next sequence reuses every buffer.
/// tracker.reset(scene.truth_at(0))?;
/// # Ok::<(), fsft_core::ConfigError>(())
/// ```
#[derive(Debug)]
pub struct Tracker {
    config: TrackerConfig,
    sensor: SensorGeometry,
    kalman: MotionFilter,
    scan: RegionScan,
    fast: FastPath,
    slow: SlowPath,
    ego: EgoMotion,
    /// The observer's gyro, when the caller gives it ([`Self::push_imu`]).
    gyro: Box<GyroRing>,
    box_size: (f32, f32),
    /// What the target's first extents say of the initial box's size.
    extent_calibration: judge::ExtentCalibration,
    position: (f32, f32),
    last_end_micros: Option<i64>,
    misses: u32,
    /// Measurements the filter took since the sequence started.
    updates: u32,
    /// Where and at what velocity the filter started moving with the first template (the speed
    /// adaptation), until the track is established: a start that carried the prediction past
    /// the box in one packet and found nothing there is undone.
    moving_start: Option<((f32, f32), (f32, f32))>,
    /// The initial box's centre and the time it stands for (the first packet's start), µs:
    /// a fast target found moving before the template is built is placed where its events'
    /// velocity carried it since.
    initial: Option<(i64, (f32, f32))>,
    /// Packets processed since the start, this one included.
    packets: u32,
    /// When the last slow-pathway activation was due, µs.
    last_activation_micros: Option<i64>,
    /// Time since the last accepted measurement or detection, s (drift awareness widens the
    /// slow pathway's search with it).
    unobserved_secs: f32,
    /// The Kalman speed at the last accepted measurement, px/s: while the target goes
    /// unobserved the speed adaptation keeps it (the coasting velocity decays, the target's
    /// speed does not), until the next measurement however long it is lost (a fast target is
    /// searched for as fast); 0 again when a start is undone or a detection resets the
    /// velocity.
    observed_speed_px_per_sec: f32,
    diagnostics: PacketDiagnostics,
    /// The activation [`Self::process_deferred`] left for [`Self::run_deferred`].
    deferred: Option<Deferred>,
}

impl Tracker {
    /// Validates the configuration and the initial box, plans the FFT and allocates every buffer.
    ///
    /// # Errors
    /// An invalid configuration value, or an initial box that is not finite, empty or outside
    /// the sensor.
    ///
    /// # Examples
    /// ```
    /// use fsft_core::{BoundingBox, ConfigError, SensorGeometry, Tracker, TrackerConfig};
    ///
    /// let init = BoundingBox { cx: 640.0, cy: 360.0, w: 24.0, h: 18.0 };
    /// let tracker = Tracker::new(TrackerConfig::default(), SensorGeometry::EVK4_HD, init)?;
    /// assert!(tracker.patch_samples() >= 4);
    ///
    /// let outside = BoundingBox { cx: 5000.0, ..init };
    /// assert!(matches!(
    ///     Tracker::new(TrackerConfig::default(), SensorGeometry::EVK4_HD, outside),
    ///     Err(ConfigError::InitialBox(_))
    /// ));
    /// # Ok::<(), ConfigError>(())
    /// ```
    pub fn new(
        config: TrackerConfig,
        sensor: SensorGeometry,
        init_box: BoundingBox,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        sensor
            .validate_for_tracking()
            .map_err(ConfigError::Sensor)?;
        init_box.validate_in(sensor)?;
        Ok(Self {
            kalman: config.kalman.filter((init_box.cx, init_box.cy)),
            scan: RegionScan::default(),
            fast: FastPath::new(
                config.fast_path,
                config.ablation,
                sensor,
                init_box,
                config.max_search_radius_px(),
            ),
            slow: SlowPath::new(config.slow_path, config.ablation.correction, sensor),
            ego: EgoMotion::new(config.ego_motion, sensor),
            gyro: Box::new(GyroRing::new()),
            box_size: (init_box.w, init_box.h),
            extent_calibration: judge::ExtentCalibration::new((init_box.w, init_box.h)),
            position: (init_box.cx, init_box.cy),
            last_end_micros: None,
            misses: 0,
            updates: 0,
            moving_start: None,
            initial: None,
            packets: 0,
            last_activation_micros: None,
            unobserved_secs: 0.0,
            observed_speed_px_per_sec: 0.0,
            diagnostics: PacketDiagnostics::default(),
            deferred: None,
            sensor,
            config,
        })
    }

    /// Starts a new sequence at `init_box`, reusing every buffer (the patch size stays the one
    /// the first box gave).
    ///
    /// # Errors
    /// An initial box that is not finite, empty or outside the sensor; the tracker is then
    /// unchanged.
    ///
    /// # Examples
    /// ```
    /// use fsft_core::{BoundingBox, SensorGeometry, Tracker, TrackerConfig};
    ///
    /// let first = BoundingBox { cx: 100.0, cy: 80.0, w: 20.0, h: 20.0 };
    /// let mut tracker = Tracker::new(TrackerConfig::default(), SensorGeometry::EVK4_HD, first)?;
    /// // ... process a sequence, then the next one starts elsewhere:
    /// tracker.reset(BoundingBox { cx: 900.0, ..first })?;
    /// assert!(tracker.reset(BoundingBox { w: f32::NAN, ..first }).is_err());
    /// # Ok::<(), fsft_core::ConfigError>(())
    /// ```
    pub fn reset(&mut self, init_box: BoundingBox) -> Result<(), ConfigError> {
        init_box.validate_in(self.sensor)?;
        let k = &self.config.kalman;
        self.kalman
            .reset((init_box.cx, init_box.cy), &k.initial_stds());
        self.fast.reset();
        self.slow.reset();
        self.ego.reset();
        self.box_size = (init_box.w, init_box.h);
        self.extent_calibration = judge::ExtentCalibration::new((init_box.w, init_box.h));
        self.position = (init_box.cx, init_box.cy);
        self.last_end_micros = None;
        self.misses = 0;
        self.updates = 0;
        self.moving_start = None;
        self.initial = None;
        self.packets = 0;
        self.last_activation_micros = None;
        self.unobserved_secs = 0.0;
        self.observed_speed_px_per_sec = 0.0;
        self.deferred = None;
        Ok(())
    }

    /// The sensor the tracker was made for.
    #[must_use]
    pub fn sensor(&self) -> SensorGeometry {
        self.sensor
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Side of the FFT patches, samples (each sample covers [`Self::patch_bin`]² pixels).
    #[must_use]
    pub fn patch_samples(&self) -> usize {
        self.fast.patch_samples()
    }

    /// Pixels per patch sample along each axis: 1, or more when the patch is wider than
    /// `fast_path.max_fft_size`.
    #[must_use]
    pub fn patch_bin(&self) -> usize {
        self.fast.patch_bin()
    }

    /// Diagnostics of the last packet (or of the last activation, when one ran after it).
    #[must_use]
    pub fn diagnostics(&self) -> PacketDiagnostics {
        self.diagnostics
    }

    /// The filter's position uncertainty, px: `sqrt(tr(P_xy) / 2)`, the standard deviation per
    /// axis (NaN without the Kalman filter).
    #[must_use]
    pub fn position_std_px(&self) -> f32 {
        if self.config.ablation.kalman {
            (self.kalman.position_variance_trace_px2() * 0.5).sqrt()
        } else {
            f32::NAN
        }
    }

    /// Processes one packet: predict, scan, fast step, the slow pathway's activation when due,
    /// estimate. Infallible and allocation-free: a sparse packet, events far from the target or
    /// a lost target are states of the [`Estimate`], not errors.
    ///
    /// # Examples
    /// An empty packet is a packet like any other: the tracker waits for events.
    /// ```
    /// use fsft_core::{BoundingBox, EventPacket, SensorGeometry, TrackStatus, Tracker, TrackerConfig};
    ///
    /// let init = BoundingBox { cx: 100.0, cy: 80.0, w: 20.0, h: 20.0 };
    /// let mut tracker = Tracker::new(TrackerConfig::default(), SensorGeometry::EVK4_HD, init)?;
    /// let empty = EventPacket::new(&[], &[], &[], &[], 0, 8_333)?;
    /// let estimate = tracker.process(&empty);
    /// assert_eq!(estimate.status, TrackStatus::Initializing);
    /// assert_eq!((estimate.timestamp_micros, estimate.bbox), (8_333, init));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn process(&mut self, packet: &EventPacket<'_>) -> Estimate {
        let fast = self.process_deferred(packet);
        self.run_deferred().unwrap_or(fast)
    }

    /// [`Self::process`] without the slow pathway's activation: when one is due it waits for
    /// [`Self::run_deferred`] (or the next packet, which runs it first), so one call does a
    /// packet's fast step or an activation, not both. The estimate is the fast pathway's.
    pub(crate) fn process_deferred(&mut self, packet: &EventPacket<'_>) -> Estimate {
        // An activation left from the previous packet runs first, as `process` would have.
        self.run_deferred();
        let end = packet.end_micros();
        let dt_secs = if let Some(last) = self.last_end_micros {
            (end - last) as f32 * 1e-6
        } else {
            self.initial = Some((packet.start_micros(), self.position));
            (end - packet.start_micros()) as f32 * 1e-6
        };
        self.last_end_micros = Some(end);
        self.packets = self.packets.saturating_add(1);
        let prior = self.predict(dt_secs, end);
        let fit = self.scan_packet(packet, &prior);
        self.fast.fill_region(prior.predicted, end);
        if !self.fast.is_initialized() {
            let start = self.start_moving(&prior);
            let built = self.fast.try_initialize(prior.predicted);
            self.position = prior.predicted;
            match start {
                Start::AtRest => {}
                Start::Moving { carried } if !built => {
                    if let Some(at) = carried {
                        // No template: the target already left the box it was given (a fast
                        // one, and a first packet of milliseconds). The next packet looks
                        // where the events' velocity took it.
                        let (x, y) = prior.predicted;
                        self.kalman.shift_position((at.0 - x, at.1 - y));
                        self.position = at;
                    } else {
                        // No template yet: the filter waits at rest where it is, so a velocity
                        // measured on a packet too sparse to build one cannot carry the box
                        // away.
                        let k = &self.config.kalman;
                        self.kalman.reset(prior.predicted, &k.initial_stds());
                    }
                }
                Start::Moving { .. } => {
                    self.moving_start = Some((prior.predicted, self.velocity()));
                }
            }
            self.slow.record(end, self.position);
            return self.estimate(end, 0.0, TrackStatus::Initializing);
        }
        let mut located = LocateStats::default();
        let measurement = self.fast.locate(&prior, fit, &mut located);
        self.diagnostics.candidates = located.candidates;
        self.diagnostics.direction_measured = located.direction_measured;
        let judged = measurement
            .and_then(|m| self.keep_identity(m, &prior))
            .and_then(|m| self.judge(m, &prior))
            .map(|(m, confidence)| (self.lead(m, &prior), confidence));
        if judged.is_none() && self.undo_leapt_start(&prior) {
            self.slow.record(end, self.position);
            return self.estimate(end, 0.0, TrackStatus::Coasting);
        }
        let (confidence, status) = match judged {
            Some((m, confidence)) => {
                self.position = if self.config.ablation.kalman {
                    self.kalman.update(m.position);
                    self.kalman.position_px()
                } else {
                    m.position
                };
                self.misses = 0;
                self.updates = self.updates.saturating_add(1);
                if self.updates >= ESTABLISHED_AFTER_UPDATES {
                    self.moving_start = None;
                }
                self.unobserved_secs = 0.0;
                let (vx, vy) = self.velocity();
                self.observed_speed_px_per_sec = vx.hypot(vy);
                self.fast.learn(&m);
                (confidence, TrackStatus::Tracking)
            }
            None => (0.0, self.coast(&prior)),
        };
        self.keep_on_sensor();
        self.slow.record(end, self.position);
        if self.slow.count_packet() {
            let since = self.last_activation_micros.or(self.initial.map(|(t, _)| t));
            self.last_activation_micros = Some(end);
            self.deferred = Some(Deferred {
                now: end,
                predicted: prior.predicted,
                since_activation_micros: since.map_or(0, |t| end.saturating_sub(t)),
                confidence,
                status,
                begun: None,
            });
        }
        self.estimate(end, confidence, status)
    }

    /// The estimate at `timestamp_micros` from the current state.
    pub(crate) fn estimate(
        &self,
        timestamp_micros: i64,
        confidence: f32,
        status: TrackStatus,
    ) -> Estimate {
        let (vx, vy) = self.velocity();
        Estimate {
            timestamp_micros,
            bbox: self.current_box(),
            velocity_px_per_sec: Velocity::new(vx, vy),
            confidence,
            status,
        }
    }

    /// Step 1: the window, process noise and reach for the target's speed; the Kalman
    /// prediction over `dt_secs` and the search radius (the last position and the fixed radius
    /// without the filter).
    fn predict(&mut self, dt_secs: f32, now_micros: i64) -> Prior {
        let adapted = self.speed_adapted(dt_secs);
        self.fast
            .adapt(adapted.window_micros, adapted.max_radius_px);
        let fast = &self.config.fast_path;
        let use_kalman = self.config.ablation.kalman;
        if use_kalman {
            self.kalman.predict_scaled(dt_secs, adapted.noise_scale);
            if let Some((vx, vy)) = self.compensation() {
                self.kalman.shift_position((vx * dt_secs, vy * dt_secs));
            }
        }
        let (predicted, radius) = if use_kalman {
            let radius = self
                .kalman
                .search_radius_px(
                    fast.search_radius_base_px,
                    fast.search_radius_gain_per_px,
                    adapted.max_radius_px,
                )
                .max(adapted.min_radius_px);
            (self.kalman.position_px(), radius)
        } else {
            (self.position, fast.fixed_search_radius_px)
        };
        self.diagnostics = PacketDiagnostics {
            search_radius_px: radius,
            window_micros: adapted.window_micros,
            event_speed_px_per_sec: self.fast.event_velocity().map_or(0.0, |(x, y)| x.hypot(y)),
            ..PacketDiagnostics::default()
        };
        Prior {
            predicted,
            radius,
            position: self.position,
            box_size: self.box_size,
            velocity: use_kalman.then(|| self.kalman.velocity_px_per_sec()),
            dt_secs,
            now_micros,
            keep_to_blob: self.config.ablation.identity && !self.kalman_says_fast(),
            neighbour_reach_px: self.config.identity.neighbour_reach_box_sides
                * self.box_size.0.max(self.box_size.1),
            background_velocity: self
                .config
                .ablation
                .ego_motion
                .then(|| self.ego.last_velocity())
                .flatten(),
        }
    }

    /// No match this packet: the estimate is the prediction, the velocity decays
    /// (`coast_velocity_tau_micros`); lost after `lost_after_packets` misses.
    fn coast(&mut self, prior: &Prior) -> TrackStatus {
        let fast = &self.config.fast_path;
        self.misses = self.misses.saturating_add(1);
        self.unobserved_secs += prior.dt_secs;
        if self.config.ablation.kalman {
            let decay = (-prior.dt_secs * 1e6 / fast.coast_velocity_tau_micros).exp();
            self.kalman.damp_velocity(decay);
            if let Some((vx, vy)) = self.compensation() {
                // Relative to the background the velocity is the target's minus the
                // background's; what decays is the velocity on the sensor (the camera keeps a
                // target it follows in view).
                self.kalman
                    .shift_velocity((-(1.0 - decay) * vx, -(1.0 - decay) * vy));
            }
        }
        self.position = prior.predicted;
        if self.misses >= fast.lost_after_packets {
            TrackStatus::Lost
        } else {
            TrackStatus::Coasting
        }
    }

    /// Applies an accepted detection `d` of the activation due after the packet predicted at
    /// `predicted`, `since_activation_micros` after the previous one was due: box size EMA
    /// (weighted by [`crate::config::SlowPathConfig::detection_weight`]), Kalman position reset (velocity
    /// kept, or the whole state with `reset_velocity`), the template rebuilt there (per
    /// `reseed_template`: by default for a fast target only). Fast or slow is judged once, on
    /// the state before the detection.
    fn correct(&mut self, d: BoundingBox, predicted: (f32, f32), since_activation_micros: i64) {
        let blur = self.blur_px(self.detection_span_micros());
        let (w, h) = deblurred((d.w, d.h), blur, self.config.speed.blur_correction);
        let slow = &self.config.slow_path;
        let fast = self.kalman_says_fast();
        // A fast target's size changes with its geometry, in milliseconds (a close pass): its
        // detections keep their weight per activation at every rate.
        let rate = slow.detection_weight(since_activation_micros, !fast);
        self.box_size = (
            (1.0 - rate) * self.box_size.0 + rate * w,
            (1.0 - rate) * self.box_size.1 + rate * h,
        );
        let reseed = match slow.reseed_template {
            TemplateReseed::Always => true,
            TemplateReseed::FastTargets => fast,
            TemplateReseed::Never => false,
        };
        if self.config.ablation.kalman {
            if slow.reset_velocity {
                let k = &self.config.kalman;
                self.kalman.reset((d.cx, d.cy), &k.initial_stds());
                self.observed_speed_px_per_sec = 0.0;
            } else {
                self.kalman
                    .reset_position((d.cx, d.cy), self.config.kalman.initial_position_std_px);
            }
        }
        self.position = (d.cx, d.cy);
        self.misses = 0;
        self.unobserved_secs = 0.0;
        if reseed {
            let delta = (d.cx - predicted.0, d.cy - predicted.1);
            self.fast.rebuild_template(predicted, delta);
        }
    }

    /// What the slow pathway reads of the shared state.
    fn target_state(&self) -> TargetState {
        let (vx, vy) = self.velocity();
        TargetState {
            bbox: self.current_box(),
            speed_px_per_sec: vx.hypot(vy),
            lost: self.misses >= self.config.fast_path.lost_after_packets,
            search_growth_px: if self.config.ablation.drift_awareness {
                2.0 * self.config.evidence.lost_search_px_per_sec * self.unobserved_secs
            } else {
                0.0
            },
            accumulation_micros: self.accumulation_micros(),
        }
    }

    /// The time the slow pathway's detection box spans, µs: its recent events, those whose
    /// time surface `exp(−Δt/τ)` is above `binarize_threshold` (`Δt < τ·ln(1/threshold)`),
    /// within the accumulation (both shortened with the window).
    fn detection_span_micros(&self) -> i64 {
        let slow = &self.config.slow_path;
        let accumulation = self.accumulation_micros();
        let scale = accumulation as f32 / slow.accumulation_micros as f32;
        let recent = scale * slow.time_surface_tau_micros * (1.0 / slow.binarize_threshold).ln();
        (recent.max(0.0) as i64).min(accumulation)
    }

    /// The slow pathway's accumulation, µs: shortened with the window.
    fn accumulation_micros(&self) -> i64 {
        let slow = self.config.slow_path.accumulation_micros;
        if self.window_shortened() {
            let base = self.config.fast_path.window_micros;
            let window = self.fast.window_micros();
            (slow as f64 * window as f64 / base as f64) as i64
        } else {
            slow
        }
    }

    /// The Kalman velocity, px/s (zero without the filter).
    fn velocity(&self) -> (f32, f32) {
        if self.config.ablation.kalman {
            self.kalman.velocity_px_per_sec()
        } else {
            (0.0, 0.0)
        }
    }

    /// Clamps the position (and the Kalman state) to the sensor: an estimate never leaves it.
    fn keep_on_sensor(&mut self) {
        let (w, h) = (f32::from(self.sensor.width), f32::from(self.sensor.height));
        self.position = (self.position.0.clamp(0.0, w), self.position.1.clamp(0.0, h));
        if self.config.ablation.kalman {
            self.kalman.clamp_position((0.0, w), (0.0, h));
        }
    }

    /// The current box.
    fn current_box(&self) -> BoundingBox {
        BoundingBox {
            cx: self.position.0,
            cy: self.position.1,
            w: self.box_size.0,
            h: self.box_size.1,
        }
    }
}
