//! The slow pathway's operators, one at a time, on the ROI sizes the tracker uses: 48² (the
//! smallest ROI), 112² (a 37 px target at the default `roi_scale` of 3) and 256² (the largest).
//! The input is a ring of events (a silhouette outline, a third of the side across) over sparse
//! noise, as a time surface and as its binarisation. Medians per call.

use divan::{Bencher, black_box};
use fsft_core::image::Image;
use fsft_core::imgproc::{
    CannyScratch, ComponentScratch, GaussianScratch, SkeletonScratch, box_mean, canny, close,
    connected_components, gaussian_blur, gradient_magnitude, max_filter, open, percentile, scharr,
    skeletonize,
};
use fsft_core::rng::XorShift64;

/// ROI sides, px: the smallest, a typical, the largest (`slow_path.roi_px_range`).
const SIDES: [usize; 3] = [48, 112, 256];

fn surface(side: usize) -> Image<f32> {
    let mut img = Image::new(side, side);
    let mut rng = XorShift64::new(5);
    let c = side as f32 / 2.0;
    let radius = side as f32 / 6.0;
    for y in 0..side {
        for x in 0..side {
            let d = (x as f32 - c).hypot(y as f32 - c);
            let on_outline = (d - radius).abs() < 2.0;
            let noise = rng.below(50) == 0;
            if on_outline || noise {
                img.set(x, y, 0.2 + 0.8 * rng.next_f64() as f32);
            }
        }
    }
    img
}

fn binary(side: usize) -> Image<u8> {
    let s = surface(side);
    let mut out = Image::new(side, side);
    for (o, &v) in out.as_mut_slice().iter_mut().zip(s.as_slice()) {
        *o = if v > 0.3 { 255 } else { 0 };
    }
    out
}

fn main() {
    divan::main();
}

#[divan::bench(args = SIDES)]
fn scharr_and_magnitude(bencher: Bencher<'_, '_>, side: usize) {
    let input = surface(side);
    let (mut dx, mut dy, mut m) = (
        Image::new(side, side),
        Image::new(side, side),
        Image::new(side, side),
    );
    bencher.bench_local(|| {
        scharr(&input, &mut dx, &mut dy);
        gradient_magnitude(&dx, &dy, &mut m);
        black_box(m.as_slice()[0])
    });
}

#[divan::bench(args = SIDES)]
fn gaussian_sigma_1_5(bencher: Bencher<'_, '_>, side: usize) {
    let input = surface(side);
    let mut out = Image::new(side, side);
    let mut scratch = GaussianScratch::new(side, side);
    bencher.bench_local(|| gaussian_blur(&input, 1.5, &mut out, &mut scratch));
}

#[divan::bench(args = SIDES)]
fn box_mean_5(bencher: Bencher<'_, '_>, side: usize) {
    let input = surface(side);
    let (mut out, mut scratch) = (Image::new(side, side), Image::new(side, side));
    bencher.bench_local(|| box_mean(&input, 5, &mut out, &mut scratch));
}

#[divan::bench(args = SIDES)]
fn max_filter_9(bencher: Bencher<'_, '_>, side: usize) {
    let input = surface(side);
    let (mut out, mut scratch) = (Image::new(side, side), Image::new(side, side));
    bencher.bench_local(|| max_filter(&input, 9, &mut out, &mut scratch));
}

#[divan::bench(args = SIDES)]
fn canny_median_thresholds(bencher: Bencher<'_, '_>, side: usize) {
    let input = surface(side);
    let mut edges = Image::new(side, side);
    let mut scratch = CannyScratch::new(side, side);
    bencher.bench_local(|| canny(&input, 1.5, 3.5, &mut edges, &mut scratch));
}

#[divan::bench(args = SIDES)]
fn skeleton(bencher: Bencher<'_, '_>, side: usize) {
    let input = binary(side);
    let mut out = Image::new(side, side);
    let mut scratch = SkeletonScratch::new(side * side);
    bencher.bench_local(|| skeletonize(&input, &mut out, &mut scratch));
}

#[divan::bench(args = SIDES)]
fn close_then_open(bencher: Bencher<'_, '_>, side: usize) {
    let input = binary(side);
    let (mut a, mut b, mut c) = (
        Image::new(side, side),
        Image::new(side, side),
        Image::new(side, side),
    );
    bencher.bench_local(|| {
        close(&input, &mut a, &mut c);
        open(&a, &mut b, &mut c);
    });
}

#[divan::bench(args = SIDES)]
fn components(bencher: Bencher<'_, '_>, side: usize) {
    let mask = binary(side);
    let score = surface(side);
    let mut out = Vec::with_capacity(256);
    let mut scratch = ComponentScratch::new(side * side);
    bencher.bench_local(|| connected_components(&mask, &score, &mut out, &mut scratch));
}

#[divan::bench(args = SIDES)]
fn quantile(bencher: Bencher<'_, '_>, side: usize) {
    let input = surface(side);
    let mut scratch = vec![0.0; side * side];
    bencher.bench_local(|| percentile(input.as_slice(), 0.9, &mut scratch));
}
