//! Issue 23, items 4 and 5: `-` for stdin and stdout, the `--json` summaries and their shapes,
//! the refusals, a broken stdout pipe, completions, man pages and `config defaults`.

#![allow(clippy::unwrap_used)]

mod common;

use std::io::{Read as _, Write as _};
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

use common::{assert_clean_failure, cli, scene, stderr};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_aeuav-cli"))
}

fn real(relative: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/real")
        .join(relative);
    assert!(path.exists(), "missing real recording {}", path.display());
    path.display().to_string()
}

/// Runs the binary with `stdin` piped in (from a thread, so a large input cannot deadlock).
fn with_stdin(args: &[&str], stdin: Vec<u8>) -> std::process::Output {
    let mut child = bin()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || {
        let _ = input.write_all(&stdin); // the child may stop reading early
    });
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    out
}

fn json(out: &std::process::Output) -> serde_json::Value {
    assert!(out.status.success(), "{}", stderr(out));
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

fn assert_keys(value: &serde_json::Value, keys: &[&str]) {
    let object = value
        .as_object()
        .unwrap_or_else(|| panic!("not an object: {value}"));
    for key in keys {
        assert!(object.contains_key(*key), "no {key:?} in {value}");
    }
}

#[test]
fn info_reads_a_pipe_as_it_reads_the_file() {
    for file in [
        "expelliarmus/evt3_test_pedestrians.raw",
        "event_camera_py/test_events_1.mcap",
        "faery/davis346.aedat4",
    ] {
        let path = real(file);
        let from_file = json(&cli(&["info", "--json", &path]));
        let from_pipe = json(&with_stdin(
            &["info", "--json", "-"],
            std::fs::read(&path).unwrap(),
        ));
        for key in [
            "format",
            "events",
            "on_events",
            "triggers",
            "first_micros",
            "last_micros",
        ] {
            assert_eq!(from_pipe[key], from_file[key], "{file}: {key}");
        }
    }
}

#[test]
fn info_reads_a_ros2_bag_folder_as_its_mcap() {
    let folder = json(&cli(&[
        "info",
        "--json",
        &real("event_camera_py/test_events_2"),
    ]));
    let file = json(&cli(&[
        "info",
        "--json",
        &real("event_camera_py/test_events_2/test_events_2_0.mcap"),
    ]));
    assert!(folder["events"].as_u64().is_some_and(|n| n > 0), "{folder}");
    for key in ["events", "on_events", "first_micros", "last_micros"] {
        assert_eq!(folder[key], file[key], "{key}");
    }
}

#[test]
fn a_stream_without_a_format_asks_for_in_format_and_an_empty_one_says_so() {
    let out = with_stdin(&["info", "-"], b"1,2,3\n4,5,6\n".to_vec());
    assert_clean_failure(&out, "unknown stream");
    assert!(stderr(&out).contains("--in-format"), "{}", stderr(&out));
    assert!(stderr(&out).contains("<stdin>"), "{}", stderr(&out));

    let out = with_stdin(&["info", "-"], Vec::new());
    assert_clean_failure(&out, "empty stream");
    assert!(stderr(&out).contains("empty"), "{}", stderr(&out));

    // HDF5 needs random access: refused from a pipe, with the reason.
    let out = with_stdin(&["info", "-", "--in-format", "hdf5"], vec![0; 64]);
    assert_clean_failure(&out, "hdf5 from stdin");
    assert!(stderr(&out).contains("random access"), "{}", stderr(&out));
}

#[test]
fn convert_reads_stdin_into_mcap_and_writes_evt3_and_csv_to_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let raw = real("expelliarmus/evt3_test_pedestrians.raw");
    let mcap = dir.path().join("piped.mcap").display().to_string();
    let out = with_stdin(&["convert", "-", &mcap], std::fs::read(&raw).unwrap());
    assert!(out.status.success(), "{}", stderr(&out));
    let report = json(&cli(&["info", "--json", &mcap]));
    assert_eq!(report["events"], 5_000);
    assert_eq!(report["first_micros"], 5_840_504);

    let out = cli(&["convert", &raw, "-"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(out.stdout.starts_with(b"% evt 3.0\n"));
    let back = json(&with_stdin(&["info", "--json", "-"], out.stdout));
    assert_eq!(back["events"], 5_000);
    assert_eq!(back["on_events"], 2_894);

    let out = cli(&["convert", &raw, "-", "--format", "csv"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let rows = text
        .lines()
        .filter(|l| !l.starts_with('%') && !l.starts_with('#'))
        .count();
    assert_eq!(rows, 5_000 + 1, "one header line, then one line per event");

    let out = cli(&["convert", &raw, "-", "--format", "mcap"]);
    assert_clean_failure(&out, "mcap to stdout");
    assert!(stderr(&out).contains("stdout"), "{}", stderr(&out));
}

/// The output of `convert - -` arrives while its input is still open: the stream is decoded as
/// it comes, not read to its end first.
#[test]
fn convert_streams_a_live_stream_without_waiting_for_its_end() {
    let bytes = std::fs::read(real("faery/evt3.raw")).unwrap();
    let mut child = bin()
        .args(["convert", "-", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut input = child.stdin.take().unwrap();
    let mut output = child.stdout.take().unwrap();
    let (first_output, got_output) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut buffer = vec![0u8; 1 << 16];
        let mut total = 0usize;
        let mut told = false;
        loop {
            match output.read(&mut buffer) {
                Ok(0) | Err(_) => break total,
                Ok(n) => {
                    total += n;
                    if !told {
                        first_output.send(()).unwrap();
                        told = true;
                    }
                }
            }
        }
    });
    input.write_all(&bytes).unwrap();
    input.flush().unwrap();
    // stdin is still open: a reader that waited for the end would write nothing yet.
    got_output
        .recv_timeout(Duration::from_secs(120))
        .expect("no output before the input ended");
    drop(input);
    let total = reader.join().unwrap();
    let status = child.wait().unwrap();
    assert!(status.success());
    assert!(total > 1 << 20, "{total} bytes");
}

#[test]
fn track_writes_its_rows_to_stdout_and_reads_a_pipe_as_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "1", "3");
    let args = ["--init-from", &keyframes, "--imu", "none", "-q"];
    let from_file = cli(&[&["track", &raw][..], &args].concat());
    assert!(from_file.status.success(), "{}", stderr(&from_file));
    assert!(from_file.stderr.is_empty(), "-q: {}", stderr(&from_file));
    let text = String::from_utf8(from_file.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t_us,cx,cy,w,h,confidence,status,latency_us")
    );
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() >= 119, "{} rows at 120 Hz over 1 s", rows.len());

    let piped = with_stdin(
        &[&["track", "-", "-o", "-"][..], &args].concat(),
        std::fs::read(&raw).unwrap(),
    );
    assert!(piped.status.success(), "{}", stderr(&piped));
    let piped = String::from_utf8(piped.stdout).unwrap();
    let boxes = |text: &str| -> Vec<String> {
        // every column but the latency, which is measured
        text.lines()
            .map(|l| l.rsplit_once(',').unwrap().0.to_owned())
            .collect()
    };
    assert_eq!(boxes(&piped), boxes(&text));
}

#[test]
fn a_closed_stdout_ends_the_run_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "1", "4");
    for args in [
        vec![
            "track",
            raw.as_str(),
            "--init-from",
            keyframes.as_str(),
            "--imu",
            "none",
        ],
        vec!["convert", raw.as_str(), "-", "--format", "csv"],
    ] {
        let mut child = bin()
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdout = child.stdout.take().unwrap();
        let mut first = [0u8; 16];
        stdout.read_exact(&mut first).unwrap();
        drop(stdout); // `| head -c 16`
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        assert!(
            !stderr(&out).contains("panicked"),
            "{args:?}: {}",
            stderr(&out)
        );
        assert!(
            !stderr(&out).contains("error"),
            "{args:?}: {}",
            stderr(&out)
        );
    }
}

