//! IMU streams: one reading interface ([`ImuSource`]) over the CSV sidecar the simulator writes
//! (`x.imu.csv`), AEDAT 4.0 `IMUS` streams ([`crate::aedat4::Aedat4ImuReader`]) and ROS 2
//! `sensor_msgs/msg/Imu` topics in MCAP ([`crate::mcap::McapImuReader`]); the sample checks every
//! reader applies; and the CSV writer.
//!
//! Every reader streams (a chunk of samples per [`ImuSource::read_chunk`], memory bounded by the
//! chunk) and passes each sample through the same checks, in file order:
//!
//! - a non-finite value (NaN, ±∞) and a time that does not move forward (a repeated or earlier
//!   time than the last sample kept) are **skipped and counted** ([`ImuChecks`], with the
//!   location of the first), or are an error with that location when the caller asks for
//!   [`OnBadSample::Fail`];
//! - a **gap** (an interval longer than [`ImuReadOptions::gap_factor`] times the stream's nominal
//!   period, the median of its first [`PERIOD_INTERVALS`] intervals) is counted with its length
//!   and location; the samples on both sides are kept;
//! - **another clock** (IMU times that do not overlap the events', as ROS time against sensor
//!   time, or ns against µs) is found by [`check_clock`], which needs both spans.
//!
//! # The CSV format
//! A header line naming the columns, then one sample per line (`#` lines are comments):
//!
//! ```text
//! t_us,gyro_x_rad_per_s,gyro_y_rad_per_s,gyro_z_rad_per_s,accel_x_m_per_s2,accel_y_m_per_s2,accel_z_m_per_s2
//! 5000,0.0012,-0.0035,0.00021,-0.031,0.042,9.79
//! ```
//!
//! Times are integer µs on the camera's clock (plus the IMU's time offset, when it has one);
//! angular rates in rad/s and specific forces in m/s², along the IMU's own axes. The columns may
//! come in any order, and the short names `t`, `gx`…`gz`, `ax`…`az` are accepted too. EuRoC /
//! TUM-VI `data.csv` files (`#timestamp [ns],w_RS_S_x [rad s^-1],…,a_RS_S_z [m s^-2]`) are read as
//! well, their nanoseconds floored to µs.

use std::fs::File;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};

use fsft_core::ImuSample;

use crate::error::{Error, ErrorKind, Location, Result};
use crate::format::{AEDAT4_MAGIC, Format, MCAP_MAGIC};

/// Standard gravity, m/s² (converts the AEDAT4 accelerometer's g).
pub const STANDARD_GRAVITY_M_PER_SEC2: f64 = 9.806_65;
/// The columns the CSV writer emits, in order.
pub const CSV_COLUMNS: [&str; 7] = [
    "t_us",
    "gyro_x_rad_per_s",
    "gyro_y_rad_per_s",
    "gyro_z_rad_per_s",
    "accel_x_m_per_s2",
    "accel_y_m_per_s2",
    "accel_z_m_per_s2",
];
/// Samples decoded per [`ImuSource::read_chunk`] call of the CSV reader.
pub const SAMPLES_PER_CHUNK: usize = 4096;
/// Intervals whose median is a stream's nominal period (the gap reference).
pub const PERIOD_INTERVALS: usize = 16;
/// Default [`ImuReadOptions::gap_factor`].
pub const DEFAULT_GAP_FACTOR: f64 = 4.0;

/// What a reader does with a sample it cannot use (non-finite value, time not moving forward).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OnBadSample {
    /// Drop it and count it (default).
    #[default]
    Skip,
    /// Stop with an error at its location.
    Fail,
}

/// How to read an IMU stream.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuReadOptions {
    /// Non-finite values and times that do not move forward: skipped (default) or an error.
    pub on_bad_sample: OnBadSample,
    /// An interval longer than this many nominal periods is a gap. Default 4.
    pub gap_factor: f64,
    /// The MCAP `sensor_msgs/msg/Imu` topic, when a file has several.
    pub topic: Option<String>,
}

impl Default for ImuReadOptions {
    fn default() -> Self {
        Self {
            on_bad_sample: OnBadSample::Skip,
            gap_factor: DEFAULT_GAP_FACTOR,
            topic: None,
        }
    }
}

