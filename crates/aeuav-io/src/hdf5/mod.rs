//! HDF5 event files: the Prophesee/Metavision layout (`/CD/events`, ECF, deflate or none, with
//! `/CD/indexes` and `/EXT_TRIGGER`), DSEC-style column layouts (`/events/{x,y,t,p}`,
//! `t_offset`, `ms_to_idx`), and any other layout named explicitly ([`Hdf5Layout`]).
//!
//! The container's metadata (groups, datasets, types, attributes, the chunk index) is read with
//! the pure-Rust `hdf5-pure` crate at open; chunks are then read by this module one at a time
//! with a seek and a read ([`stored`]), their filters undone here ([`filters`]) or, for ECF,
//! decoded straight into the event columns ([`crate::ecf`]). Memory is one chunk per column.
//!
//! Time: event times are returned as stored, in µs (or converted from the unit the layout
//! names), plus `t_offset` where the layout has one. In the Prophesee layout that is OpenEB's
//! shifted time base; the root `time_shift` attribute, when present, is subtracted as OpenEB
//! does. `/CD/indexes` entries `(id, ts)` are relative: absolute time = `ts − offset` (the
//! `offset` attribute, a missing one read as 0), which [`Hdf5Reader::seek_micros`] uses.

pub mod filters;
pub mod labels;
pub mod stored;
pub mod writer;

use std::fmt::Write as _;
use std::path::Path;

use fsft_core::{EventBuffer, SensorGeometry};
use hdf5_pure::{AttrValue, Datatype};

use self::stored::{ChunkAt, ReadSeek, Scalar, Stored, StoredError};
use crate::ecf;
use crate::error::{Error, ErrorKind, Location, Result};
use crate::format::Format;
use crate::source::{Bounds, EventSource, StreamInfo, Trigger};

/// The HDF5 signature (at byte 0 of every file this crate reads).
pub const MAGIC: &[u8] = b"\x89HDF\r\n\x1a\n";

/// The unit of a time column.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TimeUnit {
    /// Microseconds (Prophesee, DSEC).
    #[default]
    Micros,
    /// Nanoseconds (ROS-derived files).
    Nanos,
    /// Milliseconds.
    Millis,
    /// Seconds (floating-point columns).
    Secs,
}

impl TimeUnit {
    /// Converts a stored value to µs (integers exact for µs, ms and s; ns rounded down).
    #[must_use]
    pub fn micros_from_int(self, v: i64) -> i64 {
        match self {
            Self::Micros => v,
            Self::Nanos => v.div_euclid(1000),
            Self::Millis => v.saturating_mul(1000),
            Self::Secs => v.saturating_mul(1_000_000),
        }
    }

    /// Converts a stored float to µs, rounded to the nearest.
    #[must_use]
    pub fn micros_from_float(self, v: f64) -> i64 {
        let scale = match self {
            Self::Micros => 1.0,
            Self::Nanos => 1e-3,
            Self::Millis => 1e3,
            Self::Secs => 1e6,
        };
        (v * scale).round() as i64
    }
}

impl std::str::FromStr for TimeUnit {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        Ok(match s {
            "us" | "µs" | "micros" => Self::Micros,
            "ns" | "nanos" => Self::Nanos,
            "ms" | "millis" => Self::Millis,
            "s" | "secs" => Self::Secs,
            other => return Err(format!("time unit {other:?} is not one of us, ns, ms, s")),
        })
    }
}

/// Where the events of an HDF5 file are.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Hdf5Layout {
    /// One compound dataset with fields x, y, p and t (OpenEB's `/CD/events` by default).
    Compound {
        /// The dataset path.
        events: String,
        /// The unit of `t`.
        time_unit: TimeUnit,
        /// Per-event labels (one integer per event, 1 on the target), if the file carries them.
        labels: Option<String>,
    },
    /// One dataset per column (DSEC: `/events/{x,y,t,p}` and `/t_offset`).
    Columns(ColumnPaths),
}

/// The datasets of a column layout.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ColumnPaths {
    /// x, pixels.
    pub x: String,
    /// y, pixels.
    pub y: String,
    /// Time.
    pub t: String,
    /// Polarity (0/1, or −1/1, or a boolean).
    pub p: String,
    /// Per-event labels (u8), if the file carries them.
    pub labels: Option<String>,
    /// A scalar dataset added to every time (after unit conversion), if any.
    pub t_offset: Option<String>,
    /// The unit of `t` (and `t_offset`).
    pub time_unit: TimeUnit,
}

/// OpenEB's event dataset.
pub const PROPHESEE_EVENTS: &str = "/CD/events";
/// OpenEB's seek table.
pub const PROPHESEE_INDEXES: &str = "/CD/indexes";
/// OpenEB's trigger dataset.
pub const PROPHESEE_TRIGGERS: &str = "/EXT_TRIGGER/events";
/// Per-event labels beside OpenEB's events (this workspace's addition; OpenEB writes none): `u8`,
/// one per event of `/CD/events`, 1 on the target, as `aeuav-cli annotate` writes labels.
pub const PROPHESEE_LABELS: &str = "/CD/labels";
/// DSEC's seek table: entry k is the first event with `t ≥ k` ms (before `t_offset`).
pub const DSEC_MS_TO_IDX: &str = "/ms_to_idx";

impl Hdf5Layout {
    /// OpenEB's layout.
    #[must_use]
    pub fn prophesee() -> Self {
        Self::Compound {
            events: PROPHESEE_EVENTS.into(),
            time_unit: TimeUnit::Micros,
            labels: None,
        }
    }

    /// DSEC's layout (`/events/{x,y,t,p}`, `/t_offset`).
    #[must_use]
    pub fn dsec() -> Self {
        Self::Columns(ColumnPaths {
            x: "/events/x".into(),
            y: "/events/y".into(),
            t: "/events/t".into(),
            p: "/events/p".into(),
            labels: None,
            t_offset: Some("/t_offset".into()),
            time_unit: TimeUnit::Micros,
        })
    }

    /// A short name for reports (`prophesee`, `dsec`, `compound /path`, `columns`).
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Self::Compound { events, .. } if events == PROPHESEE_EVENTS => "prophesee".into(),
            Self::Compound { events, .. } => format!("compound {events}"),
            Self::Columns(c) if c.x == "/events/x" && c.t == "/events/t" => "dsec".into(),
            Self::Columns(c) => format!("columns x={} y={} t={} p={}", c.x, c.y, c.t, c.p),
        }
    }
}

impl std::str::FromStr for Hdf5Layout {
    type Err = String;

