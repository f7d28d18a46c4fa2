//! `aeuav-cli convert IN OUT`: any reader to any writer, streaming; `-` for IN reads stdin as
//! it arrives, `-` for OUT writes EVT 3.0 (or `--format csv`) to stdout.

use anyhow::bail;
use fsft_core::{EventBuffer, SensorGeometry};
use serde::Serialize;

use crate::cli::ConvertArgs;
use crate::stdio::{STDIN_NAME, is_dash};

/// What `convert --json` prints (docs/CLI.md).
#[derive(Debug, Serialize)]
struct ConvertSummary {
    input: String,
    input_format: &'static str,
    output: String,
    output_format: &'static str,
    geometry: String,
    events: u64,
    triggers: u64,
    triggers_dropped: u64,
    bytes_read: u64,
    wall_s: f64,
}

/// Runs `convert`.
pub fn run(args: &ConvertArgs) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let to_stdout = is_dash(&args.output);
    if to_stdout && crate::ui::json() {
        bail!(
            "--json prints the summary on stdout, where `-` sends the events; give an output file"
        );
    }
    if !to_stdout && !is_dash(&args.input) {
        aeuav_io::output::ensure_not_input(&[&args.input], &args.output)?;
    }
    let options = crate::resolve::open_options(&args.input_args);
    let mut source = crate::stdio::open_events(&args.input, &options)?;
    let input_name = if is_dash(&args.input) {
        STDIN_NAME.to_owned()
    } else {
        args.input.display().to_string()
    };
    crate::detail!(
        "reading {input_name} as {} ({})",
        source.info().format,
        source
            .info()
            .geometry
            .map_or("geometry not stated".to_owned(), |g| g.to_string())
    );
    let geometry = if let Some(g) = source.info().geometry {
        g
    } else if is_dash(&args.input) {
        bail!(
            "{STDIN_NAME} states no sensor geometry, and a stream cannot be read twice to find it; pass --geometry WxH"
        )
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
    if args.message_span_us <= 0 {
        bail!(
            "--message-span-us must be positive, got {}",
            args.message_span_us
        );
    }
    let write_options = write_options(args, source.info(), geometry);
    let output_format = match args.format {
        Some(f) => f,
        None if to_stdout => aeuav_io::Format::Evt3,
        None => aeuav_io::Format::from_extension(&args.output).unwrap_or(aeuav_io::Format::Evt3),
    };
    let mut sink = if to_stdout {
        crate::stdio::events_to_stdout(args.format, geometry)?
    } else {
        aeuav_io::create(&args.output, &write_options)?
    };
    let bar = crate::shared::progress_bar(source.info().total_bytes);
    let (mut events, mut triggers) = (EventBuffer::with_capacity(1 << 16), Vec::new());
    // aeuav-io's errors name the file (or `<stdin>`) once.
    while source.read_chunk(&mut events, &mut triggers)? {
        sink.write(&events.as_packet(), &triggers)?;
        events.clear();
        triggers.clear();
        bar.set_position(source.bytes_read());
    }
    bar.finish_and_clear();
    let summary = sink.finish()?;
    let output_name = if to_stdout {
        "<stdout>".to_owned()
    } else {
        args.output.display().to_string()
    };
    if summary.triggers_dropped > 0 {
        crate::note!(
            "warning: {} trigger edges not written: the output format cannot store triggers",
            summary.triggers_dropped
        );
    }
    let json = ConvertSummary {
        input: input_name,
        input_format: source.info().format.name(),
        output: output_name,
        output_format: output_format.name(),
        geometry: geometry.to_string(),
        events: summary.events,
        triggers: summary.triggers,
        triggers_dropped: summary.triggers_dropped,
        bytes_read: source.bytes_read(),
        wall_s: started.elapsed().as_secs_f64(),
    };
    if !crate::ui::print_json(&json)? {
        crate::note!(
            "wrote {} events and {} triggers to {}",
            json.events,
            json.triggers,
            json.output
        );
    }
    Ok(())
}

/// The writer's options: the flags, and the source's header entries for HDF5's root.
fn write_options(
    args: &ConvertArgs,
    info: &aeuav_io::StreamInfo,
    geometry: SensorGeometry,
) -> aeuav_io::WriteOptions {
    let mut write_options = aeuav_io::WriteOptions::new(geometry);
    write_options.format = args.format;
    write_options.message_span_micros = args.message_span_us;
    write_options.hdf5_compression = args.hdf5_compression;
    write_options.hdf5_attributes = info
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
    write_options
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