/// What is known of an IMU stream.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ImuStreamInfo {
    /// The file, when reading one.
    pub path: Option<PathBuf>,
    /// The container: `csv`, `aedat4` or `mcap`.
    pub format: Option<Format>,
    /// The stream inside it: the MCAP topic, the AEDAT4 stream id.
    pub stream: Option<String>,
    /// The frame the samples are expressed in, when the file names it (`header.frame_id`).
    pub frame_id: Option<String>,
    /// Facts of the file (column names, channel metadata such as the camera-from-IMU rotation).
    pub header: Vec<(String, String)>,
}

/// Samples dropped for one reason, and where the first was.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Skipped {
    /// How many.
    pub count: u64,
    /// The first one's location.
    pub first_at: Option<Location>,
}

/// Intervals longer than the gap threshold.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Gaps {
    /// How many.
    pub count: u64,
    /// The longest interval seen (gap or not), µs.
    pub longest_micros: i64,
    /// Where the longest gap ends.
    pub longest_at: Option<Location>,
    /// The threshold, µs (once the nominal period is known).
    pub threshold_micros: Option<i64>,
}

/// What the checks found so far.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ImuChecks {
    /// Samples handed out.
    pub accepted: u64,
    /// Samples with a NaN or infinite value.
    pub non_finite: Skipped,
    /// Samples whose time does not move forward.
    pub out_of_order: Skipped,
    /// Long intervals.
    pub gaps: Gaps,
    /// The median of the first [`PERIOD_INTERVALS`] intervals, µs.
    pub nominal_period_micros: Option<i64>,
}

/// Default MCAP topic of IMU samples.
pub const DEFAULT_IMU_TOPIC: &str = "/imu";
/// Default `header.frame_id` of IMU messages.
pub const DEFAULT_IMU_FRAME_ID: &str = "imu";
/// MCAP channel metadata key holding the camera-from-IMU rotation (rows, JSON), which ROS would
/// publish on `/tf_static`.
pub const CAMERA_FROM_IMU_METADATA_KEY: &str = "aeuav.camera_from_imu";

/// Where and how a writer stores IMU samples (MCAP `sensor_msgs/msg/Imu`).
#[derive(Clone, Debug, PartialEq)]
pub struct ImuChannel {
    /// The topic. Default [`DEFAULT_IMU_TOPIC`].
    pub topic: String,
    /// `header.frame_id`. Default [`DEFAULT_IMU_FRAME_ID`].
    pub frame_id: String,
    /// Variance of each gyro axis' white noise, (rad/s)²: the diagonal of
    /// `angular_velocity_covariance`. Default 0 (not stated).
    pub gyro_variance: [f64; 3],
    /// Variance of each accelerometer axis' white noise, (m/s²)²: the diagonal of
    /// `linear_acceleration_covariance`. Default 0.
    pub accel_variance: [f64; 3],
    /// Channel metadata (e.g. [`CAMERA_FROM_IMU_METADATA_KEY`]).
    pub metadata: Vec<(String, String)>,
}

impl Default for ImuChannel {
    fn default() -> Self {
        Self {
            topic: DEFAULT_IMU_TOPIC.to_owned(),
            frame_id: DEFAULT_IMU_FRAME_ID.to_owned(),
            gyro_variance: [0.0; 3],
            accel_variance: [0.0; 3],
            metadata: Vec::new(),
        }
    }
}

/// A stream of IMU samples read in chunks, in file order, checked (see the module docs).
pub trait ImuSource: Send {
    /// What is known of the stream.
    fn info(&self) -> &ImuStreamInfo;

    /// Decodes the next chunk, appending the samples that pass the checks to `samples`. Returns
    /// `Ok(false)` once the input is exhausted (and nothing was appended).
    ///
    /// # Errors
    /// A malformed file (with its location and the number of samples before it); with
    /// [`OnBadSample::Fail`], the first bad sample.
    fn read_chunk(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool>;

    /// What the checks counted so far.
    fn checks(&self) -> &ImuChecks;
}

/// The checks of the module docs, fed one sample at a time by every reader.
#[derive(Debug)]
pub(crate) struct ImuChecker {
    on_bad_sample: OnBadSample,
    gap_factor: f64,
    checks: ImuChecks,
    last_micros: Option<i64>,
    /// The first intervals and where they end, until the nominal period is known.
    early: Vec<(i64, Location)>,
}

impl ImuChecker {
    pub(crate) fn new(options: &ImuReadOptions) -> Self {
        Self {
            on_bad_sample: options.on_bad_sample,
            gap_factor: if options.gap_factor.is_finite() && options.gap_factor > 1.0 {
                options.gap_factor
            } else {
                DEFAULT_GAP_FACTOR
            },
            checks: ImuChecks::default(),
            last_micros: None,
            early: Vec::with_capacity(PERIOD_INTERVALS),
        }
    }

