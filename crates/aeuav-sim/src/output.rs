//! Writing one scene: the event stream (EVT 3.0 `.raw` or MCAP, by extension), the dense truth at
//! every render step, 15 Hz keyframes with annotator-like noise, the observer's IMU (`x.imu.csv`,
//! and an `/imu` topic in MCAP outputs), per-event labels on request, a JSON sidecar with the
//! scenario's attributes and challenge tags, and a preview image (drawn by
//! `aeuav-viz`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use aeuav_io::imu::{CAMERA_FROM_IMU_METADATA_KEY, DEFAULT_IMU_FRAME_ID, ImuChannel, ImuCsvWriter};
use fsft_core::{BoundingBox, EventBuffer, ImuSample, SensorGeometry};
use serde::Serialize;

use crate::distractor::{Distractor, Pass};
use crate::error::SimError;
use crate::imu::{ImuBias, ImuConfig, ImuModel};
use crate::motion::MotionPlan;
use crate::render::{SceneConfig, SceneRenderer, StepTruth, noisy_keyframes};
use crate::scenario::{Background, Scenario, SizeClass, Trajectory};
use fsft_core::CameraIntrinsics;

/// Keyframe rate of the annotations, Hz (AE-UAV annotates at 15 fps).
pub const KEYFRAME_HZ: f64 = 15.0;
/// Annotator noise: centre σ in pixels and relative size σ.
pub const ANNOTATOR_NOISE: (f64, f64) = (0.6, 0.03);
/// Render steps whose events are written together.
const STEPS_PER_WRITE: i64 = 10;
/// Half-width of the preview's accumulation window, µs.
pub const PREVIEW_HALF_WINDOW_MICROS: i64 = 10_000;

/// Where the outputs of one scene go.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneOutputs {
    /// The event file (`.raw` → EVT 3.0, `.mcap` → ROS 2 MCAP).
    pub events: PathBuf,
    /// Dense truth, CSV `t_us,cx,cy,w,h`, one row per render step.
    pub truth: PathBuf,
    /// Keyframes at [`KEYFRAME_HZ`], CSV `t_us,cx,cy,w,h`.
    pub keyframes: PathBuf,
    /// The JSON sidecar.
    pub sidecar: PathBuf,
    /// The distractors' boxes, CSV `t_us,id,kind,cx,cy,w,h`, one row per render step for each
    /// distractor on the sensor; written only when the scene has distractors (and removed when
    /// a scene without them is rendered to the same name).
    pub distractors: PathBuf,
    /// The observer's IMU samples, CSV ([`aeuav_io::imu::CSV_COLUMNS`]); written when the scene
    /// has an IMU (and removed when a scene without one is rendered to the same name).
    pub imu: PathBuf,
    /// Per-event labels (`.npy` of `u8`: 1 inside the truth box), when wanted.
    pub labels: Option<PathBuf>,
    /// An accumulated event frame with the truth box (PNG), when wanted.
    pub preview: Option<PathBuf>,
}

impl SceneOutputs {
    /// The outputs beside an event file `x.raw`: `x.gt.csv`, `x.keyframes.csv`, `x.json`,
    /// `x.distractors.csv`, `x.imu.csv`.
    #[must_use]
    pub fn beside(events: &Path) -> Self {
        let stem = events.with_extension("");
        let with = |suffix: &str| PathBuf::from(format!("{}{suffix}", stem.display()));
        Self {
            events: events.to_path_buf(),
            truth: with(".gt.csv"),
            keyframes: with(".keyframes.csv"),
            sidecar: with(".json"),
            distractors: with(".distractors.csv"),
            imu: aeuav_io::imu::sidecar_path(events),
            labels: None,
            preview: None,
        }
    }
}

