//! Per-event labels of an HDF5 event file, read beside its events: one integer per event, in
//! event order, 1 on the target and 0 elsewhere, as `aeuav-cli annotate` writes them to `.npy`
//! (AE-UAV's `.h5` files carry such a label per event).
//!
//! Where they are: the layout's `labels` dataset (`--hdf5-layout …,labels=/PATH`), a `labels`
//! or `label` column beside guessed x/y/t/p columns, or `/CD/labels` beside OpenEB's
//! `/CD/events` (this workspace's writer puts them there). The labels stream separately from
//! the events, one chunk per [`LabelReader::read`], so memory stays one chunk.

use std::path::{Path, PathBuf};

use super::{
    ColumnCursor, Hdf5Layout, PROPHESEE_EVENTS, PROPHESEE_LABELS, ReadSeek, Stored, guess_layout,
    open_container, stored_error, walk,
};
use crate::error::{Error, ErrorKind, Location, Result};

/// The labels of an HDF5 event file, chunk by chunk.
pub struct LabelReader {
    file: Box<dyn ReadSeek>,
    cursor: ColumnCursor,
    read: u64,
    path: PathBuf,
}

impl std::fmt::Debug for LabelReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LabelReader")
            .field("dataset", &self.cursor.stored.path)
            .field("len", &self.cursor.stored.len)
            .field("read", &self.read)
            .finish_non_exhaustive()
    }
}

impl LabelReader {
    /// Opens the labels of the events of `path` under `layout` (`None`: the guessed layout);
    /// `Ok(None)` when the file carries none.
    ///
    /// # Errors
    /// Not HDF5, no event layout, a named labels dataset that is missing, not integers, or of
    /// another length than the events.
    pub fn open(path: &Path, layout: Option<&Hdf5Layout>) -> Result<Option<Self>> {
        let named = |e: Error| e.in_file(path);
        let container = open_container(path)?;
        let mut objects = Vec::new();
        walk(&container, &container.root(), "/", 0, &mut objects);
        let has = |p: &str| objects.iter().any(|o| o.path == p && o.dataset.is_some());
        let layout = match layout {
            Some(l) => l.clone(),
            None => match guess_layout(&objects) {
                Some(l) => l,
                None => return Ok(None),
            },
        };
        let (events, labels) = match &layout {
            Hdf5Layout::Compound { events, labels, .. } => {
                let beside = (events == PROPHESEE_EVENTS && has(PROPHESEE_LABELS))
                    .then(|| PROPHESEE_LABELS.to_owned());
                (events.clone(), labels.clone().or(beside))
            }
            Hdf5Layout::Columns(paths) => (paths.x.clone(), paths.labels.clone()),
        };
        let Some(labels) = labels else {
            return Ok(None);
        };
        let file = std::fs::File::open(path).map_err(|e| named(e.into()))?;
        let file_len = file.metadata().map_err(|e| named(e.into()))?.len();
        let open =
            |p: &str| Stored::open(&container, p, file_len).map_err(|e| named(stored_error(e, 0)));
        let events_len = open(&events)?.len;
        let stored = open(&labels)?;
        if stored.len != events_len {
            return Err(named(Error::bare(ErrorKind::NotEvents {
                detail: format!(
                    "{labels}: {} labels for the {events_len} events of {events}",
                    stored.len
                ),
            })));
        }
        let cursor = ColumnCursor::new(stored, None).map_err(|e| named(stored_error(e, 0)))?;
        if cursor.scalar.kind == super::stored::ScalarKind::Float {
            return Err(named(Error::bare(ErrorKind::NotEvents {
                detail: format!("{labels}: labels must be integers, not floating point"),
            })));
        }
        Ok(Some(Self {
            file: Box::new(file),
            cursor,
            read: 0,
            path: path.to_path_buf(),
        }))
    }

    /// The labels dataset's path.
    #[must_use]
    pub fn dataset(&self) -> &str {
        &self.cursor.stored.path
    }

    /// Labels in the file (one per event).
    #[must_use]
    pub fn len(&self) -> u64 {
        self.cursor.stored.len
    }

    /// Whether the file has no events (so no labels).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.cursor.stored.len == 0
    }

    /// Appends the labels of the next chunk to `out`; `Ok(false)` at the end.
    ///
    /// # Errors
    /// A chunk that cannot be read or decoded, a label outside 0..=255.
    pub fn read(&mut self, out: &mut Vec<u8>) -> Result<bool> {
        let path = &self.path;
        let c = &mut self.cursor;
        if !c
            .fill(self.file.as_mut())
            .map_err(|e| stored_error(e, self.read).in_file(path))?
        {
            return Ok(false);
        }
        out.reserve(c.valid - c.taken);
        for i in c.taken..c.valid {
            let v = c.scalar.read_i64(c.record(i));
            let label = u8::try_from(v).map_err(|_| {
                let kind = ErrorKind::BadValue {
                    detail: format!("{}: label {v} is not in 0..=255", c.stored.path),
                };
                Error::new(kind, Location::Unknown, self.read + (i - c.taken) as u64).in_file(path)
            })?;
            out.push(label);
        }
        self.read += (c.valid - c.taken) as u64;
        c.taken = c.valid;
        Ok(true)
    }
}
