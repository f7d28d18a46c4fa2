//! The fast pathway of FSFT (the paper's section "Per-Packet Frequency-Domain Localization"):
//! the stage that runs on every packet. [`FastPath`] owns its state (the sliding event window,
//! the region image, the patch sampler, the planned FFT, the template and the candidate list)
//! and the tracker drives it in three calls: [`FastPath::begin_scan`] (its share of the one
//! packet scan), [`FastPath::fill_region`] and [`FastPath::locate`] (direction, candidates,
//! matching, refinement), then [`FastPath::learn`] once the tracker accepted the measurement.
//!
//! - [`event_filter`]: repeated- and reactivated-event removal, the sliding occupancy window.
//! - [`direction`]: the normal-flow plane fit and the window's local gradient.
//! - [`candidates`]: candidate positions in the forward cone of the Kalman disc.
//! - [`spectrum`]: planned 2-D FFT magnitude spectra and their normalized correlation.
//! - `region_image`, `patch`, `template`, `refine`: the occupancy around the prediction, the
//!   apodised patches cut from it, the template and the mean-shift refinement.
//! - `blobs`, `neighbour`: the target's blob in the region image (with the identity gate), and
//!   the nearest other object, followed so a look-alike that touches the target can be parted
//!   from it.

mod blobs;
pub(crate) mod candidates;
pub(crate) mod direction;
pub(crate) mod event_filter;
mod evidence;
mod neighbour;
mod patch;
mod refine;
mod region_image;
pub(crate) mod spectrum;
mod template;

use crate::config::{Ablation, DirectionMethod, FastPathConfig, Refinement};
use crate::event::Polarity;
use crate::geometry::{BoundingBox, SensorGeometry};
use crate::packet::EventPacket;
use crate::region::{PixelRegion, SCAN_BLOCK, select};
use blobs::Blobs;
use direction::{GradientFit, MotionMoments, PlaneFit};
use event_filter::{EventWindow, FilterStats, Leaving};
use neighbour::{Neighbour, Sighting};
use patch::PatchSampler;
use region_image::RegionImage;
use spectrum::Fft2d;
use template::Template;

/// What the fast pathway needs of the shared state for one packet (after the prediction).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Prior {
    /// The predicted position, sensor px.
    pub predicted: (f32, f32),
    /// The search radius, px.
    pub radius: f32,
    /// The last estimate's position, sensor px (where the refinement starts from).
    pub position: (f32, f32),
    /// The box size, px.
    pub box_size: (f32, f32),
    /// The Kalman velocity, px/s (`None` without the filter).
    pub velocity: Option<(f32, f32)>,
    /// The packet's length since the last, s.
    pub dt_secs: f32,
    /// The packet's end, µs.
    pub now_micros: i64,
    /// Whether the refinement keeps to the target's blob this packet (the identity gate runs
    /// and the target is not fast).
    pub keep_to_blob: bool,
    /// How far from the target another object is followed, px (0: not followed; see the
    /// `neighbour` module).
    pub neighbour_reach_px: f32,
    /// The background's image velocity near the target from the ego-motion stage, px/s
    /// (`None` without it).
    pub background_velocity: Option<(f32, f32)>,
}

impl Prior {
    /// Half side of the square around the prediction the direction is estimated over: the
    /// box's half side plus the search radius, px.
    fn direction_reach(&self) -> f32 {
        0.5 * self.box_size.0.max(self.box_size.1) + self.radius
    }
}

/// The packet's measurement: the best candidate passed `τ_match`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Measurement {
    /// The measured position, sensor px.
    pub position: (f32, f32),
    /// The best spectral correlation.
    pub rho: f32,
    /// Whether the best candidate's patch belongs to this position, so the template may learn
    /// from it ([`FastPath::learn`]); not when the position was sought again elsewhere.
    pub learnable: bool,
}

/// What [`FastPath::locate`] reports for the packet's diagnostics.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LocateStats {
    /// Candidates correlated.
    pub candidates: usize,
    /// Whether the direction estimate, rather than the Kalman velocity, gave the cone.
    pub direction_measured: bool,
}

