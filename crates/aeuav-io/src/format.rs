//! Event formats, and how a file's format is recognised: by its content first (magic bytes,
//! header keys), by its extension second.

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Error, ErrorKind, Result};
use crate::header::TextHeader;

/// The event formats this crate reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Format {
    /// Prophesee RAW EVT 3.0 (`.raw`).
    Evt3,
    /// Prophesee RAW EVT 2.0 (`.raw`).
    Evt2,
    /// Prophesee DAT (`.dat`).
    Dat,
    /// MCAP with ROS 2 `event_camera_msgs/msg/EventPacket` messages (`.mcap`).
    Mcap,
    /// iniVation AEDAT 4.0 (`.aedat4`).
    Aedat4,
    /// Text with a header naming the columns `t,x,y,p` (`.csv`, `.txt`).
    Csv,
    /// NumPy `.npy` structured array with fields x, y, t, p.
    Npy,
    /// HDF5 (`.h5`, `.hdf5`): the Prophesee/Metavision layout, DSEC's, or one named explicitly.
    Hdf5,
    /// ROS 1 bag 2.0 (`.bag`) with `dvs_msgs/EventArray` or `prophesee_event_msgs/EventArray`.
    Rosbag1,
}

impl Format {
    /// Every format, in the order `--help` lists them.
    pub const ALL: [Self; 9] = [
        Self::Evt3,
        Self::Evt2,
        Self::Dat,
        Self::Mcap,
        Self::Aedat4,
        Self::Csv,
        Self::Npy,
        Self::Hdf5,
        Self::Rosbag1,
    ];

    /// The short name used on the command line and in reports.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Evt3 => "evt3",
            Self::Evt2 => "evt2",
            Self::Dat => "dat",
            Self::Mcap => "mcap",
            Self::Aedat4 => "aedat4",
            Self::Csv => "csv",
            Self::Npy => "npy",
            Self::Hdf5 => "hdf5",
            Self::Rosbag1 => "bag",
        }
    }

    /// Whether this crate can write the format.
    #[must_use]
    pub const fn is_writable(self) -> bool {
        matches!(
            self,
            Self::Evt3 | Self::Mcap | Self::Csv | Self::Npy | Self::Hdf5
        )
    }

    /// The format an extension usually means (`raw` means EVT 3.0, the EVK4's format).
    #[must_use]
    pub fn from_extension(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "raw" | "evt3" => Self::Evt3,
            "evt2" => Self::Evt2,
            "dat" => Self::Dat,
            "mcap" => Self::Mcap,
            "aedat4" => Self::Aedat4,
            "csv" | "txt" => Self::Csv,
            "npy" => Self::Npy,
            "h5" | "hdf5" | "hdf" => Self::Hdf5,
            "bag" => Self::Rosbag1,
            _ => return None,
        })
    }
}

impl std::fmt::Display for Format {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Format {
    type Err = Error;

    fn from_str(text: &str) -> Result<Self> {
        let lower = text.to_ascii_lowercase();
        Self::ALL
            .into_iter()
            .find(|f| f.name() == lower)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|f| f.name()).collect();
                let detail = format!("{text:?} is not one of {}", names.join(", "));
                Error::bare(ErrorKind::UnknownFormat { detail })
            })
    }
}

/// MCAP magic.
pub const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// AEDAT 4 magic.
pub const AEDAT4_MAGIC: &[u8] = b"#!AER-DAT4.0";
/// NumPy magic.
pub const NPY_MAGIC: &[u8] = b"\x93NUMPY";

/// Recognises the format of a file from its first bytes (`head`: at least a few KiB when the file
/// is that long), falling back to its extension.
///
/// # Errors
/// [`ErrorKind::UnknownFormat`] when neither content nor extension tells, or when a RAW header
/// names an event format this crate does not decode (EVT 2.1, EVT 4).
pub fn detect(head: &[u8], path: &Path) -> Result<Format> {
    if head.starts_with(MCAP_MAGIC) {
        return Ok(Format::Mcap);
    }
    if head.starts_with(AEDAT4_MAGIC) {
        return Ok(Format::Aedat4);
    }
    if head.starts_with(NPY_MAGIC) {
        return Ok(Format::Npy);
    }
    if head.starts_with(crate::hdf5::MAGIC) {
        return Ok(Format::Hdf5);
    }
    if head.starts_with(crate::ros1bag::MAGIC) {
        return Ok(Format::Rosbag1);
    }
    if head.starts_with(b"#ROSBAG V") {
        let detail = "a ROS 1 bag of a version other than 2.0 (only #ROSBAG V2.0 is read)".into();
        return Err(Error::bare(ErrorKind::UnknownFormat { detail }));
    }
    let extension = Format::from_extension(path);
    if head.starts_with(b"% ") {
        // `head` may end inside a long header: only a header over its limits is an error here.
        let header = match TextHeader::read(&mut &head[..]) {
            Ok(header) => header,
            Err(e) if matches!(e.kind, ErrorKind::OverLimit(_)) => return Err(e),
            Err(_) => TextHeader::default(),
        };
        let evt = header.value("evt").map(str::trim);
        let format = header
            .value("format")
            .and_then(|f| f.split(';').next())
            .map(str::trim);
        return match (evt, format) {
            (Some("3.0"), _) | (_, Some("EVT3")) => Ok(Format::Evt3),
            (Some("2.0"), _) | (_, Some("EVT2")) => Ok(Format::Evt2),
            (Some(other), _) | (None, Some(other)) => {
                let detail = format!(
                    "RAW header names event format {other:?}; this reader decodes EVT 3.0, EVT 2.0 and DAT"
                );
                Err(Error::bare(ErrorKind::UnknownFormat { detail }))
            }
            (None, None)
                if extension == Some(Format::Dat)
                    || header.value("Version").is_some()
                    || header.value("Data").is_some() =>
            {
                Ok(Format::Dat)
            }
            (None, None) => {
                let detail = "a `% ` header without `evt` or `format` key; pass the input format (--in-format evt3|evt2|dat)".into();
                Err(Error::bare(ErrorKind::UnknownFormat { detail }))
            }
        };
    }
    if looks_like_csv_header(head) {
        return Ok(Format::Csv);
    }
    extension.ok_or_else(|| {
        let shown = head.iter().take(8).fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        });
        let detail = format!("first bytes {shown} match no magic and the extension is not known");
        Error::bare(ErrorKind::UnknownFormat { detail })
    })
}

fn looks_like_csv_header(head: &[u8]) -> bool {
    let line_end = head.iter().position(|&b| b == b'\n').unwrap_or(head.len());
    let Ok(line) = std::str::from_utf8(&head[..line_end]) else {
        return false;
    };
    let line = line.strip_prefix(crate::columns::BOM).unwrap_or(line);
    let names: Vec<String> = line
        .split([',', ' ', '\t', ';'])
        .filter(|s| !s.is_empty())
        .map(|s| s.trim().to_ascii_lowercase())
        .collect();
    let has = |candidates: &[&str]| {
        names.iter().any(|n| {
            let base = n.split('@').next().unwrap_or(n);
            candidates.contains(&base)
        })
    };
    names.len() >= 4 && has(&["x"]) && has(&["y"]) && has(crate::columns::TIME_NAMES)
}
