//! Any bytes fed to the ROS 1 bag reader give events or an error, never a panic or a hang: read
//! as a stream (no index, as from a pipe) and as a seekable file (the index section at the bag
//! header's `index_pos` first, as `aeuav_io::open` reads a `.bag`).
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    aeuav_fuzz::drain(aeuav_io::Format::Rosbag1, data);
    let options = aeuav_io::OpenOptions::default();
    let bytes = std::io::Cursor::new(data.to_vec());
    if let Ok(mut source) = aeuav_io::ros1bag::from_seekable(bytes, &options) {
        aeuav_fuzz::drain_source(&mut source);
    }
});
