//! The binary end to end: `info`, `convert`, `demo`, and clear failures.

#![allow(clippy::unwrap_used)]

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::{Command, Output};

fn cli(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_aeuav-cli"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs the binary and fails the test with its stderr unless it succeeds.
fn cli_ok(args: &[&str]) -> Output {
    let out = cli(args);
    assert!(
        out.status.success(),
        "{:?}: {}",
        args,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

fn real(relative: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/real")
        .join(relative);
    assert!(path.exists(), "missing real recording {}", path.display());
    path.display().to_string()
}

#[test]
fn info_json_reports_counts_and_topics() {
    let out = cli_ok(&[
        "info",
        "--json",
        &real("event_camera_py/test_events_1.mcap"),
    ]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["events"], 343_474);
    assert_eq!(report["triggers"], 4_157);
    assert_eq!(report["geometry"], "640x480");
    assert_eq!(report["topics"][0]["topic"], "/event_camera/events");
    assert_eq!(report["topics"][0]["messages"], 517);
}

#[test]
fn convert_to_evt3_then_info_agrees() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("pedestrians.raw").display().to_string();
    cli_ok(&[
        "convert",
        &real("expelliarmus/evt3_test_pedestrians.raw"),
        &out_path,
    ]);
    let out = cli(&["info", "--json", &out_path]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["events"], 5_000);
    assert_eq!(report["on_events"], 2_894);
    assert_eq!(report["first_micros"], 5_840_504);
}

#[test]
fn demo_renders_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = cli_ok(&[
        "demo",
        "--duration",
        "0.3",
        "-o",
        &dir.path().display().to_string(),
    ]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("reads back identical").count(), 2, "{text}");
}

#[test]
fn bad_input_fails_with_a_message_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("junk.xyz");
    std::fs::write(&path, b"\x01\x02\x03\x04").unwrap();
    let out = cli(&["info", &path.display().to_string()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown event format") && err.contains("junk.xyz"),
        "{err}"
    );
    let out = cli(&["info", "--geometry", "0x5", &real("faery/evt2.raw")]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("geometry"));
}

#[test]
fn sim_then_track_writes_one_row_per_packet() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("scene.raw").display().to_string();
    cli_ok(&["sim", "--duration", "0.25", "--seed", "3", "-o", &raw]);
    let keyframes = dir.path().join("scene.keyframes.csv").display().to_string();
    let track = |output: &str, extra: &[&str]| {
        let mut args = vec![
            "track",
            &raw,
            "--init-from",
            &keyframes,
            "--hz",
            "120",
            "-o",
            output,
        ];
        args.extend_from_slice(extra);
        cli_ok(&args)
    };
    let batch = dir.path().join("track.csv").display().to_string();
    let out = track(&batch, &[]);
    let text = std::fs::read_to_string(&batch).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], "t_us,cx,cy,w,h,confidence,status,latency_us");
    assert_eq!(rows.len() - 1, 30, "0.25 s at 120 Hz");
    assert!(
        rows.iter().skip(2).any(|r| r.contains(",tracking,")),
        "{}",
        rows[2]
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("latency p50"));

    // The streaming front in 1 ms chunks: the same estimates (a deferred activation's
    // correction, when there is one, is an extra row at its packet's time).
    let streamed = dir.path().join("streamed.csv").display().to_string();
    let out = track(&streamed, &["--stream-chunk-us", "1000"]);
    let summary = String::from_utf8_lossy(&out.stderr);
    assert!(
        summary.contains("push calls of 1000 µs") && summary.contains("p99.9"),
        "{summary}"
    );
    // Rows without the latency column; of two rows at one time, the later (the correction).
    let rows = |text: &str| -> Vec<(String, String)> {
        let mut rows: Vec<(String, String)> = text
            .lines()
            .skip(1)
            .map(|r| {
                let (head, _) = r.rsplit_once(',').unwrap();
                (head.split(',').next().unwrap().to_owned(), head.to_owned())
            })
            .collect();
        rows.dedup_by(|later, earlier| {
            let same = later.0 == earlier.0;
            if same {
                earlier.1.clone_from(&later.1);
            }
            same
        });
        rows
    };
    let streamed_rows = rows(&std::fs::read_to_string(&streamed).unwrap());
    assert_eq!(streamed_rows, rows(&text), "the batch run's estimates");
    let out = cli(&["track", &raw, "--init", "auto", "--stream-chunk-us", "1000"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs a given initial box"));
    let mcap = dir.path().join("streamed.mcap").display().to_string();
    let out = cli(&[
        "track",
        &raw,
        "--init-from",
        &keyframes,
        "--stream-chunk-us",
        "1000",
        "-o",
        &mcap,
    ]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("writes .csv or .json"));
}

#[test]
fn bad_initial_boxes_are_refused() {
    let raw = real("expelliarmus/evt3_test_pedestrians.raw");
    for (init, expect) in [
        ("2000,10,20,20", "outside"),
        ("100,100,0,20", "not positive"),
        ("1,2,3", "four numbers"),
        ("a,b,c,d", "four numbers"),
    ] {
        let out = cli(&["track", &raw, "--init", init]);
        assert!(!out.status.success(), "{init}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(expect), "{init}: {err}");
    }
}

#[test]
fn init_auto_finds_the_target_of_a_sky_scene_or_says_why_not() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("scene.raw").display().to_string();
    // A lit target at night against the sky (the demo's scene), the case a free search suits.
    cli_ok(&[
        "sim",
        "--light",
        "night-on",
        "--trajectory",
        "straight",
        "--duration",
        "0.5",
        "--seed",
        "4",
        "-o",
        &raw,
    ]);
    let out = cli(&["track", &raw, "--init", "auto"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    // "acquired a target at T s: box cx,cy,w,h", compared with the truth at T.
    let line = err.lines().find(|l| l.starts_with("acquired")).unwrap();
    let (t, b) = line
        .trim_start_matches("acquired a target at ")
        .split_once(" s: box ")
        .unwrap();
    let t_us = (t.parse::<f64>().unwrap() * 1e6).round() as i64;
    let b: Vec<f64> = b.split(',').map(|v| v.parse().unwrap()).collect();
    let truth = std::fs::read_to_string(dir.path().join("scene.gt.csv")).unwrap();
    let row: Vec<f64> = truth
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap())
                .collect::<Vec<f64>>()
        })
        .min_by_key(|r| (r[0] as i64 - t_us).abs())
        .unwrap();
    let error = (b[0] - row[1]).hypot(b[1] - row[2]);
    assert!(
        error < row[3].max(row[4]) / 2.0,
        "{line} against the truth {row:?}"
    );

    // Too short a search to accumulate anything: a clear failure naming what to do.
    let out = cli(&["track", &raw, "--init", "auto", "--acquire-within", "0.005"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no target") && err.contains("--init cx,cy,w,h"),
        "{err}"
    );
}

/// The body of a `.npy` of `u8` (the header's length is in bytes 8..10 of a version-1 file).
fn npy_u8(path: &std::path::Path) -> Vec<u8> {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let header = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    let dict = String::from_utf8_lossy(&bytes[10..10 + header]).to_string();
    assert!(dict.contains("'|u1'"), "{dict}");
    bytes[10 + header..].to_vec()
}

#[test]
fn annotate_writes_frames_and_one_label_per_event() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("scene.raw").display().to_string();
    cli_ok(&["sim", "--duration", "0.5", "--seed", "5", "-o", &raw]);
    let keyframes = dir.path().join("scene.keyframes.csv").display().to_string();
    let truth = dir.path().join("scene.gt.csv").display().to_string();
    let (gt, labels) = (dir.path().join("gt120.csv"), dir.path().join("labels.npy"));
    let out = cli(&[
        "annotate",
        &keyframes,
        "--events",
        &raw,
        "--labels",
        &labels.display().to_string(),
        "--frames",
        "120",
        "-o",
        &gt.display().to_string(),
        "--truth",
        &truth,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let text = std::fs::read_to_string(&gt).unwrap();
    let rows: Vec<&str> = text.lines().collect();
    assert_eq!(rows[0], "t_us,cx,cy,w,h");
    // 0.5 s of keyframes at 15 fps span 0..466 667 µs: frames at ⌊k·10⁶/120⌋ up to there.
    assert_eq!(rows.len() - 1, 57, "{}", rows[rows.len() - 1]);
    assert!(rows[1].starts_with("0,"), "{}", rows[1]);
    let info = cli(&["info", "--json", &raw]);
    let report: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let labels = npy_u8(&labels);
    assert_eq!(serde_json::json!(labels.len()), report["events"]);
    let on_target: usize = labels.iter().map(|&l| usize::from(l == 1)).sum();
    assert!(
        labels.iter().all(|&l| l <= 1) && on_target > 0,
        "{on_target}"
    );
    assert!(
        stderr.contains(&format!("{on_target} on the target")),
        "{stderr}"
    );
    assert!(
        stderr.contains("mean IoU") && stderr.contains("at 200 Hz"),
        "{stderr}"
    );
}

#[test]
fn annotate_names_the_bad_keyframe() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("k.csv");
    let run = |text: &str, extra: &[&str]| {
        std::fs::write(&path, text).unwrap();
        let mut args = vec!["annotate", path.to_str().unwrap(), "--frames", "30"];
        args.extend_from_slice(extra);
        let out = cli(&args);
        assert!(!out.status.success(), "accepted {text:?}");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let rows = "t_us,cx,cy,w,h\n0,1,1,4,4\n66667,2,1,4,4\n133333,3,1,4,4\n";
    assert!(run(rows, &[]).contains("3 keyframes"));
    let unsorted = format!("{rows}100000,4,1,4,4\n");
    assert!(run(&unsorted, &[]).contains("keyframe 3 at 100000 µs is not after keyframe 2"));
    let nan = format!("{rows}200000,NaN,1,4,4\n");
    assert!(run(&nan, &[]).contains("keyframe 3: cx is NaN"));
    let text = format!("{rows}200000,x,1,4,4\n");
    assert!(run(&text, &[]).contains("k.csv:5"));
    let good = format!("{rows}200000,4,1,4,4\n");
    assert!(run(&good, &["--lambda=-1"]).contains("lambda"));
    assert!(run(&good, &["--lambda", "0"]).contains("not-a-knot"));
    assert!(run(&good, &["--knots", "often"]).contains("--knots"));
}

#[test]
fn sim_lists_its_distractors_in_the_sidecar_and_refuses_too_many() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("crowded.raw").display().to_string();
    let run = |n: &str| {
        cli(&[
            "sim",
            "--light",
            "night-on",
            "--duration",
            "1.5",
            "--seed",
            "8",
            "--distractors",
            n,
            "-o",
            &raw,
        ])
    };
    let ok = run("2");
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let sidecar: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("crowded.json")).unwrap())
            .unwrap();
    let passes = sidecar["distractors"].as_array().unwrap();
    assert_eq!(passes.len(), 2);
    assert_eq!(sidecar["tags"]["distractors"], true);
    for pass in passes {
        let kind = pass["kind"].as_str().unwrap();
        assert!(matches!(kind, "drone" | "strobe"), "night kinds: {kind}");
        assert!(pass["miss_px"].as_f64().unwrap() > 0.0);
    }
    // Their boxes, step by step, while on the sensor.
    let boxes = std::fs::read_to_string(dir.path().join("crowded.distractors.csv")).unwrap();
    let mut lines = boxes.lines();
    assert_eq!(lines.next(), Some("t_us,id,kind,cx,cy,w,h"));
    let ids: std::collections::BTreeSet<&str> =
        lines.map(|l| l.split(',').nth(1).unwrap()).collect();
    assert!(
        !ids.is_empty() && ids.iter().all(|id| ["0", "1"].contains(id)),
        "{ids:?}"
    );
    assert!(
        sidecar["files"]
            .as_array()
            .unwrap()
            .contains(&serde_json::json!("crowded.distractors.csv"))
    );
    // Rendered again without distractors, the scene has no box file (the old one goes).
    assert!(run("0").status.success());
    assert!(!dir.path().join("crowded.distractors.csv").exists());
    let refused = run("65");
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("distractors") && stderr.contains("65"),
        "{stderr}"
    );
}