    /// `prophesee`, `dsec`, `events=/PATH[,labels=/PATH][,unit=us]` (a compound dataset), or
    /// `x=/PATH,y=/PATH,t=/PATH,p=/PATH[,labels=/PATH][,t_offset=/PATH][,unit=us|ns|ms|s]`.
    fn from_str(text: &str) -> std::result::Result<Self, String> {
        match text {
            "prophesee" | "openeb" | "metavision" => return Ok(Self::prophesee()),
            "dsec" => return Ok(Self::dsec()),
            _ => {}
        }
        let mut keys = std::collections::BTreeMap::new();
        for part in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("{part:?} is not KEY=VALUE"))?;
            keys.insert(k.trim(), absolute(v.trim()));
        }
        let unit = keys
            .remove("unit")
            .map(|u| u.trim_start_matches('/').parse())
            .transpose()?
            .unwrap_or_default();
        if let Some(events) = keys.remove("events") {
            let labels = keys.remove("labels");
            if let Some(k) = keys.keys().next() {
                return Err(format!("{k:?} does not go with events="));
            }
            return Ok(Self::Compound {
                events,
                time_unit: unit,
                labels,
            });
        }
        let mut take = |k: &str| {
            keys.remove(k)
                .ok_or_else(|| format!("the layout needs {k}=/PATH (or events=/PATH)"))
        };
        let paths = ColumnPaths {
            x: take("x")?,
            y: take("y")?,
            t: take("t")?,
            p: take("p")?,
            labels: keys.remove("labels"),
            t_offset: keys.remove("t_offset"),
            time_unit: unit,
        };
        if let Some(k) = keys.keys().next() {
            return Err(format!(
                "unknown layout key {k:?} (x, y, t, p, labels, t_offset, unit, events)"
            ));
        }
        Ok(Self::Columns(paths))
    }
}

fn absolute(path: &str) -> String {
    if path.starts_with('/') {
        path.to_owned()
    } else {
        format!("/{path}")
    }
}

/// One object of a file, as `info` lists it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ObjectInfo {
    /// Its path (`/` for the root).
    pub path: String,
    /// A dataset's type, shape, chunking and filters; `None` for a group.
    pub dataset: Option<DatasetInfo>,
    /// Attributes, name and value as text, sorted by name.
    pub attributes: Vec<(String, String)>,
}

/// A dataset's description.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DatasetInfo {
    /// The type (`u16`, `compound[16 B]{x@0:u16, …}`).
    pub dtype: String,
    /// The shape.
    pub shape: Vec<u64>,
    /// Chunk elements, when chunked.
    pub chunk: Option<u64>,
    /// Filters, as `name (id)`.
    pub filters: Vec<String>,
}

/// Objects listed at most (a file with more is summarised).
const MAX_LISTED_OBJECTS: usize = 4096;
/// Group nesting walked at most.
const MAX_DEPTH: usize = 16;

/// Lists the groups and datasets of an HDF5 file (at most a few thousand), with their types,
/// shapes, chunking, filters and attributes.
///
/// # Errors
/// A file that is not HDF5 or whose metadata cannot be read.
pub fn inventory(path: &Path) -> Result<Vec<ObjectInfo>> {
    let file = open_container(path)?;
    let mut out = Vec::new();
    walk(&file, &file.root(), "/", 0, &mut out);
    Ok(out)
}

fn open_container(path: &Path) -> Result<hdf5_pure::File> {
    hdf5_pure::File::open_streaming(path).map_err(|e| container_error(&e).in_file(path))
}

fn container_error(e: &hdf5_pure::Error) -> Error {
    Error::bare(ErrorKind::Hdf5 {
        dataset: "".into(),
        detail: format!("cannot read the HDF5 container: {e}"),
    })
}

fn join(parent: &str, name: &str) -> String {
    if parent == "/" {
        format!("/{name}")
    } else {
        format!("{parent}/{name}")
    }
}

/// Whether `name` can name a link: HDF5 refuses an empty name, `.` and any name holding `/`.
/// A corrupt symbol table can hold such names, and joined to the group's path they would name
/// the group itself (`/` + `` is `/`) or some other object, so the walk skips them: a root
/// holding two links named `` otherwise listed the root 4,096 times (a fuzzed file).
fn is_link_name(name: &str) -> bool {
    !name.is_empty() && name != "." && !name.contains('/')
}

fn walk(
    file: &hdf5_pure::File,
    group: &hdf5_pure::Group,
    path: &str,
    depth: usize,
    out: &mut Vec<ObjectInfo>,
) {
    if out.len() >= MAX_LISTED_OBJECTS || depth > MAX_DEPTH {
        return;
    }
    out.push(ObjectInfo {
        path: path.to_owned(),
        dataset: None,
        attributes: group.attrs().map(attribute_text).unwrap_or_default(),
    });
    let mut datasets = group.datasets().unwrap_or_default();
    datasets.retain(|n| is_link_name(n));
    datasets.sort();
    for name in datasets {
        if out.len() >= MAX_LISTED_OBJECTS {
            return;
        }
        let full = join(path, &name);
        let Ok(ds) = file.dataset(&full) else {
            continue;
        };
        let dtype = ds
            .datatype()
            .map_or_else(|e| format!("unreadable ({e})"), |d| stored::describe(&d));
        let chunk = ds
            .chunk_shape()
            .ok()
            .flatten()
            .and_then(|c| c.first().copied());
        let filters = ds
            .filter_pipeline()
            .iter()
            .map(|f| format!("{} ({})", filters::name(f.id), f.id))
            .collect();
        out.push(ObjectInfo {
            path: full,
            dataset: Some(DatasetInfo {
                dtype,
                shape: ds.shape().unwrap_or_default(),
                chunk,
                filters,
            }),
            attributes: ds.attrs().map(attribute_text).unwrap_or_default(),
        });
    }
    let mut groups = group.groups().unwrap_or_default();
    groups.retain(|n| is_link_name(n));
    groups.sort();
    for name in groups {
        let full = join(path, &name);
        if let Ok(g) = file.group(&full) {
            walk(file, &g, &full, depth + 1, out);
        }
    }
}

fn attribute_text(map: std::collections::HashMap<String, AttrValue>) -> Vec<(String, String)> {
    let mut list: Vec<(String, String)> = map
        .into_iter()
        .map(|(k, v)| {
            let text = v.as_str().map_or_else(
                || {
                    v.as_i64().map_or_else(
                        || {
                            v.as_f64()
                                .map_or_else(|| format!("{v:?}"), |f| f.to_string())
                        },
                        |i| i.to_string(),
                    )
                },
                str::to_owned,
            );
            (k, text)
        })
        .collect();
    list.sort();
    list
}

/// Guesses the layout from the datasets present: `/CD/events` (Prophesee), `/events/{x,y,t,p}`
/// (DSEC), x/y/t/p columns in one group, or one compound dataset with x, y, t, p fields.
#[must_use]
pub fn guess_layout(objects: &[ObjectInfo]) -> Option<Hdf5Layout> {
    // A set, not a scan per name: up to MAX_LISTED_OBJECTS groups each ask for a dozen names.
    let datasets: std::collections::HashSet<&str> = objects
        .iter()
        .filter(|o| o.dataset.is_some())
        .map(|o| o.path.as_str())
        .collect();
    let has = |p: &str| datasets.contains(p);
    if has(PROPHESEE_EVENTS) {
        return Some(Hdf5Layout::Compound {
            events: PROPHESEE_EVENTS.into(),
            time_unit: TimeUnit::Micros,
            labels: has(PROPHESEE_LABELS).then(|| PROPHESEE_LABELS.to_owned()),
        });
    }
    for o in objects.iter().filter(|o| o.dataset.is_none()) {
        let at = |n: &str| join(&o.path, n);
        let first = |names: &[&str]| names.iter().map(|n| at(n)).find(|p| has(p));
        let (Some(x), Some(y), Some(t), Some(p)) = (
            first(&["x"]),
            first(&["y"]),
            first(&["t", "ts", "timestamp", "timestamps"]),
            first(&["p", "polarity", "pol"]),
        ) else {
            continue;
        };
        let t_offset = ["/t_offset", &at("t_offset")]
            .into_iter()
            .find(|p| has(p))
            .map(str::to_owned);
        return Some(Hdf5Layout::Columns(ColumnPaths {
            x,
            y,
            t,
            p,
            labels: first(&["labels", "label"]),
            t_offset,
            time_unit: TimeUnit::Micros,
        }));
    }
    objects.iter().find_map(|o| {
        let d = o.dataset.as_ref()?;
        let fields = ["x@", "y@", "t@", "p@"];
        let is_events = d.dtype.starts_with("compound")
            && fields.iter().all(|f| {
                d.dtype.contains(&format!("{{{f}")) || d.dtype.contains(&format!(", {f}"))
            });
        is_events.then(|| Hdf5Layout::Compound {
            events: o.path.clone(),
            time_unit: TimeUnit::Micros,
            labels: None,
        })
    })
}

