//! Streaming statistics of an event stream (what `aeuav-cli info` prints), and the whole-file
//! read that gathers them beside the events ([`read_all`], for `demo` and tests).

use std::fmt::Write as _;
use std::path::Path;

use fsft_core::EventBuffer;
use serde::Serialize;

use crate::{OpenOptions, Result, StreamInfo, Trigger};

/// Window over which the peak event rate is measured, µs.
pub const PEAK_RATE_WINDOW_MICROS: i64 = 10_000;

/// Counts and extremes gathered chunk by chunk, in constant memory.
#[derive(Debug, Default)]
pub struct StreamStats {
    events: u64,
    on: u64,
    triggers: u64,
    first_micros: Option<i64>,
    last_micros: Option<i64>,
    min_micros: Option<i64>,
    max_micros: Option<i64>,
    backward_steps: u64,
    max_x: u16,
    max_y: u16,
    window_start: i64,
    window_count: u64,
    peak_window_count: u64,
}

impl StreamStats {
    /// Adds one chunk.
    #[allow(clippy::cast_possible_truncation)] // never: `usize` is at most 64 bits
    pub fn add(&mut self, events: &EventBuffer, triggers: &[Trigger]) {
        self.triggers += triggers.len() as u64;
        for i in 0..events.len() {
            let t = events.timestamp_micros[i];
            if self.first_micros.is_none() {
                self.first_micros = Some(t);
                self.window_start = t;
            }
            if self.last_micros.is_some_and(|last| t < last) {
                self.backward_steps += 1;
            }
            self.last_micros = Some(t);
            self.min_micros = Some(self.min_micros.map_or(t, |m| m.min(t)));
            self.max_micros = Some(self.max_micros.map_or(t, |m| m.max(t)));
            if t >= self.window_start + PEAK_RATE_WINDOW_MICROS {
                self.peak_window_count = self.peak_window_count.max(self.window_count);
                self.window_start +=
                    (t - self.window_start) / PEAK_RATE_WINDOW_MICROS * PEAK_RATE_WINDOW_MICROS;
                self.window_count = 0;
            }
            self.window_count += 1;
        }
        self.events += events.len() as u64;
        self.on += events
            .polarity
            .iter()
            .map(|&p| u64::from(p != 0))
            .sum::<u64>();
        self.max_x = self.max_x.max(events.x.iter().copied().max().unwrap_or(0));
        self.max_y = self.max_y.max(events.y.iter().copied().max().unwrap_or(0));
    }

    /// The report, with what the reader knows of the stream.
    #[must_use]
    #[allow(clippy::cast_precision_loss)] // counts and µs spans far below 2⁵², rates for people
    pub fn report(&self, info: &StreamInfo) -> Report {
        let duration_micros = match (self.min_micros, self.max_micros) {
            (Some(a), Some(b)) => b - a,
            _ => 0,
        };
        let peak = self.peak_window_count.max(self.window_count);
        Report {
            path: info.path.as_ref().map(|p| p.display().to_string()),
            format: info.format.name().to_owned(),
            geometry: info.geometry.map(|g| g.to_string()),
            events: self.events,
            on_events: self.on,
            off_events: self.events - self.on,
            triggers: self.triggers,
            first_micros: self.first_micros,
            last_micros: self.last_micros,
            duration_micros,
            mean_rate_events_per_sec: if duration_micros > 0 {
                self.events as f64 / (duration_micros as f64 * 1e-6)
            } else {
                0.0
            },
            peak_rate_events_per_sec: peak as f64 / (PEAK_RATE_WINDOW_MICROS as f64 * 1e-6),
            peak_rate_window_micros: PEAK_RATE_WINDOW_MICROS,
            backward_time_steps: self.backward_steps,
            x_max: (self.events > 0).then_some(self.max_x),
            y_max: (self.events > 0).then_some(self.max_y),
            event_topic: info.event_topic.clone(),
            topics: info
                .topics
                .iter()
                .map(|t| TopicReport {
                    topic: t.topic.clone(),
                    schema: t.schema.clone(),
                    messages: t.message_count,
                    events: t.is_event_topic,
                })
                .collect(),
            header: info.header.clone(),
        }
    }
}