#[test]
fn sim_and_track_json_have_their_documented_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("scene.raw").display().to_string();
    let sim = json(&cli(&[
        "sim",
        "--duration",
        "1",
        "--seed",
        "5",
        "-o",
        &raw,
        "--json",
    ]));
    assert_keys(
        &sim,
        &[
            "output",
            "events",
            "target_events",
            "mean_rate_events_per_sec",
            "box_side_px",
            "range_m",
            "wall_s",
        ],
    );
    assert_eq!(sim["box_side_px"].as_array().unwrap().len(), 3);
    let keyframes = dir.path().join("scene.keyframes.csv").display().to_string();

    let csv = dir.path().join("track.csv").display().to_string();
    let track = json(&cli(&[
        "track",
        &raw,
        "--init-from",
        &keyframes,
        "-o",
        &csv,
        "--json",
    ]));
    assert_keys(
        &track,
        &[
            "input",
            "output",
            "sensor",
            "variant",
            "packets",
            "tracking_packets",
            "events",
            "packets_per_sec",
            "mega_events_per_sec",
            "latency_us",
            "wall_s",
            "corrections",
            "imu_packets",
        ],
    );
    assert_keys(&track["latency_us"], &["p50", "p99", "max"]);
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert_eq!(track["packets"], rows);
    assert_eq!(track["events"], sim["events"]);

    let stream = json(&cli(&[
        "track",
        &raw,
        "--init-from",
        &keyframes,
        "--stream-chunk-us",
        "1000",
        "-o",
        &csv,
        "--json",
    ]));
    assert_keys(
        &stream,
        &[
            "input",
            "output",
            "chunk_us",
            "push_calls",
            "packets",
            "estimates",
            "events",
            "overflow_dropped",
            "push_us",
            "wall_s",
        ],
    );
}

