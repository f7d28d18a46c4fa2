//! The FSFT tracker: a preallocated pipeline that turns each event packet into an estimate.
//!
//! Per packet (the paper's fast pathway, Fig. "Overview of FSFT"):
//! 1. predict the Kalman state over the packet's real `dt`; search radius `r = r0 + α·tr(P_xy)`;
//! 2. ingest the packet's events near the prediction into the sliding window, dropping repeated
//!    and reactivated events ([`event_filter`](crate::fast_path::event_filter));
//! 3. estimate the normal-flow direction near the prediction
//!    ([`direction`](crate::fast_path::direction)): by default local planes, the pooled
//!    gradient of the window's latest times; or one plane over the packet's events, as the
//!    paper writes it ([`DirectionMethod`]);
//!
//!    Steps 2 and 3 and the slow pathway's event history share one pass over the packet, a
//!    [`RegionScan`] that finds the events near the prediction without a branch per event: on a
//!    dense background almost every event is far from the target, and three scans that each
//!    branched on every event were most of the fast pathway's time.
//! 4. generate candidates in the forward cone ([`crate::fast_path::candidates`]);
//! 5. for each candidate, the occupancy patch (Hann-weighted), its FFT magnitude spectrum, and
//!    its correlation with the template's ([`spectrum`](crate::fast_path::spectrum));
//! 6. the best candidate above `τ_match` is the measurement (Kalman update); above `τ_conf` the
//!    template moves towards it (EMA with rate `η`).
//!
//! Every `N` packets, the slow pathway ([`crate::slow_path`]): the detector runs in the ROI
//! extrapolated from recent positions; a valid detection resets the Kalman position, moves the
//! box size towards the detection's and rebuilds the template there. When the target is lost
//! the ROI is the largest configured, centred on the extrapolation (re-acquisition).
//!
//! Allocation contract: [`Tracker::new`] allocates every buffer (the window planes, the FFT plan
//! and its scratch, the patches, the candidate list at its capacity, the event history and the
//! detector's planes); [`Tracker::process`] allocates nothing, whatever the packet (proven by
//! `tests/no_alloc` in `aeuav-tests`).

use crate::config::{DetectionMode, DirectionMethod, Refinement, SpectralWindow, TrackerConfig};
use crate::error::ConfigError;
use crate::fast_path::candidates;
use crate::fast_path::direction::{GradientFit, PlaneFit};
use crate::fast_path::event_filter::{EventWindow, FilterStats};
use crate::fast_path::fast_fft_size;
use crate::fast_path::spectrum::{Fft2d, NormalizedSpectrum};
use crate::geometry::{BoundingBox, SensorGeometry};
use crate::kalman::MotionFilter;
use crate::packet::EventPacket;
use crate::region::{PixelRegion, RegionScan, SCAN_BLOCK, select};
use crate::slow_path::{
    ActivationStats, Detector, EventHistory, Expectation, PositionHistory, roi_side, square_roi,
};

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
}

/// The tracker's output for one packet.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Estimate {
    /// End of the packet's window, µs: the time the estimate stands for.
    pub timestamp_micros: i64,
    /// The target box, sensor pixels.
    pub bbox: BoundingBox,
    /// Velocity, px/s.
    pub velocity_px_per_sec: (f32, f32),
    /// Best spectral correlation of the packet, `[0, 1]` (0 without a match).
    pub confidence: f32,
    /// Tracking state.
    pub status: TrackStatus,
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
    /// Whether the direction estimate (plane or local gradient) gave the cone, rather than the
    /// Kalman velocity.
    pub direction_measured: bool,
    /// The slow pathway's activation this packet, if it ran.
    pub correction: Option<CorrectionDiagnostics>,
}

/// What the slow pathway did on a packet where it ran.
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

/// An activation due after a packet's fast step: what `correct` needs from that packet.
#[derive(Clone, Copy, Debug)]
struct Deferred {
    now: i64,
    predicted: (f32, f32),
    confidence: f32,
    status: TrackStatus,
    /// The ROI side, once the first half has run.
    begun: Option<usize>,
}