/// One MCAP topic in a report.
#[derive(Debug, Serialize)]
pub struct TopicReport {
    topic: String,
    schema: String,
    messages: Option<u64>,
    events: bool,
}

/// What `info` prints (as text or JSON).
#[derive(Debug, Serialize)]
pub struct Report {
    path: Option<String>,
    format: String,
    geometry: Option<String>,
    events: u64,
    on_events: u64,
    off_events: u64,
    triggers: u64,
    first_micros: Option<i64>,
    last_micros: Option<i64>,
    duration_micros: i64,
    mean_rate_events_per_sec: f64,
    peak_rate_events_per_sec: f64,
    peak_rate_window_micros: i64,
    backward_time_steps: u64,
    x_max: Option<u16>,
    y_max: Option<u16>,
    event_topic: Option<String>,
    topics: Vec<TopicReport>,
    header: Vec<(String, String)>,
}

impl Report {
    /// Human-readable lines.
    #[must_use]
    #[allow(clippy::cast_precision_loss)] // counts far below 2⁵², shares for people
    pub fn to_text(&self) -> String {
        let mut out = String::new();
        let mut line = |k: &str, v: String| {
            let _ = writeln!(out, "{k:<18}{v}");
        };
        if let Some(p) = &self.path {
            line("file", p.clone());
        }
        line("format", self.format.clone());
        line(
            "geometry",
            self.geometry.clone().unwrap_or_else(|| "not stated".into()),
        );
        line("events", self.events.to_string());
        let share = |n: u64| {
            if self.events > 0 {
                100.0 * n as f64 / self.events as f64
            } else {
                0.0
            }
        };
        line(
            "polarity",
            format!(
                "ON {} ({:.1} %), OFF {} ({:.1} %)",
                self.on_events,
                share(self.on_events),
                self.off_events,
                share(self.off_events)
            ),
        );
        line("triggers", self.triggers.to_string());
        let time = |t: Option<i64>| t.map_or("-".into(), |t| format!("{t} us"));
        line("first event", time(self.first_micros));
        line("last event", time(self.last_micros));
        line(
            "duration",
            format!("{:.6} s", self.duration_micros as f64 * 1e-6),
        );
        line(
            "mean rate",
            format!("{:.3} Mev/s", self.mean_rate_events_per_sec * 1e-6),
        );
        line(
            "peak rate",
            format!(
                "{:.3} Mev/s (over {} ms windows)",
                self.peak_rate_events_per_sec * 1e-6,
                self.peak_rate_window_micros / 1000
            ),
        );
        if let (Some(x), Some(y)) = (self.x_max, self.y_max) {
            line("extent", format!("x 0..={x}, y 0..={y}"));
        }
        if self.backward_time_steps > 0 {
            line("time steps back", self.backward_time_steps.to_string());
        }
        if let Some(t) = &self.event_topic {
            line("event topic", t.clone());
        }
        for t in &self.topics {
            let count = t.messages.map_or("?".into(), |n| n.to_string());
            line(
                "topic",
                format!(
                    "{} [{}] {count} messages{}",
                    t.topic,
                    t.schema,
                    if t.events { " (events)" } else { "" }
                ),
            );
        }
        for (k, v) in &self.header {
            line("header", format!("{k} {v}"));
        }
        out
    }
}

/// A whole file in memory: its events, their statistics and what the reader knows of it.
#[derive(Debug)]
pub struct WholeRecording {
    /// Every event, in file order.
    pub events: EventBuffer,
    /// The statistics `info` prints.
    pub stats: StreamStats,
    /// The reader's view of the file (format, geometry, topics, header).
    pub info: StreamInfo,
}

