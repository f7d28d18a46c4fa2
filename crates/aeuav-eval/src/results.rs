//! Track results, one owner per format: the track CSV (`t_us,cx,cy,w,h,confidence,status,
//! latency_us`, what `aeuav-cli track` and `bench` write and `eval`, `render` and pyfsft read),
//! its JSON twin (the estimates as serde writes them), the frame-indexed `x,y,w,h` text layout
//! of pytracking and got10k, and the `<sequence>.speed.json` record `bench` writes beside each
//! track.
//!
//! The CSV dialect is the `csv` crate's, the same for results and truth tables: fields split at
//! commas (quoting as RFC 4180), surrounding spaces trimmed, `#` lines are comments, blank lines
//! are skipped, a UTF-8 byte-order mark and CRLF line ends are accepted; columns are found by
//! header name (any case), so extra columns are ignored. The frame-indexed layout is not one-delimiter
//! CSV (trackers write it with commas, semicolons, tabs or spaces, some mixed), so it is read by
//! [`aeuav_annotate::text_table`]: the same csv crate and rules, with the delimiter sniffed from
//! the first data line and the other separators still splitting within a field.

use std::io::Write;
use std::path::Path;

use aeuav_annotate::text_table::{Separators, TableError, TextTable};
use fsft_core::{BoundingBox, Estimate, TrackStatus};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{EvalError, Result};
use crate::metrics::Rect;
use crate::sequence::{Prediction, Predictions};

/// The columns of the track CSV, in order.
pub const TRACK_CSV_COLUMNS: [&str; 8] = [
    "t_us",
    "cx",
    "cy",
    "w",
    "h",
    "confidence",
    "status",
    "latency_us",
];

/// `value` written with `N` decimals.
struct Fixed<T, const N: usize>(T);

impl<T: std::fmt::Display, const N: usize> Serialize for Fixed<T, N> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.collect_str(&format_args!("{:.*}", N, self.0))
    }
}

/// One row of the track CSV as written: the box to the thousandth of a pixel, the confidence to
/// four decimals, the latency to a tenth of a µs.
#[derive(Serialize)]
struct TrackCsvRow {
    t_us: i64,
    cx: Fixed<f32, 3>,
    cy: Fixed<f32, 3>,
    w: Fixed<f32, 3>,
    h: Fixed<f32, 3>,
    confidence: Fixed<f32, 4>,
    status: &'static str,
    latency_us: Fixed<f64, 1>,
}

/// Writes the track CSV: the header, then one row per estimate with its tracker time
/// (`latencies_ns[i]`, ns; rows stop at the shorter of the two).
///
/// # Errors
/// When `out` fails.
pub fn write_track_csv(
    out: impl Write,
    estimates: &[Estimate],
    latencies_ns: &[u64],
) -> std::io::Result<()> {
    let mut writer = TrackCsvWriter::new(out)?;
    for (e, &ns) in estimates.iter().zip(latencies_ns) {
        writer.row(e, ns)?;
    }
    writer.flush()
}

/// The track CSV written row by row, as a run goes ([`write_track_csv`] in one call): the
/// header on creation, then one [`row`](Self::row) per estimate.
pub struct TrackCsvWriter<W: Write> {
    writer: csv::Writer<W>,
    rows: u64,
}

impl<W: Write> TrackCsvWriter<W> {
    /// Writes the header to `out`.
    ///
    /// # Errors
    /// I/O faults of `out`.
    pub fn new(out: W) -> std::io::Result<Self> {
        let mut writer = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(out);
        writer.write_record(TRACK_CSV_COLUMNS)?;
        Ok(Self { writer, rows: 0 })
    }

    /// Appends the row of `estimate`, which took the tracker `latency_ns`.
    ///
    /// # Errors
    /// I/O faults of the output.
    pub fn row(&mut self, estimate: &Estimate, latency_ns: u64) -> std::io::Result<()> {
        let b = estimate.bbox;
        self.writer.serialize(TrackCsvRow {
            t_us: estimate.timestamp_micros,
            cx: Fixed(b.cx),
            cy: Fixed(b.cy),
            w: Fixed(b.w),
            h: Fixed(b.h),
            confidence: Fixed(estimate.confidence),
            status: estimate.status.name(),
            latency_us: Fixed(latency_ns as f64 * 1e-3),
        })?;
        self.rows += 1;
        Ok(())
    }

    /// Rows written so far.
    #[must_use]
    pub const fn rows(&self) -> u64 {
        self.rows
    }

