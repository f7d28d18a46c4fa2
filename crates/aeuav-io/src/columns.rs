//! The names of the event columns (CSV headers) and fields (NPY records) every reader accepts,
//! case-insensitive. One list, read by `csv`, `npy` and format recognition (`format`).

/// Names of the time column (integer µs).
pub const TIME_NAMES: &[&str] = &["t", "ts", "t_us", "timestamp", "time"];
/// Names of the x column.
pub const X_NAMES: &[&str] = &["x"];
/// Names of the y column.
pub const Y_NAMES: &[&str] = &["y"];
/// Names of the polarity column.
pub const P_NAMES: &[&str] = &["p", "pol", "polarity", "on"];

/// Which event column `name` (lower case) names: 0 time, 1 x, 2 y, 3 polarity.
#[must_use]
pub fn slot_of(name: &str) -> Option<usize> {
    [TIME_NAMES, X_NAMES, Y_NAMES, P_NAMES]
        .iter()
        .position(|names| names.contains(&name))
}

/// The UTF-8 byte-order mark some tools (Excel, PowerShell) put before a CSV's header line;
/// read past.
pub const BOM: &str = "\u{feff}";
