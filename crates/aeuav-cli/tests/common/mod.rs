//! What the CLI's test files share: running the binary, its stderr, a clean failure, a short
//! simulated scene.

#![allow(dead_code, clippy::unwrap_used)] // each test file uses some of these

use std::path::Path;
use std::process::{Command, Output};

/// Runs the binary with `args`.
pub fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_aeuav-cli"))
        .args(args)
        .output()
        .unwrap()
}

/// The run's stderr, as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A failure that is an error message (exit 1), not a panic.
pub fn assert_clean_failure(out: &Output, what: &str) {
    assert!(!out.status.success(), "{what}: succeeded");
    assert_eq!(out.status.code(), Some(1), "{what}: {}", stderr(out));
    assert!(!stderr(out).contains("panicked"), "{what}: {}", stderr(out));
}

/// A short simulated scene in `dir` (`duration` seconds, `seed`): (events, keyframes).
pub fn scene(dir: &Path, duration: &str, seed: &str) -> (String, String) {
    let raw = dir.join("scene.raw").display().to_string();
    let out = cli(&["sim", "--duration", duration, "--seed", seed, "-o", &raw]);
    assert!(out.status.success(), "{}", stderr(&out));
    (raw, dir.join("scene.keyframes.csv").display().to_string())
}