/// The text `info` and the error give when no layout fits: every dataset, and a suggestion.
#[must_use]
pub fn layout_help(objects: &[ObjectInfo]) -> String {
    let datasets: Vec<&ObjectInfo> = objects.iter().filter(|o| o.dataset.is_some()).collect();
    let mut text = String::from("datasets found:");
    for o in &datasets {
        if let Some(d) = &o.dataset {
            let _ = write!(text, " {} {} {:?};", o.path, d.dtype, d.shape);
        }
    }
    if datasets.is_empty() {
        text.push_str(" none;");
    }
    let pick = |names: &[&str]| {
        datasets
            .iter()
            .find(|o| {
                let leaf = o.path.rsplit('/').next().unwrap_or("");
                names.iter().any(|n| leaf.eq_ignore_ascii_case(n))
            })
            .map_or_else(|| "/PATH".to_owned(), |o| o.path.clone())
    };
    let _ = write!(
        text,
        " name the datasets with --hdf5-layout x={},y={},t={},p={}[,unit=us|ns|ms|s][,t_offset=/PATH] (or events=/PATH for a compound dataset with fields x, y, t, p)",
        pick(&["x", "xs", "col"]),
        pick(&["y", "ys", "row"]),
        pick(&["t", "ts", "time", "timestamp", "timestamps"]),
        pick(&["p", "polarity", "pol"]),
    );
    text
}

fn stored_error(e: StoredError, events_before: u64) -> Error {
    let location = match e.chunk {
        Some(ChunkAt { index, file_byte }) => Location::Chunk {
            dataset: e.dataset.as_str().into(),
            index,
            file_byte,
        },
        None => Location::Unknown,
    };
    Error::new(
        ErrorKind::Hdf5 {
            dataset: e.dataset.into_boxed_str(),
            detail: e.detail,
        },
        location,
        events_before,
    )
}

/// How one column's values become event fields.
#[derive(Debug)]
struct ColumnCursor {
    stored: Stored,
    scalar: Scalar,
    next_chunk: u64,
    decoded: Vec<u8>,
    scratch: Vec<u8>,
    /// Elements of `decoded` inside the extent, and how many were taken.
    valid: usize,
    taken: usize,
    /// Elements to pass over in the next chunk loaded (after [`Self::position`]).
    skip_next: usize,
}

impl ColumnCursor {
    fn new(stored: Stored, field: Option<&str>) -> std::result::Result<Self, StoredError> {
        let fail = |detail: String| StoredError {
            dataset: stored.path.clone(),
            chunk: None,
            detail,
        };
        if stored.is_ecf() {
            return Err(fail(
                "ECF holds whole events; it is read as a compound dataset".into(),
            ));
        }
        let scalar = match (field, &stored.datatype) {
            (None, dt) => Scalar::of(dt, 0),
            (Some(name), Datatype::Compound { members, .. }) => members
                .iter()
                .find(|m| m.name == name)
                .ok_or_else(|| format!("compound has no field {name:?}"))
                .and_then(|m| Scalar::of(&m.datatype, m.byte_offset as usize)),
            (Some(_), dt) => Err(format!("{} is not a compound type", stored::describe(dt))),
        }
        .map_err(fail)?;
        if scalar.offset + scalar.size > stored.element_bytes {
            return Err(fail("a field runs past its element".into()));
        }
        Ok(Self {
            stored,
            scalar,
            next_chunk: 0,
            decoded: Vec::new(),
            scratch: Vec::new(),
            valid: 0,
            taken: 0,
            skip_next: 0,
        })
    }

    /// Places the cursor before element `index` (the chunk holding it is read by the next
    /// [`Self::fill`]).
    fn position(&mut self, index: u64) {
        let index = index.min(self.stored.len);
        self.next_chunk = index / self.stored.chunk_len;
        self.skip_next = (index % self.stored.chunk_len) as usize;
        self.valid = 0;
        self.taken = 0;
    }

    /// The index of the next element.
    fn index(&self) -> u64 {
        if self.valid > 0 {
            (self.next_chunk - 1) * self.stored.chunk_len + self.taken as u64
        } else {
            self.next_chunk * self.stored.chunk_len + self.skip_next as u64
        }
    }

    /// Loads the next chunk once the current one is used up; `false` at the end.
    fn fill(&mut self, file: &mut dyn ReadSeek) -> std::result::Result<bool, StoredError> {
        if self.taken < self.valid {
            return Ok(true);
        }
        if self.next_chunk >= self.stored.chunks() {
            return Ok(false);
        }
        let k = self.next_chunk;
        self.stored
            .read_decoded(file, k, &mut self.scratch, &mut self.decoded)?;
        self.valid = self.stored.elements_in(k);
        self.taken = self.skip_next.min(self.valid);
        self.skip_next = 0;
        self.next_chunk += 1;
        Ok(self.taken < self.valid || self.fill(file)?)
    }

    fn record(&self, i: usize) -> &[u8] {
        let size = self.stored.element_bytes;
        &self.decoded[i * size..(i + 1) * size]
    }
}

/// The events of an HDF5 file, read chunk by chunk.
pub struct Hdf5Reader {
    file: Box<dyn ReadSeek>,
    info: StreamInfo,
    body: Body,
    bounds: Bounds,
    triggers: Option<TriggerCursor>,
    events_total: u64,
    bytes_read: u64,
    /// Events to drop at the front of the next read (after a seek inside a chunk).
    skip: usize,
    /// The seek table, `(first event index, absolute µs)`, when the file has one.
    seek_table: Vec<(u64, i64)>,
    time_shift: i64,
}

enum Body {
    /// ECF chunks decode straight to columns.
    Ecf {
        stored: Stored,
        next_chunk: u64,
        raw: Vec<u8>,
    },
    /// A compound dataset read through byte filters.
    Compound {
        cursor: ColumnCursor,
        fields: [Scalar; 4],
        time_unit: TimeUnit,
    },
    /// One dataset per column.
    Columns {
        columns: Box<[ColumnCursor; 4]>,
        time_unit: TimeUnit,
        t_offset: i64,
    },
}

struct TriggerCursor {
    cursor: ColumnCursor,
    fields: [Scalar; 3],
}

