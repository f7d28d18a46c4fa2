"""The analysis scripts under `scripts/`: distractor captures on a hand-made suite, and on a
scene the CLI renders with distractors."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
from conftest import CLI  # noqa: E402  ($AEUAV_CLI or target/release)
SCRIPT = ROOT / "scripts" / "distractor_captures.py"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, SCRIPT.parent / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


captures = _load("distractor_captures")


def _suite(tmp: Path) -> Path:
    """One 3 s sequence: the target still at (100, 100), 20 px; a drone crossing from the left
    at 100 px/s, closest (25 px below) at 1.5 s."""
    suite = tmp / "suite"
    suite.mkdir()
    steps = range(1000, 3_000_001, 1000)
    (suite / "a.gt.csv").write_text(
        "t_us,cx,cy,w,h\n" + "".join(f"{t},100,100,20,20\n" for t in steps)
    )
    (suite / "a.distractors.csv").write_text(
        "t_us,id,kind,cx,cy,w,h\n"
        + "".join(f"{t},0,drone,{100 + 100 * (t / 1e6 - 1.5):.3f},125,20,20\n" for t in steps)
    )
    summary = {
        "step_micros": 1000,
        "distractors": [{"kind": "drone", "time_s": 1.5, "miss_px": 25.0}],
    }
    (suite / "manifest.json").write_text(
        json.dumps({"sequences": [{"name": "a", "summary": summary}]})
    )
    return suite


def _track(pred: Path, at) -> None:
    pred.mkdir(parents=True)
    rows = []
    for k in range(1, 181):  # 60 Hz
        t = round(k * 1e6 / 60)
        x, y = at(t / 1e6)
        rows.append(f"{t},{x},{y},20,20,0.9,tracking,100\n")
    (pred / "a.csv").write_text("t_us,cx,cy,w,h,confidence,status,latency_us\n" + "".join(rows))


def test_a_tracker_that_follows_the_distractor_is_captured(tmp_path):
    suite = _suite(tmp_path)
    on_target = lambda s: (100.0, 100.0)  # noqa: E731
    follows = lambda s: (  # noqa: E731
        (100.0, 100.0) if s < 1.4 else (100 + 100 * (s - 1.5), 125.0)
    )
    wanders = lambda s: (100.0, 100.0) if s < 1.5 else (100.0, 100 - 200 * (s - 1.5))  # noqa: E731
    off_early = lambda s: (300.0, 300.0)  # noqa: E731
    outcomes = {}
    cases = [("kept", on_target), ("captured", follows), ("lost", wanders), ("skipped", off_early)]
    for name, at in cases:
        _track(tmp_path / name, at)
        [record] = captures.classify_passes(suite, tmp_path / name)
        outcomes[name] = record["outcome"]
        assert record["kind"] == "drone"
    assert outcomes == {k: k for k in outcomes}
    counts = captures.summarise(
        [{"kind": "drone", "outcome": "captured"}, {"kind": "bird", "outcome": "kept"}]
    )
    assert counts["all"] == {"captured": 1, "kept": 1} and counts["bird"] == {"kept": 1}


def test_the_script_reads_a_rendered_scene_and_names_a_missing_file(tmp_path):
    raw = tmp_path / "s.raw"
    subprocess.run(
        [str(CLI), "sim", "--duration", "2", "--seed", "3", "--distractors", "1", "-o", str(raw)],
        check=True,
        capture_output=True,
    )
    summary = json.loads((tmp_path / "s.json").read_text())
    (tmp_path / "manifest.json").write_text(
        json.dumps({"sequences": [{"name": "s", "summary": summary}]})
    )
    pred = tmp_path / "pred"
    pred.mkdir()
    subprocess.run(
        [str(CLI), "track", str(raw), "--init-from", str(tmp_path / "s.keyframes.csv"),
         "--hz", "60", "-o", str(pred / "s.csv")],
        check=True,
        capture_output=True,
    )
    [record] = captures.classify_passes(tmp_path, pred)
    [planned] = summary["distractors"]
    assert (record["kind"], record["time_s"]) == (planned["kind"], planned["time_s"])
    assert record["outcome"] in {"skipped", "captured", "lost", "kept"}
    out = subprocess.run(
        [sys.executable, str(SCRIPT), str(tmp_path), str(pred)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 0, out.stderr
    assert "all" in out.stdout
    (pred / "s.csv").unlink()
    out = subprocess.run(
        [sys.executable, str(SCRIPT), str(tmp_path), str(pred)],
        capture_output=True,
        text=True,
    )
    assert out.returncode == 2 and "s.csv" in out.stderr


direction = _load("direction_accuracy")


def test_the_local_gradient_recovers_a_moving_edge_and_needs_pairs():
    import numpy as np

    # An edge moving at 250 px/s along (0.8, -0.6): pixel (x, y) fires at (p·d)/v.
    ys, xs = np.mgrid[0:20, 0:20]
    latest = np.round((xs * 0.8 - ys * 0.6 + 20) / 250 * 1e6).astype(np.int64)
    a, b, confidence = direction.local_gradient(latest)
    assert abs(np.degrees(np.arctan2(b, a)) - np.degrees(np.arctan2(-0.6, 0.8))) < 0.5
    assert abs(1 / np.hypot(a, b) - 250) < 2
    assert confidence > 0.99
    # Pixels without events do not pair; too few pairs give no fit.
    sparse = np.full((20, 20), -1, dtype=np.int64)
    sparse[5, 5:9] = [100, 200, 300, 400]
    assert direction.local_gradient(sparse) is None