    pub(crate) fn checks(&self) -> &ImuChecks {
        &self.checks
    }

    /// Checks `sample` (found at `at()`), appending it to `out` when it passes.
    ///
    /// # Errors
    /// A bad sample under [`OnBadSample::Fail`].
    pub(crate) fn push(
        &mut self,
        sample: ImuSample,
        at: impl FnOnce() -> Location,
        out: &mut Vec<ImuSample>,
    ) -> Result<()> {
        let t = sample.timestamp_micros;
        let fault = if !sample.is_finite() {
            Some((
                &mut self.checks.non_finite,
                format!("IMU sample at t = {t} µs has a non-finite value: {sample:?}"),
            ))
        } else if let Some(last) = self.last_micros.filter(|&last| t <= last) {
            Some((
                &mut self.checks.out_of_order,
                format!("IMU sample time {t} µs does not follow the previous sample's {last} µs"),
            ))
        } else {
            None
        };
        if let Some((skipped, detail)) = fault {
            let at = at();
            if self.on_bad_sample == OnBadSample::Fail {
                return Err(Error::new(
                    ErrorKind::BadValue { detail },
                    at,
                    self.checks.accepted,
                ));
            }
            skipped.count += 1;
            skipped.first_at.get_or_insert(at);
            return Ok(());
        }
        if let Some(last) = self.last_micros {
            self.interval(t - last, at);
        }
        self.last_micros = Some(t);
        self.checks.accepted += 1;
        out.push(sample);
        Ok(())
    }

    fn interval(&mut self, dt: i64, at: impl FnOnce() -> Location) {
        let gaps = &mut self.checks.gaps;
        let longest = dt > gaps.longest_micros;
        gaps.longest_micros = gaps.longest_micros.max(dt);
        if let Some(threshold) = gaps.threshold_micros {
            if dt > threshold {
                gaps.count += 1;
                if longest {
                    gaps.longest_at = Some(at());
                }
            }
        } else {
            self.early.push((dt, at()));
            if self.early.len() == PERIOD_INTERVALS {
                self.settle_period();
            }
        }
    }

    /// Fixes the nominal period from the intervals seen so far and judges them.
    fn settle_period(&mut self) {
        if self.early.is_empty() || self.checks.gaps.threshold_micros.is_some() {
            return;
        }
        let mut dts: Vec<i64> = self.early.iter().map(|(dt, _)| *dt).collect();
        dts.sort_unstable();
        let period = dts[dts.len() / 2];
        self.checks.nominal_period_micros = Some(period);
        let threshold = (period as f64 * self.gap_factor).ceil() as i64;
        let gaps = &mut self.checks.gaps;
        gaps.threshold_micros = Some(threshold);
        let mut longest_gap = 0;
        for (dt, at) in self.early.drain(..) {
            if dt > threshold {
                gaps.count += 1;
                if dt > longest_gap {
                    longest_gap = dt;
                    gaps.longest_at = Some(at);
                }
            }
        }
    }

    /// At the end of the stream: a short stream's period comes from the intervals it had.
    pub(crate) fn finish(&mut self) {
        self.settle_period();
    }
}

/// Counts, span and rate of an IMU stream, gathered chunk by chunk (for `info`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImuStats {
    /// Samples seen.
    pub samples: u64,
    /// First sample time, µs.
    pub first_micros: Option<i64>,
    /// Last sample time, µs.
    pub last_micros: Option<i64>,
}

impl ImuStats {
    /// Adds a chunk (in time order, as readers hand them out).
    pub fn add(&mut self, samples: &[ImuSample]) {
        if let (Some(first), Some(last)) = (samples.first(), samples.last()) {
            self.first_micros.get_or_insert(first.timestamp_micros);
            self.last_micros = Some(last.timestamp_micros);
            self.samples += samples.len() as u64;
        }
    }

