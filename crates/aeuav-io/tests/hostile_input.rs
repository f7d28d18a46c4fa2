//! Hostile and degenerate inputs, made in the test: every refusal names its limit, its value,
//! the file and the byte (or line); empty files are refused alike in every format; header-only
//! files are an empty result alike; a truncated real MCAP gives its intact messages, then the
//! offset of the cut, in a message without escapes or build paths.

use std::path::{Path, PathBuf};

use aeuav_io::{Error, ErrorKind, EventSource, Location, OpenOptions, WriteOptions};
use fsft_core::{Event, EventBuffer, Polarity, SensorGeometry};

fn real(path: &str) -> PathBuf {
    let dir = std::env::var_os("AEUAV_REAL_DATA").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real"),
        PathBuf::from,
    );
    dir.join(path)
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("a test file is written");
    path
}

/// Every event of `source`, or the first error and the events before it.
fn drain(mut source: Box<dyn EventSource>) -> (EventBuffer, Option<Error>) {
    let mut events = EventBuffer::default();
    loop {
        match source.read_chunk(&mut events, &mut Vec::new()) {
            Ok(true) => {}
            Ok(false) => return (events, None),
            Err(e) => return (events, Some(e)),
        }
    }
}

fn read(path: &Path) -> Result<EventBuffer, Error> {
    let (events, error) = drain(aeuav_io::open(path, &OpenOptions::default())?);
    error.map_or(Ok(events), Err)
}

fn assert_over_limit(err: &Error, limit_name: &str, path: &Path) {
    let text = err.to_string();
    assert!(
        matches!(err.kind, ErrorKind::OverLimit(_)),
        "not a limit: {text}"
    );
    assert!(text.contains(limit_name), "limit not named: {text}");
    assert!(
        text.contains(&path.display().to_string()),
        "file not named: {text}"
    );
    assert!(
        matches!(err.location, Location::Byte(_)),
        "no byte offset: {text}"
    );
}

#[test]
fn a_csv_line_over_the_limit_is_refused_at_its_line_and_byte() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = b"t,x,y,p\n0,1,2,1\n".to_vec();
    bytes.extend(std::iter::repeat_n(
        b'9',
        aeuav_io::csv::MAX_LINE_BYTES + 10,
    ));
    let path = write(dir.path(), "long.csv", &bytes);
    let err = read(&path).unwrap_err();
    assert_over_limit(&err, "aeuav_io::csv::MAX_LINE_BYTES", &path);
    assert_eq!(err.location, Location::Byte(16));
    assert!(err.to_string().contains("CSV line 3"), "{err}");
}

#[test]
fn a_csv_without_line_breaks_is_refused_at_its_first_line() {
    // What `/dev/zero` read as CSV looks like.
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "zeros.csv", &vec![0; 1 << 20]);
    let err = read(&path).unwrap_err();
    assert_over_limit(&err, "aeuav_io::csv::MAX_LINE_BYTES", &path);
    assert_eq!(err.location, Location::Byte(0));
}

#[test]
fn a_byte_order_mark_before_the_csv_header_is_read_past() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "excel.csv",
        "\u{feff}t,x,y,p\r\n1,2,3,1\r\n2,4,5,0\r\n".as_bytes(),
    );
    let events = read(&path).unwrap();
    assert_eq!(events.len(), 2);
    // Found by content as well, whatever the extension.
    let path = write(
        dir.path(),
        "excel.dump",
        "\u{feff}t,x,y,p\n1,2,3,1\n".as_bytes(),
    );
    assert_eq!(read(&path).unwrap().len(), 1);
}

#[test]
fn unsorted_csv_times_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = write(
        dir.path(),
        "unsorted.csv",
        b"t,x,y,p\n5,1,1,1\n5,2,2,0\n3,1,1,1\n",
    );
    let err = read(&path).unwrap_err();
    assert_eq!(err.location, Location::Line(4));
    assert_eq!(err.events_before, 2);
    assert!(
        err.to_string().contains("before the previous event's 5 µs"),
        "{err}"
    );
}

