//! The allocation contract: after `Tracker::new`, `Tracker::process` (and `push_imu`, with an
//! IMU feeding the ego-motion stage) allocates nothing, over thousands of packets of real
//! recordings and of synthetic scenes; after
//! `StreamingTracker::new`, neither do `push`, `poll` and `reset`. The counting allocator
//! (`allocation-counter`, which installs a global allocator) is binary-wide, so this file holds
//! exactly one test.

use aeuav_io::OpenOptions;
use aeuav_tests::{read_all, real_data_dir};
use fsft_core::{
    BoundingBox, CameraIntrinsics, EventBuffer, ImuCalibration, ImuSample, MotionModel, Overflow,
    SensorGeometry, StreamConfig, StreamingTracker, Tracker, TrackerConfig, Variant,
};

/// Runs `tracker` over `events` cut at `hz`, counting allocations inside `process` (and, with
/// `imu`, `push_imu` of a 200 Hz gyro turning the camera) only; returns the packets, the
/// allocations and the slow pathway's activations.
fn allocations_while_tracking(
    tracker: &mut Tracker,
    events: &EventBuffer,
    hz: f64,
    imu: bool,
) -> (usize, usize, usize) {
    let t0 = events.timestamp_micros.first().copied().unwrap_or(0);
    let t_end = events.timestamp_micros.last().copied().unwrap_or(0) + 1;
    if imu {
        tracker.set_imu_calibration(ImuCalibration::new(CameraIntrinsics::EVK4_HD_12MM));
    }
    let mut next_imu = t0;
    let (mut packets, mut allocations, mut activations) = (0, 0, 0);
    for packet in events.packets_at_rate(hz, t0, t_end) {
        let mut estimate = None;
        let info = allocation_counter::measure(|| {
            while imu && next_imu <= packet.end_micros() {
                let sample = ImuSample {
                    timestamp_micros: next_imu,
                    gyro_rad_per_sec: [0.0, 0.02, 0.05],
                    accel_m_per_sec2: [0.0, 0.0, 9.81],
                };
                tracker.push_imu(&sample).expect("in-order finite samples");
                next_imu += 5_000;
            }
            estimate = Some(tracker.process(&packet));
        });
        allocations += info.count_total as usize;
        std::hint::black_box(estimate);
        packets += 1;
        activations += usize::from(tracker.diagnostics().correction.is_some());
    }
    (packets, allocations, activations)
}

/// Real recordings and synthetic scenes, with their sensors and initial boxes.
fn inputs() -> Vec<(String, EventBuffer, SensorGeometry, BoundingBox)> {
    let dir = real_data_dir();
    let mut inputs: Vec<(String, EventBuffer, SensorGeometry, BoundingBox)> = Vec::new();
    // Real: the EVK4 sky-like recording (its bright source near (660, 330)) and the rotating dot.
    let (evk4, _) =
        read_all(&dir.join("faery/evt3.raw"), &OpenOptions::default()).expect("faery/evt3.raw");
    inputs.push((
        "faery/evt3.raw".into(),
        evk4,
        SensorGeometry::EVK4_HD,
        BoundingBox {
            cx: 660.0,
            cy: 330.0,
            w: 40.0,
            h: 40.0,
        },
    ));
    let (dot, _) = read_all(
        &dir.join("expelliarmus/evt2_sample.raw"),
        &OpenOptions::default(),
    )
    .expect("expelliarmus/evt2_sample.raw");
    inputs.push((
        "expelliarmus/evt2_sample.raw".into(),
        dot,
        SensorGeometry {
            width: 640,
            height: 480,
        },
        BoundingBox {
            cx: 421.0,
            cy: 202.0,
            w: 24.0,
            h: 24.0,
        },
    ));
    // Synthetic: an urban night scene (dense ego-motion events) and the moving square.
    let scenario = aeuav_sim::Scenario {
        background: aeuav_sim::Background::Urban,
        illumination: aeuav_sim::Illumination::NightLightsOn,
        ..aeuav_sim::Scenario::default()
    };
    let mut renderer = aeuav_sim::SceneRenderer::new(aeuav_sim::SceneConfig {
        duration_s: 0.6,
        ..aeuav_sim::SceneConfig::new(scenario)
    })
    .expect("a valid scene");
    let first = renderer.truth_at(0).bbox;
    let mut urban = EventBuffer::default();
    while renderer.next_step(&mut urban).is_some() {}
    inputs.push((
        "synthetic urban night".into(),
        urban,
        SensorGeometry::EVK4_HD,
        first,
    ));
    let square = fsft_core::synthetic::MovingSquare::default();
    let mut square_events = EventBuffer::default();
    square.render(3_000_000, &mut square_events);
    inputs.push((
        "moving square".into(),
        square_events,
        square.sensor,
        square.truth_at(0),
    ));

    inputs
}

