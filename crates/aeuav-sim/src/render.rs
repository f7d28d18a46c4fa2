//! One scene, step by step: background shifted by the camera's rotation, the target composited
//! over it, the event pixel model run on the result.

use fsft_core::{BoundingBox, Event, EventBuffer};
use serde::{Deserialize, Serialize};

use crate::background::{LOG_EPS, Texture};
use crate::distractor::{Distractor, DistractorKind, Drawn, TargetAt, plan_passes};
use crate::dvs::{Dvs, DvsConfig, PixelRect};
use crate::error::SimError;
use crate::imu::ImuConfig;
use crate::motion::MotionPlan;
use crate::rng::{Distributions, stream};
use crate::scenario::{Background, Illumination, Scenario};
use crate::target::{Coverage, Silhouette, side_at_1m_px};
use fsft_core::CameraIntrinsics;

/// How to render a scene.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SceneConfig {
    /// The scenario factors.
    pub scenario: Scenario,
    /// Length, seconds. Default 8.
    pub duration_s: f64,
    /// Seed of every random choice. Default 7.
    pub seed: u64,
    /// Render step, µs (at most 1000: the events between two frames are interpolated in time).
    /// Default 1000.
    pub step_micros: i64,
    /// The camera.
    pub camera: CameraIntrinsics,
    /// The sensor model; `None` takes [`default_dvs`] for the illumination.
    pub dvs: Option<DvsConfig>,
    /// Passes of distractors near the target (another drone, a bird, a distant strobe; see
    /// [`crate::distractor`]). Default 0, at most [`MAX_DISTRACTORS`].
    #[serde(default)]
    pub distractors: u32,
    /// Finer step for the target's neighbourhood, µs: inside each render step, the pixels the
    /// target covers during the step (its box over the step, grown by its glow and 2 px) are
    /// re-rendered and stepped every `target_step_micros`, the rest of the sensor once per step.
    /// For fast targets (the fast family: 100 µs in 1000 µs steps). `None` (default): one step.
    #[serde(default)]
    pub target_step_micros: Option<i64>,
    /// The observer's IMU, written beside the events ([`crate::imu`]); `None` writes none.
    /// Default [`ImuConfig::default`].
    #[serde(default = "default_imu")]
    pub imu: Option<ImuConfig>,
}

#[allow(clippy::unnecessary_wraps)] // serde's default takes the field's type
fn default_imu() -> Option<ImuConfig> {
    Some(ImuConfig::default())
}

/// Instants over which a fast-family target's mean box side is measured to set its range.
const FAST_SIZE_SAMPLES: usize = 400;

/// The most distractor passes a scene may have.
pub const MAX_DISTRACTORS: u32 = 64;

impl SceneConfig {
    /// A scene of `scenario` with the defaults.
    #[must_use]
    pub fn new(scenario: Scenario) -> Self {
        Self {
            scenario,
            duration_s: 8.0,
            seed: 7,
            step_micros: 1000,
            camera: CameraIntrinsics::EVK4_HD_12MM,
            dvs: None,
            distractors: 0,
            target_step_micros: None,
            imu: default_imu(),
        }
    }

    /// Checks the numbers.
    ///
    /// # Errors
    /// A non-positive or non-finite duration, a step outside `1..=1000` µs, a target step that
    /// does not divide it, too many distractors, an invalid IMU ([`ImuConfig::validate`]).
    pub fn validate(&self) -> Result<(), SimError> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 3600.0) {
            return Err(SimError::BadValue {
                name: "duration_s",
                value: self.duration_s.to_string(),
                expected: "a positive number of seconds up to 3600",
            });
        }
        if !(1..=1000).contains(&self.step_micros) {
            return Err(SimError::BadValue {
                name: "step_micros",
                value: self.step_micros.to_string(),
                expected: "1 to 1000 µs",
            });
        }
        if self.distractors > MAX_DISTRACTORS {
            return Err(SimError::BadValue {
                name: "distractors",
                value: self.distractors.to_string(),
                expected: "0 to 64 passes",
            });
        }
        if let Some(d) = self.target_step_micros
            && !(d >= 1 && d <= self.step_micros && self.step_micros % d == 0)
        {
            return Err(SimError::BadValue {
                name: "target_step_micros",
                value: d.to_string(),
                expected: "a divisor of the render step, at least 1 µs",
            });
        }
        if let Some(imu) = &self.imu {
            imu.validate()?;
        }
        Ok(())
    }
}