    /// Flushes the rows written so far to the output.
    ///
    /// # Errors
    /// I/O faults of the output.
    pub fn flush(&mut self) -> std::io::Result<()> {
        self.writer.flush()
    }

    /// Flushes and returns the output.
    ///
    /// # Errors
    /// I/O faults of the output.
    pub fn into_inner(self) -> std::io::Result<W> {
        self.writer
            .into_inner()
            .map_err(csv::IntoInnerError::into_error)
    }
}

/// Writes a track to `path` (atomically): `.json`, the estimates; anything else, the track CSV
/// ([`write_track_csv`]).
///
/// # Errors
/// [`EvalError::Io`] naming `path`.
pub fn write_track(path: &Path, estimates: &[Estimate], latencies_ns: &[u64]) -> Result<()> {
    let io = |source| EvalError::Io {
        action: "writing",
        path: path.to_path_buf(),
        source,
    };
    aeuav_io::output::write_with(path, |out| {
        if path.extension().is_some_and(|e| e == "json") {
            serde_json::to_writer_pretty(&mut *out, estimates).map_err(std::io::Error::from)
        } else {
            write_track_csv(out, estimates, latencies_ns)
        }
    })
    .map_err(io)
}

/// One timestamped row as read, with its 1-based line. `N` is the box's number type: `f32` for
/// estimates (parsed as the tracker's own numbers), `f64` for scoring.
#[derive(Deserialize)]
struct TimedRow<N> {
    t_us: f64,
    cx: Option<N>,
    cy: Option<N>,
    x: Option<N>,
    y: Option<N>,
    w: N,
    h: N,
    confidence: Option<f32>,
    status: Option<String>,
    latency_us: Option<f64>,
}

/// Whether a timestamped file gives box centres or top-left corners.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Corner {
    Centre,
    TopLeft,
}

fn csv_reader(path: &Path) -> Result<csv::Reader<std::fs::File>> {
    let file = std::fs::File::open(path).map_err(|source| EvalError::Io {
        action: "reading",
        path: path.to_path_buf(),
        source,
    })?;
    Ok(csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(file))
}

fn csv_error(path: &Path, e: &csv::Error) -> EvalError {
    match e.kind() {
        csv::ErrorKind::Io(_) => EvalError::Io {
            action: "reading",
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        },
        _ => EvalError::Parse {
            path: path.to_path_buf(),
            line: e.position().map_or(0, |p| p.line() as usize),
            message: match e.kind() {
                csv::ErrorKind::Deserialize { err, .. } => err.to_string(),
                _ => e.to_string(),
            },
        },
    }
}

/// The rows of a timestamped file, each with its 1-based line, and the box convention its header
/// names.
type TimedRows<N> = (Corner, Vec<(usize, TimedRow<N>)>);

/// The timestamped rows of `path`, or `None` when its first row is no header naming `t_us` (a
/// frame-indexed file).
fn read_timed<N: DeserializeOwned>(path: &Path) -> Result<Option<TimedRows<N>>> {
    let mut reader = csv_reader(path)?;
    let mut records = reader
        .records()
        .filter(|r| r.as_ref().map_or(true, |r| r.iter().any(|f| !f.is_empty())));
    let Some(header) = records
        .next()
        .transpose()
        .map_err(|e| csv_error(path, &e))?
    else {
        return Ok(None);
    };
    if !header.iter().any(|f| f.eq_ignore_ascii_case("t_us")) {
        return Ok(None);
    }
    let header_line = header.position().map_or(1, |p| p.line() as usize);
    let names: csv::StringRecord = header.iter().map(str::to_ascii_lowercase).collect();
    let has = |name: &str| names.iter().any(|n| n == name);
    let corner = match (has("cx") && has("cy"), has("x") && has("y")) {
        (true, _) => Corner::Centre,
        (false, true) => Corner::TopLeft,
        (false, false) => {
            return Err(EvalError::Parse {
                path: path.to_path_buf(),
                line: header_line,
                message: "header has t_us but neither cx,cy nor x,y".into(),
            });
        }
    };
    if !(has("w") && has("h")) {
        return Err(EvalError::Parse {
            path: path.to_path_buf(),
            line: header_line,
            message: "header has no w and h columns".into(),
        });
    }
    let mut rows = Vec::new();
    for record in records {
        let record = record.map_err(|e| csv_error(path, &e))?;
        let line = record.position().map_or(0, |p| p.line() as usize);
        let row: TimedRow<N> = record
            .deserialize(Some(&names))
            .map_err(|e| csv_error(path, &e))?;
        if !row.t_us.is_finite() {
            return Err(EvalError::Parse {
                path: path.to_path_buf(),
                line,
                message: format!("t_us = {} is not a time", row.t_us),
            });
        }
        rows.push((line, row));
    }
    Ok(Some((corner, rows)))
}

