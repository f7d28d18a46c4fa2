//! `aeuav-cli`: event-camera UAV tracking tools (FSFT tracker, AE-UAV benchmark).

#![forbid(unsafe_code)] // unsafe lives only in aeuav-io (the EVT 3.0 AVX2 block loop)

/// `eprintln!` that cannot panic: a failing stderr (`2>/dev/full`, a closed pipe) loses the
/// message, not the run. Silent under `-q`.
#[macro_export]
macro_rules! note {
    ($($arg:tt)*) => {{
        if !$crate::ui::get().quiet {
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr(), $($arg)*);
        }
    }};
}

/// A [`note!`] printed only under `-v`.
#[macro_export]
macro_rules! detail {
    ($($arg:tt)*) => {{
        if $crate::ui::get().verbose > 0 {
            $crate::note!($($arg)*);
        }
    }};
}

mod cli;
mod commands;
mod imu_feed;
mod resolve;
mod shared;
#[cfg(unix)]
mod signals;
mod stdio;
mod summary;
mod ui;
mod values;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    #[cfg(unix)]
    signals::remove_outputs_on_termination();
    ui::set(ui::Ui {
        json: cli.json,
        quiet: cli.quiet,
        verbose: cli.verbose,
    });
    match commands::run(&cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let broken_pipe = err.chain().any(|cause| {
                let io = cause.downcast_ref::<std::io::Error>().or_else(|| {
                    // aeuav-io displays its I/O reason rather than chaining it.
                    match cause.downcast_ref::<aeuav_io::Error>().map(|e| &e.kind) {
                        Some(aeuav_io::ErrorKind::Io(e)) => Some(e),
                        _ => None,
                    }
                });
                io.is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
            });
            if broken_pipe {
                return ExitCode::SUCCESS;
            }
            // Not `note!`: `-q` keeps errors.
            let _ =
                std::io::Write::write_fmt(&mut std::io::stderr(), format_args!("error: {err:#}\n"));
            ExitCode::FAILURE
        }
    }
}
