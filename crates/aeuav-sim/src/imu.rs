//! The observer's IMU: a 6-axis gyroscope and accelerometer rigidly mounted with the camera,
//! sampled at 200 Hz (AE-UAV's platform rate), with the error model of an MPU-6000/BMI088-class
//! MEMS part.
//!
//! # What a sample holds
//! Sample `k` is at `t_k = k · period` on the camera's clock (written at `t_k + time offset`, the
//! IMU's own clock), for every `t_k` from 0 to the scene's end.
//!
//! - **Gyro**: the camera's mean angular rate over `[t_k − period, t_k]`, as an integrating MEMS
//!   gyro with a one-period anti-alias filter reports it. The camera turns by yaw ψ and pitch θ
//!   (the motion plan's, vibration included) and the renderer shifts the background by
//!   `(f·ψ, f·θ)`: in that small-angle model the camera-frame rate is `ω = (−θ̇, ψ̇, 0)`, so the
//!   sample is `(−Δθ, Δψ, 0) / period`, exactly what the rendered background did over the
//!   period (a test integrates it back to the renderer's shift). No roll: the renderer has none.
//! - **Accelerometer**: the specific force at the period's middle. The observer holds its
//!   velocity (the plans move the target relative to it), so this is the reaction to gravity,
//!   `(0, −g cos θ, −g sin θ)` in the camera frame for the attitude `R_y(ψ)·R_x(−θ)` (level at
//!   zero angles, y down).
//! - Both rotated into the IMU's axes by the fixed [`CameraFromImu`] (`v_imu = Rᵀ v_camera`),
//!   then `measured = true + turn-on bias + drift + white noise`, per axis:
//!   - the turn-on bias is drawn once per scene (σ [`ImuConfig::gyro_bias_sigma_rad_per_sec`],
//!     [`ImuConfig::accel_bias_sigma_m_per_sec2`]) and recorded in the sidecar;
//!   - the drift is a first-order Gauss–Markov process of correlation time
//!     [`ImuConfig::bias_correlation_s`], whose stationary σ is set so that its Allan deviation
//!     peaks at the configured bias instability (the peak is [`GAUSS_MARKOV_ADEV_PEAK`]·σ, at
//!     τ ≈ 1.89 τ_c);
//!   - the white noise has the configured density `N` (Allan deviation `N/√τ`): σ = `N·√rate` per
//!     sample.
//!
//! Randomness comes from the scene's `"imu"` stream only, so adding the IMU changed no other
//! output of a scene.

use fsft_core::{CameraFromImu, ImuSample};
use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::motion::MotionPlan;
use crate::rng::{Distributions, XorShift64, stream};

/// Standard gravity, m/s².
pub const GRAVITY_M_PER_SEC2: f64 = 9.806_65;
/// Peak of the Allan deviation of a first-order Gauss–Markov process, in units of its stationary
/// σ (reached at τ ≈ 1.893 τ_c): `max_x √((4e⁻ˣ − e⁻²ˣ + 2x − 3)/x²)`.
pub const GAUSS_MARKOV_ADEV_PEAK: f64 = 0.617_364;
/// Degrees per second in rad/s.
const DEG_PER_SEC: f64 = std::f64::consts::PI / 180.0;
/// µg in m/s².
const MICRO_G: f64 = 1e-6 * GRAVITY_M_PER_SEC2;

/// The IMU's rate, mounting and error model. Defaults: MPU-6000 noise densities (its datasheet's
/// rate noise spectral density 0.005 °/s/√Hz and 400 µg/√Hz), BMI088-class bias instabilities
/// (2 °/h, 40 µg), and turn-on biases left after an autopilot's level calibration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImuConfig {
    /// Sample rate, Hz. Default 200 (AE-UAV's platform).
    pub rate_hz: f64,
    /// Gyro white-noise density, rad/s/√Hz (angle random walk). Default 8.73e-5 (0.005 °/s/√Hz).
    pub gyro_noise_density_rad_per_sec_per_sqrt_hz: f64,
    /// Gyro bias instability (the Allan deviation's floor), rad/s. Default 9.70e-6 (2 °/h).
    pub gyro_bias_instability_rad_per_sec: f64,
    /// σ of the per-scene constant gyro bias, rad/s per axis. Default 3.49e-3 (0.2 °/s).
    pub gyro_bias_sigma_rad_per_sec: f64,
    /// Accelerometer white-noise density, m/s²/√Hz (velocity random walk). Default 3.92e-3
    /// (400 µg/√Hz).
    pub accel_noise_density_m_per_sec2_per_sqrt_hz: f64,
    /// Accelerometer bias instability, m/s². Default 3.92e-4 (40 µg).
    pub accel_bias_instability_m_per_sec2: f64,
    /// σ of the per-scene constant accelerometer bias, m/s² per axis. Default 0.049 (5 mg).
    pub accel_bias_sigma_m_per_sec2: f64,
    /// Correlation time of the bias drift, s. Default 100.
    pub bias_correlation_s: f64,
    /// The mounting: `v_camera = R · v_imu`. Default [`CameraFromImu::FLU_BODY`].
    pub camera_from_imu: CameraFromImu,
    /// The IMU's clock minus the camera's, µs (sample times are written on the IMU's clock).
    /// Default 0.
    pub time_offset_micros: i64,
}