#[test]
fn csv_and_npy_outputs_carry_the_sensor_geometry_back() {
    let dir = tempfile::tempdir().unwrap();
    let geometry = SensorGeometry::new(1280, 720).unwrap();
    // Events that never reach the last rows and columns: the geometry must come from the file.
    let events: EventBuffer = (0..100u16)
        .map(|i| Event {
            x: i,
            y: i / 2,
            timestamp_micros: i64::from(i) * 10,
            polarity: Polarity::from_byte((i % 2) as u8),
        })
        .collect();
    for name in ["out.csv", "out.npy"] {
        let path = dir.path().join(name);
        let mut sink = aeuav_io::create(&path, &WriteOptions::new(geometry)).unwrap();
        sink.write(&events.as_packet(), &[]).unwrap();
        sink.finish().unwrap();
        let source = aeuav_io::open(&path, &OpenOptions::default()).unwrap();
        assert_eq!(source.info().geometry, Some(geometry), "{name}");
        let (back, error) = drain(source);
        assert!(error.is_none(), "{name}: {error:?}");
        assert_eq!(back, events, "{name}");
    }
}

#[test]
fn a_raw_header_over_its_limits_is_refused_where_it_goes_over() {
    use aeuav_io::header::{MAX_HEADER_BYTES, MAX_HEADER_LINE_BYTES, MAX_HEADER_LINES};
    let dir = tempfile::tempdir().unwrap();
    let events = [0u8; 64];
    let mut many_lines = b"% evt 3.0\n".to_vec();
    for i in 0..MAX_HEADER_LINES + 5 {
        many_lines.extend_from_slice(format!("% k{i} v\n").as_bytes());
    }
    let mut many_bytes = b"% evt 3.0\n".to_vec();
    let long = format!("% key {}\n", "v".repeat(MAX_HEADER_LINE_BYTES - 20));
    while many_bytes.len() as u64 <= MAX_HEADER_BYTES {
        many_bytes.extend_from_slice(long.as_bytes());
    }
    let mut long_line = b"% evt 3.0\n% date ".to_vec();
    long_line.extend(std::iter::repeat_n(b'2', MAX_HEADER_LINE_BYTES * 5));
    long_line.push(b'\n');
    for (name, mut bytes, limit) in [
        (
            "lines.raw",
            many_lines,
            "aeuav_io::header::MAX_HEADER_LINES",
        ),
        (
            "bytes.raw",
            many_bytes,
            "aeuav_io::header::MAX_HEADER_BYTES",
        ),
        (
            "line.raw",
            long_line,
            "aeuav_io::header::MAX_HEADER_LINE_BYTES",
        ),
    ] {
        bytes.extend_from_slice(&events);
        let path = write(dir.path(), name, &bytes);
        let Err(err) = aeuav_io::open(&path, &OpenOptions::default()) else {
            panic!("{name} opened");
        };
        assert_over_limit(&err, limit, &path);
    }
}

/// The real AEDAT4 file cut to its first MiB, its first packet claiming 255 MiB.
#[test]
fn an_aedat4_packet_claiming_more_than_the_file_is_a_truncation() {
    let mut bytes = std::fs::read(real("tonic/sample.aedat4")).unwrap();
    let header_size = i32::from_le_bytes(bytes[14..18].try_into().unwrap()) as usize;
    let packet = 18 + header_size;
    bytes[packet + 4..packet + 8].copy_from_slice(&(255i32 << 20).to_le_bytes());
    bytes.truncate(1 << 20);
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "claims.aedat4", &bytes);
    let err = read(&path).unwrap_err();
    assert!(matches!(err.kind, ErrorKind::Truncated { .. }), "{err}");
    assert_eq!(err.location, Location::Byte(packet as u64));
    assert!(err.to_string().contains("267386880-byte packet"), "{err}");
    // Over the limit itself: refused by name.
    bytes[packet + 4..packet + 8].copy_from_slice(&i32::MAX.to_le_bytes());
    let path = write(dir.path(), "over.aedat4", &bytes);
    let err = read(&path).unwrap_err();
    assert_over_limit(&err, "aeuav_io::aedat4::MAX_PACKET_BYTES", &path);
}

#[test]
fn an_mcap_record_claiming_more_than_the_file_is_refused_by_its_limit() {
    let mut bytes = b"\x89MCAP0\r\n".to_vec();
    bytes.push(0x05); // a Message record
    bytes.extend_from_slice(&(255u64 << 20).to_le_bytes());
    bytes.resize(1 << 20, 0);
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "claims.mcap", &bytes);
    let Err(err) = aeuav_io::open(&path, &OpenOptions::default()) else {
        panic!("opened");
    };
    assert_over_limit(&err, "the MCAP record limit", &path);
    assert!(
        err.to_string()
            .contains("is 267386880 bytes, over the limit of 33554432 bytes"),
        "{err}"
    );
}

/// No escape, control character, backtrace or build path in a message users see.
fn assert_printable(text: &str) {
    assert!(
        !text.chars().any(char::is_control),
        "control characters in {text:?}"
    );
    for word in ["registry", ".cargo", "backtrace", "Backtrace", "src/"] {
        assert!(!text.contains(word), "{word:?} in {text:?}");
    }
}

