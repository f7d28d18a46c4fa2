//! ROS 2 bag folders: a `metadata.yaml` beside one or more `.mcap` files, read in the order the
//! metadata lists them (`relative_file_paths`), as one stream.
//!
//! Only the few metadata keys needed are read, line by line (no YAML library): the storage
//! identifier and the relative file paths. SQLite (`.db3`) bags are refused with a hint. Each
//! file is opened as its own MCAP source; a decoder's state (EVT 3.0's time base) starts again
//! at each file, as ROS 2 splits bags at message boundaries.

use std::path::{Path, PathBuf};

use fsft_core::EventBuffer;

use crate::OpenOptions;
use crate::error::{Error, ErrorKind, Limit, Location, Result};
use crate::source::{EventSource, StreamInfo, Trigger};

/// The metadata file of a ROS 2 bag folder.
pub const METADATA_FILE: &str = "metadata.yaml";
/// Largest metadata file read, bytes.
pub const MAX_METADATA_BYTES: u64 = 16 << 20;

/// Whether `path` is a ROS 2 bag folder.
#[must_use]
pub fn is_ros2_bag(path: &Path) -> bool {
    path.is_dir() && path.join(METADATA_FILE).is_file()
}

/// The bag's files, in order, from its `metadata.yaml`.
///
/// # Errors
/// A missing or unreadable metadata file, a storage other than MCAP, no files listed.
pub fn bag_files(folder: &Path) -> Result<Vec<PathBuf>> {
    let metadata = folder.join(METADATA_FILE);
    let bad = |detail: String| Error::bare(ErrorKind::BadHeader { detail }).in_file(&metadata);
    let len = std::fs::metadata(&metadata)
        .map_err(|e| Error::from(e).in_file(&metadata))?
        .len();
    if len > MAX_METADATA_BYTES {
        let limit = Limit {
            what: format!("the bag's {METADATA_FILE}"),
            claimed: len,
            limit: MAX_METADATA_BYTES,
            unit: "bytes",
            limit_name: "aeuav_io::rosbag::MAX_METADATA_BYTES",
        };
        return Err(
            Error::new(ErrorKind::OverLimit(Box::new(limit)), Location::Byte(0), 0)
                .in_file(&metadata),
        );
    }
    let text = std::fs::read_to_string(&metadata).map_err(|e| Error::from(e).in_file(&metadata))?;
    let mut files = Vec::new();
    let mut in_list = false;
    let mut storage = None;
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some(v) = trimmed.strip_prefix("storage_identifier:") {
            storage = Some(v.trim().trim_matches('"').to_owned());
        }
        if trimmed.starts_with("relative_file_paths:") {
            in_list = true;
            continue;
        }
        if in_list {
            if let Some(item) = trimmed.strip_prefix("- ") {
                files.push(item.trim().trim_matches('"').to_owned());
                continue;
            }
            in_list = false;
        }
    }
    if files.is_empty() {
        return Err(bad("no relative_file_paths listed".into()));
    }
    if let Some(f) = files.iter().find(|f| {
        !Path::new(f)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"))
    }) {
        let detail = format!(
            "bag file {f:?} (storage {:?}): only MCAP storage is read; convert with `ros2 bag convert`",
            storage.unwrap_or_default()
        );
        return Err(bad(detail));
    }
    Ok(files.into_iter().map(|f| folder.join(f)).collect())
}

/// The events of every file of a bag folder, in order.
pub struct Ros2BagSource {
    files: Vec<PathBuf>,
    next: usize,
    current: Box<dyn EventSource>,
    options: OpenOptions,
    info: StreamInfo,
    bytes_before: u64,
}

impl Ros2BagSource {
    /// Opens the bag folder `folder` (its first file at once).
    ///
    /// # Errors
    /// As [`bag_files`] and [`crate::open`] on the first file.
    pub fn open(folder: &Path, options: &OpenOptions) -> Result<Self> {
        let files = bag_files(folder)?;
        let options = OpenOptions {
            format: Some(crate::Format::Mcap),
            ..options.clone()
        };
        // Each file's faults name that file, not the folder.
        let current = crate::open(&files[0], &options).map_err(|e| e.in_file(&files[0]))?;
        let mut info = current.info().clone();
        info.path = Some(folder.to_path_buf());
        info.total_bytes = Some(
            files
                .iter()
                .filter_map(|f| f.metadata().ok())
                .map(|m| m.len())
                .sum(),
        );
        info.header
            .push(("ros2_bag_files".into(), files.len().to_string()));
        Ok(Self {
            files,
            next: 1,
            current,
            options,
            info,
            bytes_before: 0,
        })
    }
}

impl EventSource for Ros2BagSource {
    fn info(&self) -> &StreamInfo {
        &self.info
    }

    fn read_chunk(
        &mut self,
        events: &mut EventBuffer,
        triggers: &mut Vec<Trigger>,
    ) -> Result<bool> {
        loop {
            let file = &self.files[self.next - 1];
            if self
                .current
                .read_chunk(events, triggers)
                .map_err(|e| e.in_file(file))?
            {
                return Ok(true);
            }
            let Some(file) = self.files.get(self.next) else {
                return Ok(false);
            };
            self.bytes_before += self.current.bytes_read();
            self.current = crate::open(file, &self.options).map_err(|e| e.in_file(file))?;
            self.next += 1;
        }
    }

    fn bytes_read(&self) -> u64 {
        self.bytes_before + self.current.bytes_read()
    }
}
