//! `aeuav-cli info FILE`: what `metavision_file_info` and `eventcv info` print, and more; the IMU
//! stream too, when the file has one (AEDAT4 `IMUS`, MCAP `sensor_msgs/msg/Imu`) or an
//! `x.imu.csv` sidecar lies beside it (or FILE is an IMU CSV itself).

use std::io::Write as _;
use std::path::Path;

use aeuav_io::StreamStats;
use aeuav_io::imu::{ImuChecks, ImuReadOptions, ImuSource, ImuStats, check_clock, find_imu};
use anyhow::Context;
use fsft_core::{EventBuffer, ImuSample};
use serde::Serialize;

use crate::cli::InfoArgs;

/// Runs `info`.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    let imu_options = ImuReadOptions::default();
    let from_stdin = crate::stdio::is_dash(&args.file);
    if !from_stdin && is_imu_csv(&args.file)? {
        let mut source = aeuav_io::open_imu(&args.file, &imu_options)?
            .with_context(|| format!("{} holds no IMU samples", args.file.display()))?;
        let report = imu_report(source.as_mut(), None)
            .with_context(|| format!("reading {}", args.file.display()))?;
        return print(&report, &report.to_text());
    }
    let options = crate::resolve::open_options(&args.input);
    // HDF5: the groups, datasets, types and filters, shown whether or not a layout fits.
    let hdf5_objects = if !from_stdin && aeuav_io::hdf5::is_hdf5_file(&args.file) {
        Some(aeuav_io::hdf5::inventory(&args.file)?)
    } else {
        None
    };
    let mut source = match crate::stdio::open_events(&args.file, &options) {
        Ok(source) => source,
        Err(e) => {
            if let Some(objects) = &hdf5_objects {
                println!("hdf5 contents of {}:", args.file.display());
                print!("{}", aeuav_io::hdf5::listing_text(objects));
            }
            return Err(e);
        }
    };
    let bar = crate::shared::progress_bar(source.info().total_bytes);
    let mut stats = StreamStats::default();
    let (mut events, mut triggers) = (EventBuffer::with_capacity(1 << 16), Vec::new());
    let (mut first, mut last) = (None, None);
    let outcome = loop {
        match source.read_chunk(&mut events, &mut triggers) {
            Ok(true) => {
                stats.add(&events, &triggers);
                first = first.or(events.timestamp_micros.first().copied());
                last = events.timestamp_micros.last().copied().or(last);
                events.clear();
                triggers.clear();
                bar.set_position(source.bytes_read());
            }
            Ok(false) => break Ok(()),
            Err(e) => break Err(e),
        }
    };
    bar.finish_and_clear();
    outcome?; // aeuav-io's error names the file
    let info = source.info();
    let report = stats.report(info);
    let sidecar = if from_stdin {
        None
    } else {
        find_imu(&args.file, &imu_options)?
    };
    let imu = match sidecar {
        Some(mut imu) => {
            Some(imu_report(imu.as_mut(), first.zip(last)).context("reading the IMU stream")?)
        }
        None => None,
    };
    let mut text = report.to_text();
    if let Some(imu) = &imu {
        text.push_str(&imu.to_text());
    }
    if let Some(objects) = &hdf5_objects {
        text.push_str("hdf5 contents:\n");
        text.push_str(&aeuav_io::hdf5::listing_text(objects));
    }
    let hdf5_objects = hdf5_objects.map(|objects| {
        objects
            .iter()
            .map(|o| {
                let dataset = o.dataset.as_ref().map(|d| {
                    serde_json::json!({"dtype": d.dtype, "shape": d.shape, "chunk": d.chunk, "filters": d.filters})
                });
                serde_json::json!({"path": o.path, "dataset": dataset, "attributes": o.attributes})
            })
            .collect()
    });
    print(
        &Full {
            report,
            imu,
            hdf5_objects,
        },
        &text,
    )
}

/// The event report with the IMU's and the HDF5 listing after its fields, in their order.
#[derive(Serialize)]
struct Full<R> {
    #[serde(flatten)]
    report: R,
    #[serde(skip_serializing_if = "Option::is_none")]
    imu: Option<ImuReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    hdf5_objects: Option<Vec<serde_json::Value>>,
}

