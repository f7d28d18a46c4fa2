//! The command line: argument types only; each command's work is in `commands/`.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Event-camera UAV tracking: the FSFT tracker and the AE-UAV benchmark tools.
#[derive(Debug, Parser)]
#[command(name = "aeuav-cli", version, about)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Describe an event file: format, geometry, counts, times, rates, polarity, triggers, topics.
    Info(InfoArgs),
    /// Convert an event file to another format (evt3, mcap, csv, npy), streaming.
    Convert(ConvertArgs),
    /// Render the built-in synthetic scene, write it as EVT3 and MCAP, read both back and check
    /// them: the end-to-end job on an embedded default, no input needed.
    Demo(DemoArgs),
}

/// How to read an input file.
#[derive(Debug, Args)]
pub struct InputArgs {
    /// Input format, when the content and extension should not decide
    /// (evt3, evt2, dat, mcap, aedat4, csv, npy).
    #[arg(long, value_name = "FORMAT")]
    pub in_format: Option<String>,
    /// Sensor geometry WIDTHxHEIGHT, for files that do not state it.
    #[arg(long, value_name = "WxH")]
    pub geometry: Option<String>,
    /// MCAP topic to read when a file has several event topics.
    #[arg(long)]
    pub topic: Option<String>,
}

/// Arguments of `info`.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The event file.
    pub file: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// How to read the input.
    #[command(flatten)]
    pub input: InputArgs,
}

/// Arguments of `convert`.
#[derive(Debug, Args)]
pub struct ConvertArgs {
    /// The event file to read.
    pub input: PathBuf,
    /// The file to write; its extension picks the format unless --format is given.
    pub output: PathBuf,
    /// Output format (evt3, mcap, csv, npy).
    #[arg(long, value_name = "FORMAT")]
    pub format: Option<String>,
    /// Sensor time per MCAP message, microseconds.
    #[arg(long, default_value_t = 1000, value_name = "US")]
    pub message_span_us: i64,
    /// How to read the input.
    #[command(flatten)]
    pub input_args: InputArgs,
}

/// Arguments of `demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Directory for the rendered files (created if missing).
    #[arg(short, long, default_value = "aeuav-demo")]
    pub output: PathBuf,
    /// Scene length, seconds.
    #[arg(long, default_value_t = 2.0)]
    pub duration: f64,
    /// Noise seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn cli_definition_is_consistent() {
        super::Cli::command().debug_assert();
    }
}