#[test]
fn a_truncated_real_mcap_reads_its_intact_messages_then_names_the_cut() {
    let original = real("event_camera_py/test_events_1.mcap");
    let whole = read(&original).unwrap();
    let bytes = std::fs::read(&original).unwrap();
    let dir = tempfile::tempdir().unwrap();
    for percent in [99, 90, 50] {
        let cut = bytes.len() * percent / 100;
        let path = write(dir.path(), &format!("cut{percent}.mcap"), &bytes[..cut]);
        let source = aeuav_io::open(&path, &OpenOptions::default()).unwrap();
        let (events, error) = drain(source);
        let err = error.expect("a cut file reads to an error");
        assert_eq!(err.location, Location::Byte(cut as u64));
        let text = format!("{:#}", anyhow::Error::from(err));
        assert!(
            text.contains(&format!(
                "the file ends inside an MCAP record (a recording cut off there has no summary or footer) at byte {cut}"
            )) && text.contains(&path.display().to_string()),
            "{text}"
        );
        assert_printable(&text);
        assert!(
            !events.is_empty() && events.len() < whole.len(),
            "{percent}%: {} of {} events before the cut",
            events.len(),
            whole.len()
        );
        assert_eq!(
            events.as_packet().x(),
            &whole.as_packet().x()[..events.len()]
        );
    }
}

#[test]
fn corrupt_real_mcaps_fail_in_printable_messages() {
    let bytes = std::fs::read(real("event_camera_codecs/evt3_trigger.mcap")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut seen = 0;
    for at in (16..bytes.len()).step_by(bytes.len() / 97) {
        let mut corrupt = bytes.clone();
        for b in &mut corrupt[at..(at + 24).min(bytes.len())] {
            *b ^= 0xa5;
        }
        let path = write(dir.path(), "corrupt.mcap", &corrupt);
        let err = match aeuav_io::open(&path, &OpenOptions::default()) {
            Err(e) => e,
            Ok(source) => match drain(source).1 {
                Some(e) => e,
                None => continue,
            },
        };
        seen += 1;
        assert_printable(&format!("{:#}", anyhow::Error::from(err)));
    }
    assert!(seen > 10, "only {seen} corruptions were noticed");
}

/// Every format's extension, for a file with no bytes.
const EXTENSIONS: &[&str] = &[
    "raw", "evt3", "evt2", "dat", "mcap", "aedat4", "csv", "txt", "npy", "h5", "bag",
];

#[test]
fn an_empty_file_is_the_same_named_error_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    for ext in EXTENSIONS {
        let path = write(dir.path(), &format!("empty.{ext}"), b"");
        let Err(err) = aeuav_io::open(&path, &OpenOptions::default()) else {
            panic!("empty .{ext} opened");
        };
        assert!(matches!(err.kind, ErrorKind::Empty), ".{ext}: {err}");
        assert_eq!(
            err.to_string(),
            format!(
                "the file is empty (0 bytes): no header and no events in {}",
                path.display()
            )
        );
    }
}

#[test]
fn a_header_only_file_is_an_empty_result_in_every_format() {
    let dir = tempfile::tempdir().unwrap();
    let vga = SensorGeometry::new(640, 480).unwrap();
    let mut files = vec![
        write(
            dir.path(),
            "header.raw",
            b"% evt 3.0\n% geometry 640x480\n% end\n",
        ),
        write(
            dir.path(),
            "header.evt2",
            b"% evt 2.0\n% geometry 640x480\n% end\n",
        ),
        write(
            dir.path(),
            "header.dat",
            b"% Data file containing Event2D events.\n% Version 2\n% Width 640\n% Height 480\n\x00\x08",
        ),
        write(dir.path(), "header.csv", b"t,x@640,y@480,p\n"),
    ];
    // The writers' own empty files.
    for ext in ["npy", "h5", "raw", "mcap", "csv"] {
        let path = dir.path().join(format!("written.{ext}"));
        aeuav_io::create(&path, &WriteOptions::new(vga))
            .unwrap()
            .finish()
            .unwrap();
        files.push(path);
    }
    for path in files {
        let source = aeuav_io::open(&path, &OpenOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(source.info().geometry, Some(vga), "{}", path.display());
        let (events, error) = drain(source);
        assert!(error.is_none(), "{}: {error:?}", path.display());
        assert!(events.is_empty(), "{}", path.display());
    }
}