/// A one-scene suite (`sim` output plus a manifest built from its sidecar) in `dir`.
fn mini_suite(dir: &std::path::Path, name: &str, duration: &str) {
    let raw = dir.join(format!("{name}.raw")).display().to_string();
    cli_ok(&[
        "sim",
        "--light",
        "night-on",
        "--duration",
        duration,
        "--seed",
        "2",
        "-o",
        &raw,
    ]);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(format!("{name}.json"))).unwrap())
            .unwrap();
    let manifest = serde_json::json!({ "sequences": [{ "name": name, "summary": summary }] });
    std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
}

#[test]
fn eval_scores_our_track_and_a_frame_indexed_result() {
    let dir = tempfile::tempdir().unwrap();
    mini_suite(dir.path(), "scene", "1");
    let pred = dir.path().join("pred");
    std::fs::create_dir_all(pred.join("fsft")).unwrap();
    std::fs::create_dir_all(pred.join("static")).unwrap();
    cli_ok(&[
        "track",
        &dir.path().join("scene.raw").display().to_string(),
        "--init-from",
        &dir.path().join("scene.keyframes.csv").display().to_string(),
        "-o",
        &pred.join("fsft/scene.csv").display().to_string(),
    ]);
    // A tracker that never moves: the first keyframe as a corner box on every frame.
    let first: Vec<f64> = std::fs::read_to_string(dir.path().join("scene.keyframes.csv"))
        .unwrap()
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(1)
        .map(|v| v.parse().unwrap())
        .collect();
    let row = format!(
        "{},{},{},{}\n",
        first[0] - first[2] / 2.0,
        first[1] - first[3] / 2.0,
        first[2],
        first[3]
    );
    std::fs::write(pred.join("static/scene.txt"), row.repeat(120)).unwrap();
    let report = dir.path().join("report");
    let out = cli(&[
        "eval",
        "--gt",
        &dir.path().display().to_string(),
        "--pred",
        &pred.display().to_string(),
        "-o",
        &report.display().to_string(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("at 120 Hz"),
        "the rate comes from the track's timestamps: {stderr}"
    );
    let perf: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("performance.json")).unwrap())
            .unwrap();
    let score = |t: &str| perf[t]["overall"]["success_score"].as_f64().unwrap();
    assert!(
        score("fsft") > score("static") + 0.1,
        "{} vs {}",
        score("fsft"),
        score("static")
    );
    assert!(
        perf["fsft"]["overall"]["speed_fps"].as_f64().unwrap() > 0.0,
        "latency_us gives the speed"
    );
    for file in [
        "report.json",
        "report.md",
        "summary.csv",
        "sequences.csv",
        "success.png",
        "precision.svg",
        "norm_precision.png",
    ] {
        assert!(report.join(file).is_file(), "{file}");
    }
    let md = std::fs::read_to_string(report.join("report.md")).unwrap();
    assert!(
        md.contains("night-lights-on") && md.contains("| fsft |"),
        "{md}"
    );
    // The first tracker against the other, paired by sequence.
    let paired: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(report.join("paired.json")).unwrap())
            .unwrap();
    assert_eq!(paired[0]["a"], "fsft");
    assert_eq!(paired[0]["b"], "static");
    assert_eq!(paired[0]["sequences"], 1);
    assert_eq!(paired[0]["wins"], 1);
    assert!(String::from_utf8_lossy(&out.stdout).contains("| fsft − static | 1 |"));
}

