//! Decoding throughput on the real recordings, in events/s: the file bytes sit in memory (loaded
//! outside the timed part), so this measures the decoder, not the disk.
//!
//! The target of the foundation issue: EVT 3.0 on `faery/evt3.raw` at ≥ 150 Mev/s on one core.

use std::io::Cursor;
use std::path::Path;

use aeuav_io::{OpenOptions, PacketSpan, Packetizer};
use divan::counter::ItemsCount;
use divan::{Bencher, black_box};
use fsft_core::EventBuffer;

fn main() {
    divan::main();
}

fn count_events(bytes: &'static [u8]) -> usize {
    decode(bytes)
}

/// Decodes every event of `bytes` (read in place: no copy is timed) (format recognised from the content), reusing one buffer.
fn decode(bytes: &'static [u8]) -> usize {
    let reader = Cursor::new(bytes);
    let mut source = aeuav_io::open_reader(reader, Path::new("bench"), &OpenOptions::default())
        .expect("a real recording");
    let (mut events, mut triggers) = (EventBuffer::with_capacity(1 << 17), Vec::new());
    let mut total = 0;
    while source
        .read_chunk(&mut events, &mut triggers)
        .expect("decodes")
    {
        total += events.len();
        black_box(&events);
        events.clear();
        triggers.clear();
    }
    total
}

fn bench_file(bencher: Bencher<'_, '_>, relative: &str) {
    let bytes = aeuav_benches::real_file(relative);
    let n = count_events(bytes);
    bencher
        .counter(ItemsCount::new(n))
        .bench(|| decode(black_box(bytes)));
}

#[divan::bench]
fn evt3_faery_evk4(bencher: Bencher<'_, '_>) {
    bench_file(bencher, "faery/evt3.raw");
}

#[divan::bench]
fn evt3_vectors_gen41(bencher: Bencher<'_, '_>) {
    bench_file(bencher, "expelliarmus/evt3_sample.raw");
}

#[divan::bench]
fn evt2_gen31(bencher: Bencher<'_, '_>) {
    bench_file(bencher, "expelliarmus/evt2_sample.raw");
}

#[divan::bench]
fn dat_gen4(bencher: Bencher<'_, '_>) {
    bench_file(bencher, "faery/gen4.dat");
}

#[divan::bench]
fn mcap_evt3_zstd(bencher: Bencher<'_, '_>) {
    bench_file(bencher, "event_camera_py/test_events_1.mcap");
}

#[divan::bench]
fn mcap_libcaer_cmp(bencher: Bencher<'_, '_>) {
    bench_file(
        bencher,
        "event_camera_py/test_events_2/test_events_2_0.mcap",
    );
}

#[divan::bench]
fn aedat4_lz4(bencher: Bencher<'_, '_>) {
    bench_file(bencher, "faery/davis346.aedat4");
}

/// Cutting the EVK4 recording into 120 Hz packets, decode included.
#[divan::bench]
fn packetize_evt3_120hz(bencher: Bencher<'_, '_>) {
    let bytes = aeuav_benches::real_file("faery/evt3.raw");
    let n = count_events(bytes);
    bencher.counter(ItemsCount::new(n)).bench(|| {
        let reader = Cursor::new(bytes);
        let mut source = aeuav_io::open_reader(reader, Path::new("bench"), &OpenOptions::default())
            .expect("opens");
        let mut packets =
            Packetizer::new(source.as_mut(), PacketSpan::rate(120.0)).expect("valid rate");
        let mut total = 0;
        while let Some(packet) = packets.next_packet().expect("decodes") {
            total += packet.len();
        }
        total
    });
}

/// The stored ECF chunks of an HDF5 fixture (`../shared/data/derived/hdf5`), read outside the
/// timed part.
fn ecf_chunks(name: &str) -> Vec<Vec<u8>> {
    let path = aeuav_benches::derived_path(&format!("hdf5/{name}"));
    let mut chunks = aeuav_io::hdf5::StoredChunks::open(&path, aeuav_io::hdf5::PROPHESEE_EVENTS)
        .expect("fixture");
    (0..chunks.len())
        .map(|k| {
            let mut bytes = Vec::new();
            chunks.read(k, &mut bytes).expect("chunk");
            bytes
        })
        .collect()
}

fn bench_ecf(bencher: Bencher<'_, '_>, name: &str) {
    let chunks = ecf_chunks(name);
    let mut events = EventBuffer::with_capacity(aeuav_io::ecf::MAX_EVENTS);
    let n: usize = chunks
        .iter()
        .map(|c| {
            events.clear();
            aeuav_io::ecf::decode(c, aeuav_io::ecf::MAX_EVENTS, &mut events)
                .expect("decodes")
                .events
        })
        .sum();
    bencher.counter(ItemsCount::new(n)).bench_local(|| {
        let mut total = 0;
        for c in &chunks {
            events.clear();
            total += aeuav_io::ecf::decode(black_box(c), aeuav_io::ecf::MAX_EVENTS, &mut events)
                .expect("decodes")
                .events;
            black_box(&events);
        }
        total
    });
}

/// ECF chunk decoding on the EVK4 recording's first 300,000 events (every chunk P24): compare per
/// event with `evt3_faery_evk4`, the same scene (target: within 2×).
#[divan::bench]
fn hdf5_ecf_chunks_evk4(bencher: Bencher<'_, '_>) {
    bench_ecf(bencher, "evk4_ecf.hdf5");
}

/// ECF chunk decoding, masked-x and P24 chunks (dense Gen3 sparklers).
#[divan::bench]
fn hdf5_ecf_chunks_gen3_masked(bencher: Bencher<'_, '_>) {
    bench_ecf(bencher, "gen3_sparklers_ecf.hdf5");
}

/// ECF chunk decoding, P12 chunks (Gen4.1 street).
#[divan::bench]
fn hdf5_ecf_chunks_gen41_p12(bencher: Bencher<'_, '_>) {
    bench_ecf(bencher, "gen41_street_ecf.hdf5");
}

/// Every event of an HDF5 fixture through the reader from its file (metadata, chunk reads,
/// decoding).
fn bench_hdf5_file(bencher: Bencher<'_, '_>, name: &str) {
    let path = aeuav_benches::derived_path(&format!("hdf5/{name}"));
    bencher.counter(ItemsCount::new(300_000usize)).bench(|| {
        let mut source = aeuav_io::open(&path, &OpenOptions::default()).expect("opens");
        let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
        let mut total = 0;
        while source
            .read_chunk(&mut events, &mut triggers)
            .expect("decodes")
        {
            total += events.len();
            events.clear();
        }
        total
    });
}

/// The whole HDF5 reader from a file: container metadata, chunk reads, ECF decoding.
#[divan::bench]
fn hdf5_ecf_file_evk4(bencher: Bencher<'_, '_>) {
    bench_hdf5_file(bencher, "evk4_ecf.hdf5");
}

/// The gzip Prophesee file through the reader (deflate dominates).
#[divan::bench]
fn hdf5_gzip_file_evk4(bencher: Bencher<'_, '_>) {
    bench_hdf5_file(bencher, "evk4_gzip.hdf5");
}