/// The challenge tags of the AE-UAV evaluation, as this scene has them.
#[allow(clippy::struct_excessive_bools)] // independent tags, the first four named as the paper names them
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct ChallengeTags {
    /// The mean box side `sqrt(w·h)` is under 32 px.
    pub small_target: bool,
    /// The box area changes by a factor of 2 or more.
    pub scale_variation: bool,
    /// The target changes direction (turning, lateral or vertical manoeuvres).
    pub direction_change: bool,
    /// A textured background fills the view (urban).
    pub complex_background: bool,
    /// Other objects pass near the target (drones, birds, strobes; not one of the paper's tags).
    pub distractors: bool,
    /// The target's image moves at [`FAST_SPEED_PX_PER_SEC`] or more for at least half of the
    /// sequence (median box-centre speed from the dense truth; not one of the paper's tags).
    pub fast: bool,
}

/// Image speed from which a sequence is tagged [`ChallengeTags::fast`], px/s.
pub const FAST_SPEED_PX_PER_SEC: f64 = 5000.0;
/// Half the baselines of the dense truth's central differences, µs: speed, acceleration (whole
/// render steps, at least one). Long enough to average out the flicker the spinning rotor blades
/// give the box (220 Hz: a ±1 ms difference reads it as ~5·10⁵ px/s²), short enough for the
/// tightest turns (ω·h ≤ 0.6 rad: under 3 % low).
pub const MOTION_HALF_BASELINES_MICROS: (i64, i64) = (2000, 5000);

/// Median, 95th percentile and maximum of a quantity over a sequence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Percentiles {
    /// The median.
    pub median: f64,
    /// The 95th percentile.
    pub p95: f64,
    /// The maximum.
    pub max: f64,
}

impl Percentiles {
    /// Of `values` (sorted in place; NaN-free); zeros when empty.
    #[must_use]
    pub fn of(values: &mut [f64]) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        values.sort_unstable_by(f64::total_cmp);
        let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
        Self {
            median: at(0.5),
            p95: at(0.95),
            max: at(1.0),
        }
    }
}

/// How fast the target's box moves on the sensor, measured from the dense truth: central
/// differences of the box centre over ±[`MOTION_HALF_BASELINES_MICROS`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ImageMotion {
    /// Speed, px/s.
    pub speed_px_per_sec: Percentiles,
    /// Acceleration magnitude, px/s².
    pub accel_px_per_sec2: Percentiles,
    /// Share of the measured instants with a speed of 5,000–15,000 px/s (the fast family's band).
    pub share_5k_to_15k: f64,
}

impl ImageMotion {
    /// From the box centres of consecutive render steps `step_micros` apart.
    #[must_use]
    pub fn from_centres(centres: &[(f32, f32)], step_micros: i64) -> Self {
        let steps = |half: i64| ((half as f64 / step_micros as f64).round() as usize).max(1);
        let (ks, ka) = (
            steps(MOTION_HALF_BASELINES_MICROS.0),
            steps(MOTION_HALF_BASELINES_MICROS.1),
        );
        let at = |i: usize| (f64::from(centres[i].0), f64::from(centres[i].1));
        let seconds = |k: usize| k as f64 * step_micros as f64 * 1e-6;
        let mut speeds: Vec<f64> = (ks..centres.len().saturating_sub(ks))
            .map(|i| {
                let (a, c) = (at(i - ks), at(i + ks));
                (c.0 - a.0).hypot(c.1 - a.1) / (2.0 * seconds(ks))
            })
            .collect();
        let mut accels: Vec<f64> = (ka..centres.len().saturating_sub(ka))
            .map(|i| {
                let (a, b, c) = (at(i - ka), at(i), at(i + ka));
                (c.0 - 2.0 * b.0 + a.0).hypot(c.1 - 2.0 * b.1 + a.1) / seconds(ka).powi(2)
            })
            .collect();
        let in_band = speeds
            .iter()
            .filter(|v| (5000.0..=15_000.0).contains(*v))
            .count();
        Self {
            share_5k_to_15k: in_band as f64 / speeds.len().max(1) as f64,
            speed_px_per_sec: Percentiles::of(&mut speeds),
            accel_px_per_sec2: Percentiles::of(&mut accels),
        }
    }
}

