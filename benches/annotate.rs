//! The annotator: fitting 10 000 keyframes (11 min of 15 fps annotation), and labelling events
//! (decode excluded) on an AE-UAV-like stream: 3.8 Mev/s over the 1280 × 720 view with 0.4 % of
//! the events on a 40 × 30 px target that turns and drifts. In parallel (rayon, every core) and on
//! one thread. Medians per call; events/s from the item counter.

use aeuav_annotate::{FitOptions, Keyframe, Labeller, Trajectory, fit};
use divan::counter::ItemsCount;
use divan::{Bencher, black_box};
use fsft_core::rng::XorShift64;

const EVENTS: usize = 8_000_000;
const RATE_EV_PER_S: f64 = 3.8e6;

fn keyframes(n: usize) -> Vec<Keyframe> {
    let mut rng = XorShift64::new(3);
    (0..n)
        .map(|i| {
            let t = (i as f64 * 1e6 / 15.0).round() as i64;
            let s = t as f64 * 1e-6;
            let noise = |rng: &mut XorShift64| rng.next_f64() - 0.5;
            Keyframe::new(
                t,
                [
                    640.0 + 300.0 * (0.4 * s).sin() + noise(&mut rng),
                    360.0 + 150.0 * (0.3 * s).cos() + noise(&mut rng),
                    40.0 + 4.0 * (0.2 * s).sin(),
                    30.0,
                ],
            )
        })
        .collect()
}

struct Stream {
    x: Vec<u16>,
    y: Vec<u16>,
    t: Vec<i64>,
}

fn stream(trajectory: &dyn Trajectory) -> Stream {
    let mut rng = XorShift64::new(9);
    let (mut x, mut y, mut t) = (
        Vec::with_capacity(EVENTS),
        Vec::with_capacity(EVENTS),
        Vec::with_capacity(EVENTS),
    );
    for i in 0..EVENTS {
        let time = (i as f64 / RATE_EV_PER_S * 1e6) as i64;
        let (px, py) = if rng.below(250) == 0 {
            let [cx, cy, w, h] = trajectory
                .values_at(time)
                .unwrap_or([640.0, 360.0, 40.0, 30.0]);
            let u = cx + w * (rng.next_f64() - 0.5);
            let v = cy + h * (rng.next_f64() - 0.5);
            (u.clamp(0.0, 1279.0) as u16, v.clamp(0.0, 719.0) as u16)
        } else {
            (rng.below(1280) as u16, rng.below(720) as u16)
        };
        x.push(px);
        y.push(py);
        t.push(time);
    }
    Stream { x, y, t }
}

fn main() {
    divan::main();
}

#[divan::bench]
fn fit_10000_keyframes(bencher: Bencher<'_, '_>) {
    let keyframes = keyframes(10_000);
    let options = FitOptions::default();
    bencher
        .bench_local(|| black_box(fit(black_box(&keyframes), &options).map(|t| t.span_micros())));
}

#[divan::bench(args = ["parallel", "one thread"])]
fn label_events(bencher: Bencher<'_, '_>, mode: &str) {
    let spline = match fit(&keyframes(64), &FitOptions::default()) {
        Ok(spline) => spline,
        Err(e) => panic!("the bench keyframes fit: {e}"),
    };
    let events = stream(&spline);
    let mut labels = vec![0u8; EVENTS];
    let labeller = Labeller::new(&spline);
    bencher.counter(ItemsCount::new(EVENTS)).bench_local(|| {
        let counts = if mode == "parallel" {
            labeller.label(&events.x, &events.y, &events.t, &mut labels)
        } else {
            labeller.label_serial(&events.x, &events.y, &events.t, &mut labels)
        };
        black_box(counts.target)
    });
}