/// Options of [`Hdf5Reader::open`].
#[derive(Clone, Debug, Default)]
pub struct Hdf5Options {
    /// The layout; `None` guesses it.
    pub layout: Option<Hdf5Layout>,
    /// The sensor geometry, overriding the file's.
    pub geometry: Option<SensorGeometry>,
}

impl Hdf5Reader {
    /// Opens `path`, reading its metadata and chunk index (not its chunks).
    ///
    /// # Errors
    /// Not HDF5, no event layout found (the error lists the datasets and suggests
    /// `--hdf5-layout`), a dataset that is not event-shaped, a chunk past the file's end.
    pub fn open(path: &Path, options: &Hdf5Options) -> Result<Self> {
        let named = |e: Error| e.in_file(path);
        let container = open_container(path)?;
        let file = std::fs::File::open(path).map_err(|e| named(e.into()))?;
        let file_len = file.metadata().map_err(|e| named(e.into()))?.len();
        Self::from_parts(&container, Box::new(file), file_len, options).map_err(named)
    }

    /// Opens an HDF5 file held in memory (fuzzing, benches, buffers without a path).
    ///
    /// # Errors
    /// As [`Self::open`].
    pub fn from_bytes(bytes: Vec<u8>, options: &Hdf5Options) -> Result<Self> {
        let container =
            hdf5_pure::File::from_bytes(bytes.clone()).map_err(|e| container_error(&e))?;
        let len = bytes.len() as u64;
        Self::from_parts(
            &container,
            Box::new(std::io::Cursor::new(bytes)),
            len,
            options,
        )
    }

