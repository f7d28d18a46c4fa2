//! `aeuav-sim`: synthetic air-to-air event-camera scenes with exact ground truth, built the way
//! the AE-UAV paper describes its data (section "Acquisition System and Plan").
//!
//! An observer UAV carries a 1280×720 event camera (EVK4 HD, 12 mm lens) and films a small
//! quadcopter 8 to 150 m away. The target is a real silhouette (body, arms, spinning rotors,
//! legs, LEDs at night) rendered with anti-aliased edges at sub-pixel positions; the background
//! is sky or a textured city that the camera's pan, tilt and vibration slide across the sensor;
//! an event pixel model turns the frames (1 ms apart, events timed to the microsecond inside) into
//! events. Every random choice comes from the scene seed: the same seed gives the same bytes.
//!
//! | module | what |
//! |---|---|
//! | [`scenario`] | the factors: geometry, illumination, background, trajectory, size |
//! | `fsft_core::CameraIntrinsics` | pinhole projection (the workspace's one camera) |
//! | [`motion`] | target range and direction, camera rotation |
//! | [`target`] | the silhouette, its coverage of a pixel, its exact box |
//! | [`distractor`] | other drones, birds and strobes passing near the target |
//! | [`background`] | log-intensity panoramas |
//! | [`dvs`] | the event pixel |
//! | [`imu`] | the observer's IMU: gyro and accelerometer with bias and noise |
//! | [`render`] | one scene, step by step |
//! | [`output`] | events, dense truth, keyframes, labels, sidecar, preview |
//! | [`suite`] | the standard benchmark suite |

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

pub mod background;
pub mod distractor;
pub mod dvs;
pub mod error;
pub mod imu;
pub mod motion;
pub mod output;
pub mod render;
pub mod rng;
pub mod scenario;
pub mod suite;
pub mod target;

pub use error::SimError;
pub use imu::{ImuConfig, ImuModel};
pub use output::{SceneOutputs, SceneSummary, write_scene};
pub use render::{SceneConfig, SceneRenderer, StepTruth};
pub use scenario::{Background, Illumination, MotionGeometry, Scenario, SizeClass, Trajectory};
