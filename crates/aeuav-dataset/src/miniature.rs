//! A miniature AE-UAV tree rendered by the simulator, laid out as the dataset publishes its
//! files and written under this crate's default [`Assumptions`](crate::Assumptions), so the
//! runner can be built and tested without the real recordings:
//!
//! - `<MMDD-HHMMSS>/<record>/<record>.h5`: the events in OpenEB's HDF5 layout (ECF by default)
//!   with `/CD/labels` (1 inside the exact truth box at the event's render step), times in µs
//!   from the flight's recording start, so a record's events start at its segment start
//!   `Sstart` (and not at 0: `--time-origin` matters);
//! - `<record>.txt`: the simulator's noisy 15 fps keyframes (annotator-like noise) over the
//!   name's annotated frame range, `frame x y w h` with a top-left corner box, frames counted
//!   from the segment start;
//! - `train_dataset.txt`, `val_dataset.txt`, `test_dataset.txt` (record, description) and
//!   `attributes.json`; no `.pkl` (a Python pickle: `pyfsft`'s tests make one with SciPy).
//!
//! The camera is the EVK4 HD with a 12 mm lens at half resolution (640×360, half the focal
//! length: the same field of view), which keeps a record's rendering to seconds.

use std::fmt::Write as _;
use std::io::{BufWriter, Write as _};
use std::path::Path;

use aeuav_io::hdf5::writer::{Compression, Hdf5Writer};
use aeuav_sim::output::{ANNOTATOR_NOISE, KEYFRAME_HZ};
use aeuav_sim::render::noisy_keyframes;
use aeuav_sim::{Background, SceneConfig, SceneRenderer, Trajectory};
use fsft_core::{BoundingBox, CameraIntrinsics, EventBuffer, SensorGeometry};
use rayon::prelude::*;

use crate::error::{Result, io};
use crate::layout::{ATTRIBUTES_FILE, RecordName, split_file_name};

/// What to render.
#[derive(Clone, Debug, PartialEq)]
pub struct MiniatureOptions {
    /// Flight folders. Default 2.
    pub flights: usize,
    /// Records per flight. Default 2.
    pub records_per_flight: usize,
    /// Length of each record (its segment), whole seconds. Default 2.
    pub duration_secs: u32,
    /// Seed of every random choice (the same seed gives the same files). Default 1.
    pub seed: u64,
    /// `/CD/events` compression. Default ECF, as Metavision writes.
    pub compression: Compression,
}

impl Default for MiniatureOptions {
    fn default() -> Self {
        Self {
            flights: 2,
            records_per_flight: 2,
            duration_secs: 2,
            seed: 1,
            compression: Compression::Ecf,
        }
    }
}

/// Annotation frames left out at each end of a segment (the name's range lies inside it).
const UNANNOTATED_FRAMES: u64 = 2;
/// Render steps whose events are written together.
const STEPS_PER_WRITE: usize = 10;

/// One record written.
#[derive(Clone, Debug, PartialEq)]
pub struct MiniatureRecord {
    /// Its flight folder.
    pub flight: String,
    /// Its name.
    pub name: String,
    /// The split that lists it.
    pub split: &'static str,
    /// Events written.
    pub events: u64,
    /// Events labelled target.
    pub target_events: u64,
    /// Keyframes written.
    pub keyframes: usize,
}

/// The split of record `i`: of every four, two train, one val, one test.
fn split_of(i: usize) -> &'static str {
    match i % 4 {
        0 | 1 => "train",
        2 => "val",
        _ => "test",
    }
}

/// The EVK4 HD camera at half resolution (same field of view).
fn half_evk4() -> CameraIntrinsics {
    let full = CameraIntrinsics::EVK4_HD_12MM;
    let sensor = SensorGeometry {
        width: full.sensor.width / 2,
        height: full.sensor.height / 2,
    };
    CameraIntrinsics {
        sensor,
        focal_px: full.focal_px / 2.0,
        principal_px: (full.principal_px.0 / 2.0, full.principal_px.1 / 2.0),
    }
}