/// The fast pathway: every buffer it works in, allocated by [`FastPath::new`].
#[derive(Debug)]
pub(crate) struct FastPath {
    config: FastPathConfig,
    ablation: Ablation,
    sensor: SensorGeometry,
    window: EventWindow,
    region: RegionImage,
    /// The target's blob in the region image (with the identity gate).
    blobs: Blobs,
    /// The nearest other object, followed while it is near (with the identity gate).
    neighbour: Neighbour,
    sampler: PatchSampler,
    fft: Fft2d,
    patch: Vec<f32>,
    spectrum: Vec<f32>,
    best_patch: Vec<f32>,
    template: Template,
    candidates: Vec<(f32, f32)>,
    /// Side the patches span in the region image, px (samples times bin).
    patch_span: usize,
    /// The velocity of the events near the prediction over the last packet, px/s (the slope of
    /// their positions on their times; `None` with too few).
    event_velocity: Option<(f32, f32)>,
    /// Whether this packet's region image held, within the direction's reach of the
    /// prediction, occupied cells apart from the target's blob (`None` when no blob was
    /// selected this packet).
    other_near: Option<bool>,
    /// Whether the template was built (the first packet with enough events at the box).
    initialized: bool,
}

impl FastPath {
    /// Sizes the patches for `init_box` (`patch_scale` times its larger side, clamped to
    /// `patch_px_range`, sampled every `bin` px past `max_fft_size`), plans the FFT and
    /// allocates every buffer, the region's for a search radius up to `max_reach_px` (the
    /// speed adaptation's largest). `config` is valid.
    pub(crate) fn new(
        config: FastPathConfig,
        ablation: Ablation,
        sensor: SensorGeometry,
        init_box: BoundingBox,
        max_reach_px: f32,
    ) -> Self {
        let f = &config;
        let side = (init_box.w.max(init_box.h) * f.patch_scale).ceil() as usize;
        let side = side.clamp(f.patch_px_range.0, f.patch_px_range.1);
        // A patch wider than the largest FFT is sampled every `bin` px.
        let bin = side.div_ceil(f.max_fft_size).max(1);
        let n = fast_fft_size(side.div_ceil(bin));
        let patch_span = n * bin;
        let region_side = Self::region_side(patch_span, &config, f.max_search_radius_px);
        let max_side = Self::region_side(patch_span, &config, max_reach_px);
        Self {
            window: EventWindow::new(sensor, f.window_micros),
            region: RegionImage::with_max_side(region_side, max_side, bin),
            blobs: Blobs::new(if ablation.identity { max_side } else { 0 }),
            neighbour: Neighbour::default(),
            sampler: PatchSampler::new(n, f.spectral_window),
            fft: Fft2d::new(n),
            patch: vec![0.0; n * n],
            spectrum: vec![0.0; n * n],
            best_patch: vec![0.0; n * n],
            template: Template::with_len(n * n),
            candidates: Vec::with_capacity(f.max_candidates),
            patch_span,
            event_velocity: None,
            other_near: None,
            initialized: false,
            config,
            ablation,
            sensor,
        }
    }

    /// The region image's side for a search radius up to `max_radius_px`: the patch, the
    /// radius (or the fixed one without the filter, whichever is larger) on each side and 2 px
    /// to spare.
    fn region_side(patch_span: usize, config: &FastPathConfig, max_radius_px: f32) -> usize {
        let radius = max_radius_px.max(config.fixed_search_radius_px).ceil() as usize;
        patch_span + 2 * radius + 4
    }

    /// Forgets the window and the template (reuses every buffer).
    pub(crate) fn reset(&mut self) {
        self.window.clear();
        self.window.set_window_micros(self.config.window_micros);
        self.region.set_side(Self::region_side(
            self.patch_span,
            &self.config,
            self.config.max_search_radius_px,
        ));
        self.template.clear();
        self.neighbour.clear();
        self.event_velocity = None;
        self.other_near = None;
        self.initialized = false;
    }

    /// The speed adaptation's choice for the next packet: the window's length, µs, and the
    /// search radius cap, px (the region image grows with it, up to the allocated side).
    pub(crate) fn adapt(&mut self, window_micros: i64, max_radius_px: f32) {
        self.window.set_window_micros(window_micros);
        self.region.set_side(Self::region_side(
            self.patch_span,
            &self.config,
            max_radius_px,
        ));
    }

    /// The window's length this packet, µs.
    pub(crate) fn window_micros(&self) -> i64 {
        self.window.window_micros()
    }