/// Reads every event of `path` into memory (unlike [`crate::open`]'s chunks, memory grows with
/// the file), with its statistics.
///
/// # Errors
/// As [`crate::open`] and [`crate::EventSource::read_chunk`]; each names the file.
pub fn read_all(path: impl AsRef<Path>, options: &OpenOptions) -> Result<WholeRecording> {
    let path = path.as_ref();
    let mut source = crate::open(path, options)?;
    let (mut events, mut chunk, mut triggers) =
        (EventBuffer::default(), EventBuffer::default(), Vec::new());
    let mut stats = StreamStats::default();
    while source
        .read_chunk(&mut chunk, &mut triggers)
        .map_err(|e| e.in_file(path))?
    {
        stats.add(&chunk, &triggers);
        events.extend_from_range(&chunk, 0..chunk.len());
        chunk.clear();
        triggers.clear();
    }
    Ok(WholeRecording {
        events,
        stats,
        info: source.info().clone(),
    })
}

#[cfg(test)]
mod tests {
    use fsft_core::{Event, Polarity, SensorGeometry};

    use super::*;
    use crate::{Format, WriteOptions, create};

    fn events(times_micros: &[i64]) -> EventBuffer {
        let mut buffer = EventBuffer::default();
        for (i, &t) in times_micros.iter().enumerate() {
            let i = u16::try_from(i).unwrap();
            buffer.push(Event {
                x: i,
                y: 2 * i,
                timestamp_micros: t,
                polarity: if i % 3 == 0 {
                    Polarity::On
                } else {
                    Polarity::Off
                },
            });
        }
        buffer
    }

    #[test]
    fn counts_polarities_extent_backward_steps_and_the_peak_window() {
        // 3 events in the first 10 ms window, 1 in the next; one step back in time.
        let mut stats = StreamStats::default();
        stats.add(&events(&[100, 5_000, 4_000]), &[]);
        stats.add(&events(&[12_000]), &[]);
        let info = StreamInfo::new(Format::Csv);
        let report = stats.report(&info);
        assert_eq!(
            (report.events, report.on_events, report.off_events),
            (4, 2, 2)
        );
        assert_eq!(
            (report.first_micros, report.last_micros),
            (Some(100), Some(12_000))
        );
        assert_eq!(report.duration_micros, 11_900);
        assert_eq!(report.backward_time_steps, 1);
        assert_eq!((report.x_max, report.y_max), (Some(2), Some(4)));
        assert!((report.peak_rate_events_per_sec - 300.0).abs() < 1e-9);
        let text = report.to_text();
        assert!(text.contains("events            4\n"), "{text}");
        assert!(text.contains("time steps back   1\n"), "{text}");
    }

    #[test]
    fn an_empty_stream_reports_no_times_and_no_extent() {
        let report = StreamStats::default().report(&StreamInfo::new(Format::Csv));
        assert_eq!(report.events, 0);
        assert_eq!((report.first_micros, report.x_max), (None, None));
        assert!(report.to_text().contains("first event       -\n"));
        assert!(!report.to_text().contains("extent"));
    }

    #[test]
    fn read_all_returns_every_event_written_with_its_statistics() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("all.raw");
        let written = events(&[10, 20, 30, 40_000]);
        let geometry = SensorGeometry::new(640, 480).unwrap();
        let mut sink = create(&path, &WriteOptions::new(geometry)).unwrap();
        sink.write(&written.as_packet(), &[]).unwrap();
        sink.finish().unwrap();
        let whole = read_all(&path, &OpenOptions::default()).unwrap();
        assert_eq!(whole.events, written);
        assert_eq!(whole.info.format, Format::Evt3);
        assert_eq!(whole.stats.report(&whole.info).events, 4);
    }

    #[test]
    fn read_all_names_the_file_of_a_fault() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cut.csv");
        std::fs::write(&path, "x,y,p,t\n1,2,1,10\n1,2,1,5\n").unwrap();
        let err = read_all(&path, &OpenOptions::default()).unwrap_err();
        assert!(
            err.to_string().ends_with(&format!("in {}", path.display())),
            "{err}"
        );
    }
}