#[test]
fn process_never_allocates() {
    // The counter counts: a boxed value is one allocation.
    let probe = allocation_counter::measure(|| drop(std::hint::black_box(Box::new(7u64))));
    assert_eq!(
        probe.count_total, 1,
        "the counting allocator is not installed"
    );
    let inputs = inputs();
    let (mut total_packets, mut total_activations) = (0, 0);
    for (name, events, sensor, init) in &inputs {
        let mut accelerating = TrackerConfig::default();
        accelerating.kalman.motion_model = MotionModel::ConstantAcceleration;
        // The default runs the ego-motion stage (from the events, or the IMU) and drift
        // awareness; the paper preset neither.
        let configs = [
            ("full", TrackerConfig::variant(Variant::Full), false),
            (
                "full with an IMU",
                TrackerConfig::variant(Variant::Full),
                true,
            ),
            ("origin", TrackerConfig::variant(Variant::Origin), false),
            ("paper", TrackerConfig::paper(), false),
            ("constant acceleration", accelerating, false),
        ];
        for (label, config, imu) in configs {
            for hz in [120.0, 500.0] {
                let correcting = config.ablation.correction;
                let mut tracker = Tracker::new(config.clone(), *sensor, *init).unwrap();
                let (packets, allocations, activations) =
                    allocations_while_tracking(&mut tracker, events, hz, imu);
                assert_eq!(
                    allocations, 0,
                    "{name}, {label} at {hz} Hz: {allocations} allocations in {packets} packets"
                );
                assert!(
                    correcting || activations == 0,
                    "{name}, {label}: the slow pathway ran while switched off"
                );
                total_activations += activations;
                total_packets += packets;
                // reset reuses the buffers too.
                let info = allocation_counter::measure(|| tracker.reset(*init).unwrap());
                assert_eq!(info.count_total, 0, "{name}: reset allocated");
            }
        }
    }
    // The streaming front: chunks of 1, 7 and 1000 events and polls, with both overflow
    // policies (a small packet capacity so they engage), allocate nothing after construction.
    for (name, events, sensor, init) in &inputs {
        for (chunk, overflow) in [
            (1, Overflow::DropOldest),
            (7, Overflow::Subsample),
            (1000, Overflow::DropOldest),
        ] {
            let stream_config = StreamConfig {
                max_events_per_packet: 2048,
                overflow,
                ..StreamConfig::default()
            };
            let mut stream =
                StreamingTracker::new(TrackerConfig::default(), stream_config, *sensor, *init)
                    .unwrap();
            let (mut allocations, mut emitted) = (0, 0usize);
            let mut last = 0;
            // The first 400 000 events or so.
            for packet in events.chunks(chunk).take(400_000_usize.div_ceil(chunk)) {
                let info = allocation_counter::measure(|| {
                    emitted += stream.push(&packet, |e| {
                        std::hint::black_box(e);
                    });
                });
                allocations += info.count_total as usize;
                last = packet.end_micros();
            }
            let info = allocation_counter::measure(|| {
                emitted += stream.poll(last + 50_000, |e| {
                    std::hint::black_box(e);
                });
            });
            allocations += info.count_total as usize;
            let info = allocation_counter::measure(|| stream.reset(*init).unwrap());
            allocations += info.count_total as usize;
            assert_eq!(
                allocations, 0,
                "{name}: the stream allocated (chunks of {chunk}, {overflow:?})"
            );
            assert!(emitted >= 5, "{name}: {emitted} estimates");
        }
    }
    assert!(total_packets > 5000, "{total_packets} packets");
    assert!(
        total_activations > 200,
        "{total_activations} slow-pathway activations"
    );
}
