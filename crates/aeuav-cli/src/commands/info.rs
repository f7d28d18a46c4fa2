//! `aeuav-cli info FILE`: what `metavision_file_info` and `eventcv info` print, and more.

use std::io::Write as _;

use anyhow::Context;
use fsft_core::EventBuffer;

use crate::cli::InfoArgs;
use crate::stats::StreamStats;

/// Runs `info`.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    let options = super::open_options(&args.input)?;
    let mut source = aeuav_io::open(&args.file, &options)?;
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
        writeln!(out, "{}", serde_json::to_string_pretty(&report)?)?;
    } else {
        write!(out, "{}", report.to_text())?;
    }
    Ok(())
}
