//! The standard benchmark suite: 24 sequences stratified over motion geometry × illumination ×
//! background, with trajectories and size classes rotated through them so that every trajectory
//! meets every geometry and every illumination, like the AE-UAV scenario table. Each sequence has
//! its own seed derived from the suite seed; sequences render in parallel (rayon) and the output
//! does not depend on the order they finish in.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use crate::error::SimError;
use crate::output::{SceneOutputs, SceneSummary, write_scene};
use crate::render::SceneConfig;
use crate::scenario::{Background, Illumination, MotionGeometry, Scenario, SizeClass, Trajectory};

/// Manifest file name written in the suite folder.
pub const MANIFEST: &str = "manifest.json";

/// One sequence of the suite.
#[derive(Clone, Debug, Serialize)]
pub struct SuiteEntry {
    /// Sequence name, also the stem of its files.
    pub name: String,
    /// The event file, relative to the suite folder.
    pub events: String,
    /// Dense truth, relative.
    pub truth: String,
    /// Keyframes, relative.
    pub keyframes: String,
    /// What the sequence holds.
    pub summary: SceneSummary,
}

/// The manifest: every sequence and its attributes.
#[derive(Clone, Debug, Serialize)]
pub struct Manifest {
    /// Suite seed.
    pub seed: u64,
    /// Sequence length, seconds.
    pub duration_s: f64,
    /// Distractor passes per sequence.
    pub distractors: u32,
    /// The sequences.
    pub sequences: Vec<SuiteEntry>,
}

/// The 24 scenarios of the suite, in order.
#[must_use]
pub fn scenarios() -> Vec<Scenario> {
    let mut out = Vec::new();
    for (g, &geometry) in MotionGeometry::ALL.iter().enumerate() {
        for (l, &illumination) in Illumination::ALL.iter().enumerate() {
            for (b, &background) in Background::ALL.iter().enumerate() {
                let trajectory = Trajectory::ALL[(g + l + 2 * b) % 4];
                // Small and medium dominate, as in AE-UAV; head-on starts small and ends large,
                // evasion starts medium and ends small or tiny.
                let size = match (geometry, (l + b) % 4) {
                    (MotionGeometry::HeadOn, 3) | (MotionGeometry::Pursuit, 0) => SizeClass::Tiny,
                    (MotionGeometry::Evasion, 0 | 2) | (MotionGeometry::Pursuit, 3) => {
                        SizeClass::Medium
                    }
                    _ => SizeClass::Small,
                };
                out.push(Scenario {
                    geometry,
                    illumination,
                    background,
                    trajectory,
                    size,
                });
            }
        }
    }
    out
}

/// The name of sequence `index` of `scenario`, e.g. `s07-evasion-night-on-urban-turning`.
#[must_use]
pub fn name(index: usize, scenario: &Scenario) -> String {
    format!(
        "s{index:02}-{}-{}-{}-{}",
        scenario.geometry, scenario.illumination, scenario.background, scenario.trajectory
    )
}

/// How to write a suite.
#[derive(Clone, Debug, PartialEq)]
pub struct SuiteOptions {
    /// Sequence length, seconds.
    pub duration_s: f64,
    /// Suite seed (sequence `i` renders with seed `1000·seed + i`).
    pub seed: u64,
    /// Event file extension: `raw` or `mcap`.
    pub extension: String,
    /// Also write per-event labels.
    pub labels: bool,
    /// Distractor passes per sequence (see [`crate::distractor`]); 0 renders the standard suite.
    pub distractors: u32,
}

/// Writes the suite into `dir` (created) and its manifest.
///
/// # Errors
/// A file that cannot be written, an invalid scene config (named by sequence).
pub fn write_suite(dir: &Path, options: &SuiteOptions) -> Result<Manifest, SimError> {
    let SuiteOptions {
        duration_s,
        seed,
        ref extension,
        labels,
        distractors,
    } = *options;
    std::fs::create_dir_all(dir).map_err(|source| SimError::File {
        path: dir.display().to_string(),
        source,
    })?;
    let scenarios = scenarios();
    let sequences: Result<Vec<SuiteEntry>, SimError> = scenarios
        .par_iter()
        .enumerate()
        .map(|(i, scenario)| {
            let name = name(i, scenario);
            let events = PathBuf::from(format!("{name}.{extension}"));
            let mut outputs = SceneOutputs::beside(&dir.join(&events));
            if labels {
                outputs.labels = Some(dir.join(format!("{name}.labels.npy")));
            }
            let config = SceneConfig {
                duration_s,
                seed: seed.wrapping_mul(1000).wrapping_add(i as u64),
                distractors,
                ..SceneConfig::new(*scenario)
            };
            let summary = write_scene(config, &outputs)?;
            let relative = |p: &Path| {
                p.file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_default()
            };
            Ok(SuiteEntry {
                name,
                events: relative(&outputs.events),
                truth: relative(&outputs.truth),
                keyframes: relative(&outputs.keyframes),
                summary,
            })
        })
        .collect();
    let manifest = Manifest {
        seed,
        duration_s,
        distractors,
        sequences: sequences?,
    };
    let path = dir.join(MANIFEST);
    let json = serde_json::to_string_pretty(&manifest).unwrap_or_default();
    std::fs::write(&path, json).map_err(|source| SimError::File {
        path: path.display().to_string(),
        source,
    })?;
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_suite_covers_every_factor_pairing() {
        let all = scenarios();
        assert_eq!(all.len(), 24);
        for g in MotionGeometry::ALL {
            for t in Trajectory::ALL {
                assert!(
                    all.iter().any(|s| s.geometry == *g && s.trajectory == *t),
                    "{g} × {t}"
                );
            }
        }
        for l in Illumination::ALL {
            for t in Trajectory::ALL {
                assert!(
                    all.iter()
                        .any(|s| s.illumination == *l && s.trajectory == *t),
                    "{l} × {t}"
                );
            }
        }
        let small = all.iter().filter(|s| s.size == SizeClass::Small).count();
        assert!(small >= 8, "small targets dominate: {small}");
    }
}
