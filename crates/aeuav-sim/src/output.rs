//! Writing one scene: the event stream (EVT 3.0 `.raw` or MCAP, by extension), the dense truth at
//! every render step, 15 Hz keyframes with annotator-like noise, per-event labels on request, a
//! JSON sidecar with the scenario's attributes and challenge tags, and a preview image (drawn by
//! `aeuav-viz`).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use fsft_core::{BoundingBox, EventBuffer, SensorGeometry};
use serde::Serialize;

use crate::distractor::{Distractor, Pass};
use crate::error::SimError;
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
    /// Per-event labels (`.npy` of `u8`: 1 inside the truth box), when wanted.
    pub labels: Option<PathBuf>,
    /// An accumulated event frame with the truth box (PNG), when wanted.
    pub preview: Option<PathBuf>,
}

impl SceneOutputs {
    /// The outputs beside an event file `x.raw`: `x.gt.csv`, `x.keyframes.csv`, `x.json`,
    /// `x.distractors.csv`.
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
    /// The distractors' passes near the target.
    pub distractors: Vec<Pass>,
    /// File names, relative to the sidecar.
    pub files: Vec<String>,
}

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
    }

    fn summary(
        &self,
        config: &SceneConfig,
        outputs: &SceneOutputs,
        distractors: &[Distractor],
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
            },
            distractors: distractors.iter().map(|d| d.pass).collect(),
            files: [
                Some(&outputs.events),
                Some(&outputs.truth),
                Some(&outputs.keyframes),
                (!distractors.is_empty()).then_some(&outputs.distractors),
                outputs.labels.as_ref(),
                outputs.preview.as_ref(),
            ]
            .into_iter()
            .flatten()
            .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
            .collect(),
        }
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
        match std::fs::remove_file(&outputs.distractors) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(io(&outputs.distractors)(e));
            }
            _ => None,
        }
    } else {
        let mut out = create(&outputs.distractors)?;
        writeln!(out, "t_us,id,kind,cx,cy,w,h").map_err(io(&outputs.distractors))?;
        Some(out)
    };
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
        if step % STEPS_PER_WRITE == 0 || step == renderer.steps() {
            sink.write(&events.as_packet(), &[])?;
            if let Some(writer) = &mut labels {
                writer.write(&step_labels)?;
            }
            tally.events += events.len() as u64;
            events.clear();
            step_labels.clear();
        }
    }
    sink.finish()?;
    truth_csv.flush().map_err(io(&outputs.truth))?;
    if let Some(mut out) = distractors_csv {
        out.flush().map_err(io(&outputs.distractors))?;
    }
    if let Some(writer) = labels {
        writer.finish()?;
    }
    let mut keyframes_csv = create(&outputs.keyframes)?;
    writeln!(keyframes_csv, "t_us,cx,cy,w,h").map_err(io(&outputs.keyframes))?;
    for k in noisy_keyframes(&renderer, KEYFRAME_HZ, ANNOTATOR_NOISE.0, ANNOTATOR_NOISE.1) {
        write_box_row(&mut keyframes_csv, k.timestamp_micros, &k.bbox)
            .map_err(io(&outputs.keyframes))?;
    }
    keyframes_csv.flush().map_err(io(&outputs.keyframes))?;
    if let Some(path) = &outputs.preview {
        write_preview(path, sensor, &preview_events, &renderer.truth_at(mid).bbox)?;
    }
    let summary = tally.summary(&config, outputs, renderer.distractors());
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
