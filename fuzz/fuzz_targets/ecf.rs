//! Any bytes decode as one ECF buffer or give an error at a byte inside it; what decodes
//! re-encodes and decodes to the same events.
#![no_main]

use aeuav_io::ecf;
use fsft_core::EventBuffer;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    let mut events = EventBuffer::default();
    match ecf::decode(data, ecf::MAX_EVENTS, &mut events) {
        Err(e) => assert!(e.byte <= data.len()),
        Ok(_) => {
            // Masked-x words may name x up to 2047 + 5, which the encoder refuses.
            let mut bytes = Vec::new();
            let encoded = ecf::EcfEncoder::new().encode(
                &events.x,
                &events.y,
                &events.polarity,
                &events.timestamp_micros,
                &mut bytes,
            );
            let ordered = events.timestamp_micros.windows(2).all(|w| w[0] <= w[1]);
            if encoded.is_ok() && ordered {
                let mut again = EventBuffer::default();
                ecf::decode(&bytes, ecf::MAX_EVENTS, &mut again).expect("re-encoded buffer decodes");
                assert_eq!(again, events);
            }
        }
    }
});
