//! Direction-guided candidate generation (the paper's Eq. `candidate_cone`): offsets `δ` on a
//! grid with `‖δ‖ ≤ r` and `δ·d/‖δ‖ ≥ cos θ`, plus `δ = 0`, into a buffer of fixed capacity.
//!
//! With `θ = 90°` the cone is the forward half disc, about half the search area. Without a
//! direction the whole disc is searched. When the grid would exceed the capacity its spacing is
//! widened by `√2` steps until it fits, so the work per packet is bounded.

/// Fills `out` (cleared first, never grown past its capacity) with candidate offsets.
pub fn generate(
    radius_px: f32,
    step_px: f32,
    direction: Option<(f32, f32)>,
    cos_half_angle: f32,
    out: &mut Vec<(f32, f32)>,
) {
    let capacity = out.capacity().max(1);
    let mut step = step_px.max(0.25);
    loop {
        out.clear();
        out.push((0.0, 0.0));
        let k = (radius_px / step).floor() as i32;
        let mut overflow = false;
        'grid: for j in -k..=k {
            for i in -k..=k {
                if i == 0 && j == 0 {
                    continue;
                }
                let (dx, dy) = (i as f32 * step, j as f32 * step);
                let norm = dx.hypot(dy);
                if norm > radius_px {
                    continue;
                }
                if let Some((ux, uy)) = direction
                    && (dx * ux + dy * uy) < cos_half_angle * norm - 1e-6
                {
                    continue;
                }
                if out.len() == capacity {
                    overflow = true;
                    break 'grid;
                }
                out.push((dx, dy));
            }
        }
        if !overflow {
            return;
        }
        step *= std::f32::consts::SQRT_2;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forward_cone_is_about_half_the_disc() {
        let mut all = Vec::with_capacity(4096);
        generate(10.0, 1.0, None, 0.0, &mut all);
        let mut half = Vec::with_capacity(4096);
        generate(10.0, 1.0, Some((1.0, 0.0)), 0.0, &mut half);
        let ratio = half.len() as f32 / all.len() as f32;
        assert!((0.45..0.6).contains(&ratio), "{ratio}");
        assert!(half.iter().all(|&(dx, _)| dx >= 0.0));
        assert!(all.iter().all(|&(dx, dy)| dx.hypot(dy) <= 10.0));
    }

    #[test]
    fn capacity_is_never_exceeded() {
        let mut out = Vec::with_capacity(20);
        generate(30.0, 1.0, None, 0.0, &mut out);
        assert!(out.len() <= 20 && out.len() > 5, "{}", out.len());
        assert_eq!(out.capacity(), 20, "no reallocation");
        assert_eq!(out[0], (0.0, 0.0));
    }
}