impl<N: Copy> TimedRow<N> {
    /// The first two box coordinates, as the header names them.
    fn position(&self, corner: Corner) -> Option<(N, N)> {
        match corner {
            Corner::Centre => self.cx.zip(self.cy),
            Corner::TopLeft => self.x.zip(self.y),
        }
    }
}

fn missing_position(path: &Path, line: usize) -> EvalError {
    EvalError::Parse {
        path: path.to_path_buf(),
        line,
        message: "the row has no box position".into(),
    }
}

/// Reads a track as estimates (velocity unknown): a CSV whose header names `t_us` and the box
/// (`cx, cy, w, h`, or `x, y, w, h` top-left corners); `confidence` (default NaN) and `status`
/// (default `tracking`) when present.
///
/// # Errors
/// [`EvalError::Parse`] naming the file and line: a field that is not a number, a status that
/// is not one of [`TrackStatus::ALL`]; [`EvalError::Unusable`] for a file without such a header.
pub fn read_track(path: &Path) -> Result<Vec<Estimate>> {
    let Some((corner, rows)) = read_timed::<f32>(path)? else {
        return Err(EvalError::Unusable {
            path: path.to_path_buf(),
            message: "a track needs a header naming t_us,cx,cy,w,h".into(),
        });
    };
    rows.into_iter()
        .map(|(line, row)| {
            let (a, b) = row
                .position(corner)
                .ok_or_else(|| missing_position(path, line))?;
            let (cx, cy) = match corner {
                Corner::Centre => (a, b),
                Corner::TopLeft => (a + 0.5 * row.w, b + 0.5 * row.h),
            };
            let status = match &row.status {
                Some(name) => name.parse().map_err(|_: fsft_core::UnknownStatus| {
                    EvalError::Parse {
                        path: path.to_path_buf(),
                        line,
                        message: format!(
                            "unknown status {name:?} at t_us {} (expected initializing, tracking, coasting or lost)",
                            row.t_us
                        ),
                    }
                })?,
                None => TrackStatus::Tracking,
            };
            Ok(Estimate {
                timestamp_micros: row.t_us.round() as i64,
                bbox: BoundingBox {
                    cx,
                    cy,
                    w: row.w,
                    h: row.h,
                },
                velocity_px_per_sec: fsft_core::Velocity::new(f32::NAN, f32::NAN),
                confidence: row.confidence.unwrap_or(f32::NAN),
                status,
            })
        })
        .collect()
}

/// Reads a tracker's results: a CSV whose header names `t_us` (our track output; `cx, cy, w,
/// h` or `x, y, w, h` columns; an optional `latency_us`) is timestamped; anything else is the
/// frame-indexed text layout, one top-left corner box `x,y,w,h` per line (commas, tabs or
/// spaces; `nan` allowed).
///
/// # Errors
/// [`EvalError::Io`] or [`EvalError::Parse`] naming the file and line.
pub fn read_predictions(path: &Path) -> Result<Predictions> {
    if let Some((corner, rows)) = read_timed::<f64>(path)? {
        return rows
            .into_iter()
            .map(|(line, row)| {
                let (a, b) = row
                    .position(corner)
                    .ok_or_else(|| missing_position(path, line))?;
                let rect = match corner {
                    Corner::Centre => Rect {
                        cx: a,
                        cy: b,
                        w: row.w,
                        h: row.h,
                    },
                    Corner::TopLeft => Rect::from_corner([a, b, row.w, row.h]),
                };
                Ok(Prediction {
                    t_micros: row.t_us.round() as i64,
                    rect,
                    latency_micros: row.latency_us,
                })
            })
            .collect::<Result<_>>()
            .map(Predictions::Timestamped);
    }
    read_frame_indexed(path).map(Predictions::FrameIndexed)
}

fn number(path: &Path, line: usize, fields: &[&str], index: usize, name: &str) -> Result<f64> {
    let text = fields.get(index).ok_or_else(|| EvalError::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("missing {name} (field {})", index + 1),
    })?;
    text.parse::<f64>().map_err(|_| EvalError::Parse {
        path: path.to_path_buf(),
        line,
        message: format!("{name} = {text:?} is not a number"),
    })
}

