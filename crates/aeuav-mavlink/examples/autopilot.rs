//! A simulated flight: a camera driver thread delivers a synthetic air-to-air scene's events in
//! driver-sized chunks over a bounded channel; the autopilot's 200 Hz control loop feeds them to
//! the tracker (started by a `MAV_CMD_CAMERA_TRACK_RECTANGLE` from the ground station), turns
//! each estimate's bearing into gimbal yaw/pitch rate commands with a PID, and emits the
//! `CAMERA_TRACKING_IMAGE_STATUS` it would send. Time is the sensor clock, simulated (the loop
//! runs as fast as it can); the tracker's own calls are timed for real.
//!
//! ```sh
//! cargo run --release -p aeuav-mavlink --example autopilot
//! ```
//!
//! Prints the latency of `push` and `poll` (p50, p99, max), how far the gimbal's pointing lags
//! the target's true bearing (from the scene's exact box), the stream's counters and the MAVLink
//! traffic.

use std::sync::mpsc::sync_channel;
use std::time::Instant;

use aeuav_mavlink::MavlinkTracker;
use aeuav_sim::{
    Background, Illumination, MotionGeometry, Scenario, SceneConfig, SceneRenderer, Trajectory,
};
use fsft_core::{CameraIntrinsics, EventBuffer, StreamConfig, TrackerConfig};
use mavlink::dialects::common::{COMMAND_LONG_DATA, MavCmd, MavMessage};

/// Control loop rate, Hz.
const CONTROL_HZ: i64 = 200;
/// The driver hands over what the sensor produced in each millisecond, at most this many
/// events per chunk (an EVK4 USB transfer carries a few thousand).
const CHUNK_EVENTS: usize = 4096;
/// Transfer delay of a chunk after its last event, µs.
const TRANSFER_MICROS: i64 = 1_000;
/// The control loop closes packet periods this far behind its clock, µs: by then every event of
/// them has been delivered (a millisecond of events plus the transfer, with a margin).
const POLL_BEHIND_MICROS: i64 = 3_000;
/// Gimbal PID gains on the bearing error (rad → rad/s).
const KP: f64 = 12.0;
const KI: f64 = 2.0;
const KD: f64 = 0.05;

/// A chunk as the driver hands it over, with the time it becomes available (its last event
/// plus 1 ms of transfer).
struct Chunk {
    events: EventBuffer,
    available_micros: i64,
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    sorted
        .get(((sorted.len() as f64 - 1.0) * q).round() as usize)
        .copied()
        .unwrap_or(0.0)
}

/// The camera driver: renders the scene and hands over each millisecond's events.
fn drive(config: SceneConfig, sender: &std::sync::mpsc::SyncSender<Chunk>) {
    let mut renderer = SceneRenderer::new(config).expect("a valid scene");
    let mut step = EventBuffer::default();
    // One render step is one millisecond of sensor time.
    while let Some(truth) = renderer.next_step(&mut step) {
        for start in (0..step.len()).step_by(CHUNK_EVENTS) {
            let end = (start + CHUNK_EVENTS).min(step.len());
            let mut events = EventBuffer::with_capacity(end - start);
            events.extend_from_range(&step, start..end);
            let chunk = Chunk {
                events,
                available_micros: truth.timestamp_micros + TRANSFER_MICROS,
            };
            if sender.send(chunk).is_err() {
                return;
            }
        }
        step.clear();
    }
}

/// A two-axis gimbal driven by rate commands from a PID on the bearing error.
#[derive(Default)]
struct Gimbal {
    /// Pointing (yaw, pitch) in the camera's initial frame, rad.
    angle: (f64, f64),
    integral: (f64, f64),
    previous: (f64, f64),
}

impl Gimbal {
    /// One control step toward `target` (azimuth, elevation, rad) over `dt` s.
    fn step(&mut self, target: (f64, f64), dt: f64) {
        let error = (target.0 - self.angle.0, target.1 - self.angle.1);
        self.integral = (
            self.integral.0 + error.0 * dt,
            self.integral.1 + error.1 * dt,
        );
        let derivative = (
            (error.0 - self.previous.0) / dt,
            (error.1 - self.previous.1) / dt,
        );
        self.previous = error;
        let rate = (
            KP * error.0 + KI * self.integral.0 + KD * derivative.0,
            KP * error.1 + KI * self.integral.1 + KD * derivative.1,
        );
        self.angle = (self.angle.0 + rate.0 * dt, self.angle.1 + rate.1 * dt);
    }
}

/// The ground station's request to track `b` (as normalised corners).
fn track_rectangle(b: fsft_core::BoundingBox, sensor: fsft_core::SensorGeometry) -> MavMessage {
    let (w, h) = (f32::from(sensor.width), f32::from(sensor.height));
    MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        param1: (b.cx - b.w / 2.0) / w,
        param2: (b.cy - b.h / 2.0) / h,
        param3: (b.cx + b.w / 2.0) / w,
        param4: (b.cy + b.h / 2.0) / h,
        command: MavCmd::MAV_CMD_CAMERA_TRACK_RECTANGLE,
        ..COMMAND_LONG_DATA::default()
    })
}

