"""`aeuav-cli eval` against the reference toolkits: got10k 0.1.3 (PyPI) computes the same success
and precision curves on random and on real predictions (to 1e-9), and the normalized precision
under pytracking's conventions equals an oracle written from pytracking's definition."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import CLI

got10k_metrics = pytest.importorskip("got10k.utils.metrics")
from got10k.experiments.otb import ExperimentOTB  # noqa: E402

HZ = 30


def got10k_curves(anno: np.ndarray, boxes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """got10k's OTB scoring of one sequence, without the constructor (it downloads OTB)."""
    boxes = boxes.copy()
    boxes[0] = anno[0]
    experiment = ExperimentOTB.__new__(ExperimentOTB)
    experiment.nbins_iou, experiment.nbins_ce = 21, 51
    ious = got10k_metrics.rect_iou(boxes, anno)
    errors = got10k_metrics.center_error(boxes, anno)
    return experiment._calc_curves(ious, errors)


def write_sequence(gt_dir: Path, pred_dir: Path, name: str, anno: np.ndarray, boxes: np.ndarray) -> None:
    """Truth as a timed table on the 30 Hz grid, predictions frame-indexed (got10k's layout)."""
    times = np.floor(np.arange(len(anno)) * 1e6 / HZ).astype(np.int64)
    with open(gt_dir / f"{name}.gt.csv", "w") as f:
        f.write("t_us,x,y,w,h\n")
        for t, row in zip(times, anno):
            f.write(f"{t}," + ",".join(repr(float(v)) for v in row) + "\n")
    with open(pred_dir / f"{name}.txt", "w") as f:
        for row in boxes:
            f.write(",".join(repr(float(v)) for v in row) + "\n")


def evaluate(tmp: Path, compat: str) -> tuple[dict, dict]:
    out = tmp / f"report-{compat}"
    subprocess.run(
        [str(CLI), "eval", "--gt", str(tmp / "gt"), "--pred", str(tmp / "pred"), "--hz", str(HZ),
         "--compat", compat, "-o", str(out)],
        check=True, capture_output=True,
    )
    return json.loads((out / "performance.json").read_text()), json.loads((out / "report.json").read_text())


def random_sequences(rng: np.random.Generator, n: int) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    sequences = {}
    for k in range(n):
        frames = int(rng.integers(40, 120))
        anno = np.column_stack([
            rng.uniform(5, 600, frames), rng.uniform(5, 400, frames),
            rng.uniform(8, 80, frames), rng.uniform(8, 60, frames),
        ])
        boxes = anno + rng.normal(0, [6, 6, 4, 4], anno.shape)
        boxes[:, 2:] = np.abs(boxes[:, 2:])
        boxes[rng.random(frames) < 0.05, 2] = 0.0  # zero-size predictions
        boxes[rng.random(frames) < 0.05] = np.nan  # failed frames
        boxes[rng.random(frames) < 0.1, :2] += 60  # far misses
        sequences[f"r{k:02d}"] = (anno, boxes)
    return sequences


def real_sequence(scene: Path, tmp: Path) -> tuple[np.ndarray, np.ndarray]:
    """Our tracker on the rendered scene at 30 Hz, and the dense truth at its times."""
    track = tmp / "track.csv"
    subprocess.run(
        [str(CLI), "track", str(scene), "--init-from", str(scene.with_suffix(".keyframes.csv")),
         "--hz", str(HZ), "-o", str(track)],
        check=True, capture_output=True,
    )
    rows = np.loadtxt(track, delimiter=",", skiprows=1, usecols=range(5))
    dense = np.loadtxt(scene.with_suffix(".gt.csv"), delimiter=",", skiprows=1)
    truth = np.column_stack([np.interp(rows[:, 0], dense[:, 0], dense[:, c]) for c in range(1, 5)])
    corner = lambda b: np.column_stack([b[:, 0] - b[:, 2] / 2, b[:, 1] - b[:, 3] / 2, b[:, 2], b[:, 3]])  # noqa: E731
    return corner(truth), corner(rows[:, 1:5])


def test_success_and_precision_equal_got10k(scene: Path, tmp_path: Path) -> None:
    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    sequences = random_sequences(np.random.default_rng(7), 6)
    sequences["real"] = real_sequence(scene, tmp_path)
    for name, (anno, boxes) in sequences.items():
        write_sequence(tmp_path / "gt", tmp_path / "pred", name, anno, boxes)
    performance, _ = evaluate(tmp_path, "got10k")
    ours = performance["pred"]
    success, precision = [], []
    for name, (anno, boxes) in sequences.items():
        succ, prec = got10k_curves(anno, boxes)
        success.append(succ)
        precision.append(prec)
        np.testing.assert_allclose(ours["seq_wise"][name]["success_curve"], succ, rtol=0, atol=1e-9)
        np.testing.assert_allclose(ours["seq_wise"][name]["precision_curve"], prec, rtol=0, atol=1e-9)
    overall = ours["overall"]
    # got10k's overall scores: the mean curve's mean, its value at 20 px and at IoU 0.5.
    assert abs(overall["success_score"] - np.mean(np.mean(success, axis=0))) < 1e-9
    assert abs(overall["precision_score"] - np.mean(precision, axis=0)[20]) < 1e-9
    assert abs(overall["success_rate"] - np.mean(success, axis=0)[10]) < 1e-9
    assert 0.1 < overall["success_score"] < 0.9, "the random data must exercise the curve"