/// The sensor model for an illumination: night raises background activity (dark current and
/// shot noise dominate) and, with the lights off, the threshold mismatch.
#[must_use]
pub fn default_dvs(illumination: Illumination) -> DvsConfig {
    match illumination {
        Illumination::Day | Illumination::Backlit => DvsConfig::default(),
        Illumination::NightLightsOn => DvsConfig {
            background_rate_hz: 0.3,
            ..DvsConfig::default()
        },
        Illumination::NightLightsOff => DvsConfig {
            background_rate_hz: 0.45,
            threshold_sigma: 0.05,
            ..DvsConfig::default()
        },
    }
}

/// The mean event rate a scene is built to produce, events/s: sky scenes carry the target and
/// the sensor's noise (tens to hundreds of kev/s), urban scenes dense ego-motion events (AE-UAV
/// averages 3.8 Mev/s over a mostly urban, mostly night dataset).
#[must_use]
pub fn intended_rate_range(scenario: &Scenario) -> (f64, f64) {
    match scenario.background {
        Background::Sky => (2e4, 1.5e6),
        Background::Urban => (1.5e6, 1.5e7),
    }
}

/// The truth of one render step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTruth {
    /// Time of the frame, µs (events of the step lie in `[time − step, time)`).
    pub timestamp_micros: i64,
    /// The visible silhouette's box.
    pub bbox: BoundingBox,
    /// Range to the target, metres.
    pub range_m: f64,
}

/// Linear intensity of the target's body (absolute for a dark target on a bright sky; relative
/// to the local background at night) and of its LEDs.
struct TargetLook {
    body: f64,
    relative_to_background: bool,
    lights: bool,
    led_peak: f64,
}

fn target_look(illumination: Illumination) -> TargetLook {
    match illumination {
        Illumination::Day => TargetLook {
            body: 0.06,
            relative_to_background: false,
            lights: false,
            led_peak: 0.0,
        },
        Illumination::Backlit => TargetLook {
            body: 0.012,
            relative_to_background: false,
            lights: false,
            led_peak: 0.0,
        },
        Illumination::NightLightsOn => TargetLook {
            body: 0.7,
            relative_to_background: true,
            lights: true,
            led_peak: 0.8,
        },
        Illumination::NightLightsOff => TargetLook {
            body: 0.55,
            relative_to_background: true,
            lights: false,
            led_peak: 0.0,
        },
    }
}

/// Renders a scene one step at a time.
pub struct SceneRenderer {
    config: SceneConfig,
    plan: MotionPlan,
    texture: Texture,
    dvs: Dvs,
    frame: Vec<f32>,
    look: TargetLook,
    rotor_phase: [f64; 4],
    distractors: Vec<Distractor>,
    step_events: Vec<Event>,
    step: i64,
    steps: i64,
    width: usize,
    height: usize,
}

/// A box `(cx, cy, w, h)` of the simulator's `f64` geometry as the core's [`BoundingBox`].
fn sensor_box((cx, cy, w, h): (f64, f64, f64, f64)) -> BoundingBox {
    BoundingBox {
        cx: cx as f32,
        cy: cy as f32,
        w: w as f32,
        h: h as f32,
    }
}

/// The frame being drawn, in log intensity, and how the scene's objects look in it.
struct Canvas<'a> {
    frame: &'a mut [f32],
    width: usize,
    height: usize,
    /// The pixels that may be painted.
    clip: PixelRect,
    look: &'a TargetLook,
}

impl Canvas<'_> {
    /// Composites an object over the pixels of `bounds` (`x0, y0, x1, y1`, sensor px, clipped to
    /// the sensor): its body by its opacity (absolute, or relative to the background at night)
    /// and its light times `light_gain`.
    fn paint(
        &mut self,
        bounds: (f64, f64, f64, f64),
        light_gain: f64,
        coverage: impl Fn((f64, f64)) -> Coverage,
    ) {
        let clip = |v: f64, limit: usize| (v.max(0.0) as usize).min(limit);
        let (x0, y0) = (
            clip(bounds.0.floor(), self.width).max(self.clip.x0),
            clip(bounds.1.floor(), self.height).max(self.clip.y0),
        );
        let (x1, y1) = (
            clip(bounds.2.ceil(), self.width).min(self.clip.x1),
            clip(bounds.3.ceil(), self.height).min(self.clip.y1),
        );
        for y in y0..y1 {
            for x in x0..x1 {
                let c = coverage((x as f64 + 0.5, y as f64 + 0.5));
                if c.opacity <= 0.0 && c.light <= 0.0 {
                    continue;
                }
                let idx = y * self.width + x;
                let background = f64::from(self.frame[idx].exp() - LOG_EPS).max(0.0);
                let body = if self.look.relative_to_background {
                    self.look.body * background
                } else {
                    self.look.body
                };
                let value =
                    background * (1.0 - c.opacity) + body * c.opacity + light_gain * c.light;
                self.frame[idx] = (value as f32 + LOG_EPS).ln();
            }
        }
    }
}

