//! Any bytes fed to the HDF5 reader (container, layouts, filters, ECF) give events or an error,
//! never a panic or a hang.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| aeuav_fuzz::drain(aeuav_io::Format::Hdf5, data));