impl Default for ImuConfig {
    fn default() -> Self {
        Self {
            rate_hz: 200.0,
            gyro_noise_density_rad_per_sec_per_sqrt_hz: 0.005 * DEG_PER_SEC,
            gyro_bias_instability_rad_per_sec: 2.0 * DEG_PER_SEC / 3600.0,
            gyro_bias_sigma_rad_per_sec: 0.2 * DEG_PER_SEC,
            accel_noise_density_m_per_sec2_per_sqrt_hz: 400.0 * MICRO_G,
            accel_bias_instability_m_per_sec2: 40.0 * MICRO_G,
            accel_bias_sigma_m_per_sec2: 5000.0 * MICRO_G,
            bias_correlation_s: 100.0,
            camera_from_imu: CameraFromImu::FLU_BODY,
            time_offset_micros: 0,
        }
    }
}

impl ImuConfig {
    /// Checks the numbers.
    ///
    /// # Errors
    /// A rate outside 1 Hz – 10 kHz or not a whole number of µs per sample, a negative or
    /// non-finite noise figure, a non-positive correlation time, an offset beyond an hour.
    pub fn validate(&self) -> Result<(), SimError> {
        let period = 1e6 / self.rate_hz;
        if !(1.0..=10_000.0).contains(&self.rate_hz) || (period - period.round()).abs() > 1e-9 {
            return Err(SimError::BadValue {
                name: "imu.rate_hz",
                value: self.rate_hz.to_string(),
                expected: "1 to 10000 Hz with a whole number of µs per sample",
            });
        }
        let figures = [
            (
                "imu.gyro_noise_density",
                self.gyro_noise_density_rad_per_sec_per_sqrt_hz,
            ),
            (
                "imu.gyro_bias_instability",
                self.gyro_bias_instability_rad_per_sec,
            ),
            ("imu.gyro_bias_sigma", self.gyro_bias_sigma_rad_per_sec),
            (
                "imu.accel_noise_density",
                self.accel_noise_density_m_per_sec2_per_sqrt_hz,
            ),
            (
                "imu.accel_bias_instability",
                self.accel_bias_instability_m_per_sec2,
            ),
            ("imu.accel_bias_sigma", self.accel_bias_sigma_m_per_sec2),
        ];
        for (name, value) in figures {
            if !(value.is_finite() && value >= 0.0) {
                return Err(SimError::BadValue {
                    name,
                    value: value.to_string(),
                    expected: "a finite non-negative noise figure",
                });
            }
        }
        if !(self.bias_correlation_s.is_finite() && self.bias_correlation_s > 0.0) {
            return Err(SimError::BadValue {
                name: "imu.bias_correlation_s",
                value: self.bias_correlation_s.to_string(),
                expected: "a positive number of seconds",
            });
        }
        if self.time_offset_micros.abs() > 3_600_000_000 {
            return Err(SimError::BadValue {
                name: "imu.time_offset_micros",
                value: self.time_offset_micros.to_string(),
                expected: "within an hour of the camera's clock",
            });
        }
        Ok(())
    }

    /// Time between samples, µs.
    #[must_use]
    pub fn period_micros(&self) -> i64 {
        (1e6 / self.rate_hz).round() as i64
    }

    /// σ of one gyro sample's white noise, rad/s (`N·√rate`).
    #[must_use]
    pub fn gyro_sample_sigma(&self) -> f64 {
        self.gyro_noise_density_rad_per_sec_per_sqrt_hz * self.rate_hz.sqrt()
    }

    /// σ of one accelerometer sample's white noise, m/s².
    #[must_use]
    pub fn accel_sample_sigma(&self) -> f64 {
        self.accel_noise_density_m_per_sec2_per_sqrt_hz * self.rate_hz.sqrt()
    }
}