/// What one scene holds: the sidecar's content.
#[derive(Clone, Debug, Serialize)]
pub struct SceneSummary {
    /// The scenario factors.
    pub scenario: Scenario,
    /// Seed.
    pub seed: u64,
    /// Length, seconds.
    pub duration_s: f64,
    /// Render step, µs.
    pub step_micros: i64,
    /// The camera.
    pub camera: CameraIntrinsics,
    /// Events written.
    pub events: u64,
    /// Events inside the truth box.
    pub target_events: u64,
    /// Mean event rate, events/s.
    pub mean_rate_events_per_sec: f64,
    /// Closest and farthest range, metres.
    pub range_m: (f64, f64),
    /// Box side `sqrt(w·h)` at the start, the end, and its mean, pixels.
    pub box_side_px: (f64, f64, f64),
    /// Size class at the start and at the end.
    pub size_class: (SizeClass, SizeClass),
    /// Largest over smallest box area.
    pub area_ratio: f64,
    /// Challenge tags.
    pub tags: ChallengeTags,
    /// How fast the target moves on the sensor (from the dense truth).
    pub image_motion: ImageMotion,
    /// The distractors' passes near the target.
    pub distractors: Vec<Pass>,
    /// The observer's IMU, when the scene has one.
    pub imu: Option<ImuSummary>,
    /// File names, relative to the sidecar.
    pub files: Vec<String>,
}

/// The observer's IMU in the sidecar: where the samples are and how they were made.
#[derive(Clone, Debug, Serialize)]
pub struct ImuSummary {
    /// The CSV file, relative to the sidecar.
    pub file: String,
    /// Its columns (time µs on the IMU's clock; rad/s and m/s² along the IMU's axes).
    pub columns: [&'static str; 7],
    /// The MCAP topic of `sensor_msgs/msg/Imu` messages, for MCAP outputs.
    pub topic: Option<String>,
    /// `header.frame_id` of those messages.
    pub frame_id: &'static str,
    /// Samples written.
    pub samples: u64,
    /// The model: rate, noise and bias figures, the camera-from-IMU rotation (rows,
    /// `v_camera = R·v_imu`), the time offset (IMU clock − camera clock, µs).
    pub config: ImuConfig,
    /// This scene's constant (turn-on) bias, IMU axes; the drift comes on top of it.
    pub turn_on_bias: ImuBias,
    /// What a sample holds (see `aeuav_sim::imu`).
    pub model: &'static str,
}

/// [`ImuSummary::model`].
pub const IMU_MODEL: &str = "sample k at k/rate s (camera clock) + time offset; gyro = the camera's mean angular rate over the preceding period (small-angle yaw/pitch, the renderer's background shift), accel = gravity's reaction at the period's middle (the observer does not accelerate); both rotated by camera_from_imu transposed, plus turn-on bias, Gauss-Markov drift and white noise";

fn create(path: &Path) -> Result<BufWriter<File>, SimError> {
    File::create(path)
        .map(|f| BufWriter::with_capacity(1 << 20, f))
        .map_err(|source| SimError::File {
            path: path.display().to_string(),
            source,
        })
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SimError + '_ {
    move |source| SimError::File {
        path: path.display().to_string(),
        source,
    }
}

fn write_box_row(out: &mut impl Write, t: i64, b: &BoundingBox) -> std::io::Result<()> {
    write!(out, "{t},").and_then(|()| write_box_tail(out, b))
}

/// `cx,cy,w,h` and the line's end.
fn write_box_tail(out: &mut impl Write, b: &BoundingBox) -> std::io::Result<()> {
    writeln!(out, "{:.3},{:.3},{:.3},{:.3}", b.cx, b.cy, b.w, b.h)
}

fn inside(b: &BoundingBox, x: u16, y: u16) -> bool {
    let (px, py) = (f32::from(x) + 0.5, f32::from(y) + 0.5);
    (px - b.cx).abs() <= b.w / 2.0 && (py - b.cy).abs() <= b.h / 2.0
}

/// Statistics of a scene, gathered step by step.
struct Tally {
    events: u64,
    on_target: u64,
    range_m: (f64, f64),
    area_px: (f64, f64),
    side_sum_px: f64,
    steps: u64,
    first: BoundingBox,
    last: BoundingBox,
    centres: Vec<(f32, f32)>,
}

impl Tally {
    fn new(first: BoundingBox) -> Self {
        Self {
            events: 0,
            on_target: 0,
            range_m: (f64::INFINITY, 0.0),
            area_px: (f64::INFINITY, 0.0),
            side_sum_px: 0.0,
            steps: 0,
            first,
            last: first,
            centres: Vec::new(),
        }
    }