#[test]
fn eval_says_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let gt = dir.path().join("gt");
    let pred = dir.path().join("pred");
    std::fs::create_dir_all(&gt).unwrap();
    std::fs::create_dir_all(&pred).unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![
            "eval",
            "--gt",
            gt.to_str().unwrap(),
            "--pred",
            pred.to_str().unwrap(),
            "-o",
        ];
        let out_dir = dir.path().join("out").display().to_string();
        args.push(&out_dir);
        args.extend_from_slice(extra);
        let out = cli(&args);
        assert!(!out.status.success());
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    assert!(run(&[]).contains("no sequences"), "empty truth directory");
    std::fs::write(
        gt.join("a.gt.csv"),
        "t_us,cx,cy,w,h\n0,10,10,4,4\n10000,11,10,4,4\n",
    )
    .unwrap();
    std::fs::write(pred.join("a.txt"), "8,8,4,4\n9,8,4,4\n").unwrap();
    assert!(
        run(&[]).contains("give --hz"),
        "frame-indexed results carry no rate"
    );
    std::fs::write(pred.join("a.txt"), "8,8,4,4\n9,eight,4,4\n").unwrap();
    let error = run(&["--hz", "100"]);
    assert!(
        error.contains("a.txt:2") && error.contains("\"eight\""),
        "{error}"
    );
    let error = run(&["--hz", "100", "--compat", "otb"]);
    assert!(
        error.contains("--compat") && error.contains("possible values: aeuav, got10k"),
        "{error}"
    );
}

