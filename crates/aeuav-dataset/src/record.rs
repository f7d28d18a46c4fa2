//! One record read under the [`Assumptions`]: its events' facts, its keyframes on the event
//! clock, its truth for the evaluator, and how far the file's own labels agree with the labels
//! our annotator derives from the keyframes (the check that the assumptions hold).

use std::path::Path;

use aeuav_annotate::keyframes::read_aeuav_txt;
use aeuav_annotate::{AeuavLayout, FitOptions, Keyframe, Labeller};
use aeuav_eval::suite::{SuiteSequence, TruthSource};
use aeuav_io::EventSource;
use aeuav_io::hdf5::labels::LabelReader;
use aeuav_io::hdf5::{Hdf5Layout, Hdf5Options, Hdf5Reader};
use fsft_core::{EventBuffer, SensorGeometry};

use crate::error::{DatasetError, Result, io, layout};
use crate::layout::Record;

/// Where frame 0 of a record's keyframes lies on its events' clock (not published).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeOrigin {
    /// At the record's first event (the default: right whether the `.h5` times count from the
    /// segment start, the recording start or the camera's clock, as long as the segment's
    /// events start at its start).
    #[default]
    FirstEvent,
    /// At the name's segment start `Sstart`, in µs (for times counted from the recording
    /// start while the first event comes late).
    SegmentStart,
    /// At this time, µs.
    Micros(i64),
}

impl std::str::FromStr for TimeOrigin {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<Self, String> {
        match text {
            "first-event" => Ok(Self::FirstEvent),
            "segment-start" => Ok(Self::SegmentStart),
            us => us.parse().map(Self::Micros).map_err(|_| {
                format!("time origin {us:?}: use first-event, segment-start or a time in µs")
            }),
        }
    }
}

/// What the frame indices of `<record>.txt` count from (not published).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FrameBase {
    /// From the segment start (the default: the name's `(Fstart-Fend)` then brackets them).
    #[default]
    Segment,
    /// From the name's `Fstart` (the first annotated frame is frame 0).
    Annotated,
}

impl std::str::FromStr for FrameBase {
    type Err = String;

    fn from_str(text: &str) -> std::result::Result<Self, String> {
        match text {
            "segment" => Ok(Self::Segment),
            "annotated" => Ok(Self::Annotated),
            other => Err(format!("frame base {other:?}: use segment or annotated")),
        }
    }
}

/// The details the dataset does not publish, each with its default assumption; every one is a
/// command-line option (`aeuav-cli dataset info --help`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Assumptions {
    /// Keyframe columns and rate (default `frame,x,y,w,h` at 15 fps); its `origin_micros` is
    /// replaced per record by [`Self::time_origin`].
    pub keyframes: AeuavLayout,
    /// Time of frame 0.
    pub time_origin: TimeOrigin,
    /// What frame indices count from.
    pub frame_base: FrameBase,
    /// Where each `.h5` keeps its events (`None`: guessed from its datasets).
    pub hdf5_layout: Option<Hdf5Layout>,
}

impl Assumptions {
    /// How to open a record's events.
    #[must_use]
    pub fn hdf5_options(&self) -> Hdf5Options {
        Hdf5Options {
            layout: self.hdf5_layout.clone(),
            geometry: None,
        }
    }

    /// The same for [`aeuav_io::open`].
    #[must_use]
    pub fn open_options(&self) -> aeuav_io::OpenOptions {
        aeuav_io::OpenOptions {
            format: Some(aeuav_io::Format::Hdf5),
            hdf5_layout: self.hdf5_layout.clone(),
            ..aeuav_io::OpenOptions::default()
        }
    }
}

/// What `dataset info` reports of one record.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordFacts {
    /// Events in the file.
    pub events: u64,
    /// First and last event time, µs.
    pub span_micros: Option<(i64, i64)>,
    /// The sensor, when the file states it.
    pub geometry: Option<SensorGeometry>,
    /// The layout the events were read with.
    pub layout: String,
    /// The labels dataset, when the file has one.
    pub labels: Option<String>,
    /// Time of keyframe frame 0, µs of the event clock.
    pub origin_micros: i64,
    /// Keyframes read.
    pub keyframes: usize,
    /// First and last keyframe, µs.
    pub keyframe_span_micros: Option<(i64, i64)>,
    /// First and last keyframe's frame index.
    pub keyframe_frames: Option<(f64, f64)>,
    /// Where the assumptions look wrong for this record, as sentences.
    pub warnings: Vec<String>,
}

/// How far a file's labels agree with ours, over the events inside the keyframe span (where
/// the annotator labels; outside it every label of ours is 0).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LabelAgreement {
    /// Events compared (inside the keyframe span).
    pub events: u64,
    /// Events outside the keyframe span, not compared.
    pub outside_span: u64,
    /// Of those, labelled target in the file.
    pub file_target_outside_span: u64,
    /// Labelled target in the file.
    pub file_target: u64,
    /// Labelled target by our annotator (the B-spline of the keyframes).
    pub ours_target: u64,
    /// Labelled target by both.
    pub both: u64,
}