    fn add_step(&mut self, truth: &StepTruth) {
        let b = truth.bbox;
        self.range_m = (
            self.range_m.0.min(truth.range_m),
            self.range_m.1.max(truth.range_m),
        );
        let area = f64::from(b.w) * f64::from(b.h);
        self.area_px = (self.area_px.0.min(area), self.area_px.1.max(area));
        self.side_sum_px += area.sqrt();
        self.steps += 1;
        self.last = b;
        self.centres.push((b.cx, b.cy));
    }

    fn summary(
        &self,
        config: &SceneConfig,
        outputs: &SceneOutputs,
        distractors: &[Distractor],
        imu: Option<ImuSummary>,
    ) -> SceneSummary {
        let side = |b: &BoundingBox| (f64::from(b.w) * f64::from(b.h)).sqrt();
        let class = |b: &BoundingBox| SizeClass::of_box(f64::from(b.w), f64::from(b.h));
        let mean_side = if self.steps > 0 {
            self.side_sum_px / self.steps as f64
        } else {
            side(&self.first)
        };
        let (area_lo, area_hi) = self.area_px;
        let scenario = config.scenario;
        let image_motion = ImageMotion::from_centres(&self.centres, config.step_micros);
        SceneSummary {
            scenario,
            seed: config.seed,
            duration_s: config.duration_s,
            step_micros: config.step_micros,
            camera: config.camera,
            events: self.events,
            target_events: self.on_target,
            mean_rate_events_per_sec: self.events as f64 / config.duration_s,
            range_m: self.range_m,
            box_side_px: (side(&self.first), side(&self.last), mean_side),
            size_class: (class(&self.first), class(&self.last)),
            area_ratio: if area_lo > 0.0 {
                area_hi / area_lo
            } else {
                f64::INFINITY
            },
            tags: ChallengeTags {
                small_target: mean_side < 32.0,
                scale_variation: area_lo > 0.0 && area_hi / area_lo >= 2.0,
                direction_change: scenario.trajectory != Trajectory::Straight,
                complex_background: scenario.background == Background::Urban,
                distractors: !distractors.is_empty(),
                fast: image_motion.speed_px_per_sec.median >= FAST_SPEED_PX_PER_SEC,
            },
            image_motion,
            distractors: distractors.iter().map(|d| d.pass).collect(),
            files: [
                Some(&outputs.events),
                Some(&outputs.truth),
                Some(&outputs.keyframes),
                (!distractors.is_empty()).then_some(&outputs.distractors),
                imu.is_some().then_some(&outputs.imu),
                outputs.labels.as_ref(),
                outputs.preview.as_ref(),
            ]
            .into_iter()
            .flatten()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect(),
            imu,
        }
    }
}

/// Writes the scene's 15 Hz keyframes with annotator noise.
fn write_keyframes(renderer: &SceneRenderer, path: &Path) -> Result<(), SimError> {
    let mut csv = create(path)?;
    writeln!(csv, "t_us,cx,cy,w,h").map_err(io(path))?;
    for k in noisy_keyframes(renderer, KEYFRAME_HZ, ANNOTATOR_NOISE.0, ANNOTATOR_NOISE.1) {
        write_box_row(&mut csv, k.timestamp_micros, &k.bbox).map_err(io(path))?;
    }
    csv.flush().map_err(io(path))
}

/// Removes a file an earlier render of the same name left, which the new sidecar would
/// contradict.
fn remove_stale(path: &Path) -> Result<(), SimError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(io(path)(e)),
        _ => Ok(()),
    }
}