#[test]
fn bench_writes_the_resolution_and_ablation_tables() {
    let dir = tempfile::tempdir().unwrap();
    mini_suite(dir.path(), "scene", "0.5");
    let report = dir.path().join("bench");
    let out = cli_ok(&[
        "bench",
        &dir.path().display().to_string(),
        "--hz",
        "60,120",
        "--ablations",
        "-o",
        &report.display().to_string(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "Temporal resolution",
        "| 60 Hz | 120 Hz |",
        "Ablation at 60 Hz",
        "FSFT w/o Kalman @ 60 Hz",
        "Origin @ 60 Hz",
        "Paired by sequence",
        "| FSFT @ 60 Hz − FSFT w/o correction @ 60 Hz | 1 |",
        "night-lights-on",
    ] {
        assert!(stdout.contains(needle), "{needle} missing from\n{stdout}");
    }
    for file in [
        "tables.md",
        "resolution/success.png",
        "ablation/precision.svg",
        "pred/full-120hz/scene.csv",
        "pred/origin-60hz/scene.speed.json",
    ] {
        assert!(report.join(file).is_file(), "{file}");
    }
    // Four comparisons with the full tracker, three steps of the paper's order.
    let paired: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(report.join("ablation/paired.json")).unwrap(),
    )
    .unwrap();
    let rows = paired.as_array().unwrap();
    assert_eq!(rows.len(), 7);
    assert_eq!(rows[6]["a"], "FSFT w/o correction @ 60 Hz");
    assert_eq!(rows[6]["b"], "Origin @ 60 Hz");
    for row in rows {
        let (wins, losses, ties) = (&row["wins"], &row["losses"], &row["ties"]);
        let n = wins.as_u64().unwrap() + losses.as_u64().unwrap() + ties.as_u64().unwrap();
        assert_eq!(n, 1, "one sequence: {row}");
    }
}

#[test]
fn bench_runs_a_configuration_file_and_names_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    mini_suite(dir.path(), "scene", "0.5");
    let suite = dir.path().display().to_string();
    let run = |name: &str, config: Option<&str>| {
        let report = dir.path().join(name);
        let mut args = vec![
            "bench".to_owned(),
            suite.clone(),
            "--hz".into(),
            "120".into(),
            "-o".into(),
            report.display().to_string(),
        ];
        if let Some(text) = config {
            let path = dir.path().join(format!("{name}.toml"));
            std::fs::write(&path, text).unwrap();
            args.extend(["--config".into(), path.display().to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        (cli(&args), report)
    };
    let (out, defaults) = run("defaults", None);
    assert!(out.status.success());
    // No candidate can reach a correlation of 1: the fast path never measures.
    let (out, strict) = run("strict", Some("[fast_path]\nmatch_threshold = 1.0\n"));
    assert!(out.status.success());
    let track = |report: &std::path::Path| {
        std::fs::read_to_string(report.join("pred/full-120hz/scene.csv")).unwrap()
    };
    assert_ne!(
        track(&defaults),
        track(&strict),
        "the configuration is used"
    );
    let tables = std::fs::read_to_string(strict.join("tables.md")).unwrap();
    assert!(tables.contains("strict.toml"), "{tables}");
    let (out, _) = run("bad", Some("[fast_path]\nmatch_threshold = nan\n"));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("bad.toml") && stderr.contains("fast_path.match_threshold"),
        "{stderr}"
    );
}

/// A sim scene and a track CSV holding one known box on every packet.
fn scene_with_known_track(dir: &std::path::Path) -> (String, String, String) {
    let raw = dir.join("scene.raw").display().to_string();
    cli_ok(&[
        "sim",
        "--light",
        "night-on",
        "--duration",
        "0.3",
        "--seed",
        "4",
        "-o",
        &raw,
    ]);
    let track = dir.join("track.csv");
    let mut text = String::from("t_us,cx,cy,w,h,confidence,status\n");
    for k in 1..=20 {
        let _ = writeln!(text, "{},400,300,40,30,0.9,tracking", k * 1_000_000 / 60);
    }
    std::fs::write(&track, text).unwrap();
    (
        raw,
        track.display().to_string(),
        dir.join("scene.gt.csv").display().to_string(),
    )
}

#[test]
fn render_draws_the_boxes_where_they_are() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, track, gt) = scene_with_known_track(dir.path());
    let frames = dir.path().join("frames");
    cli_ok(&[
        "render",
        &raw,
        "--track",
        &track,
        "--gt",
        &gt,
        "--hz",
        "60",
        "--to",
        "0.1",
        "-o",
        &frames.display().to_string(),
    ]);
    let png = image::open(frames.join("000003.png")).unwrap().into_rgb8();
    assert_eq!((png.width(), png.height()), (1280, 720));
    // The box 400,300,40,30 is outlined one pixel outside: x 379..=420, y 284..=315.
    let tracking = image::Rgb([255, 70, 40]);
    for (x, y) in [(379, 300), (420, 300), (400, 284), (400, 315)] {
        assert_eq!(*png.get_pixel(x, y), tracking, "outline at ({x}, {y})");
    }
    assert_ne!(*png.get_pixel(400, 300), tracking, "inside stays events");
    let green = png.pixels().filter(|p| p.0 == [0, 230, 0]).count();
    assert!(green > 40, "the truth box is drawn ({green} px)");
    assert_eq!(
        *png.get_pixel(1, 1),
        image::Rgb([255, 255, 255]),
        "the inset's frame"
    );
    // GIF at half scale, every frame.
    let gif = dir.path().join("out.gif");
    cli_ok(&[
        "render",
        &raw,
        "--track",
        &track,
        "--hz",
        "60",
        "--to",
        "0.1",
        "-o",
        &gif.display().to_string(),
    ]);
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    let frames: Vec<image::Frame> = image::AnimationDecoder::into_frames(decoder)
        .collect::<Result<_, _>>()
        .unwrap();
    assert!((6..=7).contains(&frames.len()), "{} frames", frames.len());
    assert_eq!(frames[0].buffer().dimensions(), (640, 360));
    // MP4 needs ffmpeg: it works, or the message says what is missing.
    let mp4 = dir.path().join("out.mp4");
    let out = cli(&[
        "render",
        &raw,
        "--hz",
        "60",
        "--to",
        "0.05",
        "-o",
        &mp4.display().to_string(),
    ]);
    if !out.status.success() {
        assert!(
            String::from_utf8_lossy(&out.stderr).contains("needs ffmpeg"),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn render_refuses_a_status_it_does_not_know() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, track, _) = scene_with_known_track(dir.path());
    let text = std::fs::read_to_string(&track)
        .unwrap()
        .replacen(",tracking\n", ",flying\n", 1);
    std::fs::write(&track, text).unwrap();
    for output in ["out.gif", "out.mcap"] {
        let out = cli(&[
            "render",
            &raw,
            "--track",
            &track,
            "-o",
            &dir.path().join(output).display().to_string(),
        ]);
        assert!(!out.status.success(), "{output}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            stderr.contains("unknown status \"flying\" at t_us 16666"),
            "{stderr}"
        );
    }
}

