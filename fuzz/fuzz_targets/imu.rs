//! Any bytes fed to the IMU readers (CSV, AEDAT4, MCAP, by content) give samples or an error,
//! never a panic or a hang.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| aeuav_fuzz::drain_imu(data));
