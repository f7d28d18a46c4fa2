//! Outputs that never lose data (issue 23): an output that is the input is refused, a full
//! device or a read-only directory is a clear error, and a failed or killed run leaves the
//! previous file at the destination.

#![allow(clippy::unwrap_used)]

mod common;

use common::{assert_clean_failure, cli, scene, stderr};

use std::fmt::Write as _;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

fn temp_files(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "tmp"))
        .collect()
}

#[test]
fn an_output_that_is_the_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "0.1", "7");
    let before = std::fs::read(&raw).unwrap();
    let link = dir.path().join("link.raw");
    std::os::unix::fs::symlink(&raw, &link).unwrap();
    let link = link.display().to_string();
    let dotted = dir.path().join(".").join("scene.raw").display().to_string();
    for output in [&raw, &link, &dotted] {
        let out = cli(&["convert", &raw, output]);
        assert_clean_failure(&out, "convert onto its input");
        let text = stderr(&out);
        assert!(
            text.contains("refusing to write") && text.contains(output.as_str()),
            "{text}"
        );
        let track = cli(&["track", &raw, "--init-from", &keyframes, "-o", output]);
        assert_clean_failure(&track, "track onto its input");
        assert!(
            stderr(&track).contains("it is the input"),
            "{}",
            stderr(&track)
        );
    }
    let render = cli(&["render", &raw, "-o", &link]);
    assert_clean_failure(&render, "render onto its input");
    let annotate = cli(&["annotate", &keyframes, "--frames", "30", "-o", &keyframes]);
    assert_clean_failure(&annotate, "annotate onto its keyframes");
    assert_eq!(std::fs::read(&raw).unwrap(), before, "the input is intact");
    assert!(
        std::fs::read_to_string(&keyframes)
            .unwrap()
            .starts_with("t_us")
    );
}

#[test]
fn a_full_device_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "0.5", "7");
    let runs: [&[&str]; 5] = [
        &["convert", &raw, "/dev/full", "--format", "evt3"],
        &["convert", &raw, "/dev/full", "--format", "mcap"],
        &["convert", &raw, "/dev/full", "--format", "csv"],
        &["track", &raw, "--init-from", &keyframes, "-o", "/dev/full"],
        &["annotate", &keyframes, "--frames", "30", "-o", "/dev/full"],
    ];
    for args in runs {
        let out = cli(args);
        assert_clean_failure(&out, &format!("{args:?}"));
        assert!(
            stderr(&out).contains("No space left on device"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn a_read_only_directory_is_a_clear_error() {
    use std::os::unix::fs::PermissionsExt as _;
    let dir = tempfile::tempdir().unwrap();
    let (raw, _) = scene(dir.path(), "0.1", "7");
    let locked = dir.path().join("locked");
    std::fs::create_dir(&locked).unwrap();
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o555)).unwrap();
    // Root ignores the mode bits; /sys refuses new files to everyone.
    let read_only = if std::fs::write(locked.join("probe"), "").is_err() {
        locked.clone()
    } else {
        PathBuf::from("/sys")
    };
    let output = read_only.join("out.raw").display().to_string();
    let out = cli(&["convert", &raw, &output]);
    assert_clean_failure(&out, "convert into a read-only directory");
    let text = stderr(&out);
    assert!(
        text.contains("cannot create a temporary file in") && text.contains(&output),
        "{text}"
    );
    std::fs::set_permissions(&locked, std::fs::Permissions::from_mode(0o755)).unwrap();
}

#[test]
fn a_failing_convert_leaves_the_previous_file_and_no_temporary() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("events.csv");
    let mut text = String::from("t,x,y,p\n");
    for i in 0..200_000 {
        let _ = writeln!(text, "{i},{},{},1", i % 640, i % 480);
    }
    text.push_str("oops,1,2,3\n");
    std::fs::write(&input, text).unwrap();
    let output = dir.path().join("out.raw");
    std::fs::write(&output, "previous").unwrap();
    let out = cli(&[
        "convert",
        &input.display().to_string(),
        &output.display().to_string(),
        "--geometry",
        "640x480",
    ]);
    assert_clean_failure(&out, "convert of a corrupt input");
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "previous");
    assert!(
        temp_files(dir.path()).is_empty(),
        "{:?}",
        temp_files(dir.path())
    );
}