    #[allow(clippy::too_many_lines)] // one pass: layout, columns, offset, triggers, seek table
    fn from_parts(
        container: &hdf5_pure::File,
        mut file: Box<dyn ReadSeek>,
        file_len: u64,
        options: &Hdf5Options,
    ) -> Result<Self> {
        let named = |e: Error| e;
        let objects = {
            let mut out = Vec::new();
            walk(container, &container.root(), "/", 0, &mut out);
            out
        };
        let layout = match &options.layout {
            Some(l) => l.clone(),
            None => guess_layout(&objects).ok_or_else(|| {
                named(Error::bare(ErrorKind::NotEvents {
                    detail: format!("no known event layout; {}", layout_help(&objects)),
                }))
            })?,
        };
        let root_attributes = objects
            .first()
            .map(|o| o.attributes.clone())
            .unwrap_or_default();
        let open =
            |p: &str| Stored::open(container, p, file_len).map_err(|e| named(stored_error(e, 0)));
        let mut info = StreamInfo::new(Format::Hdf5);
        info.header.push(("layout".into(), layout.describe()));
        info.header.extend(root_attributes.iter().cloned());
        info.geometry = options.geometry.or_else(|| geometry_of(&root_attributes));
        let attribute = |name: &str| {
            root_attributes
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.trim().to_owned())
        };
        let time_shift = attribute("time_shift")
            .and_then(|v| v.parse::<i64>().ok())
            .unwrap_or(0);
        let not_events = |dataset: &str, detail: String| {
            named(Error::bare(ErrorKind::NotEvents {
                detail: format!("{dataset}: {detail}; {}", layout_help(&objects)),
            }))
        };
        let body = match &layout {
            Hdf5Layout::Compound {
                events, time_unit, ..
            } => {
                let stored = open(events)?;
                if stored.is_ecf() {
                    if stored.element_bytes != ecf::RECORD_BYTES || stored.filters.len() != 1 {
                        return Err(not_events(events, "ECF chunks of other than 16-byte x,y,p,t records (or with other filters)".into()));
                    }
                    Body::Ecf {
                        stored,
                        next_chunk: 0,
                        raw: Vec::new(),
                    }
                } else {
                    let fields = compound_fields(
                        &stored.datatype,
                        stored.element_bytes,
                        &[
                            &["x"],
                            &["y"],
                            &["p", "polarity"],
                            &["t", "ts", "timestamp"],
                        ],
                    )
                    .map_err(|d| not_events(events, d))?;
                    let cursor = ColumnCursor::new(stored, Some("x"))
                        .map_err(|e| named(stored_error(e, 0)))?;
                    Body::Compound {
                        cursor,
                        fields: [fields[0], fields[1], fields[2], fields[3]],
                        time_unit: *time_unit,
                    }
                }
            }
            Hdf5Layout::Columns(paths) => {
                let column = |p: &str| -> Result<ColumnCursor> {
                    let stored = open(p)?;
                    ColumnCursor::new(stored, None).map_err(|e| not_events(p, e.detail))
                };
                let columns = Box::new([
                    column(&paths.x)?,
                    column(&paths.y)?,
                    column(&paths.p)?,
                    column(&paths.t)?,
                ]);
                let n = columns[0].stored.len;
                if let Some(c) = columns.iter().find(|c| c.stored.len != n) {
                    return Err(not_events(
                        &c.stored.path,
                        format!("{} elements where {} has {n}", c.stored.len, paths.x),
                    ));
                }
                let t_offset = match &paths.t_offset {
                    None => 0,
                    Some(p) => match open(p) {
                        Ok(s) => {
                            let mut cursor =
                                ColumnCursor::new(s, None).map_err(|e| not_events(p, e.detail))?;
                            if cursor
                                .fill(file.as_mut())
                                .map_err(|e| named(stored_error(e, 0)))?
                            {
                                scalar_micros(&cursor.scalar, cursor.record(0), paths.time_unit)
                            } else {
                                0
                            }
                        }
                        // A guessed offset may be absent; a named one must be there.
                        Err(e) if options.layout.is_some() => return Err(e),
                        Err(_) => 0,
                    },
                };
                info.header.push(("t_offset".into(), t_offset.to_string()));
                Body::Columns {
                    columns,
                    time_unit: paths.time_unit,
                    t_offset,
                }
            }
        };
        let events_len = match &body {
            Body::Ecf { stored, .. } => stored.len,
            Body::Compound { cursor, .. } => cursor.stored.len,
            Body::Columns { columns, .. } => columns[0].stored.len,
        };
        info.header.push(("events".into(), events_len.to_string()));
        let is_prophesee =
            matches!(&layout, Hdf5Layout::Compound { events, .. } if events == PROPHESEE_EVENTS);
        let triggers = if is_prophesee && objects.iter().any(|o| o.path == PROPHESEE_TRIGGERS) {
            let stored = open(PROPHESEE_TRIGGERS)?;
            let fields = compound_fields(
                &stored.datatype,
                stored.element_bytes,
                &[&["p"], &["t"], &["id"]],
            )
            .map_err(|d| not_events(PROPHESEE_TRIGGERS, d))?;
            let cursor =
                ColumnCursor::new(stored, Some("p")).map_err(|e| named(stored_error(e, 0)))?;
            Some(TriggerCursor {
                cursor,
                fields: [fields[0], fields[1], fields[2]],
            })
        } else {
            None
        };
        let mut reader = Self {
            file,
            bounds: Bounds::new(info.geometry),
            info,
            body,
            triggers,
            events_total: 0,
            bytes_read: 0,
            skip: 0,
            seek_table: Vec::new(),
            time_shift,
        };
        if is_prophesee && objects.iter().any(|o| o.path == PROPHESEE_INDEXES) {
            reader.seek_table = reader.read_seek_table(container, file_len).map_err(named)?;
        } else if let Hdf5Layout::Columns(paths) = &layout
            && paths.time_unit == TimeUnit::Micros
        {
            let parent = paths.t.rsplit_once('/').map_or("", |(p, _)| p);
            let candidates = [DSEC_MS_TO_IDX.to_owned(), format!("{parent}/ms_to_idx")];
            if let Some(path) = candidates
                .iter()
                .find(|p| objects.iter().any(|o| &o.path == *p && o.dataset.is_some()))
            {
                reader.seek_table = reader.read_ms_to_idx(container, path, file_len)?;
            }
        }
        Ok(reader)
    }

    fn read_seek_table(
        &mut self,
        container: &hdf5_pure::File,
        file_len: u64,
    ) -> Result<Vec<(u64, i64)>> {
        let stored =
            Stored::open(container, PROPHESEE_INDEXES, file_len).map_err(|e| stored_error(e, 0))?;
        let offset = container
            .dataset(PROPHESEE_INDEXES)
            .ok()
            .and_then(|d| d.attrs().ok())
            .and_then(|a| a.get("offset").and_then(|v| v.as_str().map(str::to_owned)))
            .map_or(Ok(0), |v| {
                v.trim().parse::<i64>().map_err(|_| {
                    Error::bare(ErrorKind::Hdf5 {
                        dataset: PROPHESEE_INDEXES.into(),
                        detail: format!("offset attribute {v:?} is not an integer"),
                    })
                })
            })?;
        self.info
            .header
            .push(("indexes_offset".into(), offset.to_string()));
        let fields = compound_fields(&stored.datatype, stored.element_bytes, &[&["id"], &["ts"]])
            .map_err(|detail| {
            Error::bare(ErrorKind::Hdf5 {
                dataset: PROPHESEE_INDEXES.into(),
                detail,
            })
        })?;
        let mut cursor = ColumnCursor::new(stored, Some("id")).map_err(|e| stored_error(e, 0))?;
        let mut table = Vec::new();
        while cursor
            .fill(self.file.as_mut())
            .map_err(|e| stored_error(e, 0))?
        {
            for i in cursor.taken..cursor.valid {
                let r = cursor.record(i);
                let (id, ts) = (fields[0].read_i64(r), fields[1].read_i64(r));
                if ts >= 0 {
                    let absolute = ts.checked_sub(offset).ok_or_else(|| {
                        Error::bare(ErrorKind::Hdf5 {
                            dataset: PROPHESEE_INDEXES.into(),
                            detail: format!(
                                "entry ts {ts} µs minus the offset attribute {offset} overflows i64"
                            ),
                        })
                    })?;
                    table.push((id as u64, absolute));
                }
            }
            cursor.taken = cursor.valid;
        }
        Ok(table)
    }

    /// DSEC's `ms_to_idx` as a seek table: entry k is `(ms_to_idx[k], k · 1000 + t_offset)`.
    fn read_ms_to_idx(
        &mut self,
        container: &hdf5_pure::File,
        path: &str,
        file_len: u64,
    ) -> Result<Vec<(u64, i64)>> {
        let t_offset = match &self.body {
            Body::Columns { t_offset, .. } => *t_offset,
            _ => 0,
        };
        let stored = Stored::open(container, path, file_len).map_err(|e| stored_error(e, 0))?;
        let mut cursor = ColumnCursor::new(stored, None).map_err(|e| stored_error(e, 0))?;
        let mut table = Vec::new();
        while cursor
            .fill(self.file.as_mut())
            .map_err(|e| stored_error(e, 0))?
        {
            for i in cursor.taken..cursor.valid {
                let ms = table.len() as i64;
                let index = cursor.scalar.read_i64(cursor.record(i));
                let t = ms
                    .checked_mul(1000)
                    .and_then(|t| t.checked_add(t_offset))
                    .ok_or_else(|| {
                        Error::bare(ErrorKind::Hdf5 {
                            dataset: path.into(),
                            detail: format!(
                                "entry {ms} ms plus t_offset {t_offset} µs overflows i64"
                            ),
                        })
                    })?;
                table.push((index.max(0) as u64, t));
            }
            cursor.taken = cursor.valid;
        }
        Ok(table)
    }

    /// The seek table: `(first event index, µs)`, from `/CD/indexes` (one entry per 2 ms bin)
    /// or DSEC's `ms_to_idx` (one per ms); times in the file's base, before `time_shift`.
    #[must_use]
    pub fn seek_table(&self) -> &[(u64, i64)] {
        &self.seek_table
    }

    /// Positions the reader so that the next event returned is the first with `t ≥ t_micros`
    /// (and the next trigger the first at or after it), starting from the last seek-table entry
    /// at or before the time (`/CD/indexes`, or DSEC's `ms_to_idx`) and scanning forward from
    /// there; without a table the scan starts at the first event.
    ///
    /// # Errors
    /// A fault of a chunk read to find the event.
    pub fn seek_micros(&mut self, t_micros: i64) -> Result<()> {
        // Table times are in the file's time base, before `time_shift` is taken off.
        let k = self
            .seek_table
            .partition_point(|&(_, ts)| ts <= t_micros.saturating_add(self.time_shift));
        let start = k.checked_sub(1).map_or(0, |k| self.seek_table[k].0);
        self.position_at(start.min(self.event_count()));
        let mut events = EventBuffer::default();
        let mut triggers = Vec::new();
        loop {
            let at = self.events_total;
            events.clear();
            if !self.read_chunk(&mut events, &mut triggers)? {
                break;
            }
            let first_late = events.timestamp_micros.partition_point(|&t| t < t_micros);
            if first_late < events.len() {
                self.position_at(at + first_late as u64);
                break;
            }
        }
        self.position_triggers(t_micros)
    }

    /// Places the reader before event `index` (the chunk holding it is read by the next call).
    fn position_at(&mut self, index: u64) {
        match &mut self.body {
            Body::Ecf {
                stored, next_chunk, ..
            } => {
                let index = index.min(stored.len);
                *next_chunk = index / stored.chunk_len;
                self.skip = (index % stored.chunk_len) as usize;
            }
            Body::Compound { cursor, .. } => cursor.position(index),
            Body::Columns { columns, .. } => {
                for c in columns.iter_mut() {
                    c.position(index);
                }
            }
        }
        self.events_total = index;
    }

    /// Places the trigger cursor before the first trigger at or after `t_micros`.
    fn position_triggers(&mut self, t_micros: i64) -> Result<()> {
        if let Some(tc) = &mut self.triggers {
            tc.cursor.position(0);
        }
        let mut dropped = Vec::new();
        self.read_triggers(Some(t_micros - 1), &mut dropped)
    }

    /// Events in the file (the event dataset's extent).
    #[must_use]
    pub fn event_count(&self) -> u64 {
        match &self.body {
            Body::Ecf { stored, .. } => stored.len,
            Body::Compound { cursor, .. } => cursor.stored.len,
            Body::Columns { columns, .. } => columns[0].stored.len,
        }
    }

    /// The first and last event times, from the first and the last chunk only (the reader's
    /// position is kept); `None` for a file without events.
    ///
    /// # Errors
    /// A fault of either chunk.
    pub fn time_span(&mut self) -> Result<Option<(i64, i64)>> {
        let n = self.event_count();
        if n == 0 {
            return Ok(None);
        }
        let here = self.events_total;
        let triggers_here = self.triggers.as_ref().map(|tc| tc.cursor.index());
        let mut events = EventBuffer::default();
        let mut triggers = Vec::new();
        let mut time_at = |reader: &mut Self, index: u64| -> Result<Option<i64>> {
            reader.position_at(index);
            events.clear();
            reader.read_chunk(&mut events, &mut triggers)?;
            Ok(events.timestamp_micros.first().copied())
        };
        let first = time_at(self, 0)?;
        let last = time_at(self, n - 1)?;
        self.position_at(here);
        if let (Some(tc), Some(index)) = (&mut self.triggers, triggers_here) {
            tc.cursor.position(index);
        }
        Ok(first.zip(last))
    }

    fn push_events(&mut self, events: &mut EventBuffer, before: usize) -> Result<()> {
        if self.skip > 0 {
            let drop = self.skip.min(events.len() - before);
            for column in [
                &mut events.x as &mut dyn Dropper,
                &mut events.y,
                &mut events.polarity,
                &mut events.timestamp_micros,
            ] {
                column.drop_range(before, drop);
            }
            self.skip -= drop;
        }
        if self.time_shift != 0 {
            for (i, t) in events.timestamp_micros[before..].iter_mut().enumerate() {
                *t = shifted(*t, self.time_shift).ok_or_else(|| {
                    let at = self.events_total + i as u64;
                    Error::new(shift_overflow(*t, self.time_shift), Location::Unknown, at)
                })?;
            }
        }
        for i in before..events.len() {
            let (x, y) = (u32::from(events.x[i]), u32::from(events.y[i]));
            if self.bounds.excludes(x, y) {
                let at = self.events_total + (i - before) as u64;
                return Err(Error::new(self.bounds.outside(x, y), Location::Unknown, at));
            }
        }
        self.events_total += (events.len() - before) as u64;
        Ok(())
    }

    fn read_triggers(&mut self, until: Option<i64>, out: &mut Vec<Trigger>) -> Result<()> {
        let Some(tc) = &mut self.triggers else {
            return Ok(());
        };
        loop {
            if !tc
                .cursor
                .fill(self.file.as_mut())
                .map_err(|e| stored_error(e, self.events_total))?
            {
                return Ok(());
            }
            while tc.cursor.taken < tc.cursor.valid {
                let r = tc.cursor.record(tc.cursor.taken);
                let stored_t = tc.fields[1].read_i64(r);
                let t = shifted(stored_t, self.time_shift).ok_or_else(|| {
                    let kind = shift_overflow(stored_t, self.time_shift);
                    Error::new(kind, Location::Unknown, self.events_total)
                })?;
                if until.is_some_and(|u| t > u) {
                    return Ok(());
                }
                out.push(Trigger {
                    timestamp_micros: t,
                    channel: tc.fields[2].read_i64(r) as u8,
                    value: u8::from(tc.fields[0].read_i64(r) > 0),
                });
                tc.cursor.taken += 1;
            }
        }
    }
}