def pytracking_norm_precision(anno: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """Oracle from pytracking's definition: pred[0] = anno[0]; a zero-size prediction takes the
    previous one; truth valid when all four values are > 0, invalid frames count as hits (-1);
    error = centre difference / truth size per axis, Euclidean; thresholds k/100, <=."""
    boxes = boxes.copy()
    boxes[0] = anno[0]
    for i in range(1, len(boxes)):
        if boxes[i, 2] == 0 or boxes[i, 3] == 0:
            boxes[i] = boxes[i - 1]
    centre = lambda b: b[:, :2] + (b[:, 2:] - 1) / 2  # noqa: E731
    error = np.linalg.norm((centre(boxes) - centre(anno)) / anno[:, 2:], axis=1)
    valid = (anno > 0).sum(axis=1) == 4
    error[~valid] = -1
    thresholds = np.arange(0, 51) / 100
    return (error[:, None] <= thresholds[None, :]).mean(axis=0)


def test_normalized_precision_equals_the_pytracking_oracle(tmp_path: Path) -> None:
    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    rng = np.random.default_rng(11)
    sequences = random_sequences(rng, 5)
    for name, (anno, boxes) in sequences.items():
        boxes[np.isnan(boxes)] = 30.0  # pytracking raises on NaN; keep the oracle defined
        anno[rng.random(len(anno)) < 0.1, 0] = -3.0  # invalid truth (left of the view)
        write_sequence(tmp_path / "gt", tmp_path / "pred", name, anno, boxes)
    _, report = evaluate(tmp_path, "pytracking")
    results = {s["name"]: s["scores"] for s in report["trackers"][0]["sequences"]}
    for name, (anno, boxes) in sequences.items():
        want = pytracking_norm_precision(anno, boxes)
        np.testing.assert_allclose(results[name]["norm_precision_curve"], want, rtol=0, atol=1e-12)
        assert abs(results[name]["norm_precision_02"] - 100 * want[20]) < 1e-9


def test_python_scores_equal_the_cli(tmp_path: Path) -> None:
    import pyfsft
    from pyfsft import eval as ev

    (tmp_path / "gt").mkdir()
    (tmp_path / "pred").mkdir()
    sequences = random_sequences(np.random.default_rng(3), 3)
    for name, (anno, boxes) in sequences.items():
        write_sequence(tmp_path / "gt", tmp_path / "pred", name, anno, boxes)
    performance, _ = evaluate(tmp_path, "got10k")
    per_sequence = {}
    for name, (anno, boxes) in sequences.items():
        s = ev.scores(boxes, anno, hz=HZ, compat="got10k", box_format="xywh")
        per_sequence[name] = s
        np.testing.assert_allclose(s.success_curve, performance["pred"]["seq_wise"][name]["success_curve"], atol=1e-12)
        assert s.frames == len(anno) and s.matched == len(anno)
    total = ev.overall(list(per_sequence.values()))
    assert abs(total["success_auc"] / 100 - performance["pred"]["overall"]["success_score"]) < 1e-9
    ev.write_report({"random": per_sequence}, tmp_path / "py-report", compat="got10k", hz=HZ)
    assert (tmp_path / "py-report" / "success.png").is_file()
    with pytest.raises(ValueError, match="give hz"):
        ev.scores(sequences["r00"][1], sequences["r00"][0])
    with pytest.raises(ValueError, match="unknown compat"):
        ev.scores(sequences["r00"][1], sequences["r00"][0], hz=HZ, compat="otb")


def test_timestamped_scores_against_the_spline_truth(scene: Path) -> None:
    import pyfsft
    from pyfsft import annotate
    from pyfsft import eval as ev

    truth = annotate.fit(scene.with_suffix(".keyframes.csv"))
    events = pyfsft.read(scene)
    rows, _ = pyfsft.track(events, tuple(truth(truth.span_us[0])), hz=120)
    t = rows[:, 0].astype(np.int64)
    inside = t <= truth.span_us[1]
    s = ev.scores(rows[inside, 1:5], truth, pred_t_us=t[inside])
    assert s.frames > 100 and s.matched >= s.frames - 2
    assert s.success_auc > 30, s
    late = ev.scores(rows[inside, 1:5], truth, pred_t_us=t[inside], latency_aware=True, default_latency_us=40_000)
    assert late.success_auc < s.success_auc
