//! One module per command; each exposes `run`.

mod annotate;
mod bench;
mod convert;
mod dataset;
mod demo;
mod eval;
mod info;
mod render;
mod sim;
mod track;

use anyhow::Context;

use crate::cli::{Cli, Command, InputArgs};

/// Runs the parsed command.
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Info(args) => info::run(args),
        Command::Annotate(args) => annotate::run(args),
        Command::Bench(args) => bench::run(args),
        Command::Convert(args) => convert::run(args),
        Command::Dataset(args) => dataset::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Demo(args) => demo::run(args),
        Command::Render(args) => render::run(args),
        Command::Sim(args) => sim::run(args),
        Command::Track(args) => track::run(args),
    }
}

/// The library's open options from the command line's input arguments.
fn open_options(input: &InputArgs) -> anyhow::Result<aeuav_io::OpenOptions> {
    let format = input
        .in_format
        .as_deref()
        .map(str::parse)
        .transpose()
        .context("--in-format")?;
    let geometry = input
        .geometry
        .as_deref()
        .map(str::parse)
        .transpose()
        .context("--geometry")?;
    let hdf5_layout = input
        .hdf5_layout
        .as_deref()
        .map(str::parse)
        .transpose()
        .map_err(|e: String| anyhow::anyhow!(e))
        .context("--hdf5-layout")?;
    Ok(aeuav_io::OpenOptions {
        format,
        geometry,
        topic: input.topic.clone(),
        hdf5_layout,
    })
}

/// A byte progress bar on stderr for inputs large enough to take a moment; hidden when stderr is
/// not a terminal.
fn progress_bar(total_bytes: Option<u64>) -> indicatif::ProgressBar {
    const SHOW_ABOVE_BYTES: u64 = 32 << 20;
    match total_bytes {
        Some(total) if total > SHOW_ABOVE_BYTES => {
            let bar = indicatif::ProgressBar::with_draw_target(
                Some(total),
                indicatif::ProgressDrawTarget::stderr(),
            );
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {bytes}/{total_bytes} {bytes_per_sec} eta {eta}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar
        }
        _ => indicatif::ProgressBar::hidden(),
    }
}
