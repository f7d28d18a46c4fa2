//! One module per command; each exposes `run`, and none imports another (what they share is
//! in `crate::resolve` and `crate::shared`).

mod annotate;
mod bench;
mod config;
mod convert;
mod dataset;
mod demo;
mod eval;
mod info;
mod render;
mod sim;
mod track;

use std::io::Write as _;

use clap::CommandFactory as _;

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
        Command::Config(args) => config::run(args),
        Command::Completions { shell } => {
            let mut out = std::io::stdout().lock();
            clap_complete::generate(*shell, &mut Cli::command(), "aeuav-cli", &mut out);
            out.flush()?;
            Ok(())
        }
        Command::Man { output } => man(output.as_deref()),
    }
}

/// `man`: the top page to stdout, or every command's page into a folder.
fn man(output: Option<&std::path::Path>) -> anyhow::Result<()> {
    let command = Cli::command();
    match output {
        None => {
            let mut page = Vec::new();
            clap_mangen::Man::new(command).render(&mut page)?;
            let mut out = std::io::stdout().lock();
            out.write_all(&page)?;
            out.flush()?;
        }
        Some(dir) => {
            std::fs::create_dir_all(dir)
                .map_err(|e| anyhow::anyhow!("creating {}: {e}", dir.display()))?;
            let mut command = command.disable_help_subcommand(true);
            command.build();
            write_pages(command, dir)?;
            crate::note!("man pages written to {}", dir.display());
        }
    }
    Ok(())
}

/// The page of `command` and of each subcommand (`aeuav-cli-track.1`, …), each written
/// atomically.
fn write_pages(command: clap::Command, dir: &std::path::Path) -> anyhow::Result<()> {
    for sub in command
        .get_subcommands()
        .filter(|s| !s.is_hide_set())
        .cloned()
    {
        write_pages(sub, dir)?;
    }
    let man = clap_mangen::Man::new(command);
    let mut page = Vec::new();
    man.render(&mut page)?;
    let path = dir.join(man.get_filename());
    aeuav_io::output::write_atomically(&path, &page)
        .map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
    Ok(())
}
