//! The nearest other object, followed while it is near the target, so the two can be told
//! apart when they touch (the identity gate's view of a crossing; config
//! `identity.neighbour_reach_box_sides`).
//!
//! A look-alike that passes within about a box side of the target joins the target's blob (two
//! objects that touch are one blob in the region image), and the refinement's centroid is then
//! the pair's: it moves towards the other object by a fraction of the box side each packet, a
//! step the identity gate's floor admits, and when the two part the estimate leaves with
//! whichever is nearer. Before they touch, the other object is a blob of its own. This module
//! follows the nearest one within the reach: a least-squares line through its blob's centroids
//! over time. Once it has been seen on [`MIN_SEEN`] packets, keeps to its line within
//! [`MAX_RESIDUAL_BOX_SIDES`], moves relative to the target by at least
//! [`MIN_RELATIVE_BOX_SIDES_PER_SEC`], and is no longer apart, its prediction parts the
//! joined blob: two means over the blob's cells from the two predicted centres
//! ([`super::blobs::Blobs::split_towards`]); its share's centroid goes on feeding its line. It
//! is forgotten when it leaves the reach, when it goes unseen (neither apart nor joined) for
//! more than [`MAX_MISSES`] packets in a row, or after [`MAX_MERGED_SECS`] joined. A fragment
//! of the target itself (a night light outside the predicted box) moves with it, and clutter
//! moves with the background (the ego-motion stage's estimate, when it runs): neither parts the
//! blob.
//!
//! The constants are this project's. [`MAX_RESIDUAL_BOX_SIDES`] was chosen on the crowded suite
//! of seed 1 (0.1, 0.2, 0.3) and [`MIN_SEEN`] between 3 and 4 there; the others are set by
//! reasoning, and the reach (the one setting) was left at 2 box sides. Measured in
//! docs/BENCHMARKS.md, "Look-alikes that touch the target".

/// Packets an object must be seen apart from the target before its prediction parts them.
pub(crate) const MIN_SEEN: u32 = 4;
/// Largest RMS distance of its sightings from its line, box sides, for its prediction to part
/// the blob (clutter's fragments flicker; an object moves along a line).
pub(crate) const MAX_RESIDUAL_BOX_SIDES: f32 = 0.3;
/// Least speed relative to the target, box sides per second, for an object to part the blob
/// (slower, it is a fragment of the target or clutter that moves with it).
pub(crate) const MIN_RELATIVE_BOX_SIDES_PER_SEC: f32 = 2.0;
/// Packets in a row an object may go unseen (neither apart nor joined) and still be followed.
pub(crate) const MAX_MISSES: u32 = 2;
/// Longest the two stay joined on the other object's prediction, s.
pub(crate) const MAX_MERGED_SECS: f32 = 0.6;
/// An object seen within this many box sides of its prediction is the one followed.
pub(crate) const ASSOCIATION_BOX_SIDES: f32 = 0.75;
/// Smallest and largest object followed, in multiples of the target blob's cells (smaller is
/// noise, larger is clutter).
pub(crate) const CELLS_RATIO: (f32, f32) = (0.25, 3.0);

/// Where the followed object was seen in a packet, sensor px: its own blob's centroid, or the
/// centre of its share of the target's blob once the two have joined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Sighting {
    Apart((f32, f32)),
    Joined((f32, f32)),
}

/// The line fitted to an object's sightings.
#[derive(Clone, Copy, Debug)]
struct Line {
    /// Its position at the last packet, sensor px.
    at: (f32, f32),
    /// Its velocity, px/s.
    velocity: (f32, f32),
    /// The sightings' RMS distance from it, px.
    rms: f32,
}

impl Line {
    /// Its position `dt_secs` after the last packet.
    fn after(&self, dt_secs: f32) -> (f32, f32) {
        (
            self.at.0 + self.velocity.0 * dt_secs,
            self.at.1 + self.velocity.1 * dt_secs,
        )
    }
}