#[test]
fn track_to_mcap_holds_every_channel_foxglove_needs() {
    use base64::Engine as _;
    let dir = tempfile::tempdir().unwrap();
    let (raw, _, keyframes_gt) = scene_with_known_track(dir.path());
    let _ = keyframes_gt;
    let path = dir.path().join("track.mcap");
    cli_ok(&[
        "track",
        &raw,
        "--init-from",
        &dir.path().join("scene.keyframes.csv").display().to_string(),
        "-o",
        &path.display().to_string(),
    ]);
    let bytes = std::fs::read(&path).unwrap();
    let mut counts: std::collections::BTreeMap<String, (String, usize)> =
        std::collections::BTreeMap::new();
    let mut first_image: Option<serde_json::Value> = None;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        let entry = counts
            .entry(message.channel.topic.clone())
            .or_insert((schema, 0));
        entry.1 += 1;
        if message.channel.topic == "/aeuav/image" && first_image.is_none() {
            first_image = Some(serde_json::from_slice(&message.data).unwrap());
        }
    }
    // 0.3 s at 120 Hz: 36 estimates; frames every 1/15 s: 5; annotations with each frame.
    assert_eq!(counts["/aeuav/estimate"], ("aeuav.Estimate".to_owned(), 36));
    assert_eq!(
        counts["/aeuav/image"],
        ("foxglove.CompressedImage".to_owned(), 5)
    );
    assert_eq!(
        counts["/aeuav/annotations"],
        ("foxglove.ImageAnnotations".to_owned(), 5)
    );
    assert_eq!(
        counts["/event_camera/events"].0,
        "event_camera_msgs/msg/EventPacket"
    );
    let image = first_image.unwrap();
    assert_eq!(image["format"], "png");
    let png = base64::engine::general_purpose::STANDARD
        .decode(image["data"].as_str().unwrap())
        .unwrap();
    let decoded = image::load_from_memory(&png).unwrap();
    assert_eq!((decoded.width(), decoded.height()), (640, 360));
    // Our own reader reads the events back from the same file.
    let info = cli(&["info", "--json", &path.display().to_string()]);
    let report: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    let scene = cli(&["info", "--json", &raw]);
    let scene: serde_json::Value = serde_json::from_slice(&scene.stdout).unwrap();
    assert_eq!(report["events"], scene["events"]);
}