/// Drops a range of a column (one helper for the four column types).
trait Dropper {
    fn drop_range(&mut self, start: usize, n: usize);
}

impl<T> Dropper for Vec<T> {
    fn drop_range(&mut self, start: usize, n: usize) {
        self.drain(start..start + n);
    }
}

fn scalar_micros(scalar: &Scalar, record: &[u8], unit: TimeUnit) -> i64 {
    if scalar.kind == stored::ScalarKind::Float {
        unit.micros_from_float(scalar.read_f64(record))
    } else {
        unit.micros_from_int(scalar.read_i64(record))
    }
}

/// The scalars of the compound fields named (each by its accepted names).
/// The fields `names` (each by any of its accepted names) of a compound `datatype` whose
/// elements are `element_bytes` long, or why not: a missing field, a non-number, or a field
/// that does not lie inside the element (a corrupt type message can place it anywhere).
fn compound_fields(
    datatype: &Datatype,
    element_bytes: usize,
    names: &[&[&str]],
) -> std::result::Result<Vec<Scalar>, String> {
    let Datatype::Compound { members, .. } = datatype else {
        return Err(format!(
            "{} is not a compound of event fields",
            stored::describe(datatype)
        ));
    };
    names
        .iter()
        .map(|accepted| {
            let m = members
                .iter()
                .find(|m| accepted.contains(&m.name.as_str()))
                .ok_or_else(|| {
                    format!("no field {} in {}", accepted[0], stored::describe(datatype))
                })?;
            let scalar = Scalar::of(&m.datatype, m.byte_offset as usize)?;
            if scalar.offset.saturating_add(scalar.size) > element_bytes {
                return Err(format!(
                    "field {} at bytes {}..{} runs past its {element_bytes}-byte element",
                    m.name,
                    m.byte_offset,
                    m.byte_offset.saturating_add(scalar.size as u64)
                ));
            }
            Ok(scalar)
        })
        .collect()
}

/// A stored time with the root `time_shift` taken off; `None` when that overflows i64.
fn shifted(t: i64, time_shift: i64) -> Option<i64> {
    t.checked_sub(time_shift)
}

/// The error of a time the `time_shift` attribute cannot be taken off.
fn shift_overflow(t: i64, time_shift: i64) -> ErrorKind {
    ErrorKind::Hdf5 {
        dataset: "/".into(),
        detail: format!(
            "time {t} µs minus the root attribute time_shift {time_shift} overflows i64"
        ),
    }
}

/// `geometry` (`WxH`), else `format`'s `width=`/`height=`.
fn geometry_of(attributes: &[(String, String)]) -> Option<SensorGeometry> {
    let value = |k: &str| {
        attributes
            .iter()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.as_str())
    };
    if let Some((w, h)) = value("geometry").and_then(|g| g.trim().split_once('x'))
        && let (Ok(width), Ok(height)) = (w.parse(), h.parse())
    {
        return Some(SensorGeometry { width, height });
    }
    let format = value("format")?;
    let key = |k: &str| {
        format
            .split(';')
            .find_map(|part| part.trim().strip_prefix(k)?.parse::<u16>().ok())
    };
    Some(SensorGeometry {
        width: key("width=")?,
        height: key("height=")?,
    })
}

fn polarity_of(v: i64) -> std::result::Result<u8, String> {
    match v {
        1 => Ok(1),
        0 | -1 => Ok(0),
        other => Err(format!("polarity {other} is not 0, 1 or -1")),
    }
}

fn coordinate(v: i64, what: &str) -> std::result::Result<u16, String> {
    u16::try_from(v).map_err(|_| format!("{what} = {v} is not a pixel coordinate"))
}

