//! The stateless operators (`fsft_core::imgproc`) on numpy planes.

use fsft_core::image::Image;
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::convert::Plane;
use crate::error::value_error;

pub(crate) fn plane_f32(array: &PyReadonlyArray2<'_, f32>, name: &str) -> PyResult<Image<f32>> {
    let (h, w) = (array.shape()[0], array.shape()[1]);
    let values = array
        .as_slice()
        .map_err(|_| value_error(format!("{name} must be a C-contiguous 2-D array")))?;
    let mut image = Image::new(w, h);
    image.as_mut_slice().copy_from_slice(values);
    Ok(image)
}

pub(crate) fn to_numpy<'py, T: numpy::Element + Copy>(
    py: Python<'py>,
    image: &Image<T>,
) -> PyResult<Plane<'py, T>> {
    PyArray1::from_slice(py, image.as_slice()).reshape([image.height(), image.width()])
}

/// Scharr derivatives `(dx, dy)` of a float32 image (OpenCV `cv2.Scharr`, reflect-101 border).
#[pyfunction]
pub(crate) fn scharr<'py>(
    py: Python<'py>,
    image: PyReadonlyArray2<'py, f32>,
) -> PyResult<(Plane<'py, f32>, Plane<'py, f32>)> {
    let input = plane_f32(&image, "image")?;
    let (mut dx, mut dy) = (
        Image::new(input.width(), input.height()),
        Image::new(input.width(), input.height()),
    );
    fsft_core::imgproc::scharr(&input, &mut dx, &mut dy);
    Ok((to_numpy(py, &dx)?, to_numpy(py, &dy)?))
}

/// Canny edges (255/0) of a float32 image on Scharr derivatives, thresholds on the L2
/// magnitude.
#[pyfunction]
pub(crate) fn canny<'py>(
    py: Python<'py>,
    image: PyReadonlyArray2<'py, f32>,
    low: f32,
    high: f32,
) -> PyResult<Plane<'py, u8>> {
    if !(low.is_finite() && high.is_finite() && low <= high) {
        return Err(value_error(format!(
            "thresholds must be finite with low <= high ({low}, {high})"
        )));
    }
    let input = plane_f32(&image, "image")?;
    let mut edges = Image::new(input.width(), input.height());
    let mut scratch = fsft_core::imgproc::CannyScratch::new(input.width(), input.height());
    fsft_core::imgproc::canny(&input, low, high, &mut edges, &mut scratch);
    to_numpy(py, &edges)
}

/// The Zhang–Suen skeleton (255/0) of a binary uint8 image (non-zero is foreground).
#[pyfunction]
pub(crate) fn skeletonize<'py>(
    py: Python<'py>,
    mask: PyReadonlyArray2<'py, u8>,
) -> PyResult<Plane<'py, u8>> {
    let (h, w) = (mask.shape()[0], mask.shape()[1]);
    let values = mask
        .as_slice()
        .map_err(|_| value_error("mask must be a C-contiguous 2-D array"))?;
    let mut input = Image::new(w, h);
    input.as_mut_slice().copy_from_slice(values);
    let mut out = Image::new(w, h);
    let mut scratch = fsft_core::imgproc::SkeletonScratch::new(w * h);
    fsft_core::imgproc::skeletonize(&input, &mut out, &mut scratch);
    to_numpy(py, &out)
}
