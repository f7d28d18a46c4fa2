//! Simulator speed: render steps (1 ms of scene each) per second, events included, for a sparse
//! sky scene and a dense urban night scene. The scene is built (texture drawn, sensor adapted)
//! outside the timed part; each iteration renders 50 steps.
//!
//! The suite target (24 sequences of 8 s in under 10 minutes on 2 cores) needs about 640 steps/s
//! per core on average.

use aeuav_sim::{Background, Illumination, Scenario, SceneConfig, SceneRenderer};
use divan::counter::ItemsCount;
use divan::{Bencher, black_box};
use fsft_core::EventBuffer;

fn main() {
    divan::main();
}

const STEPS: usize = 50;

fn bench_scene(bencher: Bencher<'_, '_>, background: Background, illumination: Illumination) {
    let scenario = Scenario {
        background,
        illumination,
        ..Scenario::default()
    };
    let config = SceneConfig {
        duration_s: 60.0,
        ..SceneConfig::new(scenario)
    };
    let mut renderer = SceneRenderer::new(config).expect("valid scene");
    let mut events = EventBuffer::default();
    bencher.counter(ItemsCount::new(STEPS)).bench_local(|| {
        for _ in 0..STEPS {
            events.clear();
            black_box(renderer.next_step(&mut events));
        }
    });
}

#[divan::bench]
fn render_steps_sky_day(bencher: Bencher<'_, '_>) {
    bench_scene(bencher, Background::Sky, Illumination::Day);
}

#[divan::bench]
fn render_steps_urban_night_on(bencher: Bencher<'_, '_>) {
    bench_scene(bencher, Background::Urban, Illumination::NightLightsOn);
}