impl SceneRenderer {
    /// Prepares the scene: draws the background, plans the motion, adapts the sensor to the first
    /// frame.
    ///
    /// # Errors
    /// An invalid config.
    pub fn new(config: SceneConfig) -> Result<Self, SimError> {
        config.validate()?;
        let camera = config.camera;
        let (width, height) = (
            usize::from(camera.sensor.width),
            usize::from(camera.sensor.height),
        );
        let plan = MotionPlan::new(
            &config.scenario,
            &camera,
            config.duration_s,
            side_at_1m_px(camera.focal_px),
            config.seed,
        );
        let texture = Texture::new(
            config.scenario.background,
            config.scenario.illumination,
            width,
            height,
            config.seed,
        );
        let mut rng = stream(config.seed, "rotors");
        let rotor_phase = [(); 4].map(|()| rng.uniform(0.0, std::f64::consts::TAU));
        let look = target_look(config.scenario.illumination);
        let dvs_config = config
            .dvs
            .clone()
            .unwrap_or_else(|| default_dvs(config.scenario.illumination));
        let steps = ((config.duration_s * 1e6) / config.step_micros as f64).round() as i64;
        let mut renderer = Self {
            plan,
            texture,
            // Adapted to the first frame once it is drawn, below.
            dvs: Dvs::new(
                width,
                height,
                dvs_config,
                &vec![0.0; width * height],
                config.seed,
            ),
            frame: vec![0.0; width * height],
            look,
            rotor_phase,
            distractors: Vec::new(),
            step_events: Vec::new(),
            step: 0,
            steps,
            width,
            height,
            config,
        };
        let side_at = |t: i64| {
            let (_, _, w, h) = renderer.silhouette_at(t).bounding_box();
            (w * h).sqrt()
        };
        let measured = if renderer.config.scenario.geometry.is_fast() {
            // A banking, spinning, swinging fast target: its class is its mean box's.
            let end = (renderer.config.duration_s * 1e6) as i64;
            let samples = FAST_SIZE_SAMPLES as i64;
            (0..samples)
                .map(|k| side_at(k * end / samples))
                .sum::<f64>()
                / FAST_SIZE_SAMPLES as f64
        } else {
            side_at(0)
        };
        renderer.plan.calibrate(measured);
        renderer.distractors = plan_passes(
            renderer.config.distractors,
            renderer.config.scenario.illumination,
            renderer.config.duration_s,
            &camera,
            renderer.config.seed,
            |t| {
                let state = renderer.plan.state(t);
                let (x, y, z) = state.target_m;
                let silhouette = renderer.silhouette_at((t * 1e6).round() as i64);
                let (cx, cy, w, h) = silhouette.bounding_box();
                // The direction of the box's centre (the silhouette's centre is not quite it).
                let f = camera.focal_px;
                TargetAt {
                    direction_rad: (
                        x / z + (cx - silhouette.center_px.0) / f,
                        y / z + (cy - silhouette.center_px.1) / f,
                    ),
                    range_m: z,
                    side_px: (w * h).sqrt(),
                }
            },
        );
        renderer.draw(0);
        renderer.dvs.adapt(&renderer.frame);
        Ok(renderer)
    }

    /// The scene's configuration.
    #[must_use]
    pub fn config(&self) -> &SceneConfig {
        &self.config
    }

    /// The boxes `(index, kind, box)` of the distractors whose box meets the sensor at
    /// `timestamp_micros` ([`BoundingBox::validate_in`]), into `out` (cleared first).
    pub fn distractor_boxes(
        &self,
        timestamp_micros: i64,
        out: &mut Vec<(usize, DistractorKind, BoundingBox)>,
    ) {
        out.clear();
        let t = timestamp_micros as f64 * 1e-6;
        let state = self.plan.state(t);
        let camera = &self.config.camera;
        for (i, d) in self.distractors.iter().enumerate() {
            let bbox = sensor_box(d.at(t, camera, state.yaw_pitch_rad).bounding_box());
            if bbox.validate_in(camera.sensor).is_ok() {
                out.push((i, d.pass.kind, bbox));
            }
        }
    }

