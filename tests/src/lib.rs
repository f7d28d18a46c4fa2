//! Helpers shared by the end-to-end tests: where the real recordings are, and reading a whole
//! file into memory (test inputs are a few MB).

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

use std::path::PathBuf;

use aeuav_io::{OpenOptions, Trigger};
use fsft_core::EventBuffer;

/// `../shared/data/real` beside the checkout (overridable by `AEUAV_REAL_DATA`). The tests fail,
/// rather than skip, when it is missing: CI always has it.
///
/// # Panics
/// When the folder does not exist.
#[must_use]
pub fn real_data_dir() -> PathBuf {
    let dir = std::env::var_os("AEUAV_REAL_DATA").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/real"),
        PathBuf::from,
    );
    assert!(
        dir.is_dir(),
        "real recordings not found at {} (set AEUAV_REAL_DATA)",
        dir.display()
    );
    dir
}

/// Every event and trigger of a file.
///
/// # Errors
/// Any reader error.
pub fn read_all(
    path: &std::path::Path,
    options: &OpenOptions,
) -> aeuav_io::Result<(EventBuffer, Vec<Trigger>)> {
    let mut source = aeuav_io::open(path, options)?;
    let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
    while source.read_chunk(&mut events, &mut triggers)? {}
    Ok((events, triggers))
}