#[test]
fn convert_annotate_and_config_json_have_their_documented_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("scene.raw").display().to_string();
    let sim = json(&cli(&[
        "sim",
        "--duration",
        "1",
        "--seed",
        "5",
        "-o",
        &raw,
        "--json",
    ]));
    let keyframes = dir.path().join("scene.keyframes.csv").display().to_string();
    let truth = dir.path().join("scene.gt.csv").display().to_string();
    let mcap = dir.path().join("scene.mcap").display().to_string();
    let convert = json(&cli(&["convert", &raw, &mcap, "--json"]));
    assert_keys(
        &convert,
        &[
            "input",
            "input_format",
            "output",
            "output_format",
            "geometry",
            "events",
            "triggers",
            "triggers_dropped",
            "bytes_read",
            "wall_s",
        ],
    );
    assert_eq!(convert["output_format"], "mcap");
    assert_eq!(convert["events"], sim["events"]);

    let gt = dir.path().join("gt120.csv").display().to_string();
    let annotate = json(&cli(&[
        "annotate", &keyframes, "--frames", "120", "-o", &gt, "--truth", &truth, "--json",
    ]));
    assert_keys(
        &annotate,
        &[
            "keyframes",
            "span_micros",
            "lambda_s3",
            "control_points",
            "fit_ms",
            "method",
            "frames",
            "labels",
            "truth",
        ],
    );
    assert_keys(&annotate["frames"], &["hz", "rows", "output"]);
    assert_keys(
        &annotate["truth"][0],
        &["hz", "frames", "bspline_iou", "linear_iou"],
    );
    assert!(annotate["labels"].is_null());

    let config = json(&cli(&["config", "defaults", "--json"]));
    assert_keys(&config, &["kalman", "fast_path", "slow_path", "ablation"]);
}

#[test]
fn json_with_results_on_stdout_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "1", "6");
    for (args, what) in [
        (
            vec![
                "track",
                raw.as_str(),
                "--init-from",
                keyframes.as_str(),
                "--json",
            ],
            "track rows on stdout",
        ),
        (
            vec!["convert", raw.as_str(), "-", "--json"],
            "convert to stdout",
        ),
        (
            vec!["annotate", keyframes.as_str(), "--frames", "30", "--json"],
            "annotate frames on stdout",
        ),
    ] {
        let out = cli(&args);
        assert_clean_failure(&out, what);
        assert!(stderr(&out).contains("--json"), "{what}: {}", stderr(&out));
        assert!(out.stdout.is_empty(), "{what}: wrote to stdout");
    }
}