    /// The distractors' passes, in time order.
    #[must_use]
    pub fn distractors(&self) -> &[Distractor] {
        &self.distractors
    }

    /// The motion plan.
    #[must_use]
    pub fn plan(&self) -> &MotionPlan {
        &self.plan
    }

    /// Number of render steps in the scene.
    #[must_use]
    pub fn steps(&self) -> i64 {
        self.steps
    }

    /// The background's image shift the renderer applies at `timestamp_micros`, pixels: frame
    /// pixel `(x, y)` shows panorama point `(x + shift.0, y + shift.1)` (x before the panorama's
    /// wrap, y after the clamp to its margin).
    #[must_use]
    pub fn background_shift_px(&self, timestamp_micros: i64) -> (f64, f64) {
        let state = self.plan.state(timestamp_micros as f64 * 1e-6);
        let f = self.config.camera.focal_px;
        let (x, y) = (f * state.yaw_pitch_rad.0, f * state.yaw_pitch_rad.1);
        (x, self.texture.clamp_shift_y(y))
    }

    /// The silhouette at `timestamp_micros`.
    #[must_use]
    pub fn silhouette_at(&self, timestamp_micros: i64) -> Silhouette {
        let t = timestamp_micros as f64 * 1e-6;
        let state = self.plan.state(t);
        let camera = &self.config.camera;
        Silhouette {
            center_px: camera.project(state.target_m, state.yaw_pitch_rad),
            scale_px_per_m: camera.px_per_m(state.target_m.2),
            roll_rad: state.roll_rad,
            sin_elevation: state.elevation_rad.sin(),
            time_s: t,
            rotor_phase: self.rotor_phase,
        }
    }

    /// The pixels the target paints at any of the times `t0, t0 + d, …, t1` µs: the union of
    /// its painted bounds (box grown by the glow) and 2 px more, clipped to the sensor.
    fn target_rect(&self, t0: i64, t1: i64, d: i64) -> PixelRect {
        let glow = if self.look.lights { 3.0 } else { 1.0 } + 2.0;
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for t in (t0..=t1).step_by(d.max(1) as usize) {
            let (cx, cy, w, h) = self.silhouette_at(t).bounding_box();
            lo = (lo.0.min(cx - w / 2.0 - glow), lo.1.min(cy - h / 2.0 - glow));
            hi = (hi.0.max(cx + w / 2.0 + glow), hi.1.max(cy + h / 2.0 + glow));
        }
        let clip = |v: f64, limit: usize| (v.max(0.0) as usize).min(limit);
        PixelRect {
            x0: clip(lo.0.floor(), self.width),
            y0: clip(lo.1.floor(), self.height),
            x1: clip(hi.0.ceil(), self.width),
            y1: clip(hi.1.ceil(), self.height),
        }
    }

    /// The true box at any time, µs.
    #[must_use]
    pub fn truth_at(&self, timestamp_micros: i64) -> StepTruth {
        StepTruth {
            timestamp_micros,
            bbox: sensor_box(self.silhouette_at(timestamp_micros).bounding_box()),
            range_m: self.plan.range_m(timestamp_micros as f64 * 1e-6),
        }
    }

    /// The whole sensor as a [`PixelRect`].
    fn sensor_rect(&self) -> PixelRect {
        PixelRect {
            x0: 0,
            y0: 0,
            x1: self.width,
            y1: self.height,
        }
    }

    /// Draws the frame of time `timestamp_micros` into `self.frame`: the background, then the
    /// distractors farther than the target, the target, and the nearer distractors.
    fn draw(&mut self, timestamp_micros: i64) {
        self.draw_in(timestamp_micros, self.sensor_rect());
    }