/// The IMU of a scene being written: its model, the CSV, and the samples not yet handed to the
/// event sink (MCAP stores them as `sensor_msgs/msg/Imu` between the event messages).
struct SceneImu<'a> {
    model: ImuModel,
    csv: ImuCsvWriter<BufWriter<File>>,
    path: &'a Path,
    batch: Vec<ImuSample>,
    channel: ImuChannel,
    in_sink: bool,
    samples: u64,
}

impl<'a> SceneImu<'a> {
    /// The scene's IMU writing into `path`, or none (an older file of that name removed).
    fn open(
        config: Option<&ImuConfig>,
        seed: u64,
        path: &'a Path,
    ) -> Result<Option<Self>, SimError> {
        let Some(config) = config else {
            remove_stale(path)?;
            return Ok(None);
        };
        Self::new(config, seed, path).map(Some)
    }

    fn new(config: &ImuConfig, seed: u64, path: &'a Path) -> Result<Self, SimError> {
        let model = ImuModel::new(config, seed)?;
        let rows = config.camera_from_imu.rows();
        let channel = ImuChannel {
            gyro_variance: [config.gyro_sample_sigma().powi(2); 3],
            accel_variance: [config.accel_sample_sigma().powi(2); 3],
            metadata: vec![
                (
                    CAMERA_FROM_IMU_METADATA_KEY.to_owned(),
                    serde_json::to_string(&rows).unwrap_or_default(),
                ),
                (
                    "aeuav.imu_time_offset_us".to_owned(),
                    config.time_offset_micros.to_string(),
                ),
            ],
            ..ImuChannel::default()
        };
        Ok(Self {
            model,
            csv: ImuCsvWriter::new(create(path)?)?,
            path,
            batch: Vec::new(),
            channel,
            in_sink: false,
            samples: 0,
        })
    }

    /// Writes the samples up to `until_micros` (camera clock).
    fn advance(&mut self, plan: &MotionPlan, until_micros: i64) -> Result<(), SimError> {
        while let Some(reading) = self.model.next_until(plan, until_micros) {
            self.csv
                .write(&reading.measured)
                .map_err(|e| e.in_file(self.path))?;
            self.batch.push(reading.measured);
            self.samples += 1;
        }
        Ok(())
    }

    fn flush_into(&mut self, sink: &mut dyn aeuav_io::EventSink) -> Result<(), SimError> {
        if !self.batch.is_empty() {
            self.in_sink |= sink.write_imu(&self.channel, &self.batch)?;
            self.batch.clear();
        }
        Ok(())
    }

    fn finish(self, outputs: &SceneOutputs) -> Result<ImuSummary, SimError> {
        self.csv.finish().map_err(|e| e.in_file(self.path))?;
        let name = |p: &Path| {
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        };
        Ok(ImuSummary {
            file: name(&outputs.imu),
            columns: aeuav_io::imu::CSV_COLUMNS,
            topic: self.in_sink.then(|| self.channel.topic.clone()),
            frame_id: DEFAULT_IMU_FRAME_ID,
            samples: self.samples,
            config: self.model.config().clone(),
            turn_on_bias: self.model.turn_on_bias(),
            model: IMU_MODEL,
        })
    }
}

