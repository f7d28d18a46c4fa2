//! The benchmark suites. The standard (`plain`) suite: 24 sequences stratified over motion
//! geometry × illumination × background, with trajectories and size classes rotated through them
//! so that every trajectory meets every geometry and every illumination, like the AE-UAV scenario
//! table. The `fast` family: the same stratification over the fast geometries (close passes,
//! orbits, tumbling objects; [`crate::motion`]) with tiny and small targets, the target's
//! neighbourhood rendered in finer steps ([`FAST_TARGET_STEP_MICROS`]). Each sequence has its own seed derived from the suite seed;
//! sequences render in parallel (rayon) and the output does not depend on the order they finish
//! in.

use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::Serialize;

use crate::error::SimError;
use crate::imu::ImuConfig;
use crate::output::{SceneOutputs, SceneSummary, write_scene};
use crate::render::SceneConfig;
use crate::scenario::{Background, Illumination, MotionGeometry, Scenario, SizeClass, Trajectory};

/// Manifest file name written in the suite folder.
pub const MANIFEST: &str = "manifest.json";
/// Target step of the fast family, µs ([`SceneConfig::target_step_micros`], inside 1000 µs render
/// steps): the target moves 0.5–1.5 px per sub-step at 5,000–15,000 px/s. Measured
/// (`cargo run --release -p aeuav-sim --example step_study`, docs/BENCHMARKS.md): the events
/// near the target match a uniform 100 µs render exactly and a 25 µs one to 1 % in count, at a
/// fifth of the uniform render's cost; 1000 µs alone loses 20–30 % of the target's events and
/// misplaces 7–18 % of the rest.
pub const FAST_TARGET_STEP_MICROS: i64 = 100;

/// A family of suites.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Family {
    /// The standard suite: the paper's geometries (`s00`…`s23`).
    Plain,
    /// Fast targets: close passes, orbits and tumbling objects at 5,000–15,000 px/s
    /// (`f00`…`f23`).
    Fast,
}

impl Family {
    /// The family's scenarios, in order.
    #[must_use]
    pub fn scenarios(self) -> Vec<Scenario> {
        match self {
            Self::Plain => scenarios(),
            Self::Fast => fast_scenarios(),
        }
    }

    /// The family's default target step, µs (see [`SceneConfig::target_step_micros`]).
    #[must_use]
    pub const fn target_step_micros(self) -> Option<i64> {
        match self {
            Self::Plain => None,
            Self::Fast => Some(FAST_TARGET_STEP_MICROS),
        }
    }

    /// Sequence names start with this letter.
    #[must_use]
    pub const fn prefix(self) -> char {
        match self {
            Self::Plain => 's',
            Self::Fast => 'f',
        }
    }

    /// Offset of the sequence seeds within the suite seed's thousand (so that the families'
    /// sequences never share a seed).
    const fn seed_offset(self) -> u64 {
        match self {
            Self::Plain => 0,
            Self::Fast => 500,
        }
    }

    /// Every family.
    pub const ALL: [Self; 2] = [Self::Plain, Self::Fast];

    /// The name used on the command line.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Plain => "plain",
            Self::Fast => "fast",
        }
    }
}

impl std::str::FromStr for Family {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|f| f.name() == text)
            .ok_or_else(|| format!("{text:?} is not one of plain, fast"))
    }
}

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
    /// The family.
    pub family: Family,
    /// Render step, µs.
    pub step_micros: i64,
    /// Target step inside it, µs, when the target's neighbourhood is sub-stepped.
    pub target_step_micros: Option<i64>,
    /// The sequences.
    pub sequences: Vec<SuiteEntry>,
}

/// The 24 scenarios of the suite, in order.
#[must_use]
pub fn scenarios() -> Vec<Scenario> {
    stratified(MotionGeometry::PLAIN, |geometry, l, b| {
        // Small and medium dominate, as in AE-UAV; head-on starts small and ends large,
        // evasion starts medium and ends small or tiny.
        match (geometry, (l + b) % 4) {
            (MotionGeometry::HeadOn, 3) | (MotionGeometry::Pursuit, 0) => SizeClass::Tiny,
            (MotionGeometry::Evasion, 0 | 2) | (MotionGeometry::Pursuit, 3) => SizeClass::Medium,
            _ => SizeClass::Small,
        }
    })
}