    /// Last minus first sample time, µs.
    #[must_use]
    pub fn span_micros(&self) -> i64 {
        match (self.first_micros, self.last_micros) {
            (Some(a), Some(b)) => b - a,
            _ => 0,
        }
    }

    /// Mean sample rate, Hz: intervals over the span (0 for fewer than two samples).
    #[must_use]
    pub fn rate_hz(&self) -> f64 {
        let span = self.span_micros();
        if self.samples < 2 || span <= 0 {
            return 0.0;
        }
        (self.samples - 1) as f64 / (span as f64 * 1e-6)
    }
}

/// Checks that IMU samples spanning `imu_micros` (first, last) and events spanning
/// `events_micros` are on one clock: their spans must overlap.
///
/// # Errors
/// [`ErrorKind::ImuClockMismatch`] with both spans when they do not (ROS time against sensor
/// time, Unix time against time since power-up, ns against µs).
pub fn check_clock(imu_micros: (i64, i64), events_micros: (i64, i64)) -> Result<()> {
    let overlaps = imu_micros.0 <= events_micros.1 && events_micros.0 <= imu_micros.1;
    if overlaps {
        return Ok(());
    }
    Err(Error::bare(ErrorKind::ImuClockMismatch {
        imu_first_micros: imu_micros.0,
        imu_last_micros: imu_micros.1,
        events_first_micros: events_micros.0,
        events_last_micros: events_micros.1,
    }))
}

/// The IMU sidecar of an event file: `x.raw` → `x.imu.csv`.
#[must_use]
pub fn sidecar_path(events: &Path) -> PathBuf {
    let stem = events.with_extension("");
    PathBuf::from(format!("{}.imu.csv", stem.display()))
}

/// Opens the IMU stream stored in `path` itself: an IMU CSV, the `IMUS` stream of an AEDAT4
/// file, the `sensor_msgs/msg/Imu` topic of an MCAP file or of a ROS 2 bag folder's `.mcap`
/// files ([`crate::rosbag::Ros2BagImuSource`]). `Ok(None)` when the file holds none (an event
/// format without IMU, an AEDAT4 file without an `IMUS` stream, an MCAP file or bag without an
/// Imu topic).
///
/// # Errors
/// An unreadable file, a malformed header, several Imu topics and none chosen; each names the
/// file (in a bag, the `.mcap` file at fault).
pub fn open_imu(path: &Path, options: &ImuReadOptions) -> Result<Option<Box<dyn ImuSource>>> {
    if crate::rosbag::is_ros2_bag(path) {
        let bag = crate::rosbag::Ros2BagImuSource::open(path, options)?;
        return Ok(bag.map(|b| Box::new(b) as Box<dyn ImuSource>));
    }
    let named = |e: Error| e.in_file(path);
    let file = File::open(path).map_err(|e| named(e.into()))?;
    let mut reader = BufReader::with_capacity(crate::READ_BUFFER_BYTES, file);
    let head = reader.fill_buf().map_err(|e| named(e.into()))?;
    let source: Option<Box<dyn ImuSource>> = if head.starts_with(MCAP_MAGIC) {
        let (summary, bytes) = crate::mcap::summary_of(path).map_err(named)?;
        crate::mcap::McapImuReader::new(reader, options, summary.as_ref(), bytes)
            .map_err(named)?
            .map(|r| Box::new(r) as Box<dyn ImuSource>)
    } else {
        open_imu_reader(reader, options).map_err(named)?
    };
    Ok(source.map(|inner| {
        let mut info = inner.info().clone();
        info.path = Some(path.to_path_buf());
        Box::new(NamedImuSource { inner, info }) as Box<dyn ImuSource>
    }))
}

