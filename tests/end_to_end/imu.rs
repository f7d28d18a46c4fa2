//! IMU streams: the real AEDAT4 `IMUS` streams against their READMEs and the aedat package's
//! digest, the MCAP `/imu` round trip, and bad input.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use aeuav_io::aedat4::{Aedat4Imu, Aedat4ImuReader};
use aeuav_io::imu::{
    ImuChannel, ImuCsvWriter, ImuReadOptions, ImuStats, OnBadSample, check_clock, find_imu,
    open_imu, read_all as read_imu,
};
use aeuav_io::{ErrorKind, Location, OpenOptions, WriteOptions};
use aeuav_tests::{read_all, real_data_dir};
use fsft_core::{EventBuffer, ImuSample, SensorGeometry};
use sha3::{Digest, Sha3_224};

fn records(path: &Path) -> Vec<Aedat4Imu> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    let mut reader = Aedat4ImuReader::new(file, &ImuReadOptions::default())
        .unwrap()
        .expect("an IMUS stream");
    let mut out = Vec::new();
    while reader.read_records(&mut out).unwrap().is_some() {}
    out
}

/// The aedat package's digest of its `imus` arrays: SHA3-224 over 48-byte little-endian
/// records `t u64, temperature, accelerometer xyz, gyroscope xyz, magnetometer xyz (f32)`.
fn aedat_digest(records: &[Aedat4Imu]) -> String {
    let mut hasher = Sha3_224::new();
    for r in records {
        hasher.update((r.timestamp_micros as u64).to_le_bytes());
        hasher.update(r.temperature_celsius.to_le_bytes());
        for v in r
            .accelerometer_g
            .iter()
            .chain(&r.gyroscope_deg_per_sec)
            .chain(&r.magnetometer_micro_tesla)
        {
            hasher.update(v.to_le_bytes());
        }
    }
    hasher.finalize().iter().fold(String::new(), |mut s, b| {
        let _ = write!(s, "{b:02x}");
        s
    })
}

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0u32), |(s, n), v| (s + v, n + 1));
    sum / f64::from(n)
}

#[test]
fn davis346_imu_matches_the_readme_and_the_aedat_digest() {
    let path = real_data_dir().join("faery/davis346.aedat4");
    let raw = records(&path);
    // README: 2,363 IMU samples; the aedat package (tests/assets.py) publishes the digest.
    assert_eq!(raw.len(), 2363);
    assert_eq!(
        aedat_digest(&raw),
        "9dffb33769bdb00c67404c3a15479bbd7e204cdc7725976c2ec563ef"
    );
    // A static camera over a road: about 1 g in total, almost no rotation, at ~1 kHz, over the
    // events' span (one clock).
    let samples = read_imu(
        open_imu(&path, &ImuReadOptions::default())
            .unwrap()
            .as_mut()
            .unwrap()
            .as_mut(),
    )
    .unwrap();
    assert_eq!(samples.len(), 2363);
    let g = mean(samples.iter().map(|s| {
        let [x, y, z] = s.accel_m_per_sec2.map(f64::from);
        (x * x + y * y + z * z).sqrt()
    }));
    assert!((g - 9.81).abs() < 0.3, "mean |a| = {g} m/s²");
    for axis in 0..3 {
        let w = mean(samples.iter().map(|s| f64::from(s.gyro_rad_per_sec[axis])));
        assert!(w.abs() < 0.05, "gyro axis {axis} mean {w} rad/s");
    }
    let mut stats = ImuStats::default();
    stats.add(&samples);
    assert!(
        (900.0..1100.0).contains(&stats.rate_hz()),
        "{} Hz",
        stats.rate_hz()
    );
    let events = read_all(&path, &OpenOptions::default()).unwrap().0;
    let span = |e: &EventBuffer| (e.timestamp_micros[0], *e.timestamp_micros.last().unwrap());
    check_clock(
        (stats.first_micros.unwrap(), stats.last_micros.unwrap()),
        span(&events),
    )
    .unwrap();
    // The conversion is the documented one.
    let r = raw[100];
    let s = samples[100];
    assert_eq!(s.timestamp_micros, r.timestamp_micros);
    assert!(
        (f64::from(s.gyro_rad_per_sec[2]) - f64::from(r.gyroscope_deg_per_sec[2]).to_radians())
            .abs()
            < 1e-6
    );
    assert!(
        (f64::from(s.accel_m_per_sec2[1]) - f64::from(r.accelerometer_g[1]) * 9.806_65).abs()
            < 1e-4
    );
}