/// The object followed near the target: a straight line fitted by least squares to its
/// sightings (time from the first, position), so one centroid's noise, or an object entering
/// the region's edge, does not throw its prediction.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Neighbour {
    /// Time since the first sighting, s.
    age_secs: f32,
    /// Sums over the sightings: count, `t`, `t²`, `x`, `t·x`, `y`, `t·y`, `x²`, `y²` (positions
    /// relative to the first sighting, so the squares keep their precision).
    sums: [f32; 9],
    /// The first sighting, sensor px.
    origin: (f32, f32),
    /// Packets in a row it was not seen.
    misses: u32,
    /// Time it has spent joined to the target, s.
    merged_secs: f32,
}

impl Neighbour {
    /// Forgets the object.
    pub(crate) fn clear(&mut self) {
        *self = Self::default();
    }

    fn seen(&self) -> u32 {
        self.sums[0] as u32
    }

    /// The fitted line (`None` before two sightings at different times).
    fn line(&self) -> Option<Line> {
        let [n, st, stt, sx, stx, sy, sty, sxx, syy] = self.sums;
        let det = n * stt - st * st;
        if n < 2.0 || det <= 1e-9 * n * n {
            return None;
        }
        let v = ((n * stx - st * sx) / det, (n * sty - st * sy) / det);
        let a = ((sx - v.0 * st) / n, (sy - v.1 * st) / n);
        // Residual sums of squares of the least-squares fit.
        let rss = (sxx - a.0 * sx - v.0 * stx) + (syy - a.1 * sy - v.1 * sty);
        let t = self.age_secs;
        Some(Line {
            at: (self.origin.0 + a.0 + v.0 * t, self.origin.1 + a.1 + v.1 * t),
            velocity: v,
            rms: (rss.max(0.0) / n).sqrt(),
        })
    }

    /// Where it is predicted `dt_secs` on, when it has been seen on [`MIN_SEEN`] packets and
    /// moves fast enough to part the blob relative to the target (velocity `target_velocity`,
    /// px/s; box side `side_px`) and to the background (`background_velocity`, from the
    /// ego-motion stage, when known): clutter that moves with the background is not followed.
    pub(crate) fn parting(
        &self,
        dt_secs: f32,
        target_velocity: (f32, f32),
        background_velocity: Option<(f32, f32)>,
        side_px: f32,
    ) -> Option<(f32, f32)> {
        let line = self.line().filter(|_| self.seen() >= MIN_SEEN)?;
        if line.rms > MAX_RESIDUAL_BOX_SIDES * side_px {
            return None;
        }
        let (least, v) = (MIN_RELATIVE_BOX_SIDES_PER_SEC * side_px, line.velocity);
        let moves_from = |u: (f32, f32)| (v.0 - u.0).hypot(v.1 - u.1) >= least;
        (moves_from(target_velocity) && background_velocity.is_none_or(moves_from))
            .then_some(line.after(dt_secs))
    }

    /// Its predicted position `dt_secs` on (the last sighting before the line).
    fn predicted(&self, dt_secs: f32) -> (f32, f32) {
        if let Some(line) = self.line() {
            return line.after(dt_secs);
        }
        let n = self.sums[0].max(1.0);
        (
            self.origin.0 + self.sums[3] / n,
            self.origin.1 + self.sums[5] / n,
        )
    }

    fn add(&mut self, at: (f32, f32)) {
        if self.seen() == 0 {
            self.origin = at;
        }
        let t = self.age_secs;
        let (x, y) = (at.0 - self.origin.0, at.1 - self.origin.1);
        let terms = [1.0, t, t * t, x, t * x, y, t * y, x * x, y * y];
        for (sum, v) in self.sums.iter_mut().zip(terms) {
            *sum += v;
        }
    }

