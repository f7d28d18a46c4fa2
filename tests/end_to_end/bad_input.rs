//! Bad input gives an error that names the problem, the place and the file; never a panic.

use std::io::Write;

use aeuav_io::{ErrorKind, Location, OpenOptions};
use aeuav_tests::{read_all, real_data_dir};

fn write_temp(dir: &tempfile::TempDir, name: &str, bytes: &[u8]) -> std::path::PathBuf {
    let path = dir.path().join(name);
    std::fs::File::create(&path)
        .unwrap()
        .write_all(bytes)
        .unwrap();
    path
}

#[test]
fn truncated_files_report_the_offset_and_the_events_before() {
    let dir = tempfile::tempdir().unwrap();
    let real = real_data_dir();
    // Cuts fall inside a word: EVT3 headers are 225 bytes, EVT2 166, DAT 65 + 2.
    for (name, cut) in [
        ("faery/evt3.raw", 1_000_000),
        ("faery/evt2.raw", 100_003),
        ("faery/gen4.dat", 80_005),
    ] {
        let bytes = std::fs::read(real.join(name)).unwrap();
        let path = write_temp(&dir, "cut.bin", &bytes[..cut]);
        // The content (its `% ` header) tells the format, whatever the name.
        let err = read_all(&path, &OpenOptions::default()).unwrap_err();
        assert!(
            matches!(err.kind, ErrorKind::Truncated { .. }),
            "{name}: {err}"
        );
        assert!(
            matches!(err.location, Location::Byte(b) if b < cut as u64 && b + 8 > cut as u64),
            "{name}: {err}"
        );
        assert!(err.events_before > 0, "{name}: {err}");
        let text = err.to_string();
        assert!(
            text.contains("cut.bin") && text.contains("at byte"),
            "{text}"
        );
    }
    let mcap = std::fs::read(real.join("event_camera_py/test_events_1.mcap")).unwrap();
    let path = write_temp(&dir, "cut.mcap", &mcap[..mcap.len() / 2]);
    assert!(read_all(&path, &OpenOptions::default()).is_err());
}

#[test]
fn a_header_that_lies_about_geometry_is_caught() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(real_data_dir().join("faery/evt3.raw")).unwrap();
    let text =
        String::from_utf8_lossy(&bytes[..225]).replace("geometry 1280x720", "geometry 640x480");
    let mut lying = text.into_bytes();
    lying.extend_from_slice(&bytes[225..]);
    let path = write_temp(&dir, "lying.raw", &lying);
    let err = read_all(&path, &OpenOptions::default()).unwrap_err();
    assert!(
        matches!(err.kind, ErrorKind::OutsideGeometry { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("640x480"), "{err}");
}

#[test]
fn corrupt_words_and_unknown_formats_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let mut raw = b"% evt 3.0\n% geometry 1280x720\n% end\n".to_vec();
    // TIME_HIGH 0, TIME_LOW 0, ADDR_X 0, ADDR_X 0x234, then a word of the undefined type 0xB.
    raw.extend_from_slice(&[0x00, 0x80, 0x00, 0x60, 0x00, 0x20, 0x34, 0x22, 0xFF, 0xBF]);
    let path = write_temp(&dir, "corrupt.raw", &raw);
    let err = read_all(&path, &OpenOptions::default()).unwrap_err();
    assert!(
        matches!(err.kind, ErrorKind::CorruptWord { word: 0xBFFF, .. }),
        "{err}"
    );
    assert_eq!(err.location, Location::Byte(36 + 8));
    assert_eq!(err.events_before, 2);

    let path = write_temp(&dir, "mystery.bin", b"\x00\x01\x02\x03 not events");
    let err = aeuav_io::open(&path, &OpenOptions::default())
        .err()
        .unwrap();
    assert!(matches!(err.kind, ErrorKind::UnknownFormat { .. }), "{err}");
    assert!(err.to_string().contains("mystery.bin"));

    // 0 bytes is refused alike in every format (a header with no events is an empty stream).
    let path = write_temp(&dir, "empty.raw", b"");
    let err = read_all(&path, &OpenOptions::default()).unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Empty), "{err}");
    assert!(err.to_string().contains("empty.raw"), "{err}");
}

#[test]
fn an_mcap_without_event_topics_is_refused_with_its_topics() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("other.mcap");
    let mut writer = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    let schema = writer
        .add_schema("std_msgs/msg/String", "ros2msg", b"string data")
        .unwrap();
    let channel = writer
        .add_channel(
            schema,
            "/chatter",
            "cdr",
            &std::collections::BTreeMap::default(),
        )
        .unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: channel,
        sequence: 0,
        log_time: 0,
        publish_time: 0,
    };
    writer
        .write_to_known_channel(&header, &[0, 1, 0, 0, 1, 0, 0, 0, 0])
        .unwrap();
    writer.finish().unwrap();
    drop(writer);
    let err = aeuav_io::open(&path, &OpenOptions::default())
        .err()
        .unwrap();
    assert!(matches!(err.kind, ErrorKind::NoEventTopic { .. }), "{err}");
    assert!(err.to_string().contains("/chatter"), "{err}");
}

#[test]
fn an_mcap_record_claiming_exabytes_is_an_error_not_an_allocation() {
    // Found by the mcap fuzz target: a corrupt length made the reader try to allocate it.
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = aeuav_io::format::MCAP_MAGIC.to_vec();
    bytes.push(0x01); // Header record
    bytes.extend_from_slice(&(1u64 << 62).to_le_bytes());
    bytes.extend_from_slice(&[0; 64]);
    bytes.extend_from_slice(aeuav_io::format::MCAP_MAGIC);
    let path = write_temp(&dir, "huge.mcap", &bytes);
    let err = read_all(&path, &OpenOptions::default()).unwrap_err();
    assert!(matches!(err.kind, ErrorKind::OverLimit(_)), "{err}");
    let reader = std::io::Cursor::new(bytes);
    assert!(
        aeuav_io::open_reader(
            reader,
            std::path::Path::new("huge.mcap"),
            &OpenOptions::default()
        )
        .is_err()
    );
}