impl LabelAgreement {
    /// Intersection over union of the two target sets (1 when both are empty); `None` when no
    /// event fell inside the keyframe span (the keyframes miss the events: a wrong time origin).
    #[must_use]
    pub fn iou(&self) -> Option<f64> {
        let union = self.file_target + self.ours_target - self.both;
        (self.events > 0).then(|| {
            if union == 0 {
                1.0
            } else {
                self.both as f64 / union as f64
            }
        })
    }
}

impl Record {
    /// Opens the record's events.
    ///
    /// # Errors
    /// The file's faults (an unguessable layout lists its datasets and suggests the option).
    pub fn open_events(&self, assumptions: &Assumptions) -> Result<Hdf5Reader> {
        Ok(Hdf5Reader::open(&self.events, &assumptions.hdf5_options())?)
    }

    fn keyframe_path(&self) -> Result<&Path> {
        self.keyframes.as_deref().ok_or_else(|| {
            layout(
                &self.dir,
                format!("no keyframes: {}.txt is missing", self.name),
            )
        })
    }

    fn name_part<T>(&self, what: &str, part: impl Fn(&crate::RecordName) -> T) -> Result<T> {
        self.parsed.as_ref().map(part).ok_or_else(|| {
            layout(
                &self.dir,
                format!(
                    "{what} needs a record name of the form YYYY-MM-DD-HH-MM-SS-Sstart-Send(Fstart-Fend)"
                ),
            )
        })
    }

    /// The keyframe layout of this record: the assumed columns and rate, frame 0 placed on
    /// the event clock (`events` gives the first event for [`TimeOrigin::FirstEvent`]).
    ///
    /// # Errors
    /// An event file without events, a name that does not give what an option needs.
    pub fn keyframe_layout(
        &self,
        assumptions: &Assumptions,
        events: &mut Hdf5Reader,
    ) -> Result<AeuavLayout> {
        let mut origin = match assumptions.time_origin {
            TimeOrigin::FirstEvent => events.time_span()?.map(|(t0, _)| t0).ok_or_else(|| {
                layout(
                    &self.events,
                    "no events, so no first event to place the keyframes at (--time-origin)",
                )
            })?,
            TimeOrigin::SegmentStart => self.name_part("--time-origin segment-start", |n| {
                (n.segment_secs.0 * 1e6).round() as i64
            })?,
            TimeOrigin::Micros(t) => t,
        };
        if assumptions.frame_base == FrameBase::Annotated {
            let fps = assumptions.keyframes.fps;
            origin += self.name_part("--keyframe-frames annotated", |n| {
                (n.frames.0 as f64 * 1e6 / fps).round() as i64
            })?;
        }
        Ok(AeuavLayout {
            origin_micros: origin,
            ..assumptions.keyframes.clone()
        })
    }

    /// The keyframes read with `layout`.
    ///
    /// # Errors
    /// A missing or unreadable `.txt`.
    pub fn read_keyframes(&self, layout: &AeuavLayout) -> Result<Vec<Keyframe>> {
        let path = self.keyframe_path()?;
        let file = std::fs::File::open(path).map_err(io("reading", path))?;
        read_aeuav_txt(std::io::BufReader::new(file), path, layout).map_err(|source| {
            DatasetError::Keyframes {
                path: path.to_path_buf(),
                source,
            }
        })
    }

    /// The record as a sequence for the evaluator: its name, attributes, and truth (the
    /// annotator's B-spline of its keyframes on the event clock).
    ///
    /// # Errors
    /// As [`Self::open_events`] and [`Self::keyframe_layout`]; no keyframe file.
    pub fn sequence(&self, assumptions: &Assumptions) -> Result<SuiteSequence> {
        let path = self.keyframe_path()?.to_path_buf();
        let mut events = self.open_events(assumptions)?;
        let layout = self.keyframe_layout(assumptions, &mut events)?;
        Ok(SuiteSequence {
            name: self.name.clone(),
            attributes: self.attributes.clone(),
            truth: TruthSource::AeuavKeyframes { path, layout },
        })
    }