/// A bias vector of the gyro and the accelerometer, IMU axes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ImuBias {
    /// Gyro bias, rad/s.
    pub gyro_rad_per_sec: [f64; 3],
    /// Accelerometer bias, m/s².
    pub accel_m_per_sec2: [f64; 3],
}

/// One sample and what it is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuReading {
    /// What the IMU reports (IMU clock and axes, `f32`).
    pub measured: ImuSample,
    /// Sample time on the camera's clock, µs.
    pub camera_time_micros: i64,
    /// The true rate and specific force, IMU axes (no bias, no noise).
    pub truth: ImuBias,
    /// The bias in this sample: turn-on plus drift.
    pub bias: ImuBias,
}

/// Generates the samples of one scene's IMU, in time order.
#[derive(Clone, Debug)]
pub struct ImuModel {
    config: ImuConfig,
    period_micros: i64,
    next_k: i64,
    turn_on: ImuBias,
    drift: [f64; 6],
    drift_decay: f64,
    drift_step_sigma: [f64; 6],
    white_sigma: [f64; 6],
    rng: XorShift64,
}

impl ImuModel {
    /// The IMU of the scene of `seed`: draws its turn-on bias and the drift's initial state.
    ///
    /// # Errors
    /// An invalid config ([`ImuConfig::validate`]).
    pub fn new(config: &ImuConfig, seed: u64) -> Result<Self, SimError> {
        config.validate()?;
        let mut rng = stream(seed, "imu");
        let mut draw3 = |sigma: f64| [(); 3].map(|()| sigma * rng.gaussian());
        let turn_on = ImuBias {
            gyro_rad_per_sec: draw3(config.gyro_bias_sigma_rad_per_sec),
            accel_m_per_sec2: draw3(config.accel_bias_sigma_m_per_sec2),
        };
        let period_micros = config.period_micros();
        let dt = period_micros as f64 * 1e-6;
        let drift_decay = (-dt / config.bias_correlation_s).exp();
        let stationary = |b: f64| b / GAUSS_MARKOV_ADEV_PEAK;
        let (gyro_drift, accel_drift) = (
            stationary(config.gyro_bias_instability_rad_per_sec),
            stationary(config.accel_bias_instability_m_per_sec2),
        );
        let sigma = [0, 1, 2, 3, 4, 5].map(|i| if i < 3 { gyro_drift } else { accel_drift });
        let drift = sigma.map(|s| s * rng.gaussian());
        let drift_step_sigma = sigma.map(|s| s * (1.0 - drift_decay * drift_decay).sqrt());
        let white_sigma = [0, 1, 2, 3, 4, 5].map(|i| {
            if i < 3 {
                config.gyro_sample_sigma()
            } else {
                config.accel_sample_sigma()
            }
        });
        Ok(Self {
            config: config.clone(),
            period_micros,
            next_k: 0,
            turn_on,
            drift,
            drift_decay,
            drift_step_sigma,
            white_sigma,
            rng,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &ImuConfig {
        &self.config
    }

    /// The per-scene constant bias.
    #[must_use]
    pub fn turn_on_bias(&self) -> ImuBias {
        self.turn_on
    }

    /// Camera-clock time of the next sample, µs.
    #[must_use]
    pub fn next_time_micros(&self) -> i64 {
        self.next_k * self.period_micros
    }

    /// The next sample, from the true rate and specific force (IMU axes) at its time.
    pub fn measure(&mut self, truth: ImuBias) -> ImuReading {
        let t = self.next_time_micros();
        self.next_k += 1;
        let truth6 = join(truth.gyro_rad_per_sec, truth.accel_m_per_sec2);
        let turn_on6 = join(self.turn_on.gyro_rad_per_sec, self.turn_on.accel_m_per_sec2);
        let mut bias6 = [0.0; 6];
        let mut values = [0f32; 6];
        for (i, value) in values.iter_mut().enumerate() {
            bias6[i] = turn_on6[i] + self.drift[i];
            let noise = self.white_sigma[i] * self.rng.gaussian();
            *value = (truth6[i] + bias6[i] + noise) as f32;
            self.drift[i] =
                self.drift[i] * self.drift_decay + self.drift_step_sigma[i] * self.rng.gaussian();
        }
        let bias = ImuBias {
            gyro_rad_per_sec: [bias6[0], bias6[1], bias6[2]],
            accel_m_per_sec2: [bias6[3], bias6[4], bias6[5]],
        };
        ImuReading {
            measured: ImuSample {
                timestamp_micros: t + self.config.time_offset_micros,
                gyro_rad_per_sec: [values[0], values[1], values[2]],
                accel_m_per_sec2: [values[3], values[4], values[5]],
            },
            camera_time_micros: t,
            truth,
            bias,
        }
    }

    /// The next sample of the scene moving by `plan`, when it falls at or before
    /// `until_micros` (camera clock).
    pub fn next_until(&mut self, plan: &MotionPlan, until_micros: i64) -> Option<ImuReading> {
        let t = self.next_time_micros();
        if t > until_micros {
            return None;
        }
        let period_s = self.period_micros as f64 * 1e-6;
        let t_s = t as f64 * 1e-6;
        let gyro = mean_camera_rate(plan, t_s - period_s, t_s);
        let accel = specific_force(plan, t_s - 0.5 * period_s);
        let r = self.config.camera_from_imu;
        let truth = ImuBias {
            gyro_rad_per_sec: imu_from_camera(&r, gyro),
            accel_m_per_sec2: imu_from_camera(&r, accel),
        };
        Some(self.measure(truth))
    }
}

/// Gyro then accelerometer axes in one array.
fn join(gyro: [f64; 3], accel: [f64; 3]) -> [f64; 6] {
    [gyro[0], gyro[1], gyro[2], accel[0], accel[1], accel[2]]
}

/// `Rᵀ v` in `f64` for a camera-frame vector.
fn imu_from_camera(r: &CameraFromImu, v: [f64; 3]) -> [f64; 3] {
    let rows = r.rows().map(|row| row.map(f64::from));
    [0, 1, 2].map(|j| rows[0][j] * v[0] + rows[1][j] * v[1] + rows[2][j] * v[2])
}

/// The camera's mean angular rate over `[t0, t1]` seconds, camera frame, rad/s, in the
/// renderer's small-angle model: `(−Δθ, Δψ, 0) / (t1 − t0)`.
#[must_use]
pub fn mean_camera_rate(plan: &MotionPlan, t0_s: f64, t1_s: f64) -> [f64; 3] {
    let (yaw0, pitch0) = plan.state(t0_s).yaw_pitch_rad;
    let (yaw1, pitch1) = plan.state(t1_s).yaw_pitch_rad;
    let dt = t1_s - t0_s;
    [-(pitch1 - pitch0) / dt, (yaw1 - yaw0) / dt, 0.0]
}

/// The specific force the camera feels at `t_s`, camera frame, m/s²: gravity's reaction for the
/// attitude `R_y(ψ)·R_x(−θ)` (the observer does not accelerate).
#[must_use]
pub fn specific_force(plan: &MotionPlan, t_s: f64) -> [f64; 3] {
    let (_, pitch) = plan.state(t_s).yaw_pitch_rad;
    let (s, c) = pitch.sin_cos();
    [0.0, -GRAVITY_M_PER_SEC2 * c, -GRAVITY_M_PER_SEC2 * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn still() -> ImuBias {
        ImuBias::default()
    }

    /// Overlapping Allan deviation of `x` (samples `dt` apart) at `m` samples per cluster.
    fn allan_deviation(x: &[f64], dt: f64, m: usize) -> f64 {
        let mut cumulative = vec![0.0];
        for v in x {
            cumulative.push(cumulative.last().unwrap_or(&0.0) + v * dt);
        }
        let n = cumulative.len();
        let tau = m as f64 * dt;
        let terms = n - 2 * m;
        let sum: f64 = (0..terms)
            .map(|k| (cumulative[k + 2 * m] - 2.0 * cumulative[k + m] + cumulative[k]).powi(2))
            .sum();
        (sum / (2.0 * tau * tau * terms as f64)).sqrt()
    }

    #[test]
    fn white_noise_has_the_configured_density() {
        let config = ImuConfig {
            gyro_bias_instability_rad_per_sec: 0.0,
            accel_bias_instability_m_per_sec2: 0.0,
            ..ImuConfig::default()
        };
        let mut imu = ImuModel::new(&config, 3).unwrap();
        let bias = imu.turn_on_bias();
        let n = 60_000u32;
        let readings: Vec<ImuReading> = (0..n).map(|_| imu.measure(still())).collect();
        let n = f64::from(n);
        let dt = 1.0 / config.rate_hz;
        for axis in 0..6 {
            let (density, b) = if axis < 3 {
                (
                    config.gyro_noise_density_rad_per_sec_per_sqrt_hz,
                    bias.gyro_rad_per_sec[axis],
                )
            } else {
                (
                    config.accel_noise_density_m_per_sec2_per_sqrt_hz,
                    bias.accel_m_per_sec2[axis - 3],
                )
            };
            let x: Vec<f64> = readings
                .iter()
                .map(|r| {
                    let m = &r.measured;
                    let v = if axis < 3 {
                        m.gyro_rad_per_sec[axis]
                    } else {
                        m.accel_m_per_sec2[axis - 3]
                    };
                    f64::from(v) - b
                })
                .collect();
            let mean = x.iter().sum::<f64>() / n;
            let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            let expected = density * config.rate_hz.sqrt();
            assert!(
                (sd / expected - 1.0).abs() < 0.02,
                "axis {axis}: σ {sd} vs {expected}"
            );
            assert!(
                mean.abs() < 4.0 * expected / n.sqrt(),
                "axis {axis}: mean {mean}"
            );
            // Angle (velocity) random walk: the Allan deviation is N/√τ at every τ.
            for m in [1, 20, 200] {
                let adev = allan_deviation(&x, dt, m);
                let tau = m as f64 * dt;
                let expected = density / tau.sqrt();
                assert!(
                    (adev / expected - 1.0).abs() < 0.1,
                    "axis {axis} τ {tau}: {adev} vs {expected}"
                );
            }
        }
    }

    #[test]
    fn bias_drift_peaks_at_the_configured_instability() {
        // A short correlation time, so that a few thousand τ_c fit in the test.
        let config = ImuConfig {
            gyro_noise_density_rad_per_sec_per_sqrt_hz: 0.0,
            accel_noise_density_m_per_sec2_per_sqrt_hz: 0.0,
            bias_correlation_s: 0.5,
            rate_hz: 100.0,
            ..ImuConfig::default()
        };
        let mut imu = ImuModel::new(&config, 11).unwrap();
        let readings: Vec<ImuReading> = (0..400_000).map(|_| imu.measure(still())).collect();
        let dt = 0.01;
        let m = (1.893 * config.bias_correlation_s / dt).round() as usize;
        for axis in [0, 4] {
            let x: Vec<f64> = readings
                .iter()
                .map(|r| {
                    if axis < 3 {
                        r.bias.gyro_rad_per_sec[axis]
                    } else {
                        r.bias.accel_m_per_sec2[axis - 3]
                    }
                })
                .collect();
            let expected = if axis < 3 {
                config.gyro_bias_instability_rad_per_sec
            } else {
                config.accel_bias_instability_m_per_sec2
            };
            let peak = allan_deviation(&x, dt, m);
            assert!(
                (peak / expected - 1.0).abs() < 0.1,
                "axis {axis}: {peak} vs {expected}"
            );
            // The measured samples carry exactly that bias (no noise configured).
            let r = readings[1234];
            let measured = if axis < 3 {
                r.measured.gyro_rad_per_sec[axis]
            } else {
                r.measured.accel_m_per_sec2[axis - 3]
            };
            assert!((f64::from(measured) - x[1234]).abs() < 1e-6);
        }
    }

    #[test]
    fn turn_on_biases_spread_as_configured_and_follow_the_seed() {
        let config = ImuConfig::default();
        let draws: Vec<ImuBias> = (0..2000)
            .map(|seed| ImuModel::new(&config, seed).unwrap().turn_on_bias())
            .collect();
        let sd = |f: &dyn Fn(&ImuBias) -> f64| {
            (draws.iter().map(|b| f(b).powi(2)).sum::<f64>() / draws.len() as f64).sqrt()
        };
        let gyro = sd(&|b| b.gyro_rad_per_sec[1]);
        let accel = sd(&|b| b.accel_m_per_sec2[2]);
        assert!(
            (gyro / config.gyro_bias_sigma_rad_per_sec - 1.0).abs() < 0.06,
            "{gyro}"
        );
        assert!(
            (accel / config.accel_bias_sigma_m_per_sec2 - 1.0).abs() < 0.06,
            "{accel}"
        );
        assert_eq!(
            ImuModel::new(&config, 5).unwrap().turn_on_bias(),
            ImuModel::new(&config, 5).unwrap().turn_on_bias()
        );
    }

    #[test]
    fn bad_configs_are_refused() {
        for config in [
            ImuConfig {
                rate_hz: 0.0,
                ..ImuConfig::default()
            },
            ImuConfig {
                rate_hz: 300.0, // 3333.3 µs per sample
                ..ImuConfig::default()
            },
            ImuConfig {
                gyro_noise_density_rad_per_sec_per_sqrt_hz: f64::NAN,
                ..ImuConfig::default()
            },
            ImuConfig {
                bias_correlation_s: 0.0,
                ..ImuConfig::default()
            },
        ] {
            assert!(ImuModel::new(&config, 1).is_err(), "{config:?}");
        }
    }
}