/// Whether event pixel `(x, y)`'s centre lies in `b` (edges inclusive): the labelling rule of
/// the simulator and the annotator.
fn inside(b: &BoundingBox, x: u16, y: u16) -> bool {
    let (px, py) = (f32::from(x) + 0.5, f32::from(y) + 0.5);
    (px - b.cx).abs() <= b.w / 2.0 && (py - b.cy).abs() <= b.h / 2.0
}

/// Renders the tree into `dir` (created; files of the same names are replaced).
///
/// # Errors
/// A file that cannot be written, a scene the simulator refuses.
pub fn write_miniature(dir: &Path, options: &MiniatureOptions) -> Result<Vec<MiniatureRecord>> {
    std::fs::create_dir_all(dir).map_err(io("creating", dir))?;
    let scenarios = aeuav_sim::suite::scenarios();
    let plan: Vec<(usize, usize, usize)> = (0..options.flights)
        .flat_map(|f| (0..options.records_per_flight).map(move |j| (f, j)))
        .enumerate()
        .map(|(i, (f, j))| (i, f, j))
        .collect();
    let records: Vec<(MiniatureRecord, String, Vec<String>)> = plan
        .par_iter()
        .map(|&(i, f, j)| {
            // Spread the records over the suite's scenarios.
            let scenario = scenarios[(i * 7) % scenarios.len()];
            let day = 9 + f;
            let flight = format!("07{day:02}-193513");
            let segment_start = 30 + 60 * j as u32;
            let frames_total = u64::from(options.duration_secs) * KEYFRAME_HZ as u64;
            let name = RecordName {
                recorded: format!("2025-07-{day:02}-19-35-13"),
                segment_secs: (
                    f64::from(segment_start),
                    f64::from(segment_start + options.duration_secs),
                ),
                tag: None,
                frames: (UNANNOTATED_FRAMES, frames_total - UNANNOTATED_FRAMES),
            };
            let config = SceneConfig {
                duration_s: f64::from(options.duration_secs),
                seed: options.seed.wrapping_mul(1000).wrapping_add(i as u64),
                camera: half_evk4(),
                ..SceneConfig::new(scenario)
            };
            let record_dir = dir.join(&flight).join(name.to_string());
            std::fs::create_dir_all(&record_dir).map_err(io("creating", &record_dir))?;
            let offset_micros = i64::from(segment_start) * 1_000_000;
            let (events, target_events, mean_side) = write_events(
                &record_dir.join(format!("{name}.h5")),
                config.clone(),
                offset_micros,
                options.compression,
            )?;
            let renderer = SceneRenderer::new(config)?;
            let keyframes =
                write_keyframes(&record_dir.join(format!("{name}.txt")), &renderer, &name)?;
            let mut attributes = vec![
                scenario.geometry.to_string(),
                scenario.illumination.to_string(),
            ];
            if scenario.background == Background::Urban {
                attributes.push("complex background".into());
            }
            if scenario.trajectory != Trajectory::Straight {
                attributes.push("direction change".into());
            }
            if mean_side < 32.0 {
                attributes.push("small target".into());
            }
            let description = format!(
                "{}, {}, {}, {}",
                scenario.geometry, scenario.illumination, scenario.background, scenario.trajectory
            );
            Ok((
                MiniatureRecord {
                    flight,
                    name: name.to_string(),
                    split: split_of(i),
                    events,
                    target_events,
                    keyframes,
                },
                description,
                attributes,
            ))
        })
        .collect::<Result<_>>()?;
    for split in ["train", "val", "test"] {
        let path = dir.join(split_file_name(split));
        let mut text = String::new();
        for (r, description, _) in records.iter().filter(|(r, _, _)| r.split == split) {
            let _ = writeln!(text, "{} {description}", r.name);
        }
        std::fs::write(&path, text).map_err(io("writing", &path))?;
    }
    let attributes: std::collections::BTreeMap<&str, &Vec<String>> = records
        .iter()
        .map(|(r, _, a)| (r.name.as_str(), a))
        .collect();
    let path = dir.join(ATTRIBUTES_FILE);
    let json = serde_json::to_string_pretty(&attributes).unwrap_or_default();
    std::fs::write(&path, json).map_err(io("writing", &path))?;
    let path = dir.join("README.txt");
    std::fs::write(
        &path,
        "A miniature AE-UAV tree rendered by aeuav-sim (not AE-UAV data), laid out as the dataset publishes its files and written under aeuav-dataset's default assumptions: <record>.h5 in OpenEB's HDF5 layout with /CD/labels, times in µs from the flight's recording start; <record>.txt keyframes `frame x y w h` (top-left corner boxes) at 15 fps, frames counted from the segment start; split lists and attributes.json. Camera: EVK4 HD at half resolution.\n",
    )
    .map_err(io("writing", &path))?;
    Ok(records.into_iter().map(|(r, _, _)| r).collect())
}