impl EventSource for Hdf5Reader {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    #[allow(clippy::too_many_lines)] // the three bodies side by side read clearer than split
    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        let before = events.len();
        let total = self.events_total;
        match &mut self.body {
            Body::Ecf {
                stored,
                next_chunk,
                raw,
            } => {
                if *next_chunk >= stored.chunks() {
                    self.read_triggers(None, triggers)?;
                    return Ok(false);
                }
                let k = *next_chunk;
                let (mask, at) = stored
                    .read_stored(self.file.as_mut(), k, raw)
                    .map_err(|e| stored_error(e, total))?;
                let expected = stored.elements_in(k);
                let location = |chunk_byte: u64| Location::Chunk {
                    dataset: stored.path.as_str().into(),
                    index: k,
                    file_byte: at.file_byte + chunk_byte,
                };
                if mask & 1 != 0 {
                    let kind = ErrorKind::Hdf5 {
                        dataset: stored.path.as_str().into(),
                        detail: "chunk stored without the ECF filter (filter mask 1)".into(),
                    };
                    return Err(Error::new(kind, location(0), total));
                }
                let summary = ecf::decode(raw, stored.chunk_len as usize, events).map_err(|e| {
                    let kind = ErrorKind::CorruptChunk { detail: e.detail };
                    Error::new(kind, location(e.byte as u64), total)
                })?;
                if summary.events != expected {
                    events.truncate(before);
                    let kind = ErrorKind::CorruptChunk {
                        detail: format!(
                            "ECF buffer holds {} events; the chunk's extent has {expected}",
                            summary.events
                        ),
                    };
                    return Err(Error::new(kind, location(0), total));
                }
                *next_chunk += 1;
                self.bytes_read += raw.len() as u64;
            }
            Body::Compound {
                cursor,
                fields,
                time_unit,
            } => {
                if !cursor
                    .fill(self.file.as_mut())
                    .map_err(|e| stored_error(e, total))?
                {
                    self.read_triggers(None, triggers)?;
                    return Ok(false);
                }
                let n = cursor.valid - cursor.taken;
                events.reserve(n);
                for i in cursor.taken..cursor.valid {
                    let r = cursor.record(i);
                    let fail = |detail: String| {
                        let kind = ErrorKind::BadValue {
                            detail: format!("{}: {detail}", cursor.stored.path),
                        };
                        Error::new(kind, Location::Unknown, total + (i - cursor.taken) as u64)
                    };
                    let x = coordinate(fields[0].read_i64(r), "x").map_err(fail)?;
                    let y = coordinate(fields[1].read_i64(r), "y").map_err(fail)?;
                    let p = polarity_of(fields[2].read_i64(r)).map_err(fail)?;
                    let t = scalar_micros(&fields[3], r, *time_unit);
                    events.push_raw(x, y, t, p);
                }
                cursor.taken = cursor.valid;
                self.bytes_read += (n * cursor.stored.element_bytes) as u64;
            }
            Body::Columns {
                columns,
                time_unit,
                t_offset,
            } => {
                let mut n = usize::MAX;
                for c in columns.iter_mut() {
                    if !c
                        .fill(self.file.as_mut())
                        .map_err(|e| stored_error(e, total))?
                    {
                        n = 0;
                        break;
                    }
                    n = n.min(c.valid - c.taken);
                }
                if n == 0 {
                    self.read_triggers(None, triggers)?;
                    return Ok(false);
                }
                events.reserve(n);
                let [cx, cy, cp, ct] = &mut **columns;
                for j in 0..n {
                    let fail = |c: &ColumnCursor, detail: String| {
                        let kind = ErrorKind::BadValue {
                            detail: format!("{}: {detail}", c.stored.path),
                        };
                        Error::new(kind, Location::Unknown, total + j as u64)
                    };
                    let x = coordinate(cx.scalar.read_i64(cx.record(cx.taken + j)), "x")
                        .map_err(|d| fail(cx, d))?;
                    let y = coordinate(cy.scalar.read_i64(cy.record(cy.taken + j)), "y")
                        .map_err(|d| fail(cy, d))?;
                    let p = polarity_of(cp.scalar.read_i64(cp.record(cp.taken + j)))
                        .map_err(|d| fail(cp, d))?;
                    let t = scalar_micros(&ct.scalar, ct.record(ct.taken + j), *time_unit)
                        .saturating_add(*t_offset);
                    events.push_raw(x, y, t, p);
                }
                for c in columns.iter_mut() {
                    c.taken += n;
                    self.bytes_read += (n * c.stored.element_bytes) as u64;
                }
            }
        }
        self.push_events(events, before)?;
        let last = events.timestamp_micros.last().copied();
        self.read_triggers(last, triggers)?;
        Ok(true)
    }

    fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    fn seek_micros(&mut self, t_micros: i64) -> Result<bool> {
        Hdf5Reader::seek_micros(self, t_micros).map(|()| true)
    }
}

/// The stored (still filtered) chunks of one dataset, read one at a time: what the ECF
/// round-trip check and `info` use.
pub struct StoredChunks {
    file: std::fs::File,
    stored: Stored,
}

impl StoredChunks {
    /// Opens dataset `dataset` of `path`.
    ///
    /// # Errors
    /// Not HDF5, no such dataset, a chunk past the file's end.
    pub fn open(path: &Path, dataset: &str) -> Result<Self> {
        let container = open_container(path)?;
        let file = std::fs::File::open(path).map_err(|e| Error::from(e).in_file(path))?;
        let len = file
            .metadata()
            .map_err(|e| Error::from(e).in_file(path))?
            .len();
        let stored =
            Stored::open(&container, dataset, len).map_err(|e| stored_error(e, 0).in_file(path))?;
        Ok(Self { file, stored })
    }

    /// Chunks covering the dataset's extent.
    #[must_use]
    pub fn len(&self) -> u64 {
        self.stored.chunks()
    }

    /// Whether the dataset is empty.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.stored.len == 0
    }

    /// Elements per chunk.
    #[must_use]
    pub fn chunk_len(&self) -> u64 {
        self.stored.chunk_len
    }

    /// The filter ids of the pipeline, in write order.
    #[must_use]
    pub fn filter_ids(&self) -> Vec<u16> {
        self.stored.filters.iter().map(|f| f.id).collect()
    }

    /// Reads chunk `k` as stored into `out`; returns its filter mask.
    ///
    /// # Errors
    /// An unallocated chunk, an I/O fault.
    pub fn read(&mut self, k: u64, out: &mut Vec<u8>) -> Result<u32> {
        self.stored
            .read_stored(&mut self.file, k, out)
            .map(|(mask, _)| mask)
            .map_err(|e| stored_error(e, 0))
    }
}