    /// The velocity of the last packet's events near the prediction, px/s, when it had enough.
    pub(crate) fn event_velocity(&self) -> Option<(f32, f32)> {
        self.event_velocity
    }

    /// Whether the last packet's region held something apart from the target's blob within
    /// the direction's reach of the prediction (`None` when no blob was selected then: the
    /// identity gate off, a fast target, or no measurement).
    pub(crate) fn other_near(&self) -> Option<bool> {
        self.other_near
    }

    /// Keeps the velocity [`FastIngest::finish`] measured.
    pub(crate) fn set_event_velocity(&mut self, velocity: Option<(f32, f32)>) {
        self.event_velocity = velocity;
    }

    /// Side of the FFT patches, samples.
    pub(crate) fn patch_samples(&self) -> usize {
        self.sampler.samples()
    }

    /// Pixels per patch sample along each axis.
    pub(crate) fn patch_bin(&self) -> usize {
        self.region.bin()
    }

    /// Whether the template was built.
    pub(crate) fn is_initialized(&self) -> bool {
        self.initialized
    }

    /// Starts this packet's share of the scan: the window's region around the prediction,
    /// with the plane direction method the plane fit's region, and with the speed adaptation
    /// the motion moments of the events within the same reach.
    pub(crate) fn begin_scan(&mut self, packet: &EventPacket<'_>, prior: &Prior) -> FastIngest<'_> {
        let predicted = prior.predicted;
        let half = (self.region.side() / 2) as f32;
        let region = PixelRegion::around(predicted.0, predicted.1, half, self.sensor);
        // Before the first template the target's speed is unknown: the moments take the
        // events of the whole region, so a fast target's first packet is measured whole.
        let reach = if self.initialized {
            prior.direction_reach()
        } else {
            half
        };
        let fit = (self.initialized
            && self.ablation.direction
            && self.config.direction_method == DirectionMethod::Plane)
            .then(|| PlaneFit::new(predicted, packet.start_micros()));
        // Pixel centres within `reach` of the prediction, with a pixel to spare for rounding.
        let moments = self.ablation.speed_adaptation.then(|| {
            // A first packet may hold events from before its start (the recording's
            // beginning): the moments' slices cover every event's time.
            let start = packet.start_micros();
            let from = (packet.timestamp_micros().first()).map_or(start, |&t| t.min(start));
            (MotionMoments::new(packet.end_micros() - from), from)
        });
        let fit_region = if fit.is_some() || moments.is_some() {
            PixelRegion::around(predicted.0, predicted.1, reach + 1.0, self.sensor)
        } else {
            PixelRegion::EMPTY
        };
        self.other_near = None;
        let leaving = self.window.begin_packet(packet);
        FastIngest {
            window: &mut self.window,
            region,
            leaving,
            filtered: self.ablation.event_filter,
            stats: FilterStats::default(),
            fit,
            moments,
            fit_region,
            predicted,
            reach,
            initialized: self.initialized,
        }
    }

    /// Fills the region image with the window's occupancy around `center` at `now`.
    pub(crate) fn fill_region(&mut self, center: (f32, f32), now: i64) {
        self.region.fill(&self.window, center, now);
    }

    /// Builds the template at `center` when the patch there holds at least
    /// `min_template_events` on pixels; returns whether the tracker is now initialized.
    pub(crate) fn try_initialize(&mut self, center: (f32, f32)) -> bool {
        if self.rebuild_template(center, (0.0, 0.0)) {
            self.initialized = self.template.is_valid();
        }
        self.initialized
    }

    /// Rebuilds the template from the patch at `center + delta` of the current region image
    /// (centred at `center`) when it holds at least `min_template_events` on pixels; returns
    /// whether it did.
    pub(crate) fn rebuild_template(&mut self, center: (f32, f32), delta: (f32, f32)) -> bool {
        let count = self
            .sampler
            .extract(&self.region, center, delta, &mut self.patch);
        let rebuilt = count >= self.config.min_template_events;
        if rebuilt {
            self.template
                .set(&self.patch, &mut self.fft, &mut self.spectrum);
        }
        rebuilt
    }

    /// Steps 3 to 5 and the refinement: the direction (`fit` from the scan, or the window's
    /// local gradient), the candidates, their correlation with the template; the measurement
    /// when the best passes `τ_match`.
    pub(crate) fn locate(
        &mut self,
        prior: &Prior,
        fit: Option<PlaneFit>,
        stats: &mut LocateStats,
    ) -> Option<Measurement> {
        let fast = self.config;
        let direction = self.direction(prior, fit, stats);
        let cos_half_angle = fast.cone_half_angle_deg.to_radians().cos();
        candidates::generate(
            prior.radius,
            fast.candidate_step_px,
            direction,
            cos_half_angle,
            &mut self.candidates,
        );
        stats.candidates = self.candidates.len();
        let (rho, delta) = self.best_candidate(prior.predicted);
        if rho < fast.match_threshold {
            self.neighbour_unseen(prior);
            return None;
        }
        let (p, q) = (prior.predicted, prior.position);
        let mut measured = (p.0 + delta.0, p.1 + delta.1);
        let mut parted = false;
        if prior.keep_to_blob {
            let found = self.blobs.select(&self.region, p, p, prior.box_size);
            self.other_near = found.then(|| self.another_object_near(prior));
            if found {
                parted = self.part_from_neighbour(prior);
            } else {
                self.neighbour_unseen(prior);
            }
        } else {
            self.blobs.forget();
            self.neighbour.clear();
        }
        if fast.refinement == Refinement::EventCentroid {
            // The window is the box grown by the patch scale: a target whose events lie on its
            // outline (a day silhouette) needs the whole outline inside, or each step drifts
            // towards the nearer edges.
            let grow = fast.patch_scale;
            let half = (grow * prior.box_size.0 / 2.0, grow * prior.box_size.1 / 2.0);
            let blob = prior.keep_to_blob.then_some(&self.blobs);
            let start = (q.0 + delta.0, q.1 + delta.1);
            if let Some(refined) = refine::mean_shift(&self.region, p, start, half, blob) {
                measured = refined;
            }
        }
        Some(Measurement {
            position: measured,
            rho,
            // The best patch holds the other object too.
            learnable: !parted,
        })
    }

    /// A packet without the target's blob: the followed object goes unseen (its clock runs on).
    fn neighbour_unseen(&mut self, prior: &Prior) {
        let side = prior.box_size.0.max(prior.box_size.1);
        let reach = prior.neighbour_reach_px;
        self.neighbour
            .observe(None, prior.dt_secs, prior.predicted, side, reach);
    }

    /// After a [`Blobs::select`] that found the target's blob: follows the nearest other
    /// object, and when the one followed has joined the target's blob, parts it off; returns
    /// whether any cell was parted (see the `neighbour` module).
    fn part_from_neighbour(&mut self, prior: &Prior) -> bool {
        if prior.neighbour_reach_px <= 0.0 {
            return false;
        }
        let p = prior.predicted;
        let side = prior.box_size.0.max(prior.box_size.1);
        let target_velocity = prior.velocity.unwrap_or((0.0, 0.0));
        let ratio = neighbour::CELLS_RATIO;
        let Some(at) = self.neighbour.parting(
            prior.dt_secs,
            target_velocity,
            prior.background_velocity,
            side,
        ) else {
            let other = self
                .blobs
                .nearest_other(&self.region, p, p, prior.neighbour_reach_px, ratio)
                .map(Sighting::Apart);
            self.neighbour
                .observe(other, prior.dt_secs, p, side, prior.neighbour_reach_px);
            return false;
        };
        let near = neighbour::ASSOCIATION_BOX_SIDES * side;
        let apart = self.blobs.nearest_other(&self.region, p, at, near, ratio);
        let (sighting, parted) = match apart {
            Some(seen) => (Some(Sighting::Apart(seen)), 0),
            None if self.blobs.target_within(&self.region, p, at, near) => {
                let (parted, share) = self.blobs.split_towards(&self.region, p, p, at);
                (Some(Sighting::Joined(share)), parted)
            }
            None => (None, 0),
        };
        self.neighbour
            .observe(sighting, prior.dt_secs, p, side, prior.neighbour_reach_px);
        parted > 0
    }

    /// After a [`Blobs::select`] that found the target's blob: whether something else lies
    /// near it. Occupied cells apart from the blob within the direction's reach of the
    /// prediction, or a blob larger than the box and its blur over the window
    /// (`|v|·window` along each axis) by more than a cell on each side (another object touching
    /// the target joins its blob).
    fn another_object_near(&self, prior: &Prior) -> bool {
        let p = prior.predicted;
        let (vx, vy) = prior.velocity.unwrap_or((0.0, 0.0));
        let secs = self.window.window_micros() as f32 * 1e-6;
        let (w, h) = self.blobs.target_span_px();
        let spare = 2.0 * blobs::cell_px(prior.box_size.0.max(prior.box_size.1)) as f32;
        self.blobs
            .other_within(&self.region, p, p, prior.direction_reach())
            || w > prior.box_size.0 + vx.abs() * secs + spare
            || h > prior.box_size.1 + vy.abs() * secs + spare
    }

    /// The mean-shift refinement from `start` with a window of half sides `half` px, over the
    /// region image centred at `predicted` (the target's blob only, when the locate before
    /// selected and found it); `None` when the window holds no on pixel.
    pub(crate) fn refine_from(
        &self,
        predicted: (f32, f32),
        start: (f32, f32),
        half: (f32, f32),
    ) -> Option<(f32, f32)> {
        refine::mean_shift(&self.region, predicted, start, half, Some(&self.blobs))
    }

    /// The contrast and the density ratio of the box of size `box_size` at `at` in the region
    /// image centred at `predicted` (see the `evidence` module).
    pub(crate) fn box_evidence(
        &self,
        predicted: (f32, f32),
        at: (f32, f32),
        box_size: (f32, f32),
    ) -> evidence::BoxEvidence {
        evidence::box_evidence(&self.region, predicted, at, box_size)
    }

    /// The trimmed extent of the on pixels around `at` (centre and size), when it holds enough.
    pub(crate) fn extent(
        &self,
        predicted: (f32, f32),
        at: (f32, f32),
        box_size: (f32, f32),
        config: &crate::config::EvidenceConfig,
    ) -> Option<((f32, f32), (f32, f32))> {
        evidence::extent(
            &self.region,
            predicted,
            at,
            box_size,
            config.extent_scale,
            config.extent_trim,
            config.extent_min_pixels,
        )
    }

    /// Step 6's template update after an accepted measurement: above `τ_conf` the template
    /// moves towards the best patch (EMA with rate `η`), when that patch is the measurement's.
    pub(crate) fn learn(&mut self, m: &Measurement) {
        if m.learnable && m.rho > self.config.confidence_threshold {
            self.template.blend(
                &self.best_patch,
                self.config.learning_rate,
                &mut self.fft,
                &mut self.spectrum,
            );
        }
    }

    /// The normal-flow direction near the prediction (within the box's half side plus the
    /// search radius): the estimate when confident (the window's local gradient, or the plane
    /// fitted in the scan), else the Kalman velocity's direction when it moves at least half a
    /// pixel per packet, else none.
    fn direction(
        &mut self,
        prior: &Prior,
        fit: Option<PlaneFit>,
        stats: &mut LocateStats,
    ) -> Option<(f32, f32)> {
        if !self.ablation.direction {
            return None;
        }
        let estimate = match self.config.direction_method {
            DirectionMethod::Plane => fit.and_then(|f| f.solve()),
            DirectionMethod::LocalGradient => {
                let (p, reach) = (prior.predicted, prior.direction_reach());
                let region = PixelRegion::around(p.0, p.1, reach, self.sensor);
                let mut gradient = GradientFit::default();
                self.window
                    .gradient(region, prior.now_micros, &mut gradient);
                gradient.solve()
            }
        };
        match (estimate, prior.velocity) {
            (Some(d), _) if d.confidence >= self.config.min_direction_confidence => {
                stats.direction_measured = true;
                Some(d.unit)
            }
            (_, Some((vx, vy))) => {
                let speed = vx.hypot(vy);
                (speed * prior.dt_secs.max(1e-4) > 0.5).then(|| (vx / speed, vy / speed))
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
            self.sampler
                .extract(&self.region, predicted, delta, &mut self.patch);
            self.fft.magnitude(&self.patch, &mut self.spectrum);
            let rho = self.template.correlate(&self.spectrum);
            if rho > best.0 {
                best = (rho, delta);
                self.best_patch.copy_from_slice(&self.patch);
            }
        }
        best
    }
}

/// The fast pathway's share of the packet scan: the window ingests the events of its region
/// (filtered or not), and the plane fit takes those within its reach of the prediction.
#[derive(Debug)]
pub(crate) struct FastIngest<'a> {
    window: &'a mut EventWindow,
    region: PixelRegion,
    leaving: Leaving,
    filtered: bool,
    stats: FilterStats,
    fit: Option<PlaneFit>,
    /// The motion moments and the time they count from (the packet's start, or its first
    /// event when earlier), µs.
    moments: Option<(MotionMoments, i64)>,
    fit_region: PixelRegion,
    predicted: (f32, f32),
    reach: f32,
    /// Whether the template was built before this packet.
    initialized: bool,
}

impl FastIngest<'_> {
    /// The pixels this share needs scanned.
    pub(crate) fn region(&self) -> PixelRegion {
        self.region.union(self.fit_region)
    }

