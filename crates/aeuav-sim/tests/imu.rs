//! The observer's IMU against what the renderer did: the gyro integrates back to the
//! background's image shift, and the files carry the samples the model made.

#![allow(clippy::unwrap_used)]

use aeuav_io::imu::{ImuReadOptions, find_imu, read_all};
use aeuav_sim::imu::{ImuBias, ImuModel, ImuReading};
use aeuav_sim::output::SceneOutputs;
use aeuav_sim::{
    Background, Illumination, ImuConfig, MotionGeometry, Scenario, SceneConfig, SceneRenderer,
    Trajectory,
};

fn noiseless() -> ImuConfig {
    ImuConfig {
        gyro_noise_density_rad_per_sec_per_sqrt_hz: 0.0,
        gyro_bias_instability_rad_per_sec: 0.0,
        gyro_bias_sigma_rad_per_sec: 0.0,
        accel_noise_density_m_per_sec2_per_sqrt_hz: 0.0,
        accel_bias_instability_m_per_sec2: 0.0,
        accel_bias_sigma_m_per_sec2: 0.0,
        ..ImuConfig::default()
    }
}

/// Every reading of the scene's IMU.
fn readings(renderer: &SceneRenderer, config: &ImuConfig) -> Vec<ImuReading> {
    let mut model = ImuModel::new(config, renderer.config().seed).unwrap();
    let end = (renderer.config().duration_s * 1e6) as i64;
    std::iter::from_fn(|| model.next_until(renderer.plan(), end)).collect()
}

/// The image shift `(Δx, Δy)` px the gyro of `readings[from..to]` integrates to, with `bias`
/// removed: the camera-frame rate is `R·ω`, and the background moves by `f·Δψ = f·∫ω_y` across
/// and `f·Δθ = −f·∫ω_x` down.
fn integrated_shift(
    readings: &[ImuReading],
    bias: &ImuBias,
    config: &ImuConfig,
    f: f64,
) -> (f64, f64) {
    let dt = config.period_micros() as f64 * 1e-6;
    let r = config.camera_from_imu.rows().map(|row| row.map(f64::from));
    let (mut yaw, mut pitch) = (0.0, 0.0);
    for reading in readings {
        let w: Vec<f64> = (0..3)
            .map(|i| f64::from(reading.measured.gyro_rad_per_sec[i]) - bias.gyro_rad_per_sec[i])
            .collect();
        let camera: Vec<f64> = (0..3)
            .map(|i| (0..3).map(|j| r[i][j] * w[j]).sum())
            .collect();
        yaw += camera[1] * dt;
        pitch -= camera[0] * dt;
    }
    (f * yaw, f * pitch)
}

fn scene(geometry: MotionGeometry, trajectory: Trajectory, seed: u64) -> SceneRenderer {
    SceneRenderer::new(SceneConfig {
        duration_s: 8.0,
        seed,
        ..SceneConfig::new(Scenario {
            geometry,
            trajectory,
            illumination: Illumination::Day,
            background: Background::Urban,
            ..Scenario::default()
        })
    })
    .unwrap()
}

/// One-second windows of a scene: the integrated gyro against the renderer's shift, px.
fn window_errors(renderer: &SceneRenderer, config: &ImuConfig, remove: ImuBias) -> Vec<f64> {
    let all = readings(renderer, config);
    let f = renderer.config().camera.focal_px;
    let per_second = config.rate_hz as usize;
    let mut errors = Vec::new();
    for start in (0..all.len() - per_second).step_by(per_second / 2) {
        // Sample k covers (t_{k−1}, t_k]: samples start+1 ..= start+per_second span one second.
        let window = &all[start + 1..=start + per_second];
        let (t0, t1) = (
            all[start].camera_time_micros,
            window.last().unwrap().camera_time_micros,
        );
        let (x0, y0) = renderer.background_shift_px(t0);
        let (x1, y1) = renderer.background_shift_px(t1);
        let (dx, dy) = integrated_shift(window, &remove, config, f);
        errors.push((dx - (x1 - x0)).hypot(dy - (y1 - y0)));
    }
    errors
}