/// Renders the scene into `path` with its labels, times shifted by `offset_micros`; returns
/// the events, the target events and the mean box side (px).
fn write_events(
    path: &Path,
    config: SceneConfig,
    offset_micros: i64,
    compression: Compression,
) -> Result<(u64, u64, f64)> {
    let sensor = config.camera.sensor;
    let mut renderer = SceneRenderer::new(config)?;
    let file = std::fs::File::create(path).map_err(io("creating", path))?;
    let attributes = [(
        "source".to_owned(),
        "aeuav-sim miniature AE-UAV record (synthetic)".to_owned(),
    )];
    let mut writer = Hdf5Writer::new(BufWriter::new(file), sensor, compression, &attributes)
        .map_err(|e| e.in_file(path))?
        .with_labels();
    let (mut events, mut labels) = (EventBuffer::default(), Vec::new());
    let (mut total, mut target, mut side_sum, mut steps) = (0u64, 0u64, 0.0f64, 0u32);
    let mut step = 0usize;
    loop {
        let start = events.len();
        let truth = renderer.next_step(&mut events);
        if let Some(truth) = &truth {
            let b = truth.bbox;
            side_sum += (f64::from(b.w) * f64::from(b.h)).sqrt();
            steps += 1;
            for i in start..events.len() {
                let label = u8::from(inside(&b, events.x[i], events.y[i]));
                target += u64::from(label);
                labels.push(label);
                events.timestamp_micros[i] += offset_micros;
            }
            step += 1;
        }
        if truth.is_none() || step.is_multiple_of(STEPS_PER_WRITE) {
            writer
                .write(&events.as_packet(), &[])
                .and_then(|()| writer.write_labels(&labels))
                .map_err(|e| e.in_file(path))?;
            total += events.len() as u64;
            events.clear();
            labels.clear();
        }
        if truth.is_none() {
            break;
        }
    }
    let mut out = writer.finish().map_err(|e| e.in_file(path))?;
    out.flush().map_err(io("writing", path))?;
    Ok((total, target, side_sum / f64::from(steps.max(1))))
}

/// Writes the noisy keyframes of the name's annotated range; returns how many.
fn write_keyframes(path: &Path, renderer: &SceneRenderer, name: &RecordName) -> Result<usize> {
    let mut text = String::new();
    let mut n = 0;
    for k in noisy_keyframes(renderer, KEYFRAME_HZ, ANNOTATOR_NOISE.0, ANNOTATOR_NOISE.1) {
        let frame = (k.timestamp_micros as f64 * KEYFRAME_HZ / 1e6).round() as u64;
        if frame < name.frames.0 || frame > name.frames.1 {
            continue;
        }
        let b = k.bbox;
        let _ = writeln!(
            text,
            "{frame} {:.2} {:.2} {:.2} {:.2}",
            b.cx - b.w / 2.0,
            b.cy - b.h / 2.0,
            b.w,
            b.h
        );
        n += 1;
    }
    std::fs::write(path, text).map_err(io("writing", path))?;
    Ok(n)
}