/// Renders the scene of `config` and writes every output of `outputs`.
///
/// # Errors
/// An invalid config, or a file that cannot be written (named).
pub fn write_scene(config: SceneConfig, outputs: &SceneOutputs) -> Result<SceneSummary, SimError> {
    let mut renderer = SceneRenderer::new(config)?;
    let config = renderer.config().clone();
    let sensor = config.camera.sensor;
    let mut sink = aeuav_io::create(&outputs.events, &aeuav_io::WriteOptions::new(sensor))?;
    let mut truth_csv = create(&outputs.truth)?;
    writeln!(truth_csv, "t_us,cx,cy,w,h").map_err(io(&outputs.truth))?;
    let mut labels = match &outputs.labels {
        Some(path) => Some(aeuav_io::npy::NpyU8Writer::new(create(path)?)?),
        None => None,
    };
    let mut distractors_csv = if renderer.distractors().is_empty() {
        // A box file left by an earlier render of this scene with distractors would contradict
        // the new sidecar.
        remove_stale(&outputs.distractors)?;
        None
    } else {
        let mut out = create(&outputs.distractors)?;
        writeln!(out, "t_us,id,kind,cx,cy,w,h").map_err(io(&outputs.distractors))?;
        Some(out)
    };
    let mut imu = SceneImu::open(config.imu.as_ref(), config.seed, &outputs.imu)?;
    let mut boxes = Vec::new();
    let mid = (config.duration_s * 0.5e6) as i64;
    let (mut events, mut preview_events, mut step_labels) =
        (EventBuffer::default(), EventBuffer::default(), Vec::new());
    let mut tally = Tally::new(renderer.truth_at(0).bbox);
    for step in 1.. {
        let step_start = events.len();
        let Some(truth) = renderer.next_step(&mut events) else {
            break;
        };
        write_box_row(&mut truth_csv, truth.timestamp_micros, &truth.bbox)
            .map_err(io(&outputs.truth))?;
        if let Some(out) = &mut distractors_csv {
            renderer.distractor_boxes(truth.timestamp_micros, &mut boxes);
            for (id, kind, b) in &boxes {
                write!(out, "{},{id},{},", truth.timestamp_micros, kind.name())
                    .and_then(|()| write_box_tail(out, b))
                    .map_err(io(&outputs.distractors))?;
            }
        }
        for i in step_start..events.len() {
            let label = u8::from(inside(&truth.bbox, events.x[i], events.y[i]));
            tally.on_target += u64::from(label);
            step_labels.push(label);
        }
        if outputs.preview.is_some()
            && (truth.timestamp_micros - mid).abs() <= PREVIEW_HALF_WINDOW_MICROS
        {
            preview_events.extend_from_range(&events, step_start..events.len());
        }
        tally.add_step(&truth);
        if let Some(imu) = &mut imu {
            imu.advance(renderer.plan(), truth.timestamp_micros)?;
        }
        if step % STEPS_PER_WRITE == 0 || step == renderer.steps() {
            sink.write(&events.as_packet(), &[])?;
            if let Some(imu) = &mut imu {
                imu.flush_into(sink.as_mut())?;
            }
            if let Some(writer) = &mut labels {
                writer.write(&step_labels)?;
            }
            tally.events += events.len() as u64;
            events.clear();
            step_labels.clear();
        }
    }
    sink.finish()?;
    let imu_summary = match imu {
        Some(imu) => Some(imu.finish(outputs)?),
        None => None,
    };
    truth_csv.flush().map_err(io(&outputs.truth))?;
    if let Some(mut out) = distractors_csv {
        out.flush().map_err(io(&outputs.distractors))?;
    }
    if let Some(writer) = labels {
        writer.finish()?;
    }
    write_keyframes(&renderer, &outputs.keyframes)?;
    if let Some(path) = &outputs.preview {
        write_preview(path, sensor, &preview_events, &renderer.truth_at(mid).bbox)?;
    }
    let summary = tally.summary(&config, outputs, renderer.distractors(), imu_summary);
    let json = serde_json::to_string_pretty(&summary).unwrap_or_default();
    let mut sidecar = create(&outputs.sidecar)?;
    sidecar
        .write_all(json.as_bytes())
        .and_then(|()| sidecar.flush())
        .map_err(io(&outputs.sidecar))?;
    Ok(summary)
}

/// Writes the preview of `events` with `truth` ([`aeuav_viz::preview::preview`]) to `path`.
fn write_preview(
    path: &Path,
    sensor: SensorGeometry,
    events: &EventBuffer,
    truth: &BoundingBox,
) -> Result<(), SimError> {
    aeuav_viz::preview::preview(sensor, &events.as_packet(), truth)
        .save(path)
        .map_err(|source| SimError::Image {
            path: path.display().to_string(),
            source,
        })
}
