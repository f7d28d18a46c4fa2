//! Every HDF5 fixture of `../shared/data/derived/hdf5` decodes to the counts, sums, attributes,
//! seek tables and ECF modes its README (`expected.json`) gives, and re-encoding each ECF file's
//! events gives its stored chunks byte for byte.

use std::path::PathBuf;

use aeuav_io::ecf::{self, EcfEncoder};
use aeuav_io::hdf5::labels::LabelReader;
use aeuav_io::hdf5::writer::{Compression, Hdf5Writer};
use aeuav_io::hdf5::{
    Hdf5Layout, Hdf5Options, Hdf5Reader, PROPHESEE_EVENTS, PROPHESEE_LABELS, StoredChunks,
};
use aeuav_io::{ErrorKind, EventSource, Location, OpenOptions, WriteOptions};
use aeuav_tests::{read_all, real_data_dir};
use serde_json::Value;

fn hdf5_dir() -> PathBuf {
    real_data_dir().join("../derived/hdf5")
}

fn expected() -> Vec<Value> {
    let text = std::fs::read_to_string(hdf5_dir().join("expected.json")).unwrap();
    serde_json::from_str::<Value>(&text)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

fn int(v: &Value, key: &str) -> i128 {
    v[key]
        .as_i64()
        .map(i128::from)
        .or_else(|| v[key].as_u64().map(i128::from))
        .unwrap()
}

#[test]
fn every_fixture_decodes_to_its_readme_values() {
    for e in expected() {
        let name = e["file"].as_str().unwrap();
        let path = hdf5_dir().join(name);
        let (events, triggers) = read_all(&path, &OpenOptions::default()).unwrap();
        assert_eq!(events.len() as i128, int(&e, "events"), "{name}");
        let sum = |c: &[u16]| c.iter().map(|&v| i128::from(v)).sum::<i128>();
        let sum_t: i128 = events.timestamp_micros.iter().map(|&t| i128::from(t)).sum();
        assert_eq!(sum_t, int(&e, "sum_t"), "{name} sum t");
        assert_eq!(sum(&events.x), int(&e, "sum_x"), "{name} sum x");
        assert_eq!(sum(&events.y), int(&e, "sum_y"), "{name} sum y");
        let on: i128 = events.polarity.iter().map(|&p| i128::from(p == 1)).sum();
        assert_eq!(
            (on, events.len() as i128 - on),
            (int(&e, "on"), int(&e, "off")),
            "{name}"
        );
        assert_eq!(
            i128::from(events.timestamp_micros[0]),
            int(&e, "t_first"),
            "{name}"
        );
        assert_eq!(
            i128::from(*events.timestamp_micros.last().unwrap()),
            int(&e, "t_last"),
            "{name}"
        );
        assert!(triggers.is_empty(), "{name}");
        let source = aeuav_io::open(&path, &OpenOptions::default()).unwrap();
        let header = &source.info().header;
        if let Some(attributes) = e["root_attributes"].as_object() {
            for (k, v) in attributes {
                let found = header.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
                assert_eq!(found, v.as_str(), "{name} attribute {k}");
            }
            let g = source.info().geometry.unwrap();
            let geometry = attributes["geometry"].as_str().unwrap();
            assert_eq!(format!("{}x{}", g.width, g.height), geometry, "{name}");
        }
    }
}

#[test]
fn seek_tables_match_and_seeking_reaches_the_first_later_event() {
    for e in expected() {
        let name = e["file"].as_str().unwrap();
        let path = hdf5_dir().join(name);
        let (all, _) = read_all(&path, &OpenOptions::default()).unwrap();
        let mut reader = Hdf5Reader::open(&path, &Hdf5Options::default()).unwrap();
        let t_first = all.timestamp_micros[0];
        if e["layout"] == "dsec" {
            // ms_to_idx: entry k is the first event at or after k ms of the relative time.
            let table = reader.seek_table();
            assert_eq!(table.len() as i128, int(&e, "ms_to_idx_len"), "{name}");
            let t_offset = e["t_offset"].as_i64().unwrap();
            let head: Vec<u64> = e["ms_to_idx_head"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .collect();
            for (k, &index) in head.iter().enumerate() {
                assert_eq!(table[k], (index, k as i64 * 1000 + t_offset), "{name}");
            }
        } else {
            // Entry 0 of /CD/indexes (ts -1) is not a seek point.
            let entries = int(&e["indexes"], "entries") as usize;
            assert_eq!(reader.seek_table().len(), entries - 1, "{name}");
            let first = &e["indexes"]["first"][1];
            assert_eq!(
                reader.seek_table()[0],
                (
                    first[0].as_u64().unwrap(),
                    first[1].as_i64().unwrap() + t_first
                )
            );
        }
        let last_t = *all.timestamp_micros.last().unwrap();
        assert_eq!(
            reader.time_span().unwrap(),
            Some((t_first, last_t)),
            "{name} span"
        );
        for target in [
            t_first - 10,
            t_first,
            t_first + 1999,
            t_first + 2000,
            i64::midpoint(t_first, last_t),
            last_t,
            last_t + 1,
        ] {
            assert!(EventSource::seek_micros(&mut reader, target).unwrap());
            let mut events = fsft_core::EventBuffer::default();
            let mut triggers = Vec::new();
            let got = reader.read_chunk(&mut events, &mut triggers).unwrap();
            let want = all.timestamp_micros.partition_point(|&t| t < target);
            if want == all.len() {
                assert!(!got || events.is_empty(), "{name} past the end");
                continue;
            }
            assert_eq!(
                events.timestamp_micros[0], all.timestamp_micros[want],
                "{name} seek {target}"
            );
            assert_eq!(events.x[0], all.x[want], "{name} seek {target}");
            let n = events.len().min(all.len() - want);
            assert_eq!(
                &events.x[..n],
                &all.x[want..want + n],
                "{name} seek {target}"
            );
            // The span is read without moving the reader.
            let at = reader.time_span().unwrap();
            assert_eq!(at, Some((t_first, last_t)));
            let mut next = fsft_core::EventBuffer::default();
            if reader.read_chunk(&mut next, &mut triggers).unwrap() && want + n < all.len() {
                assert_eq!(next.timestamp_micros[0], all.timestamp_micros[want + n]);
            }
        }
    }
}

#[test]
fn labels_round_trip_through_cd_labels_and_explicit_layouts() {
    let dir = tempfile::tempdir().unwrap();
    let path = hdf5_dir().join("evk4_ecf.hdf5");
    let (events, _) = read_all(&path, &OpenOptions::default()).unwrap();
    // A label pattern no chunking can hide: 1 on every third event of the right half.
    let labels: Vec<u8> = (0..events.len())
        .map(|i| u8::from(i % 3 == 0 && events.x[i] >= 640))
        .collect();
    for compression in [Compression::Ecf, Compression::Gzip] {
        let out = dir.path().join(format!("labelled-{compression:?}.hdf5"));
        let file = std::fs::File::create(&out).unwrap();
        let mut writer = Hdf5Writer::new(
            std::io::BufWriter::new(file),
            fsft_core::SensorGeometry::EVK4_HD,
            compression,
            &[],
        )
        .unwrap()
        .with_labels();
        for (start, n) in [(0usize, 5usize), (5, 20_000), (20_005, 279_995)] {
            let packet = events.packet(start..start + n, 0, 1);
            writer.write(&packet, &[]).unwrap();
            writer.write_labels(&labels[start..start + n]).unwrap();
        }
        writer.finish().unwrap();
        let (back, _) = read_all(&out, &OpenOptions::default()).unwrap();
        assert_eq!(back, events);
        let mut reader = LabelReader::open(&out, None).unwrap().expect("has labels");
        assert_eq!(reader.dataset(), PROPHESEE_LABELS);
        assert_eq!(reader.len(), events.len() as u64);
        let mut got = Vec::new();
        while reader.read(&mut got).unwrap() {}
        assert_eq!(got, labels);
        // Named explicitly, and absent from a file without them.
        let layout: Hdf5Layout = "events=/CD/events,labels=/CD/labels".parse().unwrap();
        assert!(LabelReader::open(&out, Some(&layout)).unwrap().is_some());
    }
    assert!(LabelReader::open(&path, None).unwrap().is_none());
    // Labels must cover every event.
    let out = dir.path().join("short.hdf5");
    let file = std::fs::File::create(&out).unwrap();
    let mut writer = Hdf5Writer::new(
        file,
        fsft_core::SensorGeometry::EVK4_HD,
        Compression::Gzip,
        &[],
    )
    .unwrap()
    .with_labels();
    writer.write(&events.packet(0..10, 0, 1), &[]).unwrap();
    writer.write_labels(&labels[..9]).unwrap();
    let error = writer.finish().expect_err("a label short").to_string();
    assert!(error.contains("9 labels for 10 events"), "{error}");
    // A labels dataset of another length than the events is refused at open.
    let layout: Hdf5Layout = "events=/CD/events,labels=/CD/indexes".parse().unwrap();
    let error = LabelReader::open(&path, Some(&layout))
        .expect_err("wrong length")
        .to_string();
    assert!(error.contains("labels for the 300000 events"), "{error}");
}

#[test]
fn ecf_chunks_have_their_modes_and_re_encode_byte_for_byte() {
    for e in expected().into_iter().filter(|e| e["mode"] == "ecf") {
        let name = e["file"].as_str().unwrap();
        let path = hdf5_dir().join(name);
        let mut chunks = StoredChunks::open(&path, PROPHESEE_EVENTS).unwrap();
        let modes: Vec<&str> = e["ecf"]["chunk_modes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|m| m.as_str().unwrap())
            .collect();
        assert_eq!(chunks.len() as usize, modes.len(), "{name}");
        assert_eq!(chunks.filter_ids(), vec![ecf::FILTER_ID]);
        let mut encoder = EcfEncoder::new();
        let (mut stored, mut again) = (Vec::new(), Vec::new());
        let mut total_bytes = 0;
        let mut last_events = 0;
        for (k, mode) in modes.iter().enumerate() {
            assert_eq!(chunks.read(k as u64, &mut stored).unwrap(), 0);
            total_bytes += stored.len();
            let mut events = fsft_core::EventBuffer::default();
            let summary = ecf::decode(&stored, 16_384, &mut events).unwrap();
            assert_eq!(summary.mode.name(), *mode, "{name} chunk {k}");
            last_events = summary.events;
            again.clear();
            encoder
                .encode(
                    &events.x,
                    &events.y,
                    &events.polarity,
                    &events.timestamp_micros,
                    &mut again,
                )
                .unwrap();
            assert_eq!(again.len(), stored.len(), "{name} chunk {k} length");
            if let Some(i) = (0..stored.len()).find(|&i| again[i] != stored[i]) {
                panic!(
                    "{name} chunk {k} ({mode}, {} events) differs first at byte {i} of {}",
                    summary.events,
                    stored.len()
                );
            }
        }
        assert_eq!(
            total_bytes as i128,
            int(&e["ecf"], "stored_bytes"),
            "{name}"
        );
        assert_eq!(
            last_events as i128,
            int(&e["ecf"], "last_chunk_events"),
            "{name}"
        );
    }
}

fn write_hdf5(
    events: &fsft_core::EventBuffer,
    triggers: &[aeuav_io::Trigger],
    geometry: fsft_core::SensorGeometry,
    compression: Compression,
    path: &std::path::Path,
) {
    let mut options = WriteOptions::new(geometry);
    options.hdf5_compression = compression;
    let mut sink = aeuav_io::create(path, &options).unwrap();
    // Several writes of uneven size: chunking must not depend on them.
    let mut start = 0;
    for (i, n) in [1usize, 7, 16_383, 40_000].into_iter().cycle().enumerate() {
        if start >= events.len() {
            break;
        }
        let end = (start + n).min(events.len());
        let packet = events.packet(
            start..end,
            events.timestamp_micros[start],
            events.timestamp_micros[end - 1],
        );
        let edges = if i == 0 { triggers } else { &[] };
        sink.write(&packet, edges).unwrap();
        start = end;
    }
    sink.finish().unwrap();
}

#[test]
fn every_fixture_round_trips_through_our_writer_evt3_and_mcap() {
    let dir = tempfile::tempdir().unwrap();
    for e in expected() {
        let name = e["file"].as_str().unwrap();
        let path = hdf5_dir().join(name);
        let (events, _) = read_all(&path, &OpenOptions::default()).unwrap();
        let geometry = aeuav_io::open(&path, &OpenOptions::default())
            .unwrap()
            .info()
            .geometry
            .unwrap_or(fsft_core::SensorGeometry {
                width: 1280,
                height: 720,
            });
        for (compression, ext) in [
            (Compression::Ecf, "ecf.hdf5"),
            (Compression::Gzip, "gzip.h5"),
            (Compression::None, "plain.h5"),
        ] {
            let out = dir.path().join(format!("{name}.{ext}"));
            write_hdf5(&events, &[], geometry, compression, &out);
            let (back, _) = read_all(&out, &OpenOptions::default()).unwrap();
            assert_eq!(back, events, "{name} through {ext}");
        }
        for ext in ["raw", "mcap"] {
            let out = dir.path().join(format!("{name}.{ext}"));
            let mut sink = aeuav_io::create(&out, &WriteOptions::new(geometry)).unwrap();
            sink.write(&events.as_packet(), &[]).unwrap();
            sink.finish().unwrap();
            let (back, _) = read_all(&out, &OpenOptions::default()).unwrap();
            assert_eq!(back, events, "{name} through {ext}");
        }
    }
}

#[test]
fn our_ecf_files_have_the_reference_chunks_and_indexes() {
    let dir = tempfile::tempdir().unwrap();
    for e in expected()
        .into_iter()
        .filter(|e| e["layout"] == "prophesee")
    {
        let name = e["file"].as_str().unwrap();
        let path = hdf5_dir().join(name);
        let (events, _) = read_all(&path, &OpenOptions::default()).unwrap();
        let geometry = aeuav_io::open(&path, &OpenOptions::default())
            .unwrap()
            .info()
            .geometry
            .unwrap();
        let out = dir.path().join(format!("{name}.ours.hdf5"));
        let compression = if e["mode"] == "ecf" {
            Compression::Ecf
        } else {
            Compression::Gzip
        };
        write_hdf5(&events, &[], geometry, compression, &out);
        let mut theirs_index = StoredChunks::open(&path, "/CD/indexes").unwrap();
        let mut ours_index = StoredChunks::open(&out, "/CD/indexes").unwrap();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        theirs_index.read(0, &mut a).unwrap();
        ours_index.read(0, &mut b).unwrap();
        let entries = int(&e["indexes"], "entries") as usize * 16;
        assert_eq!(&b[..entries], &a[..entries], "{name} /CD/indexes");
        let ours = Hdf5Reader::open(&out, &Hdf5Options::default()).unwrap();
        let header = &ours.info().header;
        let offset = header
            .iter()
            .find(|(k, _)| k == "indexes_offset")
            .map(|(_, v)| v.clone());
        assert_eq!(
            offset.as_deref(),
            e["indexes"]["offset_attr"].as_str(),
            "{name}"
        );
        if e["mode"] != "ecf" {
            continue;
        }
        let mut theirs = StoredChunks::open(&path, PROPHESEE_EVENTS).unwrap();
        let mut mine = StoredChunks::open(&out, PROPHESEE_EVENTS).unwrap();
        assert_eq!(mine.len(), theirs.len());
        for k in 0..theirs.len() {
            theirs.read(k, &mut a).unwrap();
            mine.read(k, &mut b).unwrap();
            assert!(a == b, "{name} chunk {k}");
        }
    }
}

#[test]
fn triggers_round_trip_through_ext_trigger() {
    let dir = tempfile::tempdir().unwrap();
    let geometry = fsft_core::SensorGeometry {
        width: 640,
        height: 480,
    };
    let mut events = fsft_core::EventBuffer::default();
    for i in 0..50_000u32 {
        events.push_raw(
            (i % 640) as u16,
            (i / 640 % 480) as u16,
            i64::from(i) * 3 + 100,
            (i % 2) as u8,
        );
    }
    let triggers: Vec<aeuav_io::Trigger> = (0..20_000)
        .map(|i| aeuav_io::Trigger {
            timestamp_micros: 100 + i * 7,
            channel: (i % 3) as u8,
            value: (i % 2) as u8,
        })
        .collect();
    let out = dir.path().join("triggers.hdf5");
    write_hdf5(&events, &triggers, geometry, Compression::Ecf, &out);
    let (back, back_triggers) = read_all(&out, &OpenOptions::default()).unwrap();
    assert_eq!(back, events);
    assert_eq!(back_triggers, triggers);
}

/// The error each kind of bad HDF5 input gives (the README's bad-input table).
#[test]
fn bad_hdf5_inputs_name_the_file_dataset_and_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let ecf_bytes = std::fs::read(hdf5_dir().join("evk4_ecf.hdf5")).unwrap();
    let message = |path: &std::path::Path, options: &OpenOptions| match read_all(path, options) {
        Ok(_) => panic!("{} read without error", path.display()),
        Err(e) => e.to_string(),
    };
    let truncated = dir.path().join("truncated.hdf5");
    std::fs::write(&truncated, &ecf_bytes[..700_000]).unwrap();
    let text = message(&truncated, &OpenOptions::default());
    assert!(
        text.contains(
            "run past the end of the 700000-byte file in chunk 11 of /CD/events at file byte 695901"
        ),
        "{text}"
    );

    let mut corrupt = ecf_bytes.clone();
    corrupt[20_000] ^= 0xFF;
    corrupt[20_001] ^= 0x5A;
    let corrupt_path = dir.path().join("corrupt.hdf5");
    std::fs::write(&corrupt_path, &corrupt).unwrap();
    let text = message(&corrupt_path, &OpenOptions::default());
    assert!(text.starts_with("corrupt chunk: time run of 2 events where only 1 remain in chunk 0 of /CD/events at file byte 23090"), "{text}");
    assert!(text.ends_with("corrupt.hdf5"), "{text}");

    let mut unknown = std::fs::read(hdf5_dir().join("evk4_gzip.hdf5")).unwrap();
    let name = unknown.windows(8).position(|w| w == b"deflate\0").unwrap();
    unknown[name - 8..name - 6].copy_from_slice(&0x1234u16.to_le_bytes());
    let unknown_path = dir.path().join("unknown_filter.hdf5");
    std::fs::write(&unknown_path, &unknown).unwrap();
    let text = message(&unknown_path, &OpenOptions::default());
    assert!(
        text.contains("filter 4660 (\"deflate\") is not supported"),
        "{text}"
    );
    assert!(text.contains("in chunk 0 of /CD/events"), "{text}");

    let dsec = hdf5_dir().join("evk4_dsec.h5");
    let layout = |text: &str| OpenOptions {
        hdf5_layout: Some(text.parse().unwrap()),
        ..OpenOptions::default()
    };
    let text = message(&dsec, &layout("prophesee"));
    assert!(
        text.starts_with("hdf5 /CD/events: cannot open the dataset"),
        "{text}"
    );
    let text = message(
        &dsec,
        &layout("x=/events/x,y=/events/y,t=/ms_to_idx,p=/events/p"),
    );
    assert!(
        text.starts_with("not an event file: /ms_to_idx: 883 elements where /events/x has 300000"),
        "{text}"
    );
    assert!(
        text.contains("--hdf5-layout x=/events/x,y=/events/y,t=/events/t,p=/events/p"),
        "{text}"
    );
    let text = message(
        &dsec,
        &layout("x=/events/x,y=/events/y,t=/events/t,p=/t_offset"),
    );
    assert!(
        text.starts_with("not an event file: /t_offset: 1 elements where /events/x has 300000"),
        "{text}"
    );
}

#[test]
fn explicit_column_layout_reads_what_the_guess_reads() {
    let dsec = hdf5_dir().join("evk4_dsec.h5");
    let (guessed, _) = read_all(&dsec, &OpenOptions::default()).unwrap();
    let layout = "x=events/x,y=events/y,t=events/t,p=events/p,t_offset=t_offset,unit=us"
        .parse()
        .unwrap();
    let options = OpenOptions {
        hdf5_layout: Some(layout),
        ..OpenOptions::default()
    };
    let (named, _) = read_all(&dsec, &options).unwrap();
    assert_eq!(named, guessed);
    // In milliseconds every time (and the offset) is a thousand times larger.
    let layout = "x=events/x,y=events/y,t=events/t,p=events/p,t_offset=t_offset,unit=ms"
        .parse()
        .unwrap();
    let options = OpenOptions {
        hdf5_layout: Some(layout),
        ..OpenOptions::default()
    };
    let (ms, _) = read_all(&dsec, &options).unwrap();
    assert!(
        ms.timestamp_micros
            .iter()
            .zip(&guessed.timestamp_micros)
            .all(|(&a, &b)| a == b * 1000)
    );
}

#[test]
fn a_ros2_bag_folder_reads_as_its_mcap() {
    let folder = real_data_dir().join("event_camera_py/test_events_2");
    let (from_folder, _) = read_all(&folder, &OpenOptions::default()).unwrap();
    let (from_file, _) = read_all(
        &folder.join("test_events_2_0.mcap"),
        &OpenOptions::default(),
    )
    .unwrap();
    assert!(!from_folder.is_empty());
    assert_eq!(from_folder, from_file);
    let source = aeuav_io::open(&folder, &OpenOptions::default()).unwrap();
    assert_eq!(source.info().path.as_deref(), Some(folder.as_path()));
}

/// A fault in the second file of a bag folder names that file and its byte, not the folder; a
/// metadata file over the limit is refused before it is read.
#[test]
fn a_ros2_bag_folder_names_the_file_at_fault() {
    let mcap =
        std::fs::read(real_data_dir().join("event_camera_py/test_events_2/test_events_2_0.mcap"))
            .unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.mcap"), &mcap).unwrap();
    std::fs::write(dir.path().join("b.mcap"), &mcap[..mcap.len() * 9 / 10]).unwrap();
    let metadata = dir.path().join(aeuav_io::rosbag::METADATA_FILE);
    std::fs::write(
        &metadata,
        "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n    - a.mcap\n    - b.mcap\n",
    )
    .unwrap();
    let err = read_all(dir.path(), &OpenOptions::default()).unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Truncated { .. }), "{err}");
    assert_eq!(
        err.path.as_deref(),
        Some(dir.path().join("b.mcap").as_path()),
        "{err}"
    );
    assert!(matches!(err.location, Location::Byte(b) if b > 0), "{err}");

    std::fs::File::create(&metadata)
        .unwrap()
        .set_len(aeuav_io::rosbag::MAX_METADATA_BYTES + 1)
        .unwrap();
    let err = read_all(dir.path(), &OpenOptions::default()).unwrap_err();
    let ErrorKind::OverLimit(limit) = &err.kind else {
        panic!("{err}")
    };
    assert_eq!(limit.limit_name, "aeuav_io::rosbag::MAX_METADATA_BYTES");
    assert_eq!(err.path.as_deref(), Some(metadata.as_path()), "{err}");
}

/// Corrupted metadata and chunks (bytes flipped, files cut), as a fuzzer would make them, give
/// events or an error: never a panic. (The cargo-fuzz targets `hdf5` and `ecf` do the same
/// open-endedly.)
#[test]
fn mutated_hdf5_files_never_panic() {
    let original = std::fs::read(hdf5_dir().join("gen3_dot_ecf.hdf5")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mutated.hdf5");
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let first_chunk = 11_000; // metadata sits before the first chunk in OpenEB's files
    for round in 0..400 {
        let mut bytes = original.clone();
        for _ in 0..=next() % 4 {
            let at = if round % 2 == 0 {
                (next() % first_chunk) as usize
            } else {
                (next() % bytes.len() as u64) as usize
            };
            bytes[at] ^= (next() % 255 + 1) as u8;
        }
        if round % 7 == 0 {
            bytes.truncate((next() % bytes.len() as u64) as usize);
        }
        std::fs::write(&path, &bytes).unwrap();
        let outcome = std::panic::catch_unwind(|| {
            read_all(&path, &OpenOptions::default()).map(|(e, _)| e.len())
        });
        assert!(outcome.is_ok(), "round {round} panicked");
    }
}
