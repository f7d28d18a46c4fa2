//! `aeuav-cli info FILE`: what `metavision_file_info` and `eventcv info` print, and more.

use std::io::Write as _;

use anyhow::Context;
use fsft_core::EventBuffer;

use crate::cli::InfoArgs;
use crate::stats::StreamStats;

/// Runs `info`.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    let options = super::open_options(&args.input)?;
    // HDF5: the groups, datasets, types and filters, shown whether or not a layout fits.
    let hdf5_objects = if aeuav_io::hdf5::is_hdf5_file(&args.file) {
        Some(aeuav_io::hdf5::inventory(&args.file)?)
    } else {
        None
    };
    let mut source = match aeuav_io::open(&args.file, &options) {
        Ok(source) => source,
        Err(e) => {
            if let Some(objects) = &hdf5_objects {
                println!("hdf5 contents of {}:", args.file.display());
                print!("{}", aeuav_io::hdf5::listing_text(objects));
            }
            return Err(e.into());
        }
    };
    let bar = super::progress_bar(source.info().total_bytes);
    let mut stats = StreamStats::default();
    let (mut events, mut triggers) = (EventBuffer::with_capacity(1 << 16), Vec::new());
    let outcome = loop {
        match source.read_chunk(&mut events, &mut triggers) {
            Ok(true) => {
                stats.add(&events, &triggers);
                events.clear();
                triggers.clear();
                bar.set_position(source.bytes_read());
            }
            Ok(false) => break Ok(()),
            Err(e) => break Err(e),
        }
    };
    bar.finish_and_clear();
    outcome.with_context(|| format!("reading {}", args.file.display()))?;
    let info = source.info();
    let report = stats.report(info);
    let mut out = std::io::stdout().lock();
    if args.json {
        let mut value = serde_json::to_value(&report)?;
        if let (Some(objects), Some(map)) = (&hdf5_objects, value.as_object_mut()) {
            let listed: Vec<serde_json::Value> = objects
                .iter()
                .map(|o| {
                    let dataset = o.dataset.as_ref().map(|d| {
                        serde_json::json!({"dtype": d.dtype, "shape": d.shape, "chunk": d.chunk, "filters": d.filters})
                    });
                    serde_json::json!({"path": o.path, "dataset": dataset, "attributes": o.attributes})
                })
                .collect();
            map.insert("hdf5_objects".into(), listed.into());
        }
        writeln!(out, "{}", serde_json::to_string_pretty(&value)?)?;
    } else {
        write!(out, "{}", report.to_text())?;
        if let Some(objects) = &hdf5_objects {
            writeln!(out, "hdf5 contents:")?;
            write!(out, "{}", aeuav_io::hdf5::listing_text(objects))?;
        }
    }
    Ok(())
}