/// The 24 scenarios of the fast family: its three geometries × illumination × background, the
/// trajectories rotated as in [`scenarios`], tiny and small targets alternating.
#[must_use]
pub fn fast_scenarios() -> Vec<Scenario> {
    stratified(MotionGeometry::FAST, |_, l, b| {
        if (l + b) % 2 == 0 {
            SizeClass::Small
        } else {
            SizeClass::Tiny
        }
    })
}

/// Geometry × illumination × background, the trajectory rotated by `(g + l + 2b) mod 4`, the size
/// from `size(geometry, l, b)`.
fn stratified(
    geometries: &[MotionGeometry],
    size: impl Fn(MotionGeometry, usize, usize) -> SizeClass,
) -> Vec<Scenario> {
    let mut out = Vec::new();
    for (g, &geometry) in geometries.iter().enumerate() {
        for (l, &illumination) in Illumination::ALL.iter().enumerate() {
            for (b, &background) in Background::ALL.iter().enumerate() {
                let trajectory = Trajectory::ALL[(g + l + 2 * b) % 4];
                let size = size(geometry, l, b);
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

/// The name of sequence `index` of `scenario`, e.g. `s07-evasion-night-on-urban-turning` (the
/// fast family's start with `f`).
#[must_use]
pub fn name(index: usize, scenario: &Scenario) -> String {
    let prefix = if scenario.geometry.is_fast() {
        Family::Fast
    } else {
        Family::Plain
    }
    .prefix();
    format!(
        "{prefix}{index:02}-{}-{}-{}-{}",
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
    /// Which suite. Default [`Family::Plain`].
    pub family: Family,
    /// Render step, µs. Default 1000.
    pub step_micros: i64,
    /// Target step, µs; `None` takes the family's ([`Family::target_step_micros`]).
    pub target_step_micros: Option<i64>,
    /// The observer's IMU of every sequence; `None` writes none.
    pub imu: Option<ImuConfig>,
}

impl SuiteOptions {
    /// The standard suite of 8 s sequences for `seed`, as `.raw` files, with the default IMU.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self {
            duration_s: 8.0,
            seed,
            extension: "raw".into(),
            labels: false,
            distractors: 0,
            family: Family::Plain,
            step_micros: 1000,
            target_step_micros: None,
            imu: Some(ImuConfig::default()),
        }
    }
}

/// Writes the suite into `dir` (created) and its manifest.
///
/// # Errors
/// A file that cannot be written, an invalid scene config (named by sequence).
pub fn write_suite(dir: &Path, options: &SuiteOptions) -> Result<Manifest, SimError> {
    write_suite_with_progress(dir, options, &|_| {})
}

/// The number of sequences [`write_suite`] renders for `family`.
#[must_use]
pub fn sequence_count(family: Family) -> usize {
    family.scenarios().len()
}

/// [`write_suite`], calling `done(name)` as each sequence is written (from the rendering
/// threads, in any order).
///
/// # Errors
/// As [`write_suite`].
pub fn write_suite_with_progress(
    dir: &Path,
    options: &SuiteOptions,
    done: &(dyn Fn(&str) + Sync),
) -> Result<Manifest, SimError> {
    let SuiteOptions {
        duration_s,
        seed,
        ref extension,
        labels,
        distractors,
        family,
        step_micros,
        target_step_micros,
        ref imu,
    } = *options;
    let target_step_micros = target_step_micros.or(family.target_step_micros());
    std::fs::create_dir_all(dir).map_err(|source| SimError::File {
        path: dir.display().to_string(),
        source,
    })?;
    let scenarios = family.scenarios();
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
                seed: seed
                    .wrapping_mul(1000)
                    .wrapping_add(family.seed_offset() + i as u64),
                distractors,
                step_micros,
                target_step_micros,
                imu: imu.clone(),
                ..SceneConfig::new(*scenario)
            };
            let summary = write_scene(config, &outputs)?;
            done(&name);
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
        family,
        step_micros,
        target_step_micros,
        sequences: sequences?,
    };
    let path = dir.join(MANIFEST);
    let json = serde_json::to_string_pretty(&manifest).unwrap_or_default();
    aeuav_io::output::write_atomically(&path, json).map_err(|source| SimError::File {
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
        for g in MotionGeometry::PLAIN {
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
