//! Any bytes fed to the aedat4 reader give events or an error, never a panic or a hang.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| aeuav_fuzz::drain(aeuav_io::Format::Aedat4, data));