/// The tracker.
#[derive(Debug)]
pub struct Tracker {
    config: TrackerConfig,
    sensor: SensorGeometry,
    kalman: MotionFilter,
    window: EventWindow,
    scan: RegionScan,
    fft: Fft2d,
    n: usize,
    apodisation: Vec<f32>,
    /// Occupancy of the search region, row-major, `region_side²`.
    region: Vec<f32>,
    region_side: usize,
    /// Region pixels per patch sample along each axis (1 unless the patch is wider than
    /// `max_fft_size`).
    bin: usize,
    /// With `bin > 1`: the sums of the `bin × bin` blocks of the region image, each at its
    /// top-left pixel, and the row sums they are made from.
    binned: Vec<f32>,
    binned_rows: Vec<f32>,
    patch: Vec<f32>,
    spectrum: Vec<f32>,
    best_patch: Vec<f32>,
    template_patch: Vec<f32>,
    template: NormalizedSpectrum,
    candidates: Vec<(f32, f32)>,
    box_size: (f32, f32),
    position: (f32, f32),
    last_end_micros: Option<i64>,
    misses: u32,
    initialized: bool,
    diagnostics: PacketDiagnostics,
    history: EventHistory,
    positions: PositionHistory,
    detector: Detector,
    /// The slow pathway's mode, resolved from `Auto` over the first two activations.
    mode: DetectionMode,
    /// While the mode is still [`DetectionMode::Auto`]: the contour detection's overlap with the
    /// box at the first activation, waiting for the density detection of the second.
    contour_probe: Option<f64>,
    packets_since_correction: u32,
    /// Activations in a row without an accepted detection.
    failed_activations: u32,
    /// The activation `process_deferred` left for `run_deferred`.
    deferred: Option<Deferred>,
}

impl Tracker {
    /// Validates the configuration and the initial box, plans the FFT and allocates every buffer.
    ///
    /// # Errors
    /// An invalid configuration value, or an initial box that is not finite, empty or outside
    /// the sensor.
    pub fn new(
        config: TrackerConfig,
        sensor: SensorGeometry,
        init_box: BoundingBox,
    ) -> Result<Self, ConfigError> {
        config.validate()?;
        init_box.validate_in(sensor)?;
        let f = &config.fast_path;
        let side = (init_box.w.max(init_box.h) * f.patch_scale).ceil() as usize;
        let side = side.clamp(f.patch_px_range.0, f.patch_px_range.1);
        // A patch wider than the largest FFT is sampled every `bin` px.
        let bin = side.div_ceil(f.max_fft_size).max(1);
        let n = fast_fft_size(side.div_ceil(bin));
        let max_radius = f.max_search_radius_px.max(f.fixed_search_radius_px).ceil() as usize;
        let region_side = n * bin + 2 * max_radius + 4;
        let binned_len = if bin > 1 {
            region_side * region_side
        } else {
            0
        };
        let apodisation = apodisation(n, f.spectral_window);
        let kalman = config.kalman.filter((init_box.cx, init_box.cy));
        Ok(Self {
            window: EventWindow::new(sensor, f.window_micros),
            scan: RegionScan::default(),
            fft: Fft2d::new(n),
            apodisation,
            region: vec![0.0; region_side * region_side],
            region_side,
            bin,
            binned: vec![0.0; binned_len],
            binned_rows: vec![0.0; binned_len],
            patch: vec![0.0; n * n],
            spectrum: vec![0.0; n * n],
            best_patch: vec![0.0; n * n],
            template_patch: vec![0.0; n * n],
            template: NormalizedSpectrum::with_len(n * n),
            candidates: Vec::with_capacity(f.max_candidates),
            box_size: (init_box.w, init_box.h),
            position: (init_box.cx, init_box.cy),
            last_end_micros: None,
            misses: 0,
            initialized: false,
            diagnostics: PacketDiagnostics::default(),
            history: EventHistory::new(config.slow_path.history_capacity),
            positions: PositionHistory::new(config.slow_path.extrapolation_positions),
            detector: Detector::new(
                config.slow_path.roi_px_range.1,
                config.slow_path.roi_px_range.1,
            )
            .with_max_samples(config.slow_path.max_roi_samples),
            mode: config.slow_path.mode,
            contour_probe: None,
            packets_since_correction: 0,
            failed_activations: 0,
            deferred: None,
            kalman,
            n,
            sensor,
            config,
        })
    }

