//! What the global flags ask of every command's output: `--json` (the summary as one JSON
//! object on stdout, shapes in `docs/CLI.md`), `-q` (no progress bars, no notes; errors still
//! print) and `-v` (more detail on stderr). Set once in `main`, read wherever a note is printed.

use std::io::Write as _;
use std::sync::OnceLock;

use serde::Serialize;

/// The global output flags.
#[derive(Clone, Copy, Debug, Default)]
pub struct Ui {
    /// `--json`: the summary on stdout as JSON, instead of text.
    pub json: bool,
    /// `-q`: no progress bars, no notes.
    pub quiet: bool,
    /// `-v` (repeatable): detail.
    pub verbose: u8,
}

static UI: OnceLock<Ui> = OnceLock::new();

/// Sets the flags (first call wins; `main` calls it once).
pub fn set(ui: Ui) {
    let _ = UI.set(ui);
}

/// The flags (all off before [`set`]).
pub fn get() -> Ui {
    UI.get().copied().unwrap_or_default()
}

/// Whether `--json` was given.
pub fn json() -> bool {
    get().json
}

/// Prints `summary` as one pretty JSON object on stdout, when `--json` was given; returns
/// whether it did (the caller prints its text otherwise).
///
/// # Errors
/// A failing stdout (a broken pipe ends the run quietly in `main`).
pub fn print_json(summary: &impl Serialize) -> anyhow::Result<bool> {
    if !json() {
        return Ok(false);
    }
    let mut out = std::io::stdout().lock();
    serde_json::to_writer_pretty(&mut out, summary)?;
    writeln!(out)?;
    out.flush()?;
    Ok(true)
}
