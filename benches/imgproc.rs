//! The slow pathway's operators, one at a time, on a 112 × 112 plane (the ROI of a 37 px target
//! at the default `roi_scale` of 3): a ring of events (a silhouette outline) over sparse noise,
//! as a time surface and as its binarisation. Medians per call.

use divan::{Bencher, black_box};
use fsft_core::image::Image;
use fsft_core::imgproc::{
    CannyScratch, ComponentScratch, GaussianScratch, SkeletonScratch, box_mean, canny, close,
    connected_components, gaussian_blur, gradient_magnitude, max_filter, open, percentile, scharr,
    skeletonize,
};
use fsft_core::synthetic::XorShift64;

const SIDE: usize = 112;

fn surface() -> Image<f32> {
    let mut img = Image::new(SIDE, SIDE);
    let mut rng = XorShift64::new(5);
    let c = SIDE as f32 / 2.0;
    for y in 0..SIDE {
        for x in 0..SIDE {
            let d = (x as f32 - c).hypot(y as f32 - c);
            let on_outline = (d - 18.0).abs() < 2.0;
            let noise = rng.below(50) == 0;
            if on_outline || noise {
                img.set(x, y, 0.2 + 0.8 * rng.next_f64() as f32);
            }
        }
    }
    img
}

fn binary() -> Image<u8> {
    let s = surface();
    let mut out = Image::new(SIDE, SIDE);
    for (o, &v) in out.as_mut_slice().iter_mut().zip(s.as_slice()) {
        *o = if v > 0.3 { 255 } else { 0 };
    }
    out
}

fn main() {
    divan::main();
}

#[divan::bench]
fn scharr_and_magnitude(bencher: Bencher<'_, '_>) {
    let input = surface();
    let (mut dx, mut dy, mut m) = (
        Image::new(SIDE, SIDE),
        Image::new(SIDE, SIDE),
        Image::new(SIDE, SIDE),
    );
    bencher.bench_local(|| {
        scharr(&input, &mut dx, &mut dy);
        gradient_magnitude(&dx, &dy, &mut m);
        black_box(m.as_slice()[0])
    });
}

#[divan::bench]
fn gaussian_sigma_1_5(bencher: Bencher<'_, '_>) {
    let input = surface();
    let mut out = Image::new(SIDE, SIDE);
    let mut scratch = GaussianScratch::new(SIDE, SIDE);
    bencher.bench_local(|| gaussian_blur(&input, 1.5, &mut out, &mut scratch));
}

#[divan::bench]
fn box_mean_5(bencher: Bencher<'_, '_>) {
    let input = surface();
    let (mut out, mut scratch) = (Image::new(SIDE, SIDE), Image::new(SIDE, SIDE));
    bencher.bench_local(|| box_mean(&input, 5, &mut out, &mut scratch));
}

#[divan::bench]
fn max_filter_9(bencher: Bencher<'_, '_>) {
    let input = surface();
    let (mut out, mut scratch) = (Image::new(SIDE, SIDE), Image::new(SIDE, SIDE));
    bencher.bench_local(|| max_filter(&input, 9, &mut out, &mut scratch));
}

#[divan::bench]
fn canny_median_thresholds(bencher: Bencher<'_, '_>) {
    let input = surface();
    let mut edges = Image::new(SIDE, SIDE);
    let mut scratch = CannyScratch::new(SIDE, SIDE);
    bencher.bench_local(|| canny(&input, 1.5, 3.5, &mut edges, &mut scratch));
}

#[divan::bench]
fn skeleton(bencher: Bencher<'_, '_>) {
    let input = binary();
    let mut out = Image::new(SIDE, SIDE);
    let mut scratch = SkeletonScratch::new(SIDE * SIDE);
    bencher.bench_local(|| skeletonize(&input, &mut out, &mut scratch));
}

#[divan::bench]
fn close_then_open(bencher: Bencher<'_, '_>) {
    let input = binary();
    let (mut a, mut b, mut c) = (
        Image::new(SIDE, SIDE),
        Image::new(SIDE, SIDE),
        Image::new(SIDE, SIDE),
    );
    bencher.bench_local(|| {
        close(&input, &mut a, &mut c);
        open(&a, &mut b, &mut c);
    });
}

#[divan::bench]
fn components(bencher: Bencher<'_, '_>) {
    let mask = binary();
    let score = surface();
    let mut out = Vec::with_capacity(256);
    let mut scratch = ComponentScratch::new(SIDE * SIDE);
    bencher.bench_local(|| connected_components(&mask, &score, &mut out, &mut scratch));
}

#[divan::bench]
fn quantile(bencher: Bencher<'_, '_>) {
    let input = surface();
    let mut scratch = vec![0.0; SIDE * SIDE];
    bencher.bench_local(|| percentile(input.as_slice(), 0.9, &mut scratch));
}
