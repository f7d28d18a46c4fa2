//! Helpers for the benches: where the real recordings are, loaded once outside the timed part.

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

use std::path::PathBuf;

/// A real recording's bytes, from `../shared/data/real` (or `AEUAV_REAL_DATA`), loaded once and
/// kept for the life of the bench process (readers take `'static` sources).
///
/// # Panics
/// When the file cannot be read: the benches need the recordings.
#[must_use]
pub fn real_file(relative: &str) -> &'static [u8] {
    let dir = std::env::var_os("AEUAV_REAL_DATA").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/real"),
        PathBuf::from,
    );
    let path = dir.join(relative);
    let bytes = std::fs::read(&path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    Box::leak(bytes.into_boxed_slice())
}

/// A file of `../shared/data/derived` (or `AEUAV_DERIVED_DATA`), by path: readers that need random
/// access (HDF5) open it themselves.
#[must_use]
pub fn derived_path(relative: &str) -> PathBuf {
    let dir = std::env::var_os("AEUAV_DERIVED_DATA").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/derived"),
        PathBuf::from,
    );
    dir.join(relative)
}