    /// [`Self::draw`] for the pixels of `clip` only (the same values there).
    fn draw_in(&mut self, timestamp_micros: i64, clip: PixelRect) {
        let t = timestamp_micros as f64 * 1e-6;
        let state = self.plan.state(t);
        let f = self.config.camera.focal_px;
        let shift = (f * state.yaw_pitch_rad.0, f * state.yaw_pitch_rad.1);
        if clip == self.sensor_rect() {
            self.texture.render(shift, &mut self.frame);
        } else {
            self.texture.render_rect(shift, clip, &mut self.frame);
        }
        let silhouette = self.silhouette_at(timestamp_micros);
        let look = &self.look;
        let mut canvas = Canvas {
            frame: &mut self.frame,
            width: self.width,
            height: self.height,
            clip,
            look,
        };
        let camera = &self.config.camera;
        let target_range = state.target_m.2;
        let distractor = |canvas: &mut Canvas<'_>, d: &Distractor| {
            let drawn = d.at(t, camera, state.yaw_pitch_rad);
            // A distant strobe's light is absolute; a drone's LEDs are the target's.
            let gain = if matches!(drawn, Drawn::Light { .. }) {
                1.0
            } else {
                look.led_peak
            };
            canvas.paint(drawn.bounds(), gain, |p| drawn.coverage(p, look.lights));
        };
        for d in self
            .distractors
            .iter()
            .filter(|d| d.pass.range_m >= target_range)
        {
            distractor(&mut canvas, d);
        }
        let (cx, cy, w, h) = silhouette.bounding_box();
        let glow = if look.lights { 3.0 } else { 1.0 };
        let (hw, hh) = (w / 2.0 + glow, h / 2.0 + glow);
        canvas.paint((cx - hw, cy - hh, cx + hw, cy + hh), look.led_peak, |p| {
            silhouette.coverage(p, look.lights)
        });
        for d in self
            .distractors
            .iter()
            .filter(|d| d.pass.range_m < target_range)
        {
            distractor(&mut canvas, d);
        }
    }

    /// Renders the next step, appending its events (in time order; ties by row, then column) to
    /// `events`, and returns the truth at the step's frame time; `None` after the last step.
    pub fn next_step(&mut self, events: &mut EventBuffer) -> Option<StepTruth> {
        if self.step >= self.steps {
            return None;
        }
        self.step += 1;
        let dt = self.config.step_micros;
        let t1 = self.step * dt;
        self.step_events.clear();
        match self.config.target_step_micros.filter(|&d| d < dt) {
            None => {
                self.draw(t1);
                self.dvs
                    .step(&self.frame, t1 - dt, dt, &mut self.step_events);
            }
            Some(d) => {
                // The target's neighbourhood in sub-steps, then the rest of the sensor at once.
                let rect = self.target_rect(t1 - dt, t1, d);
                for t in (t1 - dt + d..t1).step_by(d as usize) {
                    self.draw_in(t, rect);
                    self.dvs
                        .step_rect(&self.frame, rect, t - d, d, &mut self.step_events);
                }
                self.draw(t1);
                self.dvs
                    .step_rect(&self.frame, rect, t1 - d, d, &mut self.step_events);
                self.dvs
                    .step_outside(&self.frame, rect, t1 - dt, dt, &mut self.step_events);
            }
        }
        self.step_events
            .sort_unstable_by_key(|e| (e.timestamp_micros, e.y, e.x));
        events.reserve(self.step_events.len());
        for &e in &self.step_events {
            events.push(e);
        }
        Some(self.truth_at(t1))
    }

    /// Whether the scene's background is the textured city.
    #[must_use]
    pub fn is_urban(&self) -> bool {
        self.config.scenario.background == Background::Urban
    }
}

/// Keyframe annotations as an annotator would give them: the true box every `1/hz` s with
/// Gaussian noise (centre σ `center_sigma_px`, size σ `size_sigma` relative).
#[must_use]
pub fn noisy_keyframes(
    renderer: &SceneRenderer,
    hz: f64,
    center_sigma_px: f64,
    size_sigma: f64,
) -> Vec<StepTruth> {
    let mut rng = stream(renderer.config().seed, "annotator");
    let end = (renderer.config().duration_s * 1e6) as i64;
    let mut out = Vec::new();
    let mut k = 0u32;
    loop {
        let t = (f64::from(k) * 1e6 / hz).round() as i64;
        if t > end {
            break;
        }
        let mut truth = renderer.truth_at(t);
        let b = &mut truth.bbox;
        b.cx += (center_sigma_px * rng.gaussian()) as f32;
        b.cy += (center_sigma_px * rng.gaussian()) as f32;
        b.w *= (1.0 + size_sigma * rng.gaussian()) as f32;
        b.h *= (1.0 + size_sigma * rng.gaussian()) as f32;
        out.push(truth);
        k += 1;
    }
    out
}