/// A read error late in a file: the rows tracked before it are kept, put in place atomically,
/// and the error says where the run stopped and names the file once.
#[test]
fn a_late_read_error_keeps_the_rows_and_says_where_it_stopped() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "1", "8");
    let mut bytes = std::fs::read(&raw).unwrap();
    // Cut the file inside its last 10 % at a byte that is not a word boundary.
    let cut = bytes.len() - bytes.len() / 10;
    bytes.truncate(cut - cut % 2 + 1);
    let cut_path = dir.path().join("cut.raw");
    std::fs::write(&cut_path, &bytes).unwrap();
    let cut_name = cut_path.display().to_string();
    let csv = dir.path().join("cut.csv");
    let out = cli(&[
        "track",
        &cut_name,
        "--init-from",
        &keyframes,
        "--imu",
        "none",
        "-o",
        &csv.display().to_string(),
    ]);
    if out.status.success() {
        // A reader that takes a half word as the end gives every row: nothing was lost either.
        return;
    }
    assert_clean_failure(&out, "cut file");
    let message = stderr(&out);
    assert!(message.contains("tracking stopped after"), "{message}");
    assert_eq!(
        message.matches(&cut_name).count(),
        1,
        "the file named once: {message}"
    );
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert!(rows > 100, "{rows} rows kept");
}

#[test]
fn a_reader_error_names_the_file_once() {
    let dir = tempfile::tempdir().unwrap();
    // An NPY header declaring 1000 Prophesee EventCD records, followed by one.
    let dict = "{'descr': [('x', '<u2'), ('y', '<u2'), ('p', '<i2'), ('t', '<i8')], 'fortran_order': False, 'shape': (1000,), }";
    let mut header = dict.to_owned();
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
    bytes.extend_from_slice(&u16::try_from(header.len()).unwrap().to_le_bytes());
    bytes.extend_from_slice(header.as_bytes());
    bytes.extend_from_slice(&[0u8; 16]);
    let path = dir.path().join("short.npy");
    std::fs::write(&path, bytes).unwrap();
    let name = path.display().to_string();
    let out = cli(&["info", &name]);
    assert_clean_failure(&out, "short npy");
    assert_eq!(stderr(&out).matches(&name).count(), 1, "{}", stderr(&out));
}

