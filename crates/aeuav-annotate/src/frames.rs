//! Frame-level ground truth at any rate, and the comparison of a trajectory with dense truth.

use std::io::Write;

use fsft_core::packet::rate_times;

use crate::error::{AnnotateError, Result};
use crate::keyframes::Keyframe;
use crate::trajectory::Trajectory;

/// The frame times at `hz` over the annotated span, first to last keyframe
/// (`fsft_core::packet::rate_times`).
pub fn frame_times<T: Trajectory + ?Sized>(trajectory: &T, hz: f64) -> Result<Vec<i64>> {
    if !(hz.is_finite() && hz > 0.0 && hz <= 1e6) {
        return Err(AnnotateError::BadOption {
            name: "frame rate",
            value: hz,
            reason: "the frame rate must be in (0, 1e6] Hz",
        });
    }
    let (start, end) = trajectory.span_micros();
    Ok(rate_times(start, end, hz).collect())
}

/// `(t_us, [cx, cy, w, h])` at each frame time at `hz`.
pub fn frames<T: Trajectory + ?Sized>(trajectory: &T, hz: f64) -> Result<Vec<(i64, [f64; 4])>> {
    frame_times(trajectory, hz)?
        .into_iter()
        .map(|t| Ok((t, trajectory.values_at(t)?)))
        .collect()
}

/// Writes frames as CSV `t_us,cx,cy,w,h` (the layout every tool of the workspace reads).
pub fn write_frames_csv(mut out: impl Write, frames: &[(i64, [f64; 4])]) -> std::io::Result<()> {
    writeln!(out, "t_us,cx,cy,w,h")?;
    for (t, [cx, cy, w, h]) in frames {
        writeln!(out, "{t},{cx:.3},{cy:.3},{w:.3},{h:.3}")?;
    }
    Ok(())
}

/// Dense truth (a box every few ms, as the scene renderer writes it, or frames at a rate),
/// linearly interpolated between its rows. Rows may hold invalid boxes (NaN, zero size: a target
/// out of view); whoever scores against them decides what those count as.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseTruth {
    rows: Vec<Keyframe>,
}

impl DenseTruth {
    /// Truth from rows with strictly increasing times (at least one).
    pub fn new(rows: Vec<Keyframe>) -> Result<Self> {
        crate::keyframes::validate_times(&rows, 1)?;
        Ok(Self { rows })
    }

    /// First and last row time, µs.
    #[must_use]
    pub fn span_micros(&self) -> (i64, i64) {
        let (first, last) = (&self.rows[0], &self.rows[self.rows.len() - 1]);
        (first.timestamp_micros, last.timestamp_micros)
    }

    /// The truth box at `t_micros`, or `None` outside the rows' span.
    #[must_use]
    pub fn at(&self, t_micros: i64) -> Option<[f64; 4]> {
        let i = self
            .rows
            .partition_point(|r| r.timestamp_micros <= t_micros);
        if i == 0 {
            return None;
        }
        let a = &self.rows[i - 1];
        if a.timestamp_micros == t_micros {
            return Some(a.values());
        }
        let b = self.rows.get(i)?;
        let s = (t_micros - a.timestamp_micros) as f64
            / (b.timestamp_micros - a.timestamp_micros) as f64;
        let (va, vb) = (a.values(), b.values());
        Some(std::array::from_fn(|k| va[k] + s * (vb[k] - va[k])))
    }
}

/// Mean IoU of `trajectory` against `truth` over the frames at `hz` where both are defined, and
/// the number of frames; `None` when there are none.
pub fn mean_iou<T: Trajectory + ?Sized>(
    trajectory: &T,
    truth: &DenseTruth,
    hz: f64,
) -> Result<Option<(f64, usize)>> {
    let mut sum = 0.0;
    let mut frames = 0usize;
    for t in frame_times(trajectory, hz)? {
        let (Some(want), Ok(got)) = (truth.at(t), trajectory.values_at(t)) else {
            continue;
        };
        sum += crate::keyframes::bounding_box(got).iou(&crate::keyframes::bounding_box(want));
        frames += 1;
    }
    Ok((frames > 0).then(|| (sum / frames as f64, frames)))
}
