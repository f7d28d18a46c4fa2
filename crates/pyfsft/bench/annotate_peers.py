"""The annotator against SciPy on the same inputs, side by side: fitting 10 000 keyframes
(four columns) with ``make_smoothing_spline``, and labelling 8 M events by evaluating SciPy's
splines at every event time and testing the box with numpy. Prints medians and ratios.

Run in the venv ``scripts/test-all`` builds: ``python crates/pyfsft/bench/annotate_peers.py``.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from scipy.interpolate import make_smoothing_spline

from pyfsft import annotate

LAM = 1e-3


def median_seconds(f: Callable[[], object], runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def keyframes(n: int, rng: np.random.Generator) -> np.ndarray:
    t = np.round(np.arange(n) * 1e6 / 15).astype(np.int64)
    s = t * 1e-6
    return np.column_stack(
        [
            t,
            640 + 300 * np.sin(0.4 * s) + rng.normal(0, 0.5, n),
            360 + 150 * np.cos(0.3 * s) + rng.normal(0, 0.5, n),
            40 + 4 * np.sin(0.2 * s),
            30 + 0 * s,
        ]
    ).astype(np.float64)


def main() -> None:
    rng = np.random.default_rng(0)
    rows = keyframes(10_000, rng)
    seconds = (rows[:, 0] - rows[0, 0]) * 1e-6
    ours = median_seconds(lambda: annotate.fit(rows, lam=LAM), 21)
    theirs = median_seconds(
        lambda: [make_smoothing_spline(seconds, rows[:, c], lam=LAM) for c in range(1, 5)], 21
    )
    print(f"fit 10000 keyframes: pyfsft {ours * 1e3:.2f} ms, scipy {theirs * 1e3:.1f} ms, "
          f"ratio {theirs / ours:.0f}x")

    rows = keyframes(64, rng)
    seconds = (rows[:, 0] - rows[0, 0]) * 1e-6
    n = 8_000_000
    t = np.minimum((np.arange(n) / 3.8e6 * 1e6).astype(np.int64), int(rows[-1, 0]))
    x = rng.integers(0, 1280, n).astype(np.uint16)
    y = rng.integers(0, 720, n).astype(np.uint16)
    spline = annotate.fit(rows, lam=LAM)
    splines = [make_smoothing_spline(seconds, rows[:, c], lam=LAM) for c in range(1, 5)]

    def scipy_labels() -> np.ndarray:
        s = (t - rows[0, 0]) * 1e-6
        cx, cy, w, h = (sp(s) for sp in splines)
        inside = (np.abs(x + 0.5 - cx) <= w / 2) & (np.abs(y + 0.5 - cy) <= h / 2)
        return inside.astype(np.uint8)

    same = np.array_equal(spline.labels(x, y, t), scipy_labels())
    ours = median_seconds(lambda: spline.labels(x, y, t), 7)
    theirs = median_seconds(scipy_labels, 7)
    print(f"label {n} events: pyfsft {n / ours / 1e6:.0f} Mev/s, scipy+numpy "
          f"{n / theirs / 1e6:.1f} Mev/s, ratio {theirs / ours:.0f}x, identical labels: {same}")


if __name__ == "__main__":
    main()