fn print(json: &impl Serialize, text: &str) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    if crate::ui::json() {
        writeln!(out, "{}", serde_json::to_string_pretty(json)?)?;
    } else {
        write!(out, "{text}")?;
    }
    Ok(())
}

fn is_imu_csv(path: &Path) -> anyhow::Result<bool> {
    use std::io::Read as _;
    if path.is_dir() {
        return Ok(false); // a ROS 2 bag folder: read as events
    }
    let mut head = [0u8; 4096];
    let mut file =
        std::fs::File::open(path).with_context(|| format!("opening {}", path.display()))?;
    let n = file.read(&mut head)?;
    Ok(aeuav_io::imu::is_imu_csv_header(&head[..n]))
}

/// What `info` says of an IMU stream.
#[derive(Debug, Serialize)]
struct ImuReport {
    file: Option<String>,
    format: Option<String>,
    stream: Option<String>,
    frame_id: Option<String>,
    samples: u64,
    first_micros: Option<i64>,
    last_micros: Option<i64>,
    span_micros: i64,
    rate_hz: f64,
    nominal_period_micros: Option<i64>,
    skipped_non_finite: u64,
    skipped_out_of_order: u64,
    gaps: u64,
    longest_interval_micros: i64,
    /// `None` without events to compare with; else whether both spans overlap (the error when not).
    clock: Option<String>,
}

/// Reads the whole IMU stream (chunk by chunk, one buffer) and reports it; `events_span` (first,
/// last event µs) checks the clock.
fn imu_report(
    source: &mut dyn ImuSource,
    events_span: Option<(i64, i64)>,
) -> aeuav_io::Result<ImuReport> {
    let mut stats = ImuStats::default();
    let mut chunk: Vec<ImuSample> = Vec::new();
    while source.read_chunk(&mut chunk)? {
        stats.add(&chunk);
        chunk.clear();
    }
    let info = source.info();
    let ImuChecks {
        non_finite,
        out_of_order,
        gaps,
        nominal_period_micros,
        ..
    } = source.checks().clone();
    let clock = match (events_span, stats.first_micros.zip(stats.last_micros)) {
        (Some(events), Some(imu)) => Some(match check_clock(imu, events) {
            Ok(()) => "shared with the events".to_owned(),
            Err(e) => e.to_string(),
        }),
        _ => None,
    };
    Ok(ImuReport {
        file: info.path.as_ref().map(|p| p.display().to_string()),
        format: info.format.map(|f| f.name().to_owned()),
        stream: info.stream.clone(),
        frame_id: info.frame_id.clone(),
        samples: stats.samples,
        first_micros: stats.first_micros,
        last_micros: stats.last_micros,
        span_micros: stats.span_micros(),
        rate_hz: stats.rate_hz(),
        nominal_period_micros,
        skipped_non_finite: non_finite.count,
        skipped_out_of_order: out_of_order.count,
        gaps: gaps.count,
        longest_interval_micros: gaps.longest_micros,
        clock,
    })
}

impl ImuReport {
    fn to_text(&self) -> String {
        let mut out = String::new();
        let mut line = |k: &str, v: String| {
            use std::fmt::Write as _;
            let _ = writeln!(out, "{k:<18}{v}");
        };
        let place = [self.file.as_deref(), self.stream.as_deref()]
            .into_iter()
            .flatten()
            .collect::<Vec<_>>()
            .join(" ");
        line("imu", place);
        line(
            "imu samples",
            format!(
                "{} at {:.1} Hz over {:.6} s (first {} us, last {} us)",
                self.samples,
                self.rate_hz,
                self.span_micros as f64 * 1e-6,
                self.first_micros.map_or("-".into(), |t| t.to_string()),
                self.last_micros.map_or("-".into(), |t| t.to_string()),
            ),
        );
        if let Some(frame) = &self.frame_id {
            line("imu frame", frame.clone());
        }
        line(
            "imu checks",
            format!(
                "{} non-finite and {} out-of-order samples skipped, {} gaps (longest interval {} us)",
                self.skipped_non_finite,
                self.skipped_out_of_order,
                self.gaps,
                self.longest_interval_micros
            ),
        );
        if let Some(clock) = &self.clock {
            line("imu clock", clock.clone());
        }
        out
    }
}
