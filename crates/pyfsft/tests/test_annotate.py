"""pyfsft.annotate: the B-spline fit against SciPy's make_smoothing_spline (the same problem when
there is a breakpoint at every keyframe), vectorised evaluation, labels and frames against the
CLI, clear errors."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline

import pyfsft
from pyfsft import annotate

ROOT = Path(__file__).resolve().parents[3]
from conftest import CLI  # noqa: E402  ($AEUAV_CLI or target/release)


def keyframes(n: int = 40, seed: int = 4) -> np.ndarray:
    """Jittered 15 fps keyframes of a turning, growing target, with annotator noise."""
    rng = np.random.default_rng(seed)
    t = np.round(np.arange(n) * 1e6 / 15 + rng.uniform(-3000, 3000, n)).astype(np.int64) + 2_000_000
    s = t * 1e-6
    rows = np.column_stack(
        [
            t,
            400 + 120 * np.sin(1.1 * s) + rng.normal(0, 0.6, n),
            300 + 60 * np.cos(0.8 * s) + rng.normal(0, 0.6, n),
            30 + 4 * s + rng.normal(0, 0.5, n),
            20 + rng.normal(0, 0.5, n),
        ]
    )
    return rows.astype(np.float64)


@pytest.mark.parametrize("lam", [1e-3, 0.1, 10.0])
@pytest.mark.parametrize("weighted", [False, True])
def test_fit_equals_scipy_make_smoothing_spline(lam: float, weighted: bool) -> None:
    rows = keyframes()
    weights = np.random.default_rng(1).uniform(0.5, 2.0, len(rows)) if weighted else None
    ours = annotate.fit(rows, weights=weights, lam=lam)
    seconds = (rows[:, 0] - rows[0, 0]) * 1e-6
    t = np.linspace(rows[0, 0], rows[-1, 0], 997).round().astype(np.int64)
    got = ours(t)
    assert got.shape == (len(t), 4)
    for column in range(4):
        theirs = make_smoothing_spline(seconds, rows[:, column + 1], w=weights, lam=lam)
        want = theirs((t - rows[0, 0]) * 1e-6)
        scale = np.abs(want).max()
        np.testing.assert_allclose(got[:, column], want, rtol=0, atol=1e-9 * scale)
        # Same knots and coefficients: SciPy's clamped basis is ours.
        np.testing.assert_allclose(
            ours.control_points[:, column], theirs.c, rtol=0, atol=1e-9 * scale
        )
        np.testing.assert_allclose(
            ours.derivative(t, 1)[:, column], theirs.derivative(1)((t - rows[0, 0]) * 1e-6),
            rtol=0, atol=1e-7 * scale,
        )


def test_evaluation_is_vectorised_and_refuses_outside_the_span() -> None:
    rows = keyframes(12)
    spline = annotate.fit(rows)
    start, end = spline.span_us
    assert (start, end) == (int(rows[0, 0]), int(rows[-1, 0]))
    assert spline(start).shape == (4,)
    assert spline([start, end]).shape == (2, 4)
    np.testing.assert_array_equal(spline(np.array([start], dtype=np.uint32))[0], spline(start))
    with pytest.raises(pyfsft.AnnotationError, match="outside the annotated span"):
        spline(end + 1)
    with pytest.raises(ValueError, match="integers"):
        spline(np.array([1.5]))
    held = annotate.fit(rows, clamp=True)
    np.testing.assert_array_equal(held(end + 10_000), held(end))
    baseline = annotate.linear(rows)
    np.testing.assert_array_equal(baseline(int(rows[3, 0]) + 1), rows[3, 1:])
    with pytest.raises(pyfsft.AnnotationError, match="no derivatives"):
        baseline.derivative(start)


def test_bad_keyframes_name_the_problem(tmp_path: Path) -> None:
    rows = keyframes(8)
    rows[3, 2] = np.nan
    with pytest.raises(pyfsft.AnnotationError, match="keyframe 3: cy is NaN"):
        annotate.fit(rows)
    with pytest.raises(pyfsft.AnnotationError, match="at least 4"):
        annotate.fit(keyframes(3))
    with pytest.raises(ValueError, match=r"\(n, 5\)"):
        annotate.fit(np.zeros((6, 4)))
    with pytest.raises(pyfsft.AnnotationError, match="not-a-knot"):
        annotate.fit(keyframes(8), lam=0.0)
    bad = tmp_path / "k.csv"
    bad.write_text("t_us,cx,cy,w,h\n0,1,2,3,4\n10,1,oops,3,4\n")
    with pytest.raises(pyfsft.FormatError, match="k.csv:3"):
        annotate.fit(bad)
    txt = tmp_path / "record.txt"
    txt.write_text("110 100 200 20 10\n111 102 200 20 10\n")
    rows, weights = annotate.read_keyframes(txt)
    np.testing.assert_allclose(rows[0], [7_333_333, 110, 205, 20, 10])
    np.testing.assert_array_equal(weights, [1.0, 1.0])


def test_labels_and_frames_match_the_cli(scene: Path, tmp_path: Path) -> None:
    keyframe_csv = scene.with_suffix(".keyframes.csv")
    labels_npy, frames_csv = tmp_path / "labels.npy", tmp_path / "gt120.csv"
    subprocess.run(
        [
            str(CLI), "annotate", str(keyframe_csv), "--events", str(scene),
            "--labels", str(labels_npy), "--frames", "120", "-o", str(frames_csv),
        ],
        check=True,
        capture_output=True,
    )
    spline = annotate.fit(keyframe_csv)
    events = pyfsft.read(scene)
    labels = spline.labels(events)
    assert labels.dtype == np.uint8 and labels.shape == (len(events),)
    np.testing.assert_array_equal(labels, np.load(labels_npy))
    x, y, t, _ = pyfsft.columns(events)
    np.testing.assert_array_equal(spline.labels(x, y, t), labels)
    assert 0 < labels.sum() < len(labels)
    times, boxes = spline.frames(120)
    cli = np.loadtxt(frames_csv, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(times, cli[:, 0].astype(np.int64))
    np.testing.assert_allclose(boxes, cli[:, 1:], atol=5e-4)