#[test]
fn completions_man_pages_and_the_default_configuration() {
    let out = cli(&["completions", "bash"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let script = String::from_utf8(out.stdout).unwrap();
    assert!(script.contains("aeuav-cli") && script.contains("--stream-chunk-us"));

    let out = cli(&["man"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        out.stdout.starts_with(b".ie") || out.stdout.starts_with(b".TH"),
        "{}",
        String::from_utf8_lossy(&out.stdout[..80])
    );
    let dir = tempfile::tempdir().unwrap();
    let pages = dir.path().join("man");
    let out = cli(&["man", "-o", &pages.display().to_string()]);
    assert!(out.status.success(), "{}", stderr(&out));
    for page in [
        "aeuav-cli.1",
        "aeuav-cli-track.1",
        "aeuav-cli-sim-suite.1",
        "aeuav-cli-config-defaults.1",
    ] {
        assert!(pages.join(page).is_file(), "no {page}");
    }

    let out = cli(&["config", "defaults"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../configs/defaults.toml");
    if std::env::var_os("UPDATE_GOLDEN").is_some() {
        std::fs::write(&shipped, &text).unwrap();
    }
    assert_eq!(
        std::fs::read_to_string(&shipped).unwrap(),
        text,
        "configs/defaults.toml is `aeuav-cli config defaults` (UPDATE_GOLDEN=1 rewrites it)"
    );
    // The text is a configuration the tracker takes.
    let (raw, keyframes) = scene(dir.path(), "1", "9");
    let csv = dir.path().join("t.csv").display().to_string();
    let config = shipped.display().to_string();
    let out = cli(&[
        "track",
        &raw,
        "--init-from",
        &keyframes,
        "--config",
        &config,
        "-o",
        &csv,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

/// A one-sequence suite (its manifest beside it) for `eval` and `bench`.
fn one_sequence_suite(dir: &std::path::Path) {
    let raw = dir.join("scene.raw").display().to_string();
    let out = cli(&[
        "sim",
        "--light",
        "night-on",
        "--duration",
        "1",
        "--seed",
        "2",
        "-o",
        &raw,
        "-q",
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("scene.json")).unwrap()).unwrap();
    let manifest = serde_json::json!({ "sequences": [{ "name": "scene", "summary": summary }] });
    std::fs::write(dir.join("manifest.json"), manifest.to_string()).unwrap();
}

const SCORE_KEYS: [&str; 11] = [
    "name",
    "hz",
    "sequences",
    "sr_auc",
    "sr_50",
    "pr_20",
    "npr_02",
    "np_auc",
    "test_fps",
    "actual_fps",
    "atq",
];

#[test]
fn eval_and_bench_json_have_their_documented_shapes() {
    let dir = tempfile::tempdir().unwrap();
    let suite = dir.path().join("suite");
    std::fs::create_dir_all(&suite).unwrap();
    one_sequence_suite(&suite);
    let pred = dir.path().join("pred");
    std::fs::create_dir_all(pred.join("fsft")).unwrap();
    let track = cli(&[
        "track",
        &suite.join("scene.raw").display().to_string(),
        "--init-from",
        &suite.join("scene.keyframes.csv").display().to_string(),
        "-o",
        &pred.join("fsft/scene.csv").display().to_string(),
        "-q",
    ]);
    assert!(track.status.success(), "{}", stderr(&track));

    let eval = json(&cli(&[
        "eval",
        "--gt",
        &suite.display().to_string(),
        "--pred",
        &pred.display().to_string(),
        "-o",
        &dir.path().join("report").display().to_string(),
        "--json",
    ]));
    assert_keys(
        &eval,
        &["output", "hz", "compat", "sequences", "trackers", "paired"],
    );
    assert_eq!(eval["sequences"], 1);
    assert_keys(&eval["trackers"][0], &SCORE_KEYS);
    assert_eq!(eval["trackers"][0]["name"], "fsft");
    assert!(eval["paired"].as_array().unwrap().is_empty());

    let bench = json(&cli(&[
        "bench",
        &suite.display().to_string(),
        "--hz",
        "60",
        "-o",
        &dir.path().join("bench").display().to_string(),
        "--json",
    ]));
    assert_keys(&bench, &["output", "tables", "sequences", "runs"]);
    assert_keys(&bench["runs"][0], &SCORE_KEYS);
    assert_keys(&bench["runs"][0], &["variant", "packet_hz"]);
    assert_eq!(bench["runs"][0]["variant"], "full");
    assert!(std::path::Path::new(bench["tables"].as_str().unwrap()).is_file());
}

#[test]
fn render_json_has_its_documented_shape() {
    let dir = tempfile::tempdir().unwrap();
    let (raw, keyframes) = scene(dir.path(), "1", "5");
    let csv = dir.path().join("track.csv").display().to_string();
    let out = cli(&["track", &raw, "--init-from", &keyframes, "-o", &csv]);
    assert!(out.status.success(), "{}", stderr(&out));
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;

    let gif = dir.path().join("out.gif").display().to_string();
    let render = json(&cli(&[
        "render", &raw, "--track", &csv, "--hz", "30", "-o", &gif, "--json",
    ]));
    assert_keys(
        &render,
        &[
            "input",
            "output",
            "sensor",
            "hz",
            "frames",
            "track_rows",
            "truth",
            "mcap",
            "wall_s",
        ],
    );
    assert_eq!(render["output"], gif.as_str());
    assert_eq!(render["track_rows"], rows);
    assert_eq!(render["truth"], false);
    assert!(render["mcap"].is_null());
    // 1 s at 30 Hz: 30 packets, give or take the one the scene's end cuts.
    let frames = render["frames"].as_u64().unwrap();
    assert!((29..=31).contains(&frames), "{frames} frames");
    assert!(std::fs::metadata(&gif).unwrap().len() > 0);

    let mcap = dir.path().join("out.mcap").display().to_string();
    let render = json(&cli(&[
        "render", &raw, "--track", &csv, "--hz", "30", "-o", &mcap, "--json",
    ]));
    assert_keys(&render["mcap"], &["images", "annotations", "estimates"]);
    assert_eq!(render["mcap"]["images"], render["frames"]);
    assert_eq!(render["mcap"]["annotations"], render["frames"]);
    // One estimate per image: the track (120 Hz rows) has one at each 30 Hz frame's end.
    assert_eq!(render["mcap"]["estimates"], render["frames"]);
}

#[test]
fn demo_json_has_its_documented_shape_and_moves_the_text_to_stderr() {
    let dir = tempfile::tempdir().unwrap();
    let demo_dir = dir.path().join("demo").display().to_string();
    let out = cli(&["demo", "--duration", "1", "-o", &demo_dir, "--json"]);
    let demo = json(&out);
    // The text report moved to stderr; stdout is the one JSON object.
    assert!(
        stderr(&out).contains("reads back identical"),
        "{}",
        stderr(&out)
    );
    assert_keys(
        &demo,
        &[
            "output",
            "duration_s",
            "seed",
            "scenario",
            "events",
            "target_events",
            "render_s",
            "recordings",
            "files",
            "annotation",
            "tracking",
            "wall_s",
        ],
    );
    let recordings = demo["recordings"].as_array().unwrap();
    assert_eq!(recordings.len(), 2);
    for r in recordings {
        assert_keys(r, &["path", "bytes", "info"]);
        assert_eq!(r["info"]["events"], demo["events"]);
        let bytes = std::fs::metadata(r["path"].as_str().unwrap())
            .unwrap()
            .len();
        assert_eq!(r["bytes"], bytes);
    }
    assert_eq!(recordings[1]["info"]["format"], "mcap");
    assert_keys(
        &demo["annotation"],
        &[
            "lambda_s3",
            "keyframes",
            "hz",
            "frames",
            "mean_iou",
            "labels",
        ],
    );
    assert_eq!(demo["annotation"]["mean_iou"].as_array().unwrap().len(), 2);
    assert_keys(
        &demo["annotation"]["labels"][0],
        &["trajectory", "on_target", "shared", "extra", "missed", "f1"],
    );
    assert_keys(
        &demo["tracking"],
        &["hz", "packets", "sr_auc", "pr_20", "packets_per_sec"],
    );
    let gt = demo["files"]["gt"].as_str().unwrap();
    let gt_rows = std::fs::read_to_string(gt).unwrap().lines().count() - 1;
    assert_eq!(demo["annotation"]["frames"], gt_rows);
    // -q with --json: only the JSON, nothing on stderr.
    let quiet = cli(&["demo", "--duration", "1", "-o", &demo_dir, "--json", "-q"]);
    assert!(quiet.status.success(), "{}", stderr(&quiet));
    assert!(quiet.stderr.is_empty(), "{}", stderr(&quiet));
    assert_eq!(json(&quiet)["events"], demo["events"]);
}

#[test]
fn dataset_miniature_json_has_its_documented_shape() {
    let dir = tempfile::tempdir().unwrap();
    let tree = dir.path().join("tree").display().to_string();
    let miniature = json(&cli(&[
        "dataset",
        "miniature",
        "-o",
        &tree,
        "--flights",
        "1",
        "--records",
        "2",
        "--duration",
        "1",
        "--json",
    ]));
    assert_keys(
        &miniature,
        &[
            "output",
            "flights",
            "duration_s",
            "seed",
            "records",
            "wall_s",
        ],
    );
    let records = miniature["records"].as_array().unwrap();
    assert_eq!(records.len(), 2);
    for r in records {
        assert_keys(
            r,
            &[
                "flight",
                "name",
                "split",
                "events",
                "target_events",
                "keyframes",
            ],
        );
        assert!(r["events"].as_u64().unwrap() > 0, "{r}");
    }
    // The tree reads back as `dataset info` sees it: the same records.
    let info = json(&cli(&["dataset", "info", &tree, "--json"]));
    assert!(
        info.to_string()
            .contains(records[0]["name"].as_str().unwrap())
    );
}