/// Opens the IMU stream of any buffered byte source, recognised by its content as
/// [`open_imu`] does (MCAP without its summary: the first Imu topic met is read).
///
/// # Errors
/// As [`open_imu`], without the file name.
pub fn open_imu_reader<R: BufRead + Send + 'static>(
    mut reader: R,
    options: &ImuReadOptions,
) -> Result<Option<Box<dyn ImuSource>>> {
    let head = reader.fill_buf()?;
    Ok(if head.starts_with(MCAP_MAGIC) {
        crate::mcap::McapImuReader::new(reader, options, None, None)?
            .map(|r| Box::new(r) as Box<dyn ImuSource>)
    } else if head.starts_with(AEDAT4_MAGIC) {
        crate::aedat4::Aedat4ImuReader::new(reader, options)?
            .map(|r| Box::new(r) as Box<dyn ImuSource>)
    } else if is_imu_csv_header(head) {
        Some(Box::new(CsvImuReader::new(reader, options)?))
    } else {
        None
    })
}

/// The IMU stream that goes with an event file: the file's own (see [`open_imu`]), else its
/// sidecar `x.imu.csv` when there is one. For a ROS 2 bag folder the file's own stream is its
/// Imu topic read across its `.mcap` files in the metadata's order, as its events are, and
/// checked as one stream: a sample in a later file that does not follow the last one kept is
/// skipped and counted (or is an error under [`OnBadSample::Fail`]), as within a file.
///
/// # Errors
/// As [`open_imu`].
pub fn find_imu(events: &Path, options: &ImuReadOptions) -> Result<Option<Box<dyn ImuSource>>> {
    if let Some(source) = open_imu(events, options)? {
        return Ok(Some(source));
    }
    let sidecar = sidecar_path(events);
    if sidecar.is_file() {
        return open_imu(&sidecar, options);
    }
    Ok(None)
}

/// A source read from a named file: its errors name the file.
struct NamedImuSource {
    inner: Box<dyn ImuSource>,
    info: ImuStreamInfo,
}

impl ImuSource for NamedImuSource {
    fn info(&self) -> &ImuStreamInfo {
        &self.info
    }

    fn read_chunk(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool> {
        let path = self.info.path.as_deref();
        self.inner.read_chunk(samples).map_err(|e| match path {
            Some(p) => e.in_file(p),
            None => e,
        })
    }

    fn checks(&self) -> &ImuChecks {
        self.inner.checks()
    }
}

/// The column roles of an IMU CSV: time, then gyro x, y, z, then accel x, y, z.
const ROLE_NAMES: [&[&str]; 7] = [
    &[
        "t_us",
        "t",
        "timestamp_us",
        "#timestamp [ns]",
        "timestamp [ns]",
    ],
    &["gyro_x_rad_per_s", "gx", "w_rs_s_x [rad s^-1]"],
    &["gyro_y_rad_per_s", "gy", "w_rs_s_y [rad s^-1]"],
    &["gyro_z_rad_per_s", "gz", "w_rs_s_z [rad s^-1]"],
    &["accel_x_m_per_s2", "ax", "a_rs_s_x [m s^-2]"],
    &["accel_y_m_per_s2", "ay", "a_rs_s_y [m s^-2]"],
    &["accel_z_m_per_s2", "az", "a_rs_s_z [m s^-2]"],
];

/// The header's columns for each role, and whether times are ns; `None` when a role is missing.
fn imu_columns(header: &str) -> Option<([usize; 7], bool)> {
    let names: Vec<String> = header
        .split(',')
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let mut columns = [0; 7];
    for (slot, candidates) in columns.iter_mut().zip(ROLE_NAMES) {
        *slot = names
            .iter()
            .position(|n| candidates.contains(&n.as_str()))?;
    }
    Some((columns, names[columns[0]].contains("[ns]")))
}

/// Whether `head` starts with an IMU CSV header line.
#[must_use]
pub fn is_imu_csv_header(head: &[u8]) -> bool {
    let line_end = head.iter().position(|&b| b == b'\n').unwrap_or(head.len());
    std::str::from_utf8(&head[..line_end]).is_ok_and(|line| imu_columns(line).is_some())
}

/// A streaming reader of IMU CSV (see the module docs). Its lines are held to the event CSV's
/// [`crate::csv::MAX_LINE_BYTES`]: a longer one, or a file without line breaks, is refused at
/// its line and byte.
pub struct CsvImuReader<R> {
    source: R,
    columns: [usize; 7],
    nanoseconds: bool,
    line: String,
    line_number: u64,
    /// Bytes read, for the offset of a line over the limit.
    bytes: u64,
    checker: ImuChecker,
    info: ImuStreamInfo,
    finished: bool,
}

impl<R: BufRead + Send> CsvImuReader<R> {
    /// Reads the header line (leading blank lines are skipped; a `#` line is a comment unless it
    /// is EuRoC's header).
    ///
    /// # Errors
    /// [`ErrorKind::BadHeader`] naming the missing column, I/O faults.
    pub fn new(mut source: R, options: &ImuReadOptions) -> Result<Self> {
        let mut line = String::new();
        let (mut line_number, mut bytes) = (0, 0);
        let (columns, nanoseconds) = loop {
            let n = crate::csv::read_line(&mut source, &mut line, line_number + 1, bytes)?;
            line_number += 1;
            bytes += n as u64;
            let text = line.trim();
            if n == 0 || !(text.is_empty() || text.starts_with('#')) || imu_columns(text).is_some()
            {
                break imu_columns(text).ok_or_else(|| {
                    let detail = format!(
                        "no IMU header line naming the columns {} (got {text:?})",
                        CSV_COLUMNS.join(",")
                    );
                    Error::new(
                        ErrorKind::BadHeader { detail },
                        Location::Line(line_number),
                        0,
                    )
                })?;
            }
        };
        let info = ImuStreamInfo {
            format: Some(Format::Csv),
            header: vec![("columns".into(), line.trim().to_owned())],
            ..ImuStreamInfo::default()
        };
        Ok(Self {
            source,
            columns,
            nanoseconds,
            line,
            line_number,
            bytes,
            checker: ImuChecker::new(options),
            info,
            finished: false,
        })
    }