    /// Takes the events at offsets `inside` of one scan block (`xs`, `ys`, `ts`, of
    /// polarities `ps`), narrowing them to each consumer's region with [`select`] (`spare` is
    /// its scratch).
    #[inline]
    pub(crate) fn take(
        &mut self,
        (xs, ys, ts): (&[u16], &[u16], &[i64]),
        ps: &[u8],
        inside: &[u16],
        spare: &mut [u16; SCAN_BLOCK],
    ) {
        let region = self.region;
        for &k in select(inside, |k| region.contains(xs[k], ys[k]), spare) {
            let (x, y, t) = (xs[usize::from(k)], ys[usize::from(k)], ts[usize::from(k)]);
            if self.filtered {
                self.window.offer(x, y, t, self.leaving, &mut self.stats);
            } else {
                self.window.offer_unfiltered(x, y, t, &mut self.stats);
            }
        }
        if self.fit.is_none() && self.moments.is_none() {
            return;
        }
        let (predicted, reach) = (self.predicted, self.reach);
        let near = |k: usize| {
            let dx = f32::from(xs[k]) + 0.5 - predicted.0;
            let dy = f32::from(ys[k]) + 0.5 - predicted.1;
            (dx.abs() <= reach) & (dy.abs() <= reach)
        };
        for &k in select(inside, near, spare) {
            let k = usize::from(k);
            if let Some(fit) = &mut self.fit {
                fit.add(xs[k], ys[k], ts[k]);
            }
            if let Some((moments, start)) = &mut self.moments {
                moments.add(xs[k], ys[k], ts[k] - *start, Polarity::from_byte(ps[k]));
            }
        }
    }

