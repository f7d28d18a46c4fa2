//! Streaming statistics of an event stream, for `info` and `demo`.

use std::fmt::Write as _;

use aeuav_io::{StreamInfo, Trigger};
use fsft_core::EventBuffer;
use serde::Serialize;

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
