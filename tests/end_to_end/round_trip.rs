//! Converting every real file to EVT 3.0 and to MCAP (and the small ones to CSV and NPY) and
//! reading it back gives the same events, bit for bit, and the same triggers.

use aeuav_io::{Format, OpenOptions, WriteOptions};
use aeuav_tests::{read_all, real_data_dir};
use fsft_core::SensorGeometry;

const FILES: &[&str] = &[
    "faery/evt3.raw",
    "faery/gen4.dat",
    "faery/evt2.raw",
    "faery/davis346.aedat4",
    "expelliarmus/evt2_sample.raw",
    "expelliarmus/evt3_sample.raw",
    "expelliarmus/evt3_test_pedestrians.raw",
    "expelliarmus/NCARS_obj_004397_td.dat",
    "event_camera_py/test_events_1.mcap",
    "event_camera_py/test_events_2/test_events_2_0.mcap",
    "event_camera_codecs/evt3_trigger.mcap",
    "tonic/sample.aedat4",
];

#[test]
fn every_real_file_survives_evt3_and_mcap() {
    let dir = real_data_dir();
    let out = tempfile::tempdir().unwrap();
    for name in FILES {
        let source = aeuav_io::open(dir.join(name), &OpenOptions::default()).unwrap();
        let (events, triggers) = read_all(&dir.join(name), &OpenOptions::default()).unwrap();
        // The N-CARS crop states no geometry: use the extent of its events.
        let geometry = source.info().geometry.unwrap_or_else(|| {
            let w = events.x.iter().max().map_or(1, |&x| x + 1);
            let h = events.y.iter().max().map_or(1, |&y| y + 1);
            SensorGeometry::new(w, h).unwrap()
        });
        let mut formats = vec![Format::Evt3, Format::Mcap];
        if events.len() < 300_000 {
            formats.extend([Format::Npy, Format::Csv]);
        }
        for format in formats {
            let path = out.path().join(format!("out.{}", format.name()));
            let mut options = WriteOptions::new(geometry);
            options.format = Some(format);
            let mut sink = aeuav_io::create(&path, &options).unwrap();
            // Write in uneven pieces so that encoder state crosses calls.
            let mut start = 0;
            for (k, piece) in [1usize, 7, 1000, 65_536].iter().cycle().enumerate() {
                if start >= events.len() {
                    break;
                }
                let end = (start + piece).min(events.len());
                let chunk = events.packet(start..end, 0, 0);
                let chunk_triggers: &[_] = if k == 0 { &triggers } else { &[] };
                sink.write(&chunk, chunk_triggers).unwrap();
                start = end;
            }
            let summary = sink.finish().unwrap();
            assert_eq!(summary.events, events.len() as u64);
            let (back, back_triggers) = read_all(&path, &OpenOptions::default())
                .unwrap_or_else(|e| panic!("{name} as {format}: {e}"));
            assert!(back == events, "{name} as {format}: events differ");
            if matches!(format, Format::Evt3 | Format::Mcap) {
                let mut want = triggers.clone();
                want.sort_by_key(|t| t.timestamp_micros);
                let mut got = back_triggers.clone();
                got.sort_by_key(|t| t.timestamp_micros);
                assert_eq!(got, want, "{name} as {format}: triggers differ");
            }
        }
    }
}