#[test]
fn the_gyro_integrates_to_the_background_shift_the_renderer_applied() {
    for (geometry, trajectory, seed) in [
        (MotionGeometry::Pursuit, Trajectory::Turning, 3),
        (MotionGeometry::HeadOn, Trajectory::Lateral, 8),
        (MotionGeometry::Evasion, Trajectory::Vertical, 21),
    ] {
        let renderer = scene(geometry, trajectory, seed);
        // Without noise the model is the renderer's (to f32 rounding of the samples).
        let exact = window_errors(&renderer, &noiseless(), ImuBias::default());
        let worst = exact.iter().copied().fold(0.0, f64::max);
        assert!(worst < 1e-3, "{geometry} noiseless: {worst} px");
        // With the default MPU-6000-class noise and the turn-on bias removed, a second of
        // integration stays within a fraction of a pixel: angle random walk N·√T·f ≈ 0.22 px.
        let config = ImuConfig::default();
        let bias = ImuModel::new(&config, seed).unwrap().turn_on_bias();
        let errors = window_errors(&renderer, &config, bias);
        let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
        let worst = errors.iter().copied().fold(0.0, f64::max);
        assert!(
            rms < 0.45 && worst < 1.0,
            "{geometry}: rms {rms} px, worst {worst} px"
        );
        // And the background really moved: the test measures something.
        let (x0, _) = renderer.background_shift_px(0);
        let moved = (0..8).map(|s| (renderer.background_shift_px(s * 1_000_000).0 - x0).abs());
        assert!(
            moved.fold(0.0, f64::max) > 50.0,
            "{geometry}: the camera should pan"
        );
    }
}

#[test]
fn a_level_camera_feels_gravity_up_and_the_mounting_rotates_it() {
    let renderer = scene(MotionGeometry::Pursuit, Trajectory::Straight, 4);
    for r in readings(&renderer, &noiseless()).iter().step_by(97) {
        // FLU body axes: up is +z, and the camera pitches by a few degrees at most.
        let [x, y, z] = r.truth.accel_m_per_sec2;
        assert!((x * x + y * y + z * z).sqrt() - 9.806_65 < 1e-9);
        assert!(z > 9.7 && y.abs() < 1e-12, "{:?}", r.truth);
    }
}

#[test]
fn the_written_imu_is_the_model_s_in_csv_and_in_mcap() {
    let dir = tempfile::tempdir().unwrap();
    let config = SceneConfig {
        duration_s: 0.3,
        seed: 5,
        imu: Some(ImuConfig {
            time_offset_micros: -2_500,
            ..ImuConfig::default()
        }),
        ..SceneConfig::new(Scenario::default())
    };
    let renderer = SceneRenderer::new(config.clone()).unwrap();
    let expected: Vec<_> = readings(&renderer, config.imu.as_ref().unwrap())
        .iter()
        .map(|r| r.measured)
        .collect();
    // 0.3 s at 200 Hz: samples at 0, 5, …, 300 ms, stamped 2.5 ms earlier on the IMU's clock.
    assert_eq!(expected.len(), 61);
    assert_eq!(expected[0].timestamp_micros, -2_500);
    for (name, is_mcap) in [("scene.raw", false), ("scene.mcap", true)] {
        let outputs = SceneOutputs::beside(&dir.path().join(name));
        let summary = aeuav_sim::write_scene(config.clone(), &outputs).unwrap();
        let imu = summary.imu.as_ref().unwrap();
        assert_eq!(imu.samples, 61);
        assert_eq!(imu.topic.is_some(), is_mcap);
        assert!(summary.files.contains(&"scene.imu.csv".to_owned()));
        let csv = aeuav_io::open_imu(&outputs.imu, &ImuReadOptions::default())
            .unwrap()
            .unwrap();
        let mut csv = csv;
        assert_eq!(read_all(csv.as_mut()).unwrap(), expected, "{name}: csv");
        // For MCAP the event file itself carries them; for RAW the sidecar is found beside it.
        let mut found = find_imu(&outputs.events, &ImuReadOptions::default())
            .unwrap()
            .unwrap();
        assert_eq!(
            read_all(found.as_mut()).unwrap(),
            expected,
            "{name}: {:?}",
            found.info()
        );
    }
    // Without an IMU the sidecar file goes, as a stale one would contradict the sidecar.
    let outputs = SceneOutputs::beside(&dir.path().join("scene.raw"));
    let summary = aeuav_sim::write_scene(
        SceneConfig {
            imu: None,
            ..config
        },
        &outputs,
    )
    .unwrap();
    assert!(summary.imu.is_none() && !outputs.imu.exists());
}
