//! One module per command; each exposes `run`, and none imports another (what they share is
//! in `crate::resolve` and `crate::shared`).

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

use crate::cli::{Cli, Command};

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
