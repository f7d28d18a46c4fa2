//! The `% key value` text header of Prophesee RAW (EVT 2.0 / 3.0) and DAT files.
//!
//! Reference: OpenEB `generic_header.cpp`. Lines are read while the next two bytes are `%` and a
//! space; each line is `% <key> <value...>` (key = first token, value = the remaining tokens joined
//! by single spaces). Reading stops after a `% end` line or before the first line that does not
//! start with `"% "`: binary data starts there. A header line that runs to end of file without a
//! newline is a truncated file.
//!
//! Limits (real headers are 10 to 30 lines, under 2 KiB): a line of at most
//! [`MAX_HEADER_LINE_BYTES`], at most [`MAX_HEADER_LINES`] lines and [`MAX_HEADER_BYTES`] in all;
//! a header over any of them is refused at the byte where it went over, before it is kept.

use std::io::{BufRead, Read};

use fsft_core::SensorGeometry;

use crate::error::{Error, ErrorKind, Limit, Location, Result};

/// Longest header line accepted, bytes (real headers have lines under 100 bytes).
pub const MAX_HEADER_LINE_BYTES: usize = 4096;
/// Most header lines accepted.
pub const MAX_HEADER_LINES: usize = 1024;
/// Largest header accepted, bytes.
pub const MAX_HEADER_BYTES: u64 = 64 * 1024;

/// A parsed `% key value` header.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct TextHeader {
    /// `(key, value)` pairs in file order.
    pub entries: Vec<(String, String)>,
    /// Bytes the header occupies, including a `% end` line.
    pub len_bytes: u64,
}

impl TextHeader {
    /// Reads the header from the start of `source`, leaving it at the first data byte.
    ///
    /// # Errors
    /// [`ErrorKind::Truncated`] when a header line has no newline, [`ErrorKind::OverLimit`] for a
    /// header over one of the limits, [`ErrorKind::BadHeader`] for a line not UTF-8,
    /// [`ErrorKind::Io`].
    pub fn read<R: BufRead>(source: &mut R) -> Result<Self> {
        let mut header = Self::default();
        let mut line = Vec::new();
        let mut lines = 0;
        loop {
            let next = source.fill_buf()?;
            // Readers wrap files in a BufReader of at least 64 KiB, so fewer than two bytes here
            // means end of input.
            if next.len() < 2 || &next[..2] != b"% " {
                return Ok(header);
            }
            let at = Location::Byte(header.len_bytes);
            lines += 1;
            if lines > MAX_HEADER_LINES {
                let kind = ErrorKind::OverLimit(Box::new(Limit {
                    what: "a `% ` header".into(),
                    claimed: lines as u64,
                    limit: MAX_HEADER_LINES as u64,
                    unit: "lines",
                    limit_name: "aeuav_io::header::MAX_HEADER_LINES",
                }));
                return Err(Error::new(kind, at, 0));
            }
            line.clear();
            let n = Read::by_ref(source)
                .take(MAX_HEADER_LINE_BYTES as u64 + 1)
                .read_until(b'\n', &mut line)?;
            if line.last() != Some(&b'\n') {
                let kind = if n > MAX_HEADER_LINE_BYTES {
                    ErrorKind::OverLimit(Box::new(Limit {
                        what: "a `% ` header line (no line break within the limit)".into(),
                        claimed: n as u64,
                        limit: MAX_HEADER_LINE_BYTES as u64,
                        unit: "bytes",
                        limit_name: "aeuav_io::header::MAX_HEADER_LINE_BYTES",
                    }))
                } else {
                    ErrorKind::Truncated {
                        detail: "file ends inside a header line".into(),
                    }
                };
                return Err(Error::new(kind, at, 0));
            }
            header.len_bytes += n as u64;
            if header.len_bytes > MAX_HEADER_BYTES {
                let kind = ErrorKind::OverLimit(Box::new(Limit {
                    what: "a `% ` header".into(),
                    claimed: header.len_bytes,
                    limit: MAX_HEADER_BYTES,
                    unit: "bytes",
                    limit_name: "aeuav_io::header::MAX_HEADER_BYTES",
                }));
                return Err(Error::new(kind, at, 0));
            }
            let text = std::str::from_utf8(&line[2..]).map_err(|_| {
                let detail = "header line is not UTF-8 text".into();
                Error::new(ErrorKind::BadHeader { detail }, at, 0)
            })?;
            let mut tokens = text.split_whitespace();
            let Some(key) = tokens.next() else { continue };
            let value = tokens.collect::<Vec<_>>().join(" ");
            if key == "end" && value.is_empty() {
                return Ok(header);
            }
            header.entries.push((key.to_owned(), value));
        }
    }