/// Whether the file at `path` starts with the HDF5 signature.
#[must_use]
pub fn is_hdf5_file(path: &Path) -> bool {
    let mut head = [0u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok()
        && head == MAGIC
}

/// The listing `info` prints: one line per object (`path`, type, shape, chunk, filters) and its
/// attributes indented below.
#[must_use]
pub fn listing_text(objects: &[ObjectInfo]) -> String {
    let mut text = String::new();
    for o in objects {
        match &o.dataset {
            None => {
                let _ = writeln!(text, "  {} (group)", o.path);
            }
            Some(d) => {
                let chunk = d
                    .chunk
                    .map_or_else(|| "contiguous".to_owned(), |c| format!("chunk {c}"));
                let filters = if d.filters.is_empty() {
                    "no filter".to_owned()
                } else {
                    d.filters.join(" + ")
                };
                let _ = writeln!(
                    text,
                    "  {} {} {:?} {chunk} {filters}",
                    o.path, d.dtype, d.shape
                );
            }
        }
        for (k, v) in &o.attributes {
            let _ = writeln!(text, "      @{k} = {v:?}");
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    const UNDEFINED: u64 = u64::MAX;

    /// The smallest old-style HDF5 file (superblock version 0, a version-1 object header, a
    /// symbol table with its v1 B-tree, symbol node and local heap) whose root group holds
    /// `links` entries, each named by its offset in the local heap `names` and pointing back
    /// at the root's own object header. The shape of a fuzzed file that timed out.
    fn root_linking_to_itself(names: &[u8], links: &[u64]) -> Vec<u8> {
        let u64le = |v: u64| v.to_le_bytes();
        let (superblock_len, header_len, heap_len, btree_len) = (96, 40, 32, 48);
        let header_at = superblock_len;
        let heap_at = header_at + header_len;
        let names_at = heap_at + heap_len;
        let names_len = names.len().next_multiple_of(8) as u64;
        let btree_at = names_at + names_len;
        let snod_at = btree_at + btree_len;
        let end = snod_at + 8 + 40 * links.len() as u64;
        let mut b = Vec::new();
        // Superblock v0: offsets and lengths of 8 bytes, group K 4 and 16.
        b.extend_from_slice(b"\x89HDF\r\n\x1a\n");
        b.extend_from_slice(&[0, 0, 0, 0, 0, 8, 8, 0]);
        b.extend_from_slice(&4u16.to_le_bytes());
        b.extend_from_slice(&16u16.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes());
        for v in [0, UNDEFINED, end, UNDEFINED] {
            b.extend_from_slice(&u64le(v));
        }
        // The root's symbol table entry, caching its B-tree and heap.
        for v in [0, header_at] {
            b.extend_from_slice(&u64le(v));
        }
        b.extend_from_slice(&1u32.to_le_bytes());
        b.extend_from_slice(&0u32.to_le_bytes());
        for v in [btree_at, heap_at] {
            b.extend_from_slice(&u64le(v));
        }
        // Object header v1 with one symbol table message (type 0x11).
        b.extend_from_slice(&[1, 0]);
        b.extend_from_slice(&1u16.to_le_bytes());
        b.extend_from_slice(&1u32.to_le_bytes());
        b.extend_from_slice(&24u32.to_le_bytes());
        b.extend_from_slice(&[0; 4]);
        b.extend_from_slice(&0x11u16.to_le_bytes());
        b.extend_from_slice(&16u16.to_le_bytes());
        b.extend_from_slice(&[0; 4]);
        for v in [btree_at, heap_at] {
            b.extend_from_slice(&u64le(v));
        }
        // Local heap holding the names.
        b.extend_from_slice(b"HEAP\0\0\0\0");
        for v in [names_len, UNDEFINED, names_at] {
            b.extend_from_slice(&u64le(v));
        }
        b.extend_from_slice(names);
        b.resize(b.len() + (names_len as usize - names.len()), 0);
        // Group B-tree leaf with one child, the symbol node.
        b.extend_from_slice(b"TREE\0\0");
        b.extend_from_slice(&1u16.to_le_bytes());
        for v in [UNDEFINED, UNDEFINED, 0, snod_at, 0] {
            b.extend_from_slice(&u64le(v));
        }
        // Symbol node: every entry points at the root's object header.
        b.extend_from_slice(b"SNOD\x01\0");
        b.extend_from_slice(&(links.len() as u16).to_le_bytes());
        for &name in links {
            for v in [name, header_at] {
                b.extend_from_slice(&u64le(v));
            }
            b.extend_from_slice(&[0; 24]);
        }
        assert_eq!(b.len() as u64, end);
        b
    }

    fn listing(bytes: Vec<u8>) -> Vec<ObjectInfo> {
        let file = hdf5_pure::File::from_bytes(bytes).unwrap();
        let mut out = Vec::new();
        walk(&file, &file.root(), "/", 0, &mut out);
        out
    }

    #[test]
    fn links_with_empty_names_are_not_walked_as_the_group_itself() {
        // Two links named "" (heap offset 0): joined to "/" each named the root again, a
        // tree 16 deep listing the root 4,096 times (10 s under the fuzzer for one file).
        let bytes = root_linking_to_itself(b"\0", &[0, 0]);
        let objects = listing(bytes.clone());
        let paths: Vec<&str> = objects.iter().map(|o| o.path.as_str()).collect();
        assert_eq!(paths, ["/"]);
        let e = Hdf5Reader::from_bytes(bytes, &Hdf5Options::default())
            .err()
            .expect("no events in it");
        assert!(matches!(e.kind, ErrorKind::NotEvents { .. }), "{e}");
        assert!(e.to_string().contains("datasets found: none;"), "{e}");
    }

    /// A compound of 16-byte records `id i64 @0, ts i64 @ts_at`, as `/CD/indexes` is (built
    /// with `ts` at 8, which the builder checks, then moved as a corrupt type message can).
    fn index_type(ts_at: u64) -> Datatype {
        let mut datatype = hdf5_pure::CompoundTypeBuilder::with_size(16)
            .i64_field("id", 0)
            .i64_field("ts", 8)
            .build()
            .unwrap();
        if let Datatype::Compound { members, .. } = &mut datatype {
            members[1].byte_offset = ts_at;
        }
        datatype
    }

    #[test]
    fn a_compound_field_past_its_element_is_refused_not_read() {
        // A fuzzed `/CD/indexes` type placed `ts` at byte 536,870,910 of a 16-byte record:
        // reading it sliced out of the record and panicked.
        let e = compound_fields(&index_type(536_870_910), 16, &[&["id"], &["ts"]]).unwrap_err();
        assert_eq!(
            e,
            "field ts at bytes 536870910..536870918 runs past its 16-byte element"
        );
        let e = compound_fields(&index_type(9), 16, &[&["id"], &["ts"]]).unwrap_err();
        assert!(e.contains("bytes 9..17"), "{e}");
        let fields = compound_fields(&index_type(8), 16, &[&["id"], &["ts"]]).unwrap();
        assert_eq!((fields[1].offset, fields[1].size), (8, 8));
    }

    #[test]
    fn a_time_shift_that_overflows_is_an_error_not_a_wrapped_time() {
        assert_eq!(shifted(5_856, 5_000), Some(856));
        assert_eq!(shifted(i64::MIN + 1, 2), None);
        let kind = shift_overflow(i64::MIN + 1, 2);
        assert!(
            kind.to_string().contains("time_shift 2 overflows"),
            "{kind}"
        );
    }

    #[test]
    fn a_group_linking_to_itself_stops_at_the_depth_and_listing_limits() {
        // Named links back to the root are legal HDF5: the walk follows them to MAX_DEPTH,
        // and lists MAX_LISTED_OBJECTS at most, and guessing a layout over that is quick.
        let objects = listing(root_linking_to_itself(b"\0a\0b\0\0\0\0", &[1, 3]));
        assert_eq!(objects.len(), MAX_LISTED_OBJECTS);
        assert_eq!(objects[1].path, "/a");
        assert!(
            objects
                .iter()
                .all(|o| o.path.matches('/').count() <= MAX_DEPTH + 1)
        );
        assert!(guess_layout(&objects).is_none());
    }
}