    /// What `dataset info` shows: counts and spans from the file's metadata and its first and
    /// last chunk (no full decode), the keyframes on the event clock, and warnings where the
    /// assumptions look wrong.
    ///
    /// # Errors
    /// The event file's faults; unreadable keyframes.
    pub fn facts(&self, assumptions: &Assumptions) -> Result<RecordFacts> {
        let mut events = self.open_events(assumptions)?;
        let span_micros = events.time_span()?;
        let info = events.info();
        let layout_name = info
            .header
            .iter()
            .find(|(k, _)| k == "layout")
            .map(|(_, v)| v.clone())
            .unwrap_or_default();
        let geometry = info.geometry;
        let labels = LabelReader::open(&self.events, assumptions.hdf5_layout.as_ref())?
            .map(|r| r.dataset().to_owned());
        let mut facts = RecordFacts {
            events: events.event_count(),
            span_micros,
            geometry,
            layout: layout_name,
            labels,
            origin_micros: 0,
            keyframes: 0,
            keyframe_span_micros: None,
            keyframe_frames: None,
            warnings: Vec::new(),
        };
        if self.keyframes.is_none() {
            facts
                .warnings
                .push(format!("no {}.txt: no truth", self.name));
            return Ok(facts);
        }
        let layout = self.keyframe_layout(assumptions, &mut events)?;
        facts.origin_micros = layout.origin_micros;
        let keyframes = self.read_keyframes(&layout)?;
        facts.keyframes = keyframes.len();
        let (Some(first), Some(last)) = (keyframes.first(), keyframes.last()) else {
            facts.warnings.push("the keyframe file is empty".into());
            return Ok(facts);
        };
        let kf_span = (first.timestamp_micros, last.timestamp_micros);
        facts.keyframe_span_micros = Some(kf_span);
        let frame = |t: i64| {
            let base = if assumptions.frame_base == FrameBase::Annotated {
                self.parsed.as_ref().map_or(0.0, |n| n.frames.0 as f64)
            } else {
                0.0
            };
            (t - layout.origin_micros) as f64 * layout.fps / 1e6 + base
        };
        let frames = (frame(kf_span.0), frame(kf_span.1));
        facts.keyframe_frames = Some(frames);
        if let Some(name) = &self.parsed {
            let (f0, f1) = (name.frames.0 as f64, name.frames.1 as f64);
            if frames.0 < f0 - 0.5 || frames.1 > f1 + 0.5 {
                facts.warnings.push(format!(
                    "keyframe frames {:.0}–{:.0} lie outside the name's ({f0}-{f1}): the .txt may count frames from the annotated start (--keyframe-frames annotated) or hold other columns (--keyframe-columns)",
                    frames.0, frames.1
                ));
            }
        }
        if let Some((t0, t1)) = span_micros
            && (kf_span.0 < t0 || kf_span.1 > t1)
        {
            facts.warnings.push(format!(
                "the keyframes span [{}, {}] µs, outside the events' [{t0}, {t1}]: check --time-origin",
                kf_span.0, kf_span.1
            ));
        }
        Ok(facts)
    }

    /// Compares the file's per-event labels with those our annotator gives from the keyframes
    /// (B-spline under `fit`, events outside the keyframe span labelled 0), decoding every
    /// event; `None` when the file carries no labels. Memory: a chunk of events and labels.
    ///
    /// # Errors
    /// The event file's faults; unreadable or unfittable keyframes.
    pub fn label_agreement(
        &self,
        assumptions: &Assumptions,
        fit: &FitOptions,
    ) -> Result<Option<LabelAgreement>> {
        let Some(mut file_labels) =
            LabelReader::open(&self.events, assumptions.hdf5_layout.as_ref())?
        else {
            return Ok(None);
        };
        let mut events = self.open_events(assumptions)?;
        let keyframe_layout = self.keyframe_layout(assumptions, &mut events)?;
        let keyframes = self.read_keyframes(&keyframe_layout)?;
        let path = self.keyframe_path()?;
        let spline =
            aeuav_annotate::fit(&keyframes, fit).map_err(|source| DatasetError::Keyframes {
                path: path.to_path_buf(),
                source,
            })?;
        let labeller = Labeller::new(&spline);
        let span = aeuav_annotate::Trajectory::span_micros(&spline);
        let (mut chunk, mut triggers) = (EventBuffer::default(), Vec::new());
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        let mut agreement = LabelAgreement::default();
        loop {
            chunk.clear();
            if !events.read_chunk(&mut chunk, &mut triggers)? {
                break;
            }
            triggers.clear();
            ours.resize(chunk.len(), 0);
            labeller.label(&chunk.x, &chunk.y, &chunk.timestamp_micros, &mut ours);
            while theirs.len() < chunk.len() && file_labels.read(&mut theirs)? {}
            if theirs.len() < chunk.len() {
                return Err(layout(
                    &self.events,
                    format!("{} ends before the events do", file_labels.dataset()),
                ));
            }
            for ((&a, &b), &t) in ours.iter().zip(&theirs).zip(&chunk.timestamp_micros) {
                let (a, b) = (a != 0, b != 0);
                if t < span.0 || t > span.1 {
                    agreement.outside_span += 1;
                    agreement.file_target_outside_span += u64::from(b);
                    continue;
                }
                agreement.events += 1;
                agreement.ours_target += u64::from(a);
                agreement.file_target += u64::from(b);
                agreement.both += u64::from(a && b);
            }
            theirs.drain(..chunk.len());
        }
        Ok(Some(agreement))
    }
}