    /// Starts a new sequence at `init_box`, reusing every buffer.
    ///
    /// # Errors
    /// An initial box that is not finite, empty or outside the sensor.
    pub fn reset(&mut self, init_box: BoundingBox) -> Result<(), ConfigError> {
        init_box.validate_in(self.sensor)?;
        let k = &self.config.kalman;
        self.kalman
            .reset((init_box.cx, init_box.cy), &k.initial_stds());
        self.window.clear();
        self.box_size = (init_box.w, init_box.h);
        self.position = (init_box.cx, init_box.cy);
        self.last_end_micros = None;
        self.misses = 0;
        self.initialized = false;
        self.template.clear();
        self.history.clear();
        self.positions.clear();
        self.mode = self.config.slow_path.mode;
        self.contour_probe = None;
        self.packets_since_correction = 0;
        self.failed_activations = 0;
        self.deferred = None;
        Ok(())
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    /// Side of the FFT patches, samples (each sample covers [`Self::patch_bin`]² pixels).
    #[must_use]
    pub fn patch_samples(&self) -> usize {
        self.n
    }

    /// Pixels per patch sample along each axis: 1, or more when the patch is wider than
    /// `fast_path.max_fft_size`.
    #[must_use]
    pub fn patch_bin(&self) -> usize {
        self.bin
    }

    /// Diagnostics of the last packet.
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

    /// The current estimate without processing anything.
    #[must_use]
    pub fn estimate(
        &self,
        timestamp_micros: i64,
        confidence: f32,
        status: TrackStatus,
    ) -> Estimate {
        let v = if self.config.ablation.kalman {
            self.kalman.velocity_px_per_sec()
        } else {
            (0.0, 0.0)
        };
        Estimate {
            timestamp_micros,
            bbox: self.current_box(),
            velocity_px_per_sec: v,
            confidence,
            status,
        }
    }

    /// Processes one packet. Infallible and allocation-free: a sparse packet, events far from the
    /// target or a lost target are states of the [`Estimate`], not errors.
    pub fn process(&mut self, packet: &EventPacket<'_>) -> Estimate {
        let fast = self.process_deferred(packet);
        self.run_deferred().unwrap_or(fast)
    }

    /// [`Self::process`] without the slow pathway's activation: when one is due it waits for
    /// [`Self::run_deferred`] (or the next packet, which runs it first), so one call does a
    /// packet's fast step or an activation, not both. The estimate is the fast pathway's; the
    /// state after `run_deferred` is the one `process` leaves, so later packets give the same
    /// estimates either way.
    pub fn process_deferred(&mut self, packet: &EventPacket<'_>) -> Estimate {
        // An activation left from the previous packet runs first, as `process` would have.
        self.run_deferred();
        let end = packet.end_micros();
        let dt_secs = match self.last_end_micros {
            Some(last) => (end - last) as f32 * 1e-6,
            None => (end - packet.start_micros()) as f32 * 1e-6,
        };
        self.last_end_micros = Some(end);
        let fast = self.config.fast_path;
        let use_kalman = self.config.ablation.kalman;
        if use_kalman {
            self.kalman.predict(dt_secs);
        }
        let predicted = if use_kalman {
            self.kalman.position_px()
        } else {
            self.position
        };
        let radius = if use_kalman {
            self.kalman.search_radius_px(
                fast.search_radius_base_px,
                fast.search_radius_gain_per_px,
                fast.max_search_radius_px,
            )
        } else {
            fast.fixed_search_radius_px
        };
        self.diagnostics = PacketDiagnostics {
            search_radius_px: radius,
            ..PacketDiagnostics::default()
        };

        let fit = self.scan_packet(packet, predicted, radius);
        self.fill_region(predicted, end);

        if !self.initialized {
            let count = self.extract_patch(predicted, (0.0, 0.0));
            if count >= fast.min_template_events {
                self.template_patch.copy_from_slice(&self.patch);
                self.refresh_template();
                self.initialized = self.template.is_valid();
            }
            self.position = predicted;
            self.positions.push(end, predicted.0, predicted.1);
            return self.estimate(end, 0.0, TrackStatus::Initializing);
        }

        let (confidence, status) = self.fast_step(fit, predicted, radius, dt_secs);
        self.keep_on_sensor();
        self.positions.push(end, self.position.0, self.position.1);

        if self.config.ablation.correction {
            self.packets_since_correction += 1;
            if self.packets_since_correction >= self.config.slow_path.interval_packets {
                self.packets_since_correction = 0;
                self.deferred = Some(Deferred {
                    now: end,
                    predicted,
                    confidence,
                    status,
                    begun: None,
                });
            }
        }
        self.estimate(end, confidence, status)
    }

    /// Runs the activation [`Self::process_deferred`] left, if any (both its halves). Returns
    /// the packet's estimate again, corrected, when the activation's detection reset the state
    /// (`None` when nothing was pending or nothing was detected: the fast estimate stands).
    /// Infallible and allocation-free; [`Self::diagnostics`] then holds the activation's.
    pub fn run_deferred(&mut self) -> Option<Estimate> {
        while self.deferred.is_some() {
            if let Some(corrected) = self.run_deferred_half() {
                return Some(corrected);
            }
        }
        None
    }

    /// Runs the next half of the deferred activation: first the accumulation and the features
    /// every mode shares, then the mode's features, the segmentation and the correction (which
    /// returns as [`Self::run_deferred`] does). A caller with spare calls between packets (an
    /// autopilot's driver chunks) so spreads an activation over two of them.
    pub fn run_deferred_half(&mut self) -> Option<Estimate> {
        let deferred = self.deferred?;
        match deferred.begun {
            None => {
                let side = self.begin_correction(deferred.now);
                self.deferred = Some(Deferred {
                    begun: Some(side),
                    ..deferred
                });
                None
            }
            Some(side) => {
                self.deferred = None;
                let Deferred {
                    now,
                    predicted,
                    confidence,
                    status,
                    ..
                } = deferred;
                self.finish_correction(now, predicted, status, side)
                    .then(|| self.estimate(now, confidence, TrackStatus::Tracking))
            }
        }
    }

    /// Whether an activation waits for [`Self::run_deferred`].
    #[must_use]
    pub fn has_deferred(&self) -> bool {
        self.deferred.is_some()
    }

    /// The one pass over the packet's events: the slow pathway keeps those near the target (a
    /// region twice its ROI) from the packets that can fall inside the next activation's
    /// accumulation; the window ingests those around the prediction (step 2); and the plane of
    /// step 3 is fitted to those within the box's half side plus the search radius of it.
    /// A [`RegionScan`] over the union of the three regions finds them; each consumer then tests
    /// its own region. Returns the plane fit, when the direction is estimated this packet.
    fn scan_packet(
        &mut self,
        packet: &EventPacket<'_>,
        predicted: (f32, f32),
        radius: f32,
    ) -> Option<PlaneFit> {
        let gather = (self.config.ablation.correction && self.gathers(packet))
            .then(|| square_roi(predicted, self.roi_side(true), self.sensor));
        let half = (self.region_side / 2) as f32;
        let window = PixelRegion::around(predicted.0, predicted.1, half, self.sensor);
        let reach = self.direction_reach(radius);
        let mut fit = (self.initialized
            && self.config.ablation.direction
            && self.config.fast_path.direction_method == DirectionMethod::Plane)
            .then(|| PlaneFit::new(predicted, packet.start_micros()));
        // Pixel centres within `reach` of the prediction, with a pixel to spare for rounding.
        let fit_region =
            fit.map(|_| PixelRegion::around(predicted.0, predicted.1, reach + 1.0, self.sensor));
        let union = window
            .union(gather.unwrap_or(PixelRegion::EMPTY))
            .union(fit_region.unwrap_or(PixelRegion::EMPTY));

        let filtered = self.config.ablation.event_filter;
        let leaving = self.window.begin_packet(packet);
        let mut stats = FilterStats::default();
        let (xs, ys, ts) = (packet.x(), packet.y(), packet.timestamp_micros());
        let (history, events) = (&mut self.history, &mut self.window);
        let budget = self.config.fast_path.max_events_near_target;
        let (stride, skipped) = if xs.len() > budget {
            let near = RegionScan::count_inside(xs, ys, union);
            let stride = near.div_ceil(budget).max(1);
            (stride, near - near.div_ceil(stride))
        } else {
            (1, 0)
        };
        stats.skipped = skipped as u32;
        // Block by block, each consumer narrows the block's indices to its own region without a
        // branch, then runs on those: the regions overlap in no pattern a predictor could learn.
        self.scan
            .for_each_block_inside_every(xs, ys, union, stride, |base, inside, spare| {
                let end = (base + SCAN_BLOCK).min(xs.len());
                let (xs, ys, ts) = (&xs[base..end], &ys[base..end], &ts[base..end]);
                if let Some(g) = gather {
                    for &k in select(inside, |k| g.contains(xs[k], ys[k]), spare) {
                        let k = usize::from(k);
                        history.push(xs[k], ys[k], ts[k]);
                    }
                }
                for &k in select(inside, |k| window.contains(xs[k], ys[k]), spare) {
                    let (x, y, t) = (xs[usize::from(k)], ys[usize::from(k)], ts[usize::from(k)]);
                    if filtered {
                        events.offer(x, y, t, leaving, &mut stats);
                    } else {
                        events.offer_unfiltered(x, y, t, &mut stats);
                    }
                }
                if let Some(fit) = &mut fit {
                    let near = |k: usize| {
                        let dx = f32::from(xs[k]) + 0.5 - predicted.0;
                        let dy = f32::from(ys[k]) + 0.5 - predicted.1;
                        (dx.abs() <= reach) & (dy.abs() <= reach)
                    };
                    for &k in select(inside, near, spare) {
                        let k = usize::from(k);
                        fit.add(xs[k], ys[k], ts[k]);
                    }
                }
            });
        stats.outside =
            (xs.len() as u32) - stats.accepted - stats.repeated - stats.reactivated - stats.skipped;
        self.diagnostics.filter = stats;
        fit
    }

    /// Steps 3 to 6 of the fast pathway; updates the position and returns the confidence and
    /// the status.
    fn fast_step(
        &mut self,
        fit: Option<PlaneFit>,
        predicted: (f32, f32),
        radius: f32,
        dt_secs: f32,
    ) -> (f32, TrackStatus) {
        let fast = self.config.fast_path;
        // 3. Direction: the estimate, else the Kalman velocity, else none.
        let direction = self.direction(fit, predicted, radius, dt_secs);

        // 4. Candidates.
        let cos_half_angle = fast.cone_half_angle_deg.to_radians().cos();
        candidates::generate(
            radius,
            fast.candidate_step_px,
            direction,
            cos_half_angle,
            &mut self.candidates,
        );
        self.diagnostics.candidates = self.candidates.len();

        // 5. Match.
        let (rho, delta) = self.best_candidate(predicted);

        // 6. Measurement, template update, state.
        if rho >= fast.match_threshold {
            let mut measured = (predicted.0 + delta.0, predicted.1 + delta.1);
            if fast.refinement == Refinement::EventCentroid
                && let Some(refined) = self.mean_shift(
                    predicted,
                    (self.position.0 + delta.0, self.position.1 + delta.1),
                )
            {
                measured = refined;
            }
            if self.config.ablation.kalman {
                self.kalman.update(measured);
                self.position = self.kalman.position_px();
            } else {
                self.position = measured;
            }
            self.misses = 0;
            if rho > fast.confidence_threshold {
                let eta = fast.learning_rate;
                for (t, c) in self.template_patch.iter_mut().zip(&self.best_patch) {
                    *t = (1.0 - eta) * *t + eta * c;
                }
                self.refresh_template();
            }
            (rho.max(0.0), TrackStatus::Tracking)
        } else {
            self.misses = self.misses.saturating_add(1);
            if self.config.ablation.kalman {
                let decay = (-dt_secs * 1e6 / fast.coast_velocity_tau_micros).exp();
                self.kalman.damp_velocity(decay);
            }
            self.position = predicted;
            let status = if self.misses >= fast.lost_after_packets {
                TrackStatus::Lost
            } else {
                TrackStatus::Coasting
            };
            (0.0, status)
        }
    }

    /// Whether `packet` can hold events of the next activation's accumulation: the packets after
    /// it until the activation span less than `accumulation_micros` (at this packet's length).
    fn gathers(&self, packet: &EventPacket<'_>) -> bool {
        let slow = &self.config.slow_path;
        if !self.initialized {
            return true;
        }
        let after = slow
            .interval_packets
            .saturating_sub(self.packets_since_correction + 1);
        let length = packet.end_micros() - packet.start_micros();
        i64::from(after) * length < slow.accumulation_micros
    }

    /// The slow pathway's ROI side for the current box and speed; `gather` gives the region the
    /// history keeps (twice the ROI, so the next activation finds its events wherever the
    /// extrapolation puts it). Lost targets search the largest ROI.
    fn roi_side(&self, gather: bool) -> usize {
        let slow = &self.config.slow_path;
        let (lo, hi) = slow.roi_px_range;
        if self.misses >= self.config.fast_path.lost_after_packets {
            return hi;
        }
        let (vx, vy) = if self.config.ablation.kalman {
            self.kalman.velocity_px_per_sec()
        } else {
            (0.0, 0.0)
        };
        let side = roi_side(
            self.box_size.0.max(self.box_size.1),
            vx.hypot(vy),
            slow.accumulation_micros as f32 * 1e-6,
            slow.roi_scale,
            (lo, hi),
        );
        if gather { (2 * side).min(hi) } else { side }
    }

    /// The first half of an activation at `now` (the ROI, the accumulation and the features every
    /// mode shares); returns the ROI side.
    fn begin_correction(&mut self, now: i64) -> usize {
        let (center, _) = self
            .positions
            .extrapolate(now)
            .unwrap_or((self.position, (0.0, 0.0)));
        let side = self.roi_side(false);
        let region = square_roi(center, side, self.sensor);
        self.detector
            .begin(&self.history, region, now, &self.config.slow_path);
        side
    }

    /// The second half of the activation [`Self::begin_correction`] started; returns whether a
    /// detection reset the state.
    fn finish_correction(
        &mut self,
        now: i64,
        predicted: (f32, f32),
        status: TrackStatus,
        side: usize,
    ) -> bool {
        let slow = self.config.slow_path;
        let current = self.current_box();
        let expect = Expectation::like(current);
        let (detection, activation);
        if self.mode == DetectionMode::Auto {
            // The mode whose detection overlaps the box most: contour at the first activation
            // (its detection corrects as usual), density at the second, then the choice. One
            // detection per activation keeps the worst case of a packet to one mode's cost.
            match self.contour_probe {
                None => {
                    (detection, activation) =
                        self.detector.finish(DetectionMode::Contour, expect, &slow);
                    self.contour_probe = Some(detection.map_or(-1.0, |d| d.bbox.iou(&current)));
                }
                Some(contour) => {
                    let (d, s) = self.detector.finish(DetectionMode::Density, expect, &slow);
                    activation = s;
                    let density = d.map_or(-1.0, |d| d.bbox.iou(&current));
                    (self.mode, detection) = if density > contour {
                        (DetectionMode::Density, d)
                    } else {
                        (DetectionMode::Contour, None)
                    };
                    self.contour_probe = None;
                }
            }
        } else {
            (detection, activation) = self.detector.finish(self.mode, expect, &slow);
            if detection.is_none()
                && slow.mode == DetectionMode::Auto
                && self.failed_activations + 1 >= slow.mode_recheck_after
            {
                // Re-check: the next activations run the other mode (one detection per
                // activation, so the cost stays bounded); it keeps the lead while it detects.
                self.mode = match self.mode {
                    DetectionMode::Density => DetectionMode::Contour,
                    _ => DetectionMode::Density,
                };
                self.failed_activations = 0;
            }
        }
        let mut diagnostics = CorrectionDiagnostics {
            mode: self.mode,
            roi_side_px: side,
            stats: activation,
            accepted: false,
        };
        let accepted = detection.filter(|d| {
            let box_side = self.box_size.0.max(self.box_size.1);
            let jump = (d.bbox.cx - self.position.0).hypot(d.bbox.cy - self.position.1) / box_side;
            status != TrackStatus::Tracking || jump <= slow.max_jump_box_sides
        });
        let Some(detection) = accepted else {
            self.failed_activations = self.failed_activations.saturating_add(1);
            self.diagnostics.correction = Some(diagnostics);
            return false;
        };
        self.failed_activations = 0;
        diagnostics.accepted = true;
        self.diagnostics.correction = Some(diagnostics);
        let d = detection.bbox;
        let rate = slow.scale_learning_rate;
        self.box_size = (
            (1.0 - rate) * self.box_size.0 + rate * d.w,
            (1.0 - rate) * self.box_size.1 + rate * d.h,
        );
        if self.config.ablation.kalman {
            self.kalman
                .reset_position((d.cx, d.cy), self.config.kalman.initial_position_std_px);
        }
        self.position = (d.cx, d.cy);
        self.misses = 0;
        self.positions.clear();
        self.positions.push(now, d.cx, d.cy);
        if slow.reseed_template {
            let delta = (d.cx - predicted.0, d.cy - predicted.1);
            if self.extract_patch(predicted, delta) >= self.config.fast_path.min_template_events {
                self.template_patch.copy_from_slice(&self.patch);
                self.refresh_template();
            }
        }
        true
    }

    /// Clamps the position (and the Kalman state) to the sensor: an estimate never leaves it.
    fn keep_on_sensor(&mut self) {
        let (w, h) = (f32::from(self.sensor.width), f32::from(self.sensor.height));
        self.position = (self.position.0.clamp(0.0, w), self.position.1.clamp(0.0, h));
        if self.config.ablation.kalman {
            self.kalman.clamp_position((0.0, w), (0.0, h));
        }
    }

    /// Recomputes the template's spectrum from `template_patch`.
    fn refresh_template(&mut self) {
        self.fft.magnitude(&self.template_patch, &mut self.spectrum);
        self.template.set(&self.spectrum);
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

    /// The normal-flow direction near `predicted` (within the box's half side plus the search
    /// radius): the estimate when confident (the window's local gradient, or the plane fitted in
    /// [`Self::scan_packet`]), else the Kalman velocity's direction when it moves at least half
    /// a pixel per packet, else none.
    fn direction(
        &mut self,
        fit: Option<PlaneFit>,
        predicted: (f32, f32),
        radius: f32,
        dt_secs: f32,
    ) -> Option<(f32, f32)> {
        if !self.config.ablation.direction {
            return None;
        }
        let estimate = match self.config.fast_path.direction_method {
            DirectionMethod::Plane => fit.and_then(|f| f.solve()),
            DirectionMethod::LocalGradient => {
                let reach = self.direction_reach(radius);
                let region = PixelRegion::around(predicted.0, predicted.1, reach, self.sensor);
                let mut gradient = GradientFit::default();
                let now = self.last_end_micros.unwrap_or(0);
                self.window.gradient(region, now, &mut gradient);
                gradient.solve()
            }
        };
        match estimate {
            Some(d) if d.confidence >= self.config.fast_path.min_direction_confidence => {
                self.diagnostics.direction_measured = true;
                Some(d.unit)
            }
            _ if self.config.ablation.kalman => {
                let (vx, vy) = self.kalman.velocity_px_per_sec();
                let speed = vx.hypot(vy);
                (speed * dt_secs.max(1e-4) > 0.5).then(|| (vx / speed, vy / speed))
            }
            _ => None,
        }
    }

    /// Correlates every candidate around `predicted` with the template; returns the best `ρ` and
    /// its offset, and leaves its patch in `best_patch`.
    fn best_candidate(&mut self, predicted: (f32, f32)) -> (f32, (f32, f32)) {
        let mut best = (f32::NEG_INFINITY, (0.0f32, 0.0f32));
        for k in 0..self.candidates.len() {
            let delta = self.candidates[k];
            self.extract_patch(predicted, delta);
            self.fft.magnitude(&self.patch, &mut self.spectrum);
            let rho = self.template.correlate(&self.spectrum);
            if rho > best.0 {
                best = (rho, delta);
                self.best_patch.copy_from_slice(&self.patch);
            }
        }
        best
    }

    /// Mean-shift refinement of `start` (sensor px) over the region image: the centroid of the on
    /// pixels inside a window of the box's size times `patch_scale`, re-centred up to [`MEAN_SHIFT_ITERATIONS`] times or until
    /// it moves less than [`MEAN_SHIFT_TOLERANCE_PX`]. Unweighted, so the window's own position
    /// does not bias the result; returns `None` when the window holds no event.
    fn mean_shift(&self, region_center: (f32, f32), start: (f32, f32)) -> Option<(f32, f32)> {
        let side = self.region_side;
        let (x0, y0) = self.region_origin(region_center);
        let (x0, y0) = (x0 as f32, y0 as f32);
        // The window is the box grown by the patch scale: a target whose events lie on its outline
        // (a day silhouette) needs the whole outline inside, or each step drifts towards the
        // nearer edges.
        let grow = self.config.fast_path.patch_scale;
        let (hw, hh) = (grow * self.box_size.0 / 2.0, grow * self.box_size.1 / 2.0);
        let mut at = start;
        let mut found = false;
        for _ in 0..MEAN_SHIFT_ITERATIONS {
            let clip = |v: f32| (v.max(0.0) as usize).min(side);
            let (c0, c1) = (
                clip((at.0 - hw - x0).floor()),
                clip((at.0 + hw - x0).ceil()),
            );
            let (r0, r1) = (
                clip((at.1 - hh - y0).floor()),
                clip((at.1 + hh - y0).ceil()),
            );
            // Counts and twice the coordinate sums of the on pixels (pixel centres are at
            // half-integers), in integers: exact, and a branch-free loop over each row.
            let (mut count, mut sx2, mut sy2) = (0u64, 0u64, 0u64);
            for r in r0..r1 {
                let (mut row_count, mut row_sx2) = (0u32, 0u32);
                for (c, &v) in (c0..c1).zip(&self.region[r * side + c0..r * side + c1]) {
                    let on = u32::from(v > 0.0);
                    row_count += on;
                    row_sx2 += on * (2 * c as u32 + 1);
                }
                count += u64::from(row_count);
                sx2 += u64::from(row_sx2);
                sy2 += u64::from(row_count) * (2 * r as u64 + 1);
            }
            if count == 0 {
                break;
            }
            found = true;
            let (count, sx, sy) = (count as f32, sx2 as f32 / 2.0, sy2 as f32 / 2.0);
            let next = (x0 + sx / count, y0 + sy / count);
            let moved = (next.0 - at.0).hypot(next.1 - at.1);
            at = next;
            if moved < MEAN_SHIFT_TOLERANCE_PX {
                break;
            }
        }
        found.then_some(at)
    }

    /// Half side of the square around the prediction the direction is estimated over: the box's
    /// half side plus the search radius, px.
    fn direction_reach(&self, radius: f32) -> f32 {
        0.5 * self.box_size.0.max(self.box_size.1) + radius
    }

    /// The sensor pixel at the top-left corner of the region image centred at `center`.
    fn region_origin(&self, center: (f32, f32)) -> (i32, i32) {
        let half = (self.region_side / 2) as f32;
        (
            (center.0 - half).floor() as i32,
            (center.1 - half).floor() as i32,
        )
    }

    /// The region pixel at the top-left corner of the patch centred at `center + delta` in the
    /// region centred at `center` (the patch covers `n·bin` pixels a side).
    fn patch_corner(&self, center: (f32, f32), delta: (f32, f32)) -> (i32, i32) {
        let (x0, y0) = self.region_origin(center);
        let half = (self.n * self.bin) as f32 / 2.0;
        (
            (center.0 + delta.0 - half).round() as i32 - x0,
            (center.1 + delta.1 - half).round() as i32 - y0,
        )
    }

    /// Fills the region image with the window's occupancy around `center` at time `now`.
    fn fill_region(&mut self, center: (f32, f32), now: i64) {
        let side = self.region_side;
        let (x0, y0) = self.region_origin(center);
        for (r, row) in self.region.chunks_exact_mut(side).enumerate() {
            self.window.occupancy_row(x0, y0 + r as i32, now, row);
        }
        if self.bin > 1 {
            block_sums(
                &self.region,
                side,
                self.bin,
                &mut self.binned_rows,
                &mut self.binned,
            );
        }
    }

    /// Copies the apodised `n × n` patch centred at `center + delta` from the region image into
    /// `self.patch`; returns the number of on pixels in it. Parts of the patch outside the region
    /// are off.
    fn extract_patch(&mut self, center: (f32, f32), delta: (f32, f32)) -> usize {
        if self.bin > 1 {
            return self.extract_binned_patch(center, delta);
        }
        let (side, n) = (self.region_side, self.n);
        let (px, py) = self.patch_corner(center, delta);
        // Columns of the patch that fall inside the region: [c0, c1).
        let c0 = (-px).clamp(0, n as i32) as usize;
        let c1 = (side as i32 - px).clamp(0, n as i32) as usize;
        let mut count = 0;
        for r in 0..n {
            let out = &mut self.patch[r * n..(r + 1) * n];
            let ry = py + r as i32;
            if ry < 0 || ry as usize >= side || c0 >= c1 {
                out.fill(0.0);
                continue;
            }
            out[..c0].fill(0.0);
            out[c1..].fill(0.0);
            let src_start = (ry as usize) * side + (px + c0 as i32) as usize;
            let src = &self.region[src_start..src_start + (c1 - c0)];
            let weights = &self.apodisation[r * n + c0..r * n + c1];
            for ((o, &on), &w) in out[c0..c1].iter_mut().zip(src).zip(weights) {
                *o = on * w;
                count += usize::from(on > 0.0);
            }
        }
        count
    }

    /// [`Self::extract_patch`] on the coarse grid: patch sample `(r, c)` is the mean of the
    /// `bin × bin` block of the region at `(c·bin, r·bin)` from the patch's top-left corner.
    /// Samples whose block starts outside the region are off. Returns the on pixels covered.
    fn extract_binned_patch(&mut self, center: (f32, f32), delta: (f32, f32)) -> usize {
        let (side, n, bin) = (self.region_side, self.n, self.bin);
        let (px, py) = self.patch_corner(center, delta);
        let inv = 1.0 / (bin * bin) as f32;
        let mut covered = 0.0f32;
        for r in 0..n {
            let out = &mut self.patch[r * n..(r + 1) * n];
            let weights = &self.apodisation[r * n..(r + 1) * n];
            let ry = py + (r * bin) as i32;
            if ry < 0 || ry as usize >= side {
                out.fill(0.0);
                continue;
            }
            let row = &self.binned[ry as usize * side..(ry as usize + 1) * side];
            for (c, (o, &w)) in out.iter_mut().zip(weights).enumerate() {
                let rx = px + (c * bin) as i32;
                let sum = if rx >= 0 && (rx as usize) < side {
                    row[rx as usize]
                } else {
                    0.0
                };
                covered += sum;
                *o = sum * inv * w;
            }
        }
        covered as usize
    }
}

/// `out[y][x] = Σ region[y + dy][x + dx]` over `dy, dx < bin`, the block clipped to the
/// `side × side` region (pixels past its right and bottom edges count 0); `rows` holds the
/// horizontal sums.
fn block_sums(region: &[f32], side: usize, bin: usize, rows: &mut [f32], out: &mut [f32]) {
    for (line, sums) in region.chunks_exact(side).zip(rows.chunks_exact_mut(side)) {
        sums.copy_from_slice(line);
        for dx in 1..bin.min(side) {
            for (s, &v) in sums[..side - dx].iter_mut().zip(&line[dx..]) {
                *s += v;
            }
        }
    }
    for y in 0..side {
        let out_row = &mut out[y * side..(y + 1) * side];
        out_row.copy_from_slice(&rows[y * side..(y + 1) * side]);
        for dy in 1..bin.min(side - y) {
            for (o, &v) in out_row
                .iter_mut()
                .zip(&rows[(y + dy) * side..(y + dy + 1) * side])
            {
                *o += v;
            }
        }
    }
}

/// Most mean-shift steps of the centroid refinement.
pub const MEAN_SHIFT_ITERATIONS: usize = 4;
/// Mean-shift stops when a step moves less than this, px.
pub const MEAN_SHIFT_TOLERANCE_PX: f32 = 0.25;

/// Separable window weights for an `n × n` patch.
fn apodisation(n: usize, window: SpectralWindow) -> Vec<f32> {
    let w1: Vec<f32> = (0..n)
        .map(|i| match window {
            SpectralWindow::None => 1.0,
            SpectralWindow::Hann => {
                let x = (i as f32 + 0.5) / n as f32;
                (std::f32::consts::PI * x).sin().powi(2)
            }
        })
        .collect();
    let mut out = vec![0.0; n * n];
    for r in 0..n {
        for c in 0..n {
            out[r * n + c] = w1[r] * w1[c];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::block_sums;

    #[test]
    fn block_sums_are_the_clipped_block_totals() {
        let side = 7;
        let region: Vec<f32> = (0..side * side).map(|i| ((i * 37) % 5) as f32).collect();
        for bin in [1, 2, 3, 8] {
            let (mut rows, mut out) = (vec![0.0; side * side], vec![0.0; side * side]);
            block_sums(&region, side, bin, &mut rows, &mut out);
            for y in 0..side {
                for x in 0..side {
                    let mut total = 0.0;
                    for dy in 0..bin {
                        for dx in 0..bin {
                            if y + dy < side && x + dx < side {
                                total += region[(y + dy) * side + x + dx];
                            }
                        }
                    }
                    assert!(
                        (out[y * side + x] - total).abs() < 1e-6,
                        "bin {bin} at ({x}, {y})"
                    );
                }
            }
        }
    }
}
