//! What every fuzz target does: open the bytes as one format and read to the end or the first
//! error. A panic, a hang or an allocation past the RSS limit is a finding.

/// Reads all of `data` as `format`, discarding events and errors.
pub fn drain(format: aeuav_io::Format, data: &[u8]) {
    let options = aeuav_io::OpenOptions { format: Some(format), ..Default::default() };
    let reader = std::io::Cursor::new(data.to_vec());
    let Ok(mut source) = aeuav_io::open_reader(reader, std::path::Path::new("fuzz"), &options) else {
        return;
    };
    drain_source(source.as_mut());
}

/// Reads `source` to the end or the first error, discarding events and errors.
pub fn drain_source(source: &mut dyn aeuav_io::EventSource) {
    let mut events = fsft_core::EventBuffer::default();
    let mut triggers = Vec::new();
    while let Ok(true) = source.read_chunk(&mut events, &mut triggers) {
        events.clear();
        triggers.clear();
    }
}

/// Reads all of `data` as an IMU stream (CSV, AEDAT4 `IMUS` or MCAP `sensor_msgs/msg/Imu`, by
/// content), discarding samples and errors.
pub fn drain_imu(data: &[u8]) {
    let reader = std::io::Cursor::new(data.to_vec());
    let options = aeuav_io::ImuReadOptions::default();
    let Ok(Some(mut source)) = aeuav_io::imu::open_imu_reader(reader, &options) else {
        return;
    };
    let mut samples = Vec::new();
    while let Ok(true) = source.read_chunk(&mut samples) {
        samples.clear();
    }
}
