//! `aeuav-cli demo`: the end-to-end job on the embedded default scene.
//!
//! Renders `fsft_core::synthetic::MovingSquare`, writes it as RAW EVT 3.0 and as ROS 2 MCAP,
//! reads both back through the readers, and checks that every event survived bit for bit.

use anyhow::{Context, ensure};
use fsft_core::EventBuffer;
use fsft_core::synthetic::MovingSquare;

use crate::cli::DemoArgs;
use crate::stats::StreamStats;

/// Runs `demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    ensure!(
        args.duration.is_finite() && args.duration > 0.0,
        "--duration must be positive seconds, got {}",
        args.duration
    );
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let scene = MovingSquare {
        seed: args.seed,
        ..MovingSquare::default()
    };
    let mut events = EventBuffer::default();
    scene.render((args.duration * 1e6) as i64, &mut events);
    println!(
        "rendered {} events of a {} px square over {} s",
        events.len(),
        scene.side_px,
        args.duration
    );
    for name in ["demo.raw", "demo.mcap"] {
        let path = args.output.join(name);
        let mut sink = aeuav_io::create(&path, &aeuav_io::WriteOptions::new(scene.sensor))?;
        sink.write(&events.as_packet(), &[])?;
        sink.finish()?;
        let mut source = aeuav_io::open(&path, &aeuav_io::OpenOptions::default())?;
        let (mut back, mut chunk, mut triggers) =
            (EventBuffer::default(), EventBuffer::default(), Vec::new());
        let mut stats = StreamStats::default();
        while source.read_chunk(&mut chunk, &mut triggers)? {
            stats.add(&chunk, &triggers);
            back.extend_from_range(&chunk, 0..chunk.len());
            chunk.clear();
        }
        ensure!(
            back == events,
            "{} did not read back to the rendered events",
            path.display()
        );
        let bytes = std::fs::metadata(&path)?.len();
        println!("\n{} ({bytes} bytes) reads back identical:", path.display());
        print!("{}", stats.report(source.info()).to_text());
    }
    Ok(())
}