fn derived(relative: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/derived")
        .join(relative);
    assert!(path.exists(), "missing fixture {}", path.display());
    path.display().to_string()
}

#[test]
fn hdf5_info_convert_and_track_end_to_end() {
    let ecf = derived("hdf5/evk4_ecf.hdf5");
    let out = cli_ok(&["info", "--json", &ecf]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["events"], 300_000);
    assert_eq!(report["geometry"], "1280x720");
    let objects = report["hdf5_objects"].as_array().unwrap();
    let events = objects.iter().find(|o| o["path"] == "/CD/events").unwrap();
    assert_eq!(events["dataset"]["filters"][0], "ecf (36559)");

    let dir = tempfile::tempdir().unwrap();
    for codec in ["ecf", "gzip"] {
        let path = dir
            .path()
            .join(format!("copy_{codec}.hdf5"))
            .display()
            .to_string();
        cli_ok(&["convert", &ecf, &path, "--hdf5-compression", codec]);
        let out = cli_ok(&["info", "--json", &path]);
        let copy: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for key in ["events", "on_events", "first_micros", "last_micros"] {
            assert_eq!(copy[key], report[key], "{codec} {key}");
        }
    }
    let track = dir.path().join("track.csv").display().to_string();
    cli_ok(&[
        "track",
        &ecf,
        "--init",
        "640,360,40,40",
        "--hz",
        "120",
        "-o",
        &track,
    ]);
    let rows = std::fs::read_to_string(&track).unwrap().lines().count();
    assert!(rows > 50, "{rows} rows");

    // No layout fits: the listing and a suggestion.
    let out = cli(&[
        "info",
        &derived("hdf5/evk4_dsec.h5"),
        "--hdf5-layout",
        "prophesee",
    ]);
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("/events/x u16 [300000] chunk 16384 deflate (1)"),
        "{stdout}"
    );
}

#[test]
fn dataset_runner_on_a_miniature_aeuav_tree() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("AE-UAV").display().to_string();
    cli_ok(&["dataset", "miniature", "-o", &tree, "--duration", "1"]);
    let report = dataset_info_checks_the_tree(&tree);
    dataset_bench_and_eval_agree(&tree, &report, dir.path());
}

