//! End-to-end tests across crates (one test binary, as ripgrep does).

mod bad_input;
mod real_data;
mod round_trip;