    fn parse_line(&self) -> std::result::Result<ImuSample, String> {
        let mut fields = [""; 7];
        let mut seen = 0;
        for (i, field) in self.line.trim().split(',').map(str::trim).enumerate() {
            for (slot, &column) in self.columns.iter().enumerate() {
                if column == i {
                    fields[slot] = field;
                    seen += 1;
                }
            }
        }
        if seen < 7 {
            return Err(format!(
                "expected at least {} columns",
                self.columns.iter().max().unwrap_or(&0) + 1
            ));
        }
        let t: i64 = fields[0]
            .parse()
            .map_err(|_| format!("time {:?} is not an integer", fields[0]))?;
        let t = if self.nanoseconds {
            t.div_euclid(1000)
        } else {
            t
        };
        let mut values = [0f32; 6];
        for (k, v) in values.iter_mut().enumerate() {
            *v = fields[k + 1].parse().map_err(|_| {
                format!("{} {:?} is not a number", CSV_COLUMNS[k + 1], fields[k + 1])
            })?;
        }
        Ok(ImuSample {
            timestamp_micros: t,
            gyro_rad_per_sec: [values[0], values[1], values[2]],
            accel_m_per_sec2: [values[3], values[4], values[5]],
        })
    }
}

impl<R: BufRead + Send> ImuSource for CsvImuReader<R> {
    fn info(&self) -> &ImuStreamInfo {
        &self.info
    }

    fn read_chunk(&mut self, samples: &mut Vec<ImuSample>) -> Result<bool> {
        if self.finished {
            return Ok(false);
        }
        let before = samples.len();
        for _ in 0..SAMPLES_PER_CHUNK {
            let (number, at) = (self.line_number + 1, self.bytes);
            let n = crate::csv::read_line(&mut self.source, &mut self.line, number, at).map_err(
                |mut err| {
                    err.events_before = self.checker.checks().accepted;
                    err
                },
            )?;
            self.bytes += n as u64;
            if n == 0 {
                self.finished = true;
                self.checker.finish();
                break;
            }
            self.line_number += 1;
            let text = self.line.trim();
            if text.is_empty() || text.starts_with('#') {
                continue;
            }
            let line = self.line_number;
            match self.parse_line() {
                Ok(sample) => {
                    if let Err(e) = self.checker.push(sample, || Location::Line(line), samples) {
                        self.finished = true;
                        return Err(e);
                    }
                }
                Err(detail) => {
                    self.finished = true;
                    return Err(Error::new(
                        ErrorKind::BadValue { detail },
                        Location::Line(line),
                        self.checker.checks().accepted,
                    ));
                }
            }
        }
        Ok(samples.len() > before || !self.finished)
    }