#[test]
fn a_killed_convert_leaves_the_previous_file() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, _) = scene(dir.path(), "1.0", "7");
    let output = dir.path().join("out.csv");
    std::fs::write(&output, "previous").unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_aeuav-cli"))
        .args(["convert", &raw, &output.display().to_string()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once the temporary file holds data: mid-write.
    let started = Instant::now();
    let killed_mid_write = loop {
        let written = temp_files(dir.path())
            .iter()
            .any(|p| std::fs::metadata(p).is_ok_and(|m| m.len() > 0));
        if written {
            child.kill().unwrap();
            break true;
        }
        if child.try_wait().unwrap().is_some() || started.elapsed() > Duration::from_secs(60) {
            break false;
        }
        std::thread::sleep(Duration::from_micros(200));
    };
    let _ = child.wait();
    assert!(
        killed_mid_write,
        "convert finished before it could be killed"
    );
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "previous");
}

#[cfg(unix)]
/// Starts `convert RAW OUTPUT` and sends it `signal` (`kill -SIGNAL`) once the temporary file
/// beside OUTPUT holds data; returns how the process ended.
fn convert_signalled_mid_write(
    raw: &str,
    output: &Path,
    (signal, name): (rustix::process::Signal, &str),
) -> std::process::ExitStatus {
    let dir = output.parent().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_aeuav-cli"))
        .args(["convert", raw, &output.display().to_string()])
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let signalled_mid_write = loop {
        let written = temp_files(dir)
            .iter()
            .any(|p| std::fs::metadata(p).is_ok_and(|m| m.len() > 0));
        if written {
            let pid = rustix::process::Pid::from_child(&child);
            rustix::process::kill_process(pid, signal).expect("kill");
            break true;
        }
        if child.try_wait().unwrap().is_some() || started.elapsed() > Duration::from_secs(60) {
            break false;
        }
        std::thread::sleep(Duration::from_micros(200));
    };
    let status = child.wait().unwrap();
    assert!(signalled_mid_write, "convert finished before the {name}");
    status
}

#[cfg(unix)]
#[test]
fn sigint_and_sigterm_mid_write_leave_the_previous_file_and_no_temporary_file() {
    use rustix::process::Signal;
    use std::os::unix::process::ExitStatusExt as _;
    let dir = tempfile::tempdir().unwrap();
    let (raw, _) = scene(dir.path(), "1.0", "7");
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    for (kill, signal, number) in [(Signal::TERM, "TERM", 15), (Signal::INT, "INT", 2)] {
        // A previous file stays as it was.
        let output = out_dir.join("out.csv");
        std::fs::write(&output, "previous").unwrap();
        let status = convert_signalled_mid_write(&raw, &output, (kill, signal));
        assert_eq!(
            status.signal(),
            Some(number),
            "{signal}: ended by {status:?}"
        );
        assert_eq!(std::fs::read_to_string(&output).unwrap(), "previous");
        assert!(
            temp_files(&out_dir).is_empty(),
            "{signal}: {:?}",
            temp_files(&out_dir)
        );
        // No previous file: none appears, torn or whole.
        let fresh = out_dir.join("fresh.csv");
        let status = convert_signalled_mid_write(&raw, &fresh, (kill, signal));
        assert_eq!(
            status.signal(),
            Some(number),
            "{signal}: ended by {status:?}"
        );
        assert!(!fresh.exists(), "{signal}: {} appeared", fresh.display());
        assert!(
            temp_files(&out_dir).is_empty(),
            "{signal}: {:?}",
            temp_files(&out_dir)
        );
        std::fs::remove_file(&output).unwrap();
    }
}
