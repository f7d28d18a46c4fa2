//! Any bytes fed to the aedat4 reader give events or an error, never a panic or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let options = aeuav_io::OpenOptions {
        format: Some(aeuav_io::Format::Aedat4),
        geometry: None,
        topic: None,
    };
    let reader = std::io::Cursor::new(data.to_vec());
    let Ok(mut source) = aeuav_io::open_reader(reader, std::path::Path::new("fuzz.aedat4"), &options) else {
        return;
    };
    let mut events = fsft_core::EventBuffer::default();
    let mut triggers = Vec::new();
    while let Ok(true) = source.read_chunk(&mut events, &mut triggers) {
        events.clear();
        triggers.clear();
    }
});