    fn checks(&self) -> &ImuChecks {
        self.checker.checks()
    }
}

/// Writes IMU samples as CSV ([`CSV_COLUMNS`]; values in the shortest form that reads back to
/// the same `f32`).
pub struct ImuCsvWriter<W: Write> {
    sink: W,
}

impl<W: Write> ImuCsvWriter<W> {
    /// Writes the header line.
    ///
    /// # Errors
    /// I/O faults.
    pub fn new(mut sink: W) -> Result<Self> {
        writeln!(sink, "{}", CSV_COLUMNS.join(","))?;
        Ok(Self { sink })
    }

    /// Appends one sample.
    ///
    /// # Errors
    /// I/O faults.
    pub fn write(&mut self, s: &ImuSample) -> Result<()> {
        let [gx, gy, gz] = s.gyro_rad_per_sec;
        let [ax, ay, az] = s.accel_m_per_sec2;
        writeln!(
            self.sink,
            "{},{gx},{gy},{gz},{ax},{ay},{az}",
            s.timestamp_micros
        )?;
        Ok(())
    }

    /// Flushes and returns the sink.
    ///
    /// # Errors
    /// I/O faults.
    pub fn finish(mut self) -> Result<W> {
        self.sink.flush()?;
        Ok(self.sink)
    }
}

/// Reads every sample of `source` (tests and small files; memory grows with the stream).
///
/// # Errors
/// The source's first error.
pub fn read_all(source: &mut dyn ImuSource) -> Result<Vec<ImuSample>> {
    let mut out = Vec::new();
    while source.read_chunk(&mut out)? {}
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(t: i64, gz: f32) -> ImuSample {
        ImuSample {
            timestamp_micros: t,
            gyro_rad_per_sec: [0.001, -0.002, gz],
            accel_m_per_sec2: [0.1, -9.8, 0.25],
        }
    }

    fn write(samples: &[ImuSample]) -> Vec<u8> {
        let mut w = ImuCsvWriter::new(Vec::new()).unwrap();
        for s in samples {
            w.write(s).unwrap();
        }
        w.finish().unwrap()
    }

    fn reader(bytes: Vec<u8>, options: &ImuReadOptions) -> CsvImuReader<std::io::Cursor<Vec<u8>>> {
        CsvImuReader::new(std::io::Cursor::new(bytes), options).unwrap()
    }

    #[test]
    fn csv_round_trips_bit_for_bit() {
        let samples: Vec<ImuSample> = (0..10_000)
            .map(|k| sample(k * 5000, (k as f32 * 0.37).sin() * 1e-3 + 1e-9))
            .collect();
        let bytes = write(&samples);
        assert!(is_imu_csv_header(&bytes));
        let mut r = reader(bytes, &ImuReadOptions::default());
        assert_eq!(read_all(&mut r).unwrap(), samples);
        let checks = r.checks();
        assert_eq!(checks.accepted, 10_000);
        assert_eq!(checks.nominal_period_micros, Some(5000));
        assert_eq!(checks.gaps.count, 0);
    }

    #[test]
    fn nan_and_backward_times_are_skipped_and_located() {
        let text = format!(
            "{}\n0,0,0,0,0,0,9.8\n5000,NaN,0,0,0,0,9.8\n10000,0,0,0,0,0,9.8\n10000,0,0,0,0,0,9.8\n\
             7000,0,0,0,0,0,9.8\n15000,0,0,inf,0,0,9.8\n20000,0,0,0,0,0,9.8\n",
            CSV_COLUMNS.join(",")
        );
        let mut r = reader(text.clone().into_bytes(), &ImuReadOptions::default());
        let kept = read_all(&mut r).unwrap();
        let times: Vec<i64> = kept.iter().map(|s| s.timestamp_micros).collect();
        assert_eq!(times, [0, 10_000, 20_000]);
        let checks = r.checks();
        assert_eq!(checks.non_finite.count, 2);
        assert_eq!(checks.non_finite.first_at, Some(Location::Line(3)));
        assert_eq!(checks.out_of_order.count, 2);
        assert_eq!(checks.out_of_order.first_at, Some(Location::Line(5)));

        let strict = ImuReadOptions {
            on_bad_sample: OnBadSample::Fail,
            ..ImuReadOptions::default()
        };
        let err = read_all(&mut reader(text.into_bytes(), &strict)).unwrap_err();
        assert_eq!(err.location, Location::Line(3));
        assert_eq!(err.events_before, 1);
        assert!(err.to_string().contains("non-finite"), "{err}");
    }

    #[test]
    fn gaps_are_counted_against_the_nominal_period() {
        let mut samples: Vec<ImuSample> = (0..40).map(|k| sample(k * 5000, 0.0)).collect();
        // A gap of 50 ms after sample 29 (inside the first intervals would be judged too).
        for s in &mut samples[30..] {
            s.timestamp_micros += 45_000;
        }
        samples[3].timestamp_micros += 2000; // jitter, not a gap
        let mut r = reader(write(&samples), &ImuReadOptions::default());
        assert_eq!(read_all(&mut r).unwrap().len(), 40);
        let gaps = &r.checks().gaps;
        assert_eq!(gaps.count, 1);
        assert_eq!(gaps.longest_micros, 50_000);
        assert_eq!(gaps.threshold_micros, Some(20_000));
        // Line 1 is the header: sample 30 is on line 32.
        assert_eq!(gaps.longest_at, Some(Location::Line(32)));
    }

    #[test]
    fn malformed_lines_and_headers_are_errors_at_their_line() {
        let text = format!(
            "{}\n0,0,0,0,0,0,9.8\n5000,0,0,x,0,0,9.8\n",
            CSV_COLUMNS.join(",")
        );
        let err = read_all(&mut reader(text.into_bytes(), &ImuReadOptions::default())).unwrap_err();
        assert_eq!(err.location, Location::Line(3));
        assert!(err.to_string().contains("gyro_z_rad_per_s"), "{err}");
        let short = format!("{}\n0,0,0\n", CSV_COLUMNS.join(","));
        let err =
            read_all(&mut reader(short.into_bytes(), &ImuReadOptions::default())).unwrap_err();
        assert_eq!(err.location, Location::Line(2));
        let long = format!(
            "t_us,gx,gy,gz,ax,ay,az\n0,{}\n",
            "0".repeat(crate::csv::MAX_LINE_BYTES)
        );
        let mut reader =
            CsvImuReader::new(std::io::Cursor::new(long), &ImuReadOptions::default()).unwrap();
        let err = reader.read_chunk(&mut Vec::new()).unwrap_err().to_string();
        assert!(
            err.contains("MAX_LINE_BYTES") && err.contains("line 2"),
            "{err}"
        );
        let Err(err) = CsvImuReader::new(&b"t_us,gx,gy,gz,ax,ay\n"[..], &ImuReadOptions::default())
        else {
            panic!("a header without az opened");
        };
        assert!(matches!(err.kind, ErrorKind::BadHeader { .. }), "{err}");
    }

    #[test]
    fn euroc_headers_are_read_in_nanoseconds() {
        let text = "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],\
                    a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n\
                    1403636579758555392,-0.099134701513277898,0.14032447186034408,0.02653587583878908,\
                    8.1476917083333333,-0.37592158333333331,-2.4026292499999999\n";
        assert!(is_imu_csv_header(text.as_bytes()));
        let got = read_all(&mut reader(text.into(), &ImuReadOptions::default())).unwrap();
        assert_eq!(got[0].timestamp_micros, 1_403_636_579_758_555);
        assert!((got[0].accel_m_per_sec2[0] - 8.147_692).abs() < 1e-5);
    }

    #[test]
    fn clocks_that_do_not_overlap_are_refused() {
        assert!(check_clock((0, 8_000_000), (10, 7_999_000)).is_ok());
        let ros = 1_700_000_000_000_000;
        let err = check_clock((ros, ros + 8_000_000), (0, 8_000_000)).unwrap_err();
        assert!(
            matches!(err.kind, ErrorKind::ImuClockMismatch { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("clock"), "{err}");
    }

    #[test]
    fn stats_give_rate_and_span() {
        let mut stats = ImuStats::default();
        let samples: Vec<ImuSample> = (0..201).map(|k| sample(k * 5000, 0.0)).collect();
        stats.add(&samples[..100]);
        stats.add(&samples[100..]);
        assert_eq!(stats.samples, 201);
        assert_eq!(stats.span_micros(), 1_000_000);
        assert!((stats.rate_hz() - 200.0).abs() < 1e-9);
    }
}
