//! Work bounded by the input, not its claims (issue 23): time gaps, configuration size, sensor
//! geometry, evaluation rate, and a stderr that cannot be written.

#![allow(clippy::unwrap_used)]

mod common;

use common::{assert_clean_failure, cli, scene, stderr};

use std::fmt::Write as _;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_time_jump_of_years_is_crossed_in_bounded_work() {
    let dir = tempfile::tempdir().unwrap();
    let events = dir.path().join("jump.csv");
    let mut text = String::from("t,x@640,y@480,p\n");
    for i in 0..2000 {
        let _ = writeln!(text, "{},{},{},1", i * 50, 300 + i % 20, 200 + i % 20);
    }
    // Ten years later (a corrupt time), a few more events.
    let later = 10 * 365 * 24 * 3_600 * 1_000_000_i64;
    for i in 0..100 {
        let _ = writeln!(text, "{},{},{},1", later + i * 50, 310, 210);
    }
    std::fs::write(&events, text).unwrap();
    let track = dir.path().join("track.csv");
    let started = Instant::now();
    let out = cli(&[
        "track",
        &events.display().to_string(),
        "--init",
        "310,210,20,20",
        "--hz",
        "1000",
        "-o",
        &track.display().to_string(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        started.elapsed() < Duration::from_secs(60),
        "took {:?}",
        started.elapsed()
    );
    let rows = std::fs::read_to_string(&track).unwrap().lines().count() - 1;
    // 100 ms before, 5 ms after, and at most 256 empty packets for the gap.
    assert!(rows <= 100 + 256 + 6, "{rows} rows");
}

#[test]
fn an_oversized_config_is_refused_without_reading_it_all() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "0.5", "4");
    let out = cli(&[
        "track",
        &raw,
        "--init-from",
        &keyframes,
        "--config",
        "/dev/zero",
    ]);
    assert_clean_failure(&out, "--config /dev/zero");
    assert!(
        stderr(&out).contains("larger than the 1048576-byte limit"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_huge_sensor_claim_is_refused_before_the_tracker_allocates() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "0.5", "4");
    // The same file with a header that claims 65535 x 65535.
    let bytes = std::fs::read(&raw).unwrap();
    let end = bytes.windows(6).position(|w| w == b"% end\n").unwrap() + 6;
    let header = String::from_utf8(bytes[..end].to_vec()).unwrap();
    let lying: String = header
        .lines()
        .map(|l| match l {
            l if l.starts_with("% geometry") => "% geometry 65535x65535".to_owned(),
            l if l.starts_with("% format") => "% format EVT3;height=65535;width=65535".to_owned(),
            l => l.to_owned(),
        })
        .map(|l| l + "\n")
        .collect();
    let huge = dir.path().join("huge.raw");
    std::fs::write(&huge, [lying.as_bytes(), &bytes[end..]].concat()).unwrap();
    for init in [&["--init-from", &keyframes][..], &["--init", "auto"][..]] {
        let mut args = vec!["track", huge.to_str().unwrap()];
        args.extend_from_slice(init);
        let out = cli(&args);
        assert_clean_failure(&out, "a 65535x65535 header");
        assert!(
            stderr(&out).contains("exceeds the tracker's limit of 8192x8192"),
            "{}",
            stderr(&out)
        );
    }
}

#[test]
fn an_absurd_evaluation_rate_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "0.5", "4");
    let summary = std::fs::read_to_string(dir.path().join("scene.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&summary).unwrap();
    let manifest = serde_json::json!({ "sequences": [{ "name": "scene", "summary": summary }] });
    std::fs::write(dir.path().join("manifest.json"), manifest.to_string()).unwrap();
    let pred = dir.path().join("pred");
    std::fs::create_dir_all(&pred).unwrap();
    let track = pred.join("scene.csv").display().to_string();
    let out = cli(&["track", &raw, "--init-from", &keyframes, "-o", &track]);
    assert!(out.status.success(), "{}", stderr(&out));
    let report = dir.path().join("report").display().to_string();
    let gt = dir.path().display().to_string();
    let pred = pred.display().to_string();
    for hz in ["1e9", "0", "NaN"] {
        let out = cli(&[
            "eval", "--gt", &gt, "--pred", &pred, "--hz", hz, "-o", &report,
        ]);
        assert_clean_failure(&out, &format!("eval --hz {hz}"));
        assert!(stderr(&out).contains("(0, 10000] Hz"), "{}", stderr(&out));
    }
}

#[test]
fn a_full_stderr_is_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "0.5", "4");
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_aeuav-cli"))
            .args(args)
            .stdout(Stdio::null())
            .stderr(full())
            .status()
            .unwrap()
    };
    let failing = run(&["info", "/nonexistent.raw"]);
    assert_eq!(failing.code(), Some(1), "an error, quietly");
    let out = dir.path().join("out.csv").display().to_string();
    let working = run(&["track", &raw, "--init-from", &keyframes, "-o", &out]);
    assert_eq!(working.code(), Some(0), "a summary that cannot be printed");
}
