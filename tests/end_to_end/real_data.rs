//! Every real recording in `../shared/data/real` decodes to the counts, sums and digests that its
//! README (and the project that published it) gives.

use std::fmt::Write as _;

use aeuav_io::OpenOptions;
use aeuav_tests::{read_all, real_data_dir};
use fsft_core::EventBuffer;
use sha3::{Digest, Sha3_224};

/// Published reference values of one file; `None` where the README gives none.
struct Expected {
    path: &'static str,
    events: u64,
    on: u64,
    triggers: Option<u64>,
    /// Sum of t, or of t − first t when `relative`.
    sum_t: Option<i128>,
    relative: bool,
    sum_x: Option<u64>,
    sum_y: Option<u64>,
    first_t: Option<i64>,
    /// faery's SHA3-224 digests (or their published prefixes) of t (u64), x, y (u16), on (bool).
    digests: [Option<&'static str>; 4],
}

const NONE4: [Option<&str>; 4] = [None; 4];

const FILES: &[Expected] = &[
    Expected {
        path: "faery/evt3.raw",
        events: 1_218_618,
        on: 553_295,
        triggers: Some(0),
        sum_t: Some(18_523_856_550_493),
        relative: false,
        sum_x: Some(606_868_036),
        sum_y: Some(367_486_055),
        first_t: Some(11_200_224),
        digests: [
            Some("5844f7335f33b60910c5956fac9a6b169414a54f2da8ca2c6d17012d"),
            Some("436762030fbc50f12caaf9fff1fa3a55d3aaff574e8d84159f9eabe6"),
            Some("e7793490007f5b8ad1aa61f3c5adb6af5471af1c40164cd44b17f961"),
            Some("7829ba15f633174ffae397128ce7b2c97bb39bcb7f0042060007c65a"),
        ],
    },
    Expected {
        path: "faery/gen4.dat",
        events: 1_218_618,
        on: 553_295,
        triggers: Some(0),
        sum_t: Some(4_882_198_207_069),
        relative: false,
        sum_x: Some(606_868_036),
        sum_y: Some(367_486_055),
        first_t: Some(5_856),
        digests: [
            Some("78517458e03478cbd6830659dcb09393ba8e013793f2177f18840fc6"),
            Some("436762030fbc50f12caaf9fff1fa3a55d3aaff574e8d84159f9eabe6"),
            Some("e7793490007f5b8ad1aa61f3c5adb6af5471af1c40164cd44b17f961"),
            Some("7829ba15f633174ffae397128ce7b2c97bb39bcb7f0042060007c65a"),
        ],
    },
    Expected {
        path: "faery/evt2.raw",
        events: 521_252,
        on: 185_861,
        triggers: Some(0),
        sum_t: Some(476_298_094_656_969),
        relative: false,
        sum_x: None,
        sum_y: None,
        first_t: Some(913_716_224),
        digests: [
            Some("9855ba39"),
            Some("93fc6cff"),
            Some("07cfaef5"),
            Some("d2b5e9c4"),
        ],
    },
    Expected {
        path: "faery/davis346.aedat4",
        events: 78_830,
        on: 41_257,
        triggers: None,
        sum_t: Some(90_875_505_184),
        relative: true,
        sum_x: None,
        sum_y: None,
        first_t: Some(1_589_163_147_368_868),
        digests: [
            Some("f1e093ca"),
            Some("1d8ea97b"),
            Some("18f89da3"),
            Some("6f99cf01"),
        ],
    },
    Expected {
        path: "expelliarmus/evt2_sample.raw",
        events: 539_481,
        on: 367_855,
        triggers: Some(0),
        sum_t: Some(724_340_275_912),
        relative: false,
        sum_x: Some(171_811_022),
        sum_y: Some(110_162_026),
        first_t: Some(1_317_888),
        digests: NONE4,
    },
    Expected {
        path: "expelliarmus/evt3_sample.raw",
        events: 219_596,
        on: 115_532,
        triggers: Some(0),
        sum_t: None,
        relative: false,
        sum_x: None,
        sum_y: None,
        first_t: None,
        digests: NONE4,
    },
    Expected {
        path: "expelliarmus/evt3_test_pedestrians.raw",
        events: 5_000,
        on: 2_894,
        triggers: Some(0),
        sum_t: Some(29_310_165_280),
        relative: false,
        sum_x: Some(3_415_152),
        sum_y: Some(1_425_333),
        first_t: Some(5_840_504),
        digests: NONE4,
    },
    Expected {
        path: "expelliarmus/NCARS_obj_004397_td.dat",
        events: 4_407,
        on: 1_671,
        triggers: Some(0),
        sum_t: Some(239_318_661),
        relative: false,
        sum_x: Some(108_033),
        sum_y: Some(134_194),
        first_t: Some(0),
        digests: NONE4,
    },
    Expected {
        path: "event_camera_py/test_events_1.mcap",
        events: 343_474,
        on: 125_183,
        triggers: Some(4_157),
        sum_t: Some(2_851_601_611_994),
        relative: false,
        sum_x: Some(116_731_888),
        sum_y: Some(80_879_209),
        first_t: Some(7_139_845),
        digests: NONE4,
    },
    Expected {
        path: "event_camera_py/test_events_2/test_events_2_0.mcap",
        events: 571_266,
        on: 211_043,
        triggers: Some(0),
        sum_t: Some(335_555_680_277),
        relative: true,
        sum_x: None,
        sum_y: None,
        first_t: Some(1_744_227_144_732_712),
        digests: NONE4,
    },
    Expected {
        path: "tonic/sample.aedat4",
        events: 111_954,
        on: 55_023,
        triggers: None,
        sum_t: Some(31_685_685_498),
        relative: true,
        sum_x: None,
        sum_y: None,
        first_t: Some(1_605_537_493_718_345),
        digests: NONE4,
    },
];

fn digest(bytes: impl Iterator<Item = u8>) -> String {
    let bytes: Vec<u8> = bytes.collect();
    Sha3_224::digest(&bytes)
        .iter()
        .fold(String::new(), |mut s, b| {
            let _ = write!(s, "{b:02x}");
            s
        })
}

fn digests(events: &EventBuffer) -> [String; 4] {
    [
        digest(
            events
                .timestamp_micros
                .iter()
                .flat_map(|&t| (t as u64).to_le_bytes()),
        ),
        digest(events.x.iter().flat_map(|x| x.to_le_bytes())),
        digest(events.y.iter().flat_map(|y| y.to_le_bytes())),
        digest(events.polarity.iter().map(|&p| u8::from(p != 0))),
    ]
}

#[test]
fn every_real_recording_matches_its_published_reference() {
    let dir = real_data_dir();
    for expected in FILES {
        let path = dir.join(expected.path);
        let (events, triggers) = read_all(&path, &OpenOptions::default())
            .unwrap_or_else(|e| panic!("{}: {e}", expected.path));
        let name = expected.path;
        assert_eq!(events.len() as u64, expected.events, "{name}: events");
        let on = events.polarity.iter().filter(|&&p| p != 0).count() as u64;
        assert_eq!(on, expected.on, "{name}: ON events");
        if let Some(n) = expected.triggers {
            assert_eq!(triggers.len() as u64, n, "{name}: triggers");
        }
        let first = events.timestamp_micros[0];
        if let Some(t0) = expected.first_t {
            assert_eq!(first, t0, "{name}: first time");
        }
        if let Some(sum) = expected.sum_t {
            let base = if expected.relative {
                i128::from(first)
            } else {
                0
            };
            let got: i128 = events
                .timestamp_micros
                .iter()
                .map(|&t| i128::from(t) - base)
                .sum();
            assert_eq!(got, sum, "{name}: sum of t");
        }
        if let Some(sum) = expected.sum_x {
            assert_eq!(
                events.x.iter().map(|&x| u64::from(x)).sum::<u64>(),
                sum,
                "{name}: sum of x"
            );
        }
        if let Some(sum) = expected.sum_y {
            assert_eq!(
                events.y.iter().map(|&y| u64::from(y)).sum::<u64>(),
                sum,
                "{name}: sum of y"
            );
        }
        let got = digests(&events);
        for (field, (want, got)) in ["t", "x", "y", "on"]
            .iter()
            .zip(expected.digests.iter().zip(&got))
        {
            if let Some(want) = want {
                assert!(
                    got.starts_with(want),
                    "{name}: faery digest of {field}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn mcap_triggers_and_cd_sum_to_the_repository_value() {
    // event_camera_py tests/test_1.py sums t over CD and trigger events together.
    let path = real_data_dir().join("event_camera_py/test_events_1.mcap");
    let (events, triggers) = read_all(&path, &OpenOptions::default()).unwrap();
    let total: i64 = events.timestamp_micros.iter().sum::<i64>()
        + triggers.iter().map(|t| t.timestamp_micros).sum::<i64>();
    assert_eq!(total, 2_885_601_049_874);
    assert!(triggers.iter().all(|t| t.channel == 6));
    assert_eq!(triggers.iter().filter(|t| t.value == 1).count(), 2_079);
}

#[test]
fn evt3_and_dat_of_the_same_recording_agree_up_to_the_time_offset() {
    let dir = real_data_dir();
    let (raw, _) = read_all(&dir.join("faery/evt3.raw"), &OpenOptions::default()).unwrap();
    let (dat, _) = read_all(&dir.join("faery/gen4.dat"), &OpenOptions::default()).unwrap();
    assert_eq!(raw.x, dat.x);
    assert_eq!(raw.y, dat.y);
    assert_eq!(raw.polarity, dat.polarity);
    assert!(
        raw.timestamp_micros
            .iter()
            .zip(&dat.timestamp_micros)
            .all(|(a, b)| a - b == 11_194_368)
    );
}

#[test]
fn the_trigger_bag_holds_cd_events_and_triggers() {
    // No published counts; check what the README states: CD events and a few triggers, 1280x720.
    let path = real_data_dir().join("event_camera_codecs/evt3_trigger.mcap");
    let source = aeuav_io::open(&path, &OpenOptions::default()).unwrap();
    assert_eq!(
        source.info().geometry,
        Some(fsft_core::SensorGeometry::EVK4_HD)
    );
    let (events, triggers) = read_all(&path, &OpenOptions::default()).unwrap();
    assert!(!events.is_empty());
    assert!(
        !triggers.is_empty() && triggers.len() < 100,
        "{} triggers",
        triggers.len()
    );
}
