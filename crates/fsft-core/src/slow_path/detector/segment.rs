//! The segmentation of one activation's score (the paper's Eq. `select`): quantile threshold,
//! closing and opening, components, and the choice of the valid component that best matches
//! the expectation.

use super::{Detection, Detector, Expectation, MAX_SEEDS};
use crate::config::SlowPathConfig;
use crate::geometry::BoundingBox;
use crate::image::Image;
use crate::imgproc::{Component, close, connected_components, open, percentile, threshold};
use crate::region::PixelRegion;

impl Detector {
    /// Thresholds the score, cleans the mask and finds its components (into `found`). With an
    /// expected box, the quantile leaves about `score_area_factor` times its area above the
    /// threshold.
    pub(super) fn segment(&mut self, expect: Expectation, config: &SlowPathConfig) {
        let (w, h) = (self.score.width(), self.score.height());
        let expected_area = expect
            .size
            .map_or(expect.max_side_px * expect.max_side_px, |(bw, bh)| bw * bh);
        // In samples.
        let expected_area = expected_area / (self.bin * self.bin) as f32;
        let share = config.score_area_factor * expected_area / (w * h) as f32;
        let quantile = config.score_quantile.max(1.0 - share);
        let q = percentile(self.score.as_slice(), quantile, &mut self.quantile).unwrap_or(0.0);
        // Zero scores (no feature at all) never pass, whatever the quantile.
        threshold(&self.score, q.max(0.0), &mut self.mask);
        close(&self.mask, &mut self.mask_out, &mut self.mask_tmp);
        open(&self.mask_out, &mut self.mask, &mut self.mask_tmp);
        connected_components(
            &self.mask,
            &self.score,
            &mut self.found,
            &mut self.components,
        );
    }

    /// The first valid box among the best [`MAX_SEEDS`] components (by score sum times the
    /// centre prior), in sensor coordinates.
    pub(super) fn select(
        &mut self,
        region: PixelRegion,
        expect: Expectation,
        config: &SlowPathConfig,
    ) -> Option<Detection> {
        let (w, h) = (self.score.width(), self.score.height());
        let center = (w as f32 / 2.0, h as f32 / 2.0);
        let bin = self.bin as f32;
        let prior_sigma = config.center_prior_box_sides
            * expect
                .size
                .map_or(w.max(h) as f32 / 2.0, |(bw, bh)| bw.max(bh) / bin);
        // Components by score times the centre prior: the best MAX_SEEDS, by repeated scans.
        let weight = |c: &Component| {
            let (l, t, r, b) = c.bounds;
            let cx = (l + r) as f32 / 2.0 - center.0;
            let cy = (t + b) as f32 / 2.0 - center.1;
            c.score * (-(cx * cx + cy * cy) / (2.0 * prior_sigma * prior_sigma)).exp()
        };
        let mut tried = [usize::MAX; MAX_SEEDS];
        for slot in 0..MAX_SEEDS {
            let mut best = None;
            for (i, c) in self.found.iter().enumerate() {
                if tried[..slot].contains(&i) {
                    continue;
                }
                let w = weight(c);
                if best.is_none_or(|(_, bw)| w > bw) {
                    best = Some((i, w));
                }
            }
            let Some((k, _)) = best else { break };
            tried[slot] = k;
            let Component {
                bounds,
                area,
                score,
            } = self.found[k];
            let Some((l, t, r, b)) =
                recent_bounds(bounds, &self.mask, &self.surface, config.binarize_threshold)
            else {
                continue;
            };
            // Sensor pixels from samples.
            let (cw, ch) = ((r - l) as f32 * bin, (b - t) as f32 * bin);
            let area = area * self.bin * self.bin;
            if !valid(cw, ch, area, expect, config) {
                continue;
            }
            let detection = Detection {
                bbox: BoundingBox {
                    cx: f32::from(region.x0) + l as f32 * bin + cw / 2.0,
                    cy: f32::from(region.y0) + t as f32 * bin + ch / 2.0,
                    w: cw,
                    h: ch,
                },
                score,
                area,
            };
            return Some(detection);
        }
        None
    }
}

/// The bounds of the recent events (`S > threshold`) on the mask inside `bounds`: the box of
/// the target's events rather than of the smoothed score around them.
fn recent_bounds(
    bounds: (usize, usize, usize, usize),
    mask: &Image<u8>,
    surface: &Image<f32>,
    threshold: f32,
) -> Option<(usize, usize, usize, usize)> {
    let (l, t, r, b) = bounds;
    let mut out: Option<(usize, usize, usize, usize)> = None;
    for y in t..b {
        for x in l..r {
            if mask.at(x, y) != 0 && surface.at(x, y) > threshold {
                out = Some(out.map_or((x, y, x + 1, y + 1), |(l, t, r, b)| {
                    (l.min(x), t.min(y), r.max(x + 1), b.max(y + 1))
                }));
            }
        }
    }
    out
}

/// Whether a component of size `w × h` and `area` pixels passes the validation.
fn valid(w: f32, h: f32, area: usize, expect: Expectation, config: &SlowPathConfig) -> bool {
    let compact = area as f32 / (w * h) >= config.min_compactness;
    let aspect = w / h;
    match expect.size {
        Some((bw, bh)) => {
            let change = (aspect / (bw / bh)).max((bw / bh) / aspect);
            let scale = (w * h / (bw * bh)).sqrt();
            compact
                && change <= config.max_aspect_change
                && scale >= config.min_scale_change
                && scale <= 1.0 / config.min_scale_change
        }
        None => {
            compact
                && w.min(h) >= expect.min_side_px
                && w.max(h) <= expect.max_side_px
                && aspect.max(1.0 / aspect) <= expect.max_aspect
        }
    }
}

#[cfg(test)]
mod tests {
    use super::valid;
    use crate::config::SlowPathConfig;
    use crate::geometry::BoundingBox;
    use crate::slow_path::detector::Expectation;

    #[test]
    fn a_box_of_the_wrong_shape_is_not_valid() {
        let config = SlowPathConfig::default();
        let expect = Expectation::like(BoundingBox {
            cx: 0.0,
            cy: 0.0,
            w: 20.0,
            h: 20.0,
        });
        assert!(valid(20.0, 18.0, 300, expect, &config));
        assert!(
            !valid(60.0, 10.0, 500, expect, &config),
            "aspect 6 against 1"
        );
        assert!(!valid(6.0, 6.0, 36, expect, &config), "a third of the size");
        assert!(!valid(20.0, 20.0, 20, expect, &config), "compactness 0.05");
        assert!(valid(10.0, 10.0, 60, Expectation::any(4.0, 64.0), &config));
        assert!(!valid(3.0, 3.0, 9, Expectation::any(4.0, 64.0), &config));
        assert!(!valid(
            80.0,
            80.0,
            3000,
            Expectation::any(4.0, 64.0),
            &config
        ));
    }
}
