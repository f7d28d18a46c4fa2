//! Differential: any EVT 3.0 words decode to the same events, triggers and first fault on the
//! block loop (AVX2), the scalar loop and the reference, wherever the stream is cut. The first
//! byte picks the geometry check and a cut; the rest is the word stream.
#![no_main]

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let Some((&control, words)) = data.split_first() else {
        return;
    };
    let geometry = (control & 1 != 0).then_some(fsft_core::SensorGeometry::EVK4_HD);
    let cut = usize::from(control >> 1) * words.len() / 128;
    aeuav_io::evt3::assert_every_path_agrees(words, &[cut], geometry);
});
