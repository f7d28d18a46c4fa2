//! End-to-end tests across crates (one test binary, as ripgrep does).

// Helpers outside #[test] functions unwrap too: a failing fixture should fail the test.
#![allow(clippy::unwrap_used)]

mod annotate;
mod bad_input;
mod hdf5;
mod imu;
mod real_data;
mod round_trip;
mod start;