/// `dataset info` on the miniature tree: every record found, its labels agreeing with the
/// annotator's, and a wrong time origin caught. Returns the JSON report.
fn dataset_info_checks_the_tree(tree: &str) -> serde_json::Value {
    let out = cli_ok(&["dataset", "info", tree, "--labels"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("4 records in 2 flights") && text.contains("splits: test 1, train 2, val 1"),
        "{text}"
    );
    assert!(!text.contains("warnings"), "{text}");
    let out = cli_ok(&["dataset", "info", tree, "--json", "--labels"]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let records = report["records"].as_array().unwrap();
    assert_eq!(records.len(), 4);
    for r in records {
        assert_eq!(r["keyframes"], 12, "{r}");
        assert_eq!(r["layout"], "prophesee");
        assert_eq!(r["labels"], "/CD/labels");
        let iou = r["label_agreement"]["iou"].as_f64().unwrap();
        assert!(iou > 0.8, "{r}");
    }
    // A wrong time origin is caught by the checks.
    let out = cli_ok(&["dataset", "info", tree, "--time-origin", "0"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.matches("check --time-origin").count(), 4, "{text}");
    let out = cli(&["dataset", "info", tree, "--split", "holdout"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("no split \"holdout\""),
        "{stderr}"
    );
    report
}

/// `bench --dataset --split test`, then `eval --dataset` on its results: the same scores.
fn dataset_bench_and_eval_agree(tree: &str, report: &serde_json::Value, dir: &std::path::Path) {
    let report_dir = dir.join("bench").display().to_string();
    cli_ok(&[
        "bench",
        "--dataset",
        tree,
        "--split",
        "test",
        "--hz",
        "60",
        "-o",
        &report_dir,
    ]);
    let tables = std::fs::read_to_string(dir.join("bench/tables.md")).unwrap();
    assert!(
        tables.contains("AE-UAV tree (test records)") && tables.contains("| FSFT @ 60 Hz |"),
        "{tables}"
    );
    let test_record = report["records"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["splits"][0] == "test")
        .unwrap()["name"]
        .as_str()
        .unwrap()
        .to_owned();
    let pred = dir.join("bench/pred/full-60hz");
    let track = std::fs::read_to_string(pred.join(format!("{test_record}.csv"))).unwrap();
    // The packets start at the first keyframe (frame 2 of 15 fps), not at the segment start.
    let first_t: i64 = track
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    let start = &report["records"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r["name"] == test_record.as_str())
        .unwrap()["keyframe_span_us"][0];
    let truth_start = start.as_i64().unwrap();
    assert!(
        first_t > truth_start && first_t <= truth_start + 16_667,
        "{first_t} {truth_start}"
    );

    let eval_dir = dir.join("eval").display().to_string();
    let out = cli_ok(&[
        "eval",
        "--dataset",
        tree,
        "--split",
        "test",
        "--pred",
        &pred.display().to_string(),
        "-o",
        &eval_dir,
    ]);
    let table = String::from_utf8_lossy(&out.stdout);
    let bench_row = tables
        .lines()
        .find(|l| l.starts_with("| FSFT @ 60 Hz |"))
        .unwrap();
    let eval_row = table
        .lines()
        .find(|l| l.starts_with("| full-60hz |"))
        .unwrap();
    // The same scores from bench and from eval over the same tree.
    assert_eq!(
        bench_row.split('|').skip(2).take(5).collect::<Vec<_>>(),
        eval_row.split('|').skip(2).take(5).collect::<Vec<_>>()
    );

    // Clear failures: a suite option on a tree, a folder that is not a tree.
    let out = cli(&[
        "bench",
        "--dataset",
        tree,
        "--truth",
        "dense",
        "-o",
        &report_dir,
    ]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("truth is its keyframes"));
    let out = cli(&["dataset", "info", &dir.join("bench").display().to_string()]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("no records"));
}

#[test]
fn info_shows_the_imu_stream_of_a_recording_and_of_a_sim_sidecar() {
    let out = cli_ok(&["info", "--json", &real("faery/davis346.aedat4")]);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["imu"]["samples"], 2363);
    assert_eq!(report["imu"]["clock"], "shared with the events");
    let rate = report["imu"]["rate_hz"].as_f64().unwrap();
    assert!((900.0..1100.0).contains(&rate), "{rate}");

    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("s.raw").display().to_string();
    cli_ok(&[
        "sim",
        "--duration",
        "0.3",
        "--imu-time-offset-us",
        "-700",
        "-o",
        &raw,
    ]);
    let text = String::from_utf8(cli_ok(&["info", &raw]).stdout).unwrap();
    assert!(text.contains("imu samples       61 at 200.0 Hz"), "{text}");
    assert!(
        text.contains("imu clock         shared with the events"),
        "{text}"
    );
    // The sidecar alone, and its stamps on the IMU's clock.
    let csv = dir.path().join("s.imu.csv").display().to_string();
    let alone: serde_json::Value =
        serde_json::from_slice(&cli_ok(&["info", "--json", &csv]).stdout).unwrap();
    assert_eq!(alone["first_micros"], -700);
    // Without an IMU there is none to show.
    cli_ok(&["sim", "--duration", "0.3", "--imu-rate", "0", "-o", &raw]);
    let text = String::from_utf8(cli_ok(&["info", &raw]).stdout).unwrap();
    assert!(!text.contains("imu"), "{text}");
    assert!(!dir.path().join("s.imu.csv").exists());
}

/// The IMU summary `track` prints, without the stream's name: "N samples to the tracker, M of
/// P packets used its rotation…".
fn imu_summary(out: &Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr);
    let line = stderr
        .lines()
        .find(|l| l.contains("samples to the tracker"))
        .unwrap_or_else(|| panic!("no IMU summary in: {stderr}"));
    line.rsplit_once(": ").unwrap().1.to_owned()
}

#[test]
fn track_reads_the_imu_of_a_ros2_bag_split_over_two_files() {
    use aeuav_io::imu::ImuChannel;
    use aeuav_io::mcap::McapWriter;

    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("scene.mcap");
    let mcap_name = mcap.display().to_string();
    cli_ok(&["sim", "--duration", "0.25", "--seed", "3", "-o", &mcap_name]);
    let keyframes = dir.path().join("scene.keyframes.csv").display().to_string();

    // The same recording as a ROS 2 bag of two files, cut in the middle of its span.
    let whole = aeuav_io::read_all(&mcap, &aeuav_io::OpenOptions::default()).unwrap();
    let mut imu = aeuav_io::open_imu(&mcap, &aeuav_io::ImuReadOptions::default())
        .unwrap()
        .expect("sim writes the IMU into the MCAP file");
    let samples = aeuav_io::imu::read_all(imu.as_mut()).unwrap();
    let channel = ImuChannel {
        metadata: imu.info().header.clone(),
        ..ImuChannel::default()
    };
    let e = &whole.events;
    let ts = &e.timestamp_micros;
    let cut = i64::midpoint(ts[0], ts[ts.len() - 1]);
    let bag = dir.path().join("bag");
    std::fs::create_dir(&bag).unwrap();
    let mut names = String::new();
    for (k, (from, to)) in [(i64::MIN, cut), (cut, i64::MAX)].into_iter().enumerate() {
        let name = format!("bag_{k}.mcap");
        let file = std::fs::File::create(bag.join(&name)).unwrap();
        let geometry = whole.info.geometry.unwrap();
        let mut writer = McapWriter::new(file, geometry, "/events", 1000).unwrap();
        let (a, b) = (
            ts.partition_point(|&t| t < from),
            ts.partition_point(|&t| t < to),
        );
        let packet = fsft_core::EventPacket::new(
            &e.x[a..b],
            &e.y[a..b],
            &ts[a..b],
            &e.polarity[a..b],
            ts[a],
            ts[b - 1] + 1,
        )
        .unwrap();
        writer.write(&packet, &[]).unwrap();
        let part: Vec<_> = samples
            .iter()
            .filter(|s| (from..to).contains(&s.timestamp_micros))
            .copied()
            .collect();
        assert!(!part.is_empty(), "IMU samples in file {k}");
        writer.write_imu(&channel, &part).unwrap();
        writer.finish().unwrap();
        let _ = writeln!(names, "    - {name}");
    }
    std::fs::write(
        bag.join("metadata.yaml"),
        format!(
            "rosbag2_bagfile_information:\n  storage_identifier: mcap\n  relative_file_paths:\n{names}"
        ),
    )
    .unwrap();
    let bag_name = bag.display().to_string();

    let info: serde_json::Value =
        serde_json::from_slice(&cli_ok(&["info", "--json", &bag_name]).stdout).unwrap();
    assert_eq!(info["imu"]["samples"], samples.len());

    // Tracked from the bag (its IMU found, as `--imu auto` does, or named): the rows and the
    // IMU use of the single file.
    let track = |input: &str, output: &str, imu: &str| {
        let out = cli_ok(&[
            "track",
            input,
            "--init-from",
            &keyframes,
            "--imu",
            imu,
            "-o",
            output,
        ]);
        let rows: Vec<String> = std::fs::read_to_string(output)
            .unwrap()
            .lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_owned()) // without latency_us
            .collect();
        (rows, imu_summary(&out))
    };
    let path = |name: &str| dir.path().join(name).display().to_string();
    let single = track(&mcap_name, &path("single.csv"), "auto");
    assert!(
        single.1.starts_with(&format!("{} samples", samples.len())),
        "{}",
        single.1
    );
    assert_eq!(track(&bag_name, &path("bag.csv"), "auto"), single);
    assert_eq!(track(&bag_name, &path("named.csv"), &bag_name), single);
}

#[test]
fn sim_suite_renders_the_fast_family_and_refuses_bad_steps() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("fast");
    cli_ok(&[
        "sim",
        "suite",
        "--family",
        "fast",
        "--duration",
        "0.05",
        "-o",
        &suite.display().to_string(),
    ]);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(suite.join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["family"], "fast");
    assert_eq!(manifest["target_step_micros"], 100);
    let sequences = manifest["sequences"].as_array().unwrap();
    assert_eq!(sequences.len(), 24);
    for (i, s) in sequences.iter().enumerate() {
        let name = s["name"].as_str().unwrap();
        assert!(name.starts_with(&format!("f{i:02}-")), "{name}");
        let summary = &s["summary"];
        assert_eq!(summary["tags"]["fast"], true, "{name}");
        let median = summary["image_motion"]["speed_px_per_sec"]["median"]
            .as_f64()
            .unwrap();
        // 50 ms of each: fast, near the 5,000–15,000 px/s band of whole sequences (sim tests).
        assert!((5000.0..=17_000.0).contains(&median), "{name}: {median}");
        assert!(suite.join(format!("{name}.imu.csv")).exists());
    }
    let bad = cli(&["sim", "suite", "--family", "quick", "-o", "x"]);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--family"));
    let raw = dir.path().join("o.raw").display().to_string();
    let bad = cli(&[
        "sim",
        "--geometry",
        "orbit",
        "--target-step-us",
        "300",
        "-o",
        &raw,
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("target_step_micros"));
}