#[test]
fn dvxplorer_imu_matches_the_readme() {
    let path = real_data_dir().join("tonic/sample.aedat4");
    let mut source = open_imu(&path, &ImuReadOptions::default())
        .unwrap()
        .expect("an IMUS stream");
    let samples = read_imu(source.as_mut()).unwrap();
    // README: 475 IMU samples over the 0.59 s recording.
    assert_eq!(samples.len(), 475);
    assert_eq!(source.checks().out_of_order.count, 0);
    assert_eq!(source.checks().non_finite.count, 0);
    let g = mean(samples.iter().map(|s| {
        let [x, y, z] = s.accel_m_per_sec2.map(f64::from);
        (x * x + y * y + z * z).sqrt()
    }));
    // A static camera, tilted: the mean reads (1.26, −9.76, −3.86) m/s², |a| 10.57, 8 % above
    // 1 g (an uncalibrated MEMS accelerometer), and it hardly moves; the gyro stays near 0.
    assert!((9.0..11.0).contains(&g), "mean |a| = {g} m/s²");
    for axis in 0..3 {
        let a = mean(samples.iter().map(|s| f64::from(s.accel_m_per_sec2[axis])));
        let spread = mean(
            samples
                .iter()
                .map(|s| (f64::from(s.accel_m_per_sec2[axis]) - a).powi(2)),
        )
        .sqrt();
        assert!(spread < 0.3, "axis {axis}: σ {spread} m/s²");
        let w = mean(samples.iter().map(|s| f64::from(s.gyro_rad_per_sec[axis])));
        assert!(w.abs() < 0.05, "gyro axis {axis} mean {w} rad/s");
    }
    let events = read_all(&path, &OpenOptions::default()).unwrap().0;
    check_clock(
        (samples[0].timestamp_micros, samples[474].timestamp_micros),
        (
            events.timestamp_micros[0],
            *events.timestamp_micros.last().unwrap(),
        ),
    )
    .unwrap();
}

#[test]
fn event_files_without_imu_have_none() {
    let real = real_data_dir();
    for file in ["faery/evt3.raw", "event_camera_py/test_events_1.mcap"] {
        assert!(
            open_imu(&real.join(file), &ImuReadOptions::default())
                .unwrap()
                .is_none(),
            "{file}"
        );
    }
}

fn samples(n: i64) -> Vec<ImuSample> {
    (0..n)
        .map(|k| {
            let t = k as f32 * 0.005;
            ImuSample {
                timestamp_micros: 1_000 + k * 5000,
                gyro_rad_per_sec: [0.01 * t.sin(), -0.02 * t.cos(), 0.003 + 1e-7 * k as f32],
                accel_m_per_sec2: [0.05 * t, -9.80665, 0.125 * t.cos()],
            }
        })
        .collect()
}

#[test]
#[allow(clippy::float_cmp)] // the values are written and read, not computed
fn mcap_imu_round_trips_beside_the_events() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.mcap");
    let mut events = EventBuffer::default();
    for k in 0..2000u16 {
        events.push_raw(k % 1280, k % 720, i64::from(k) * 10, u8::from(k % 2 == 0));
    }
    let written = samples(400);
    let channel = ImuChannel {
        gyro_variance: [1e-8, 2e-8, 3e-8],
        accel_variance: [1e-5; 3],
        metadata: vec![(
            "aeuav.camera_from_imu".into(),
            "[[0,-1,0],[0,0,-1],[1,0,0]]".into(),
        )],
        ..ImuChannel::default()
    };
    let mut sink = aeuav_io::create(&path, &WriteOptions::new(SensorGeometry::EVK4_HD)).unwrap();
    sink.write(&events.as_packet(), &[]).unwrap();
    assert!(sink.write_imu(&channel, &written[..150]).unwrap());
    assert!(sink.write_imu(&channel, &written[150..]).unwrap());
    sink.finish().unwrap();

    // The events read back unchanged, and the IMU topic beside them.
    assert!(read_all(&path, &OpenOptions::default()).unwrap().0 == events);
    let mut source = find_imu(&path, &ImuReadOptions::default())
        .unwrap()
        .unwrap();
    let info = source.info().clone();
    assert_eq!(info.stream.as_deref(), Some("/imu"));
    assert_eq!(info.frame_id.as_deref(), Some("imu"));
    assert!(
        info.header
            .iter()
            .any(|(k, _)| k == "aeuav.camera_from_imu")
    );
    assert_eq!(read_imu(source.as_mut()).unwrap(), written);

    // The covariances and the unknown orientation, as sensor_msgs/Imu states them (raw CDR).
    let bytes = std::fs::read(&path).unwrap();
    let stream = mcap::MessageStream::new(&bytes).unwrap();
    let first = stream
        .map(Result::unwrap)
        .find(|m| m.channel.topic == "/imu")
        .unwrap();
    assert_eq!(
        first.channel.schema.as_ref().unwrap().name,
        "sensor_msgs/msg/Imu"
    );
    let data = &first.data;
    // Body after the 4-byte encapsulation: stamp 8 + frame_id (4 + "imu\0") = 16, already
    // aligned to 8, so orientation at 4 + 16 = 20 (4 + 9 f64), angular velocity at 124, its
    // covariance at 148, acceleration at 220, its covariance at 244, end at 316.
    assert_eq!(data.len(), 316);
    let f64_at = |at: usize| f64::from_le_bytes(data[at..at + 8].try_into().unwrap());
    assert_eq!(f64_at(20 + 3 * 8), 1.0, "orientation w");
    assert_eq!(f64_at(20 + 4 * 8), -1.0, "orientation_covariance[0]");
    assert_eq!(f64_at(148 + 4 * 8), 2e-8, "gyro y variance");
    assert_eq!(f64_at(244 + 8 * 8), 1e-5, "accel z variance");
    assert_eq!(f64_at(220 + 8), f64::from(-9.80665f32), "accel y");
}

