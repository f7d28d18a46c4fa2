//! Binarisation: `out = 255` where `input > threshold`, else 0 (OpenCV `cv2.threshold` with
//! `THRESH_BINARY` and `maxval = 255`). NaN is below every threshold.

use crate::image::Image;

/// Writes `255 · 1[input > threshold]` into `out`.
///
/// # Panics
/// When the images differ in size.
pub fn threshold(input: &Image<f32>, threshold: f32, out: &mut Image<u8>) {
    assert!(input.same_size(out), "threshold: image sizes differ");
    for (o, &v) in out.as_mut_slice().iter_mut().zip(input.as_slice()) {
        *o = if v > threshold { 255 } else { 0 };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strictly_above_is_on() {
        let input = Image::from_rows(&[[0.0f32, 0.5, 0.51, f32::NAN]]);
        let mut out = Image::new(4, 1);
        threshold(&input, 0.5, &mut out);
        assert_eq!(out.as_slice(), &[0, 0, 255, 0]);
    }
}
