//! `aeuav-cli convert IN OUT`: any reader to any writer, streaming.

use anyhow::{Context, bail};
use fsft_core::{EventBuffer, SensorGeometry};

use crate::cli::ConvertArgs;

/// Runs `convert`.
pub fn run(args: &ConvertArgs) -> anyhow::Result<()> {
    aeuav_io::output::ensure_not_input(&[&args.input], &args.output)?;
    let options = crate::resolve::open_options(&args.input_args);
    let mut source = aeuav_io::open(&args.input, &options)?;
    let geometry = if let Some(g) = source.info().geometry {
        g
    } else {
        // Files without a stated geometry (headerless DAT, CSV): one streaming pass finds
        // the smallest sensor holding every event.
        let g = scan_geometry(&args.input, &options)?;
        crate::note!(
            "note: {} states no geometry; writing {g} (the extent of its events)",
            args.input.display()
        );
        g
    };
    let mut write_options = aeuav_io::WriteOptions::new(geometry);
    write_options.format = args.format;
    write_options.message_span_micros = args.message_span_us;
    write_options.hdf5_compression = args.hdf5_compression;
    write_options.hdf5_attributes = source
        .info()
        .header
        .iter()
        .filter(|(k, _)| {
            !matches!(
                k.as_str(),
                "" | "layout" | "events" | "t_offset" | "indexes_offset"
            )
        })
        .cloned()
        .collect();
    if args.message_span_us <= 0 {
        bail!(
            "--message-span-us must be positive, got {}",
            args.message_span_us
        );
    }
    let mut sink = aeuav_io::create(&args.output, &write_options)?;
    let bar = crate::shared::progress_bar(source.info().total_bytes);
    let (mut events, mut triggers) = (EventBuffer::with_capacity(1 << 16), Vec::new());
    while source
        .read_chunk(&mut events, &mut triggers)
        .with_context(|| format!("reading {}", args.input.display()))?
    {
        sink.write(&events.as_packet(), &triggers)?;
        events.clear();
        triggers.clear();
        bar.set_position(source.bytes_read());
    }
    bar.finish_and_clear();
    let summary = sink.finish()?;
    crate::note!(
        "wrote {} events and {} triggers to {}",
        summary.events,
        summary.triggers,
        args.output.display()
    );
    if summary.triggers_dropped > 0 {
        crate::note!(
            "warning: {} trigger edges not written: the output format cannot store triggers",
            summary.triggers_dropped
        );
    }
    Ok(())
}

fn scan_geometry(
    path: &std::path::Path,
    options: &aeuav_io::OpenOptions,
) -> anyhow::Result<SensorGeometry> {
    let mut source = aeuav_io::open(path, options)?;
    let (mut events, mut triggers) = (EventBuffer::default(), Vec::new());
    let (mut width, mut height) = (1u16, 1u16);
    while source.read_chunk(&mut events, &mut triggers)? {
        width = width.max(events.x.iter().max().map_or(0, |&x| x.saturating_add(1)));
        height = height.max(events.y.iter().max().map_or(0, |&y| y.saturating_add(1)));
        events.clear();
        triggers.clear();
    }
    Ok(SensorGeometry::new(width, height)?)
}