#[test]
fn bad_imu_input_is_an_error_or_a_counted_skip_never_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    // A CSV with a NaN, a step back and a gap.
    let mut rows = samples(60);
    rows[10].gyro_rad_per_sec[1] = f32::NAN;
    rows[20].timestamp_micros = rows[18].timestamp_micros;
    for r in &mut rows[40..] {
        r.timestamp_micros += 1_000_000;
    }
    let path = dir.path().join("x.imu.csv");
    let mut w = ImuCsvWriter::new(std::fs::File::create(&path).unwrap()).unwrap();
    for r in &rows {
        w.write(r).unwrap();
    }
    w.finish().unwrap();
    let mut source = open_imu(&path, &ImuReadOptions::default())
        .unwrap()
        .unwrap();
    assert_eq!(read_imu(source.as_mut()).unwrap().len(), 58);
    let checks = source.checks().clone();
    assert_eq!(checks.non_finite.count, 1);
    assert_eq!(checks.non_finite.first_at, Some(Location::Line(12)));
    assert_eq!(checks.out_of_order.count, 1);
    assert_eq!(checks.gaps.count, 1);
    assert_eq!(checks.gaps.longest_micros, 1_005_000);
    // The sidecar is found beside its event file.
    let events = dir.path().join("x.raw");
    std::fs::write(&events, b"% evt 3.0\n% end\n").unwrap();
    assert!(
        find_imu(&events, &ImuReadOptions::default())
            .unwrap()
            .is_some()
    );
    // Strict reading stops at the NaN, naming the file and the line.
    let strict = ImuReadOptions {
        on_bad_sample: OnBadSample::Fail,
        ..ImuReadOptions::default()
    };
    let err = read_imu(open_imu(&path, &strict).unwrap().unwrap().as_mut()).unwrap_err();
    assert_eq!(err.location, Location::Line(12));
    assert!(err.to_string().contains("x.imu.csv"), "{err}");

    // Every truncation of a real AEDAT4 file is an error at an offset or a clean end.
    let real = std::fs::read(real_data_dir().join("tonic/sample.aedat4")).unwrap();
    for cut in (0..real.len()).step_by(real.len() / 97) {
        let truncated = dir.path().join("cut.aedat4");
        std::fs::write(&truncated, &real[..cut]).unwrap();
        match open_imu(&truncated, &ImuReadOptions::default()) {
            Err(e) => assert!(e.path.is_some(), "{e}"),
            Ok(None) => {}
            Ok(Some(mut s)) => match read_imu(s.as_mut()) {
                Ok(got) => assert!(got.len() <= 475),
                Err(e) => assert!(
                    matches!(e.location, Location::Byte(b) if b <= cut as u64),
                    "{e}"
                ),
            },
        }
    }

    // A corrupt IMU message in an MCAP file is an error naming the message.
    let mcap_path = dir.path().join("bad.mcap");
    let mut writer = mcap::WriteOptions::new()
        .profile("ros2")
        .create(std::io::BufWriter::new(
            std::fs::File::create(&mcap_path).unwrap(),
        ))
        .unwrap();
    let schema = writer
        .add_schema("sensor_msgs/msg/Imu", "ros2msg", b"")
        .unwrap();
    let channel = writer
        .add_channel(schema, "/imu", "cdr", &BTreeMap::default())
        .unwrap();
    let header = |sequence| mcap::records::MessageHeader {
        channel_id: channel,
        sequence,
        log_time: 0,
        publish_time: 0,
    };
    let mut good = vec![0, 1, 0, 0];
    good.extend_from_slice(&[0; 8]);
    good.extend_from_slice(&4u32.to_le_bytes());
    good.extend_from_slice(b"imu\0");
    good.resize(316, 0);
    writer.write_to_known_channel(&header(0), &good).unwrap();
    writer
        .write_to_known_channel(&header(1), &good[..100])
        .unwrap();
    writer.finish().unwrap();
    drop(writer);
    let mut source = open_imu(&mcap_path, &ImuReadOptions::default())
        .unwrap()
        .unwrap();
    let err = read_imu(source.as_mut()).unwrap_err();
    assert!(matches!(err.kind, ErrorKind::BadMessage { .. }), "{err}");
    assert!(
        matches!(&err.location, Location::Message { index: 1, topic, .. } if topic == "/imu"),
        "{err}"
    );
}