/// The frame-indexed layout: one top-left corner box `x,y,w,h` per line.
fn read_frame_indexed(path: &Path) -> Result<Vec<Rect>> {
    let io = |source| EvalError::Io {
        action: "reading",
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let table_error = |error| match error {
        TableError::Io(source) => io(source),
        TableError::Malformed { line, message } => EvalError::Parse {
            path: path.to_path_buf(),
            line,
            message,
        },
    };
    let mut table = TextTable::new(
        std::io::BufReader::new(file),
        Separators::CommaSemicolonOrWhitespace,
    )
    .map_err(table_error)?;
    let mut out = Vec::new();
    while let Some(row) = table.next_row().map_err(table_error)? {
        let f = row.fields;
        if f.len() < 4 {
            return Err(EvalError::Parse {
                path: path.to_path_buf(),
                line: row.line,
                message: format!("{} fields, a box is x,y,w,h", f.len()),
            });
        }
        let get = |k, name| number(path, row.line, &f, k, name);
        out.push(Rect::from_corner([
            get(0, "x")?,
            get(1, "y")?,
            get(2, "w")?,
            get(3, "h")?,
        ]));
    }
    Ok(out)
}

/// Writes frame-indexed results: one top-left corner box `x,y,w,h` per line (full precision).
///
/// # Errors
/// [`EvalError::Io`] naming `path`.
pub fn write_frame_indexed(path: &Path, rects: &[Rect]) -> Result<()> {
    let io = |source| EvalError::Io {
        action: "writing",
        path: path.to_path_buf(),
        source,
    };
    aeuav_io::output::write_with(path, |out| {
        for r in rects {
            let [x, y, w, h] = r.corner();
            writeln!(out, "{x},{y},{w},{h}")?;
        }
        Ok(())
    })
    .map_err(io)
}

/// `<sequence>.speed.json`: how fast one configuration ran over one sequence (fields in the
/// order written).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedRecord {
    /// Packets per second from file bytes to boxes (decoding and packetizing included).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub actual_fps: Option<f64>,
    /// Packets tracked.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub packets: Option<u64>,
    /// Packets per second of tracker time only.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub test_fps: Option<f64>,
}

impl SpeedRecord {
    /// The file name of `sequence`'s record.
    #[must_use]
    pub fn file_name(sequence: &str) -> String {
        format!("{sequence}.speed.json")
    }