    /// Takes the packet's sighting (`None` when the object was not seen), `dt_secs` the packet's length, `target`
    /// the target's predicted position, `side_px` its box side and `reach_px` how far from the
    /// target an object is followed.
    pub(crate) fn observe(
        &mut self,
        sighting: Option<Sighting>,
        dt_secs: f32,
        target: (f32, f32),
        side_px: f32,
        reach_px: f32,
    ) {
        let dt = dt_secs.max(1e-4);
        if self.seen() == 0 {
            if let Some(Sighting::Apart(at)) = sighting {
                self.add(at);
            }
            return;
        }
        let predicted = self.predicted(dt);
        self.age_secs += dt;
        let near = |at: (f32, f32)| {
            (at.0 - predicted.0).hypot(at.1 - predicted.1) <= ASSOCIATION_BOX_SIDES * side_px
        };
        match sighting {
            Some(Sighting::Apart(at)) if near(at) => {
                self.add(at);
                self.misses = 0;
                self.merged_secs = 0.0;
            }
            Some(Sighting::Joined(at)) if self.seen() >= MIN_SEEN => {
                // Its share of the joined blob: the line goes on from it.
                self.add(at);
                self.merged_secs += dt;
            }
            Some(Sighting::Apart(at)) if self.seen() < MIN_SEEN => {
                // Another object, before this one was established: follow that one instead.
                self.clear();
                self.add(at);
                return;
            }
            _ => self.misses += 1,
        }
        let at = self.predicted(0.0);
        let gone = (at.0 - target.0).hypot(at.1 - target.1) > reach_px;
        if gone || self.misses > MAX_MISSES || self.merged_secs > MAX_MERGED_SECS {
            self.clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f32 = 1.0 / 60.0;
    const SIDE: f32 = 12.0;
    const REACH: f32 = 24.0;

    #[test]
    fn an_object_seen_apart_is_predicted_along_its_line() {
        // 120 px/s along x towards a target at rest at (100, 100), with a pixel of wobble.
        let mut n = Neighbour::default();
        for k in 0..6 {
            let wobble = if k % 2 == 0 { 0.5 } else { -0.5 };
            let at = (80.0 + 120.0 * DT * k as f32, 104.0 + wobble);
            assert_eq!(
                n.parting(DT, (0.0, 0.0), None, SIDE).is_some(),
                k >= MIN_SEEN as usize
            );
            n.observe(Some(Sighting::Apart(at)), DT, (100.0, 100.0), SIDE, REACH);
        }
        let at = n.parting(DT, (0.0, 0.0), None, SIDE).expect("established");
        let want = 80.0 + 120.0 * DT * 6.0;
        assert!(
            (at.0 - want).abs() < 0.5 && (at.1 - 104.0).abs() < 0.5,
            "{at:?}"
        );
        // Joined to the target, it still parts the blob.
        n.observe(Some(Sighting::Joined(at)), DT, (100.0, 100.0), SIDE, REACH);
        assert!(n.parting(DT, (0.0, 0.0), None, SIDE).is_some());
        // Unseen for more than `MAX_MISSES` packets, it is forgotten.
        for _ in 0..=MAX_MISSES {
            n.observe(None, DT, (100.0, 100.0), SIDE, REACH);
        }
        assert!(n.parting(DT, (0.0, 0.0), None, SIDE).is_none());
    }

    #[test]
    fn an_object_that_moves_with_the_target_does_not_part_it() {
        // A fragment 10 px beside a target that moves at 60 px/s: it moves with it.
        let mut n = Neighbour::default();
        for k in 0..8 {
            let x = 100.0 + 60.0 * DT * k as f32;
            n.observe(
                Some(Sighting::Apart((x + 10.0, 100.0))),
                DT,
                (x, 100.0),
                SIDE,
                REACH,
            );
        }
        assert!(n.parting(DT, (60.0, 0.0), None, SIDE).is_none());
        assert!(
            n.parting(DT, (-60.0, 0.0), None, SIDE).is_some(),
            "against a target going the other way"
        );
        // Moving with the background, it is clutter.
        assert!(
            n.parting(DT, (-60.0, 0.0), Some((55.0, 0.0)), SIDE)
                .is_none(),
            "with the background"
        );
    }
}