    /// The value of the first entry named `key` (case-sensitive).
    #[must_use]
    pub fn value(&self, key: &str) -> Option<&str> {
        self.entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The geometry the header states or implies, in order of trust: `format ...;width=;height=`,
    /// `geometry WxH`, DAT `Width`/`Height`, then the camera named by `plugin_name` or `system_ID`
    /// (see [`geometry_of_camera`]).
    #[must_use]
    pub fn geometry(&self) -> Option<SensorGeometry> {
        if let Some(format) = self.value("format") {
            let field = |name: &str| {
                format.split(';').find_map(|part| {
                    let (k, v) = part.split_once('=')?;
                    (k.trim() == name)
                        .then(|| v.trim().parse::<u16>().ok())
                        .flatten()
                })
            };
            if let (Some(w), Some(h)) = (field("width"), field("height"))
                && let Ok(g) = SensorGeometry::new(w, h)
            {
                return Some(g);
            }
        }
        if let Some(g) = self.value("geometry").and_then(|v| v.parse().ok()) {
            return Some(g);
        }
        let dim = |key: &str| self.value(key).and_then(|v| v.parse::<u16>().ok());
        if let (Some(w), Some(h)) = (dim("Width"), dim("Height"))
            && let Ok(g) = SensorGeometry::new(w, h)
        {
            return Some(g);
        }
        geometry_of_camera(self.value("plugin_name"), self.value("system_ID"))
    }
}

/// The sensor size of a Prophesee camera named by its HAL plugin or system id, as seen in real
/// headers: IMX636 / Gen4.1 (EVK3, EVK4) are 1280x720, Gen3 / Gen3.1 are 640x480, GenX320
/// (IMX8) is 320x320. `system_ID` 48 and 49 are Gen4.1 EVK3 and IMX636 EVK4, 21 is a Gen3.1 EVK2.
#[must_use]
pub fn geometry_of_camera(
    plugin_name: Option<&str>,
    system_id: Option<&str>,
) -> Option<SensorGeometry> {
    if let Some(plugin) = plugin_name.map(str::to_ascii_lowercase) {
        let hd = ["imx636", "imx646", "gen41", "gen4"];
        if hd.iter().any(|k| plugin.contains(k)) {
            return Some(SensorGeometry::EVK4_HD);
        }
        if plugin.contains("gen3") || plugin.contains("gen31") {
            return Some(SensorGeometry {
                width: 640,
                height: 480,
            });
        }
        if plugin.contains("genx320") || plugin.contains("imx8") {
            return Some(SensorGeometry {
                width: 320,
                height: 320,
            });
        }
    }
    match system_id.map(str::trim) {
        Some("48" | "49" | "52" | "53") => Some(SensorGeometry::EVK4_HD),
        Some("20" | "21" | "28" | "30" | "31") => Some(SensorGeometry {
            width: 640,
            height: 480,
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_without_end_stops_at_binary() {
        let bytes = b"% evt 3.0\n% format EVT3;height=720;width=1280\n\x01\x80rest";
        let mut reader = &bytes[..];
        let header = TextHeader::read(&mut reader).unwrap();
        assert_eq!(header.value("evt"), Some("3.0"));
        assert_eq!(header.geometry(), Some(SensorGeometry::EVK4_HD));
        assert_eq!(header.len_bytes, 46);
        assert_eq!(reader, b"\x01\x80rest");
    }

    #[test]
    fn header_with_end_consumes_it() {
        let bytes = b"% geometry 640x480\n% end\n% not a header any more";
        let mut reader = &bytes[..];
        let header = TextHeader::read(&mut reader).unwrap();
        assert_eq!(header.entries.len(), 1);
        assert_eq!(
            header.geometry(),
            Some(SensorGeometry {
                width: 640,
                height: 480
            })
        );
        assert_eq!(reader, b"% not a header any more");
    }

    #[test]
    fn geometry_from_plugin_name() {
        let bytes = b"% plugin_name hal_plugin_gen41_evk3\n% system_ID 48\n";
        let header = TextHeader::read(&mut &bytes[..]).unwrap();
        assert_eq!(header.geometry(), Some(SensorGeometry::EVK4_HD));
    }

    #[test]
    fn truncated_header_line_is_an_error() {
        let err = TextHeader::read(&mut &b"% evt 3.0\n% date 20"[..]).unwrap_err();
        assert!(matches!(err.kind, ErrorKind::Truncated { .. }), "{err}");
        assert_eq!(err.location, Location::Byte(10));
    }
}