    /// The filter's counts over a packet of `total` events of which `skipped` near the target
    /// were left out by the budget, the plane fit, and the velocity of the events near the
    /// prediction (with the speed adaptation).
    pub(crate) fn finish(
        self,
        total: usize,
        skipped: usize,
    ) -> (FilterStats, Option<PlaneFit>, Option<(f32, f32)>) {
        let mut stats = self.stats;
        stats.skipped = skipped as u32;
        stats.outside =
            (total as u32) - stats.accepted - stats.repeated - stats.reactivated - stats.skipped;
        // Before the first template the events are not yet known to be the target's: the
        // velocity a start is made at must show in the packet's slices too.
        let velocity = self.moments.and_then(|(m, _)| {
            if self.initialized {
                m.velocity()
            } else {
                m.steady_velocity()
            }
        });
        (stats, self.fit, velocity)
    }
}

/// Rounds `n` up to the next size of the form `2^a·3^b` (the sizes RustFFT is fastest at).
#[must_use]
pub(crate) fn fast_fft_size(n: usize) -> usize {
    let n = n.max(1);
    let mut best = usize::MAX;
    let mut p2 = 1usize;
    while p2 < 2 * n {
        let mut size = p2;
        while size < n {
            size *= 3;
        }
        best = best.min(size);
        p2 *= 2;
    }
    best
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_sizes_are_smooth_and_not_smaller() {
        for (n, want) in [
            (1, 1),
            (5, 6),
            (17, 18),
            (30, 32),
            (33, 36),
            (50, 54),
            (97, 108),
        ] {
            assert_eq!(super::fast_fft_size(n), want, "{n}");
        }
    }
}