    /// Writes the record (compact JSON, atomically).
    ///
    /// # Errors
    /// [`EvalError::Io`] naming `path`.
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string(self).map_err(|e| EvalError::Io {
            action: "writing",
            path: path.to_path_buf(),
            source: e.into(),
        })?;
        aeuav_io::output::write_atomically(path, text).map_err(|source| EvalError::Io {
            action: "writing",
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads the record at `path`; `None` when there is none or it is not such a record (speed
    /// is optional: a result without it is scored all the same).
    #[must_use]
    pub fn read(path: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(path).ok()?;
        serde_json::from_str(&text).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(t: i64, status: TrackStatus) -> Estimate {
        Estimate {
            timestamp_micros: t,
            bbox: BoundingBox {
                cx: 10.25,
                cy: 20.5,
                w: 8.0,
                h: 6.125,
            },
            velocity_px_per_sec: fsft_core::Velocity::new(0.0, 0.0),
            confidence: 0.75,
            status,
        }
    }

    fn file(text: &[u8]) -> tempfile::NamedTempFile {
        let mut f = tempfile::NamedTempFile::new().unwrap();
        f.write_all(text).unwrap();
        f
    }

    #[test]
    fn track_csv_rows_are_fixed_decimals() {
        let mut out = Vec::new();
        let estimates = [
            estimate(1000, TrackStatus::Initializing),
            estimate(2000, TrackStatus::Coasting),
        ];
        write_track_csv(&mut out, &estimates, &[1500, 25_000]).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "t_us,cx,cy,w,h,confidence,status,latency_us\n\
             1000,10.250,20.500,8.000,6.125,0.7500,initializing,1.5\n\
             2000,10.250,20.500,8.000,6.125,0.7500,coasting,25.0\n"
        );
    }

    #[test]
    fn an_empty_track_is_its_header() {
        let mut out = Vec::new();
        write_track_csv(&mut out, &[], &[]).unwrap();
        assert_eq!(out, b"t_us,cx,cy,w,h,confidence,status,latency_us\n");
    }

    #[test]
    fn a_written_track_reads_back() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.csv");
        let estimates = [
            estimate(1000, TrackStatus::Tracking),
            estimate(2000, TrackStatus::Lost),
        ];
        write_track(&path, &estimates, &[1, 2]).unwrap();
        let back = read_track(&path).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!(back[1].status, TrackStatus::Lost);
        assert_eq!(back[0].bbox, estimates[0].bbox);
        let Predictions::Timestamped(p) = read_predictions(&path).unwrap() else {
            panic!("timestamped")
        };
        assert_eq!(p[1].t_micros, 2000);
        assert_eq!(p[0].latency_micros, Some(0.0));
    }

    #[test]
    fn unknown_status_names_file_and_line() {
        let f = file(b"t_us,cx,cy,w,h,status\n1,2,3,4,5,tracking\n2,2,3,4,5,found\n");
        let err = read_track(f.path()).unwrap_err().to_string();
        assert!(err.contains(":3:"), "{err}");
        assert!(err.contains("\"found\""), "{err}");
        assert!(err.contains(&f.path().display().to_string()), "{err}");
    }

    #[test]
    fn bom_crlf_comments_quotes_and_case_read_alike() {
        let plain = file(b"t_us,cx,cy,w,h\n1,2,3,4,5\n2,3,4,5,6\n");
        let odd = file(
            b"\xEF\xBB\xBF# a comment\r\nT_US, CX ,cy,\"w\",h,extra\r\n\r\n1,2,3,4,5,x\r\n# mid\r\n\"2\",3,4,5,6,y\r\n",
        );
        assert_eq!(
            read_predictions(plain.path()).unwrap(),
            read_predictions(odd.path()).unwrap()
        );
        // Debug text, as the estimates' unknown velocity and confidence are NaN (never equal).
        assert_eq!(
            format!("{:?}", read_track(plain.path()).unwrap()),
            format!("{:?}", read_track(odd.path()).unwrap())
        );
    }

    #[test]
    fn corner_columns_are_centred() {
        let f = file(b"t_us,x,y,w,h\n5,0,0,4,2\n");
        let Predictions::Timestamped(p) = read_predictions(f.path()).unwrap() else {
            panic!("timestamped")
        };
        assert_eq!(p[0].rect, Rect::from_corner([0.0, 0.0, 4.0, 2.0]));
    }

    #[test]
    fn frame_indexed_text_splits_at_commas_tabs_and_spaces() {
        let f = file(b"1,2,3,4\n1\t2\t3\t4\nnan nan nan nan\n");
        let Predictions::FrameIndexed(r) = read_predictions(f.path()).unwrap() else {
            panic!("frame-indexed")
        };
        assert_eq!(r.len(), 3);
        assert_eq!(r[0], r[1]);
        let rows = |text: &[u8]| {
            let f = file(text);
            let Predictions::FrameIndexed(r) = read_predictions(f.path()).unwrap() else {
                panic!("frame-indexed: {:?}", String::from_utf8_lossy(text))
            };
            r
        };
        let want = rows(b"1,2,3,4\n5,6,7,8\n");
        for text in [
            &b"1\t2\t3\t4\n5\t6\t7\t8\n"[..],
            b"1 2  3 4\n  5 6 7 8  \n",
            b"1, 2,\t3 4\n5;6;7;8\n",
            b"\xEF\xBB\xBF1,2,3,4\r\n5,6,7,8\r\n\r\n",
            b"# got10k\n\n1,2,3,4\n  # mid\n5,6,7,8",
            b"1,2,3,4,extra\n5,6,7,8,9\n",
        ] {
            assert_eq!(rows(text), want, "{:?}", String::from_utf8_lossy(text));
        }
        let f = file(b"# c\n\n1,2,3,4\n\n# d\n5,6,7\n");
        let err = read_predictions(f.path()).unwrap_err().to_string();
        assert!(err.contains(":6:") && err.contains("3 fields"), "{err}");
        let f = file(b"1,2,3,4\n5,6,seven,8\n");
        let err = read_predictions(f.path()).unwrap_err().to_string();
        assert!(err.contains(":2:") && err.contains("\"seven\""), "{err}");
    }

    #[test]
    fn a_bad_number_names_its_line() {
        let f = file(b"t_us,cx,cy,w,h\n1,2,3,4,5\n2,3,four,5,6\n");
        let err = read_predictions(f.path()).unwrap_err().to_string();
        assert!(err.contains(":3:"), "{err}");
    }

    #[test]
    fn speed_record_keeps_its_bytes() {
        let record = SpeedRecord {
            actual_fps: Some(1.5),
            packets: Some(3),
            test_fps: Some(2.0),
        };
        assert_eq!(
            serde_json::to_string(&record).unwrap(),
            serde_json::json!({"test_fps": 2.0, "actual_fps": 1.5, "packets": 3}).to_string()
        );
    }
}