/// Latency and pointing percentiles.
fn print_timings(
    push_us: &mut [f64],
    poll_us: &mut [f64],
    lag_deg: &mut [f64],
    estimates: usize,
    camera: &CameraIntrinsics,
) {
    for v in [&mut *push_us, &mut *poll_us, &mut *lag_deg] {
        v.sort_by(f64::total_cmp);
    }
    println!("simulated 4 s flight, {CONTROL_HZ} Hz control, {estimates} estimates at 120 Hz");
    println!(
        "push ({} calls, 1 ms chunks of at most {CHUNK_EVENTS} events): p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        push_us.len(),
        percentile(push_us, 0.5),
        percentile(push_us, 0.99),
        percentile(push_us, 1.0)
    );
    println!(
        "poll ({} calls): p50 {:.1} µs, p99 {:.1} µs, max {:.1} µs",
        poll_us.len(),
        percentile(poll_us, 0.5),
        percentile(poll_us, 0.99),
        percentile(poll_us, 1.0)
    );
    println!(
        "gimbal pointing against the true bearing: median {:.3}°, p90 {:.3}°, max {:.3}° (1 px = {:.4}°)",
        percentile(lag_deg, 0.5),
        percentile(lag_deg, 0.9),
        percentile(lag_deg, 1.0),
        (1.0 / camera.focal_px).atan().to_degrees()
    );
}

fn main() {
    let scenario = Scenario {
        geometry: MotionGeometry::Pursuit,
        illumination: Illumination::NightLightsOn,
        background: Background::Sky,
        trajectory: Trajectory::Turning,
        ..Scenario::default()
    };
    let config = SceneConfig {
        duration_s: 4.0,
        seed: 3,
        ..SceneConfig::new(scenario)
    };
    let sensor = config.camera.sensor;
    let truth = SceneRenderer::new(config.clone()).expect("a valid scene");
    let camera = CameraIntrinsics::EVK4_HD_12MM;

    // The camera driver: renders the scene and sends chunks over a bounded channel.
    let (sender, receiver) = sync_channel::<Chunk>(32);
    let driver = std::thread::spawn(move || drive(config, &sender));

    // The ground station asks to track the target's first box.
    let start = track_rectangle(truth.truth_at(0).bbox, sensor);
    let stream = StreamConfig {
        camera,
        ..StreamConfig::default()
    };
    let mut tracker =
        MavlinkTracker::new(TrackerConfig::default(), stream, sensor).expect("valid config");
    tracker.handle(&start).expect("a valid rectangle");

    let mut gimbal = Gimbal::default();
    let mut latest: Option<(f64, f64)> = None;
    let (mut push_us, mut poll_us, mut lag_deg) = (Vec::new(), Vec::new(), Vec::new());
    let (mut mavlink_messages, mut mavlink_bytes, mut estimates) = (0usize, 0usize, 0usize);
    let mut wire = Vec::with_capacity(512);
    let mut waiting: Option<Chunk> = None;
    let dt = 1.0 / CONTROL_HZ as f64;
    let end_micros = 4_000_000i64;
    for tick in 1..=(end_micros * CONTROL_HZ / 1_000_000) {
        let now = tick * 1_000_000 / CONTROL_HZ;
        // Take every chunk the driver has delivered by now.
        loop {
            let chunk = match waiting.take() {
                Some(c) => c,
                None => match receiver.recv() {
                    Ok(c) => c,
                    Err(_) => break,
                },
            };
            if chunk.available_micros > now {
                waiting = Some(chunk);
                break;
            }
            let clock = Instant::now();
            tracker.push(&chunk.events.as_packet(), |e| {
                latest = Some((f64::from(e.azimuth_rad), f64::from(e.elevation_rad)));
                estimates += 1;
            });
            push_us.push(clock.elapsed().as_secs_f64() * 1e6);
        }
        let clock = Instant::now();
        tracker.poll(now - POLL_BEHIND_MICROS, |e| {
            latest = Some((f64::from(e.azimuth_rad), f64::from(e.elevation_rad)));
            estimates += 1;
        });
        poll_us.push(clock.elapsed().as_secs_f64() * 1e6);
        // PID on the bearing error: drive the gimbal toward the tracked bearing.
        if let Some(target) = latest {
            gimbal.step(target, dt);
        }
        let t = truth.truth_at(now).bbox;
        let (true_az, true_el) = camera.bearing(f64::from(t.cx), f64::from(t.cy));
        lag_deg.push(((gimbal.angle.0 - true_az).hypot(gimbal.angle.1 - true_el)).to_degrees());
        // The status message, serialised as it would go out.
        wire.clear();
        let header = mavlink::MavHeader {
            system_id: 1,
            component_id: 100,
            sequence: (tick % 256) as u8,
        };
        mavlink_bytes +=
            mavlink::write_v2_msg(&mut wire, header, &tracker.status()).expect("serialises");
        mavlink_messages += 1;
    }
    let stop = MavMessage::COMMAND_LONG(COMMAND_LONG_DATA {
        command: MavCmd::MAV_CMD_CAMERA_STOP_TRACKING,
        ..COMMAND_LONG_DATA::default()
    });
    tracker.handle(&stop).expect("stop");
    drop(receiver);
    let _ = driver.join();

    print_timings(&mut push_us, &mut poll_us, &mut lag_deg, estimates, &camera);
    let stats = tracker.stream().stats();
    println!(
        "stream: {} events accepted, {} out of order, {} too old, {} outside the sensor, {} dropped on overflow; {} packets ({} empty)",
        stats.accepted,
        stats.out_of_order,
        stats.too_old,
        stats.outside_sensor,
        stats.overflow_dropped,
        stats.packets,
        stats.empty_packets
    );
    println!(
        "MAVLink: {mavlink_messages} CAMERA_TRACKING_IMAGE_STATUS messages, {mavlink_bytes} bytes"
    );
}
