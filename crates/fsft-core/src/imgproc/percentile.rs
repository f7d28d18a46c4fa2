//! The `q`-quantile of a plane by selection (`select_nth_unstable`) on a caller-provided copy:
//! O(n) on average, no allocation (faster than a 4096-bin histogram on a 112² plane: 16 against
//! 23 µs, `cargo bench --bench imgproc`). Nearest-rank: the value of rank `round(q·(n − 1))`.
//! NaN values sort last (`f32::total_cmp`).

/// The `q`-quantile (`q` clamped to `[0, 1]`) of `values`, using `scratch` (resized within its
/// capacity by the caller: it must hold `values.len()` elements). `None` for no values.
///
/// # Panics
/// When `scratch` is shorter than `values`.
pub fn percentile(values: &[f32], q: f32, scratch: &mut [f32]) -> Option<f32> {
    if values.is_empty() {
        return None;
    }
    let copy = &mut scratch[..values.len()];
    copy.copy_from_slice(values);
    let rank = ((values.len() - 1) as f32 * q.clamp(0.0, 1.0)).round() as usize;
    let (_, value, _) = copy.select_nth_unstable_by(rank, f32::total_cmp);
    Some(*value)
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // exact values are selected, not computed
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_a_known_set() {
        let values = [5.0, 1.0, 4.0, 2.0, 3.0];
        let mut scratch = [0.0; 5];
        assert_eq!(percentile(&values, 0.0, &mut scratch), Some(1.0));
        assert_eq!(percentile(&values, 0.5, &mut scratch), Some(3.0));
        assert_eq!(percentile(&values, 1.0, &mut scratch), Some(5.0));
        assert_eq!(percentile(&[], 0.5, &mut scratch), None);
        assert_eq!(values, [5.0, 1.0, 4.0, 2.0, 3.0], "input untouched");
    }
}
