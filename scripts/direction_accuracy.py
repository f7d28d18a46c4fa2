#!/usr/bin/env python3
"""How often the fast path's normal-flow direction is confident, and how right it is, on a
rendered suite: the local-gradient estimate (the fast pathway's `GradientFit`)
recomputed on the window the tracker would see if it were on the truth, against the truth's own
motion.

    python3 scripts/direction_accuracy.py SUITE [--hz 60]

For every packet of every sequence (packets of `1/hz` s after the first six): the latest event
time per pixel over the last `WINDOW_US` within `reach = half the box's larger side +
RADIUS_PX` of the truth's centre; the means of the time differences of neighbouring on pixels
along x and along y; the confidence as the tracker computes it (the share of the squared
differences the means explain, scaled down below 40 pairs). Packets are grouped by the truth's
displacement over the packet and the background; a row gives the share confident (at least
`--min-confidence`) and, of those, the share within 45° of the truth's motion (the default cone)
and the median error. Needs numpy and the pyfsft wheel.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import List, Optional, Tuple

import numpy as np

#: The tracker's `fast_path.window_micros` default, µs.
WINDOW_US = 12_000
#: A typical search radius at 60 Hz (`r0 + α·tr P` settles near it), px.
RADIUS_PX = 6.0
#: Pairs below which the tracker does not fit, per axis; pairs from which confidence is whole.
MIN_FIT_PAIRS, MIN_CONFIDENT_PAIRS = 8, 40
#: Displacement bins, px per packet.
BINS = ((0.0, 1.5), (1.5, 5.0), (5.0, float("inf")))


def local_gradient(latest_us: np.ndarray) -> Optional[Tuple[float, float, float]]:
    """`(a, b, confidence)` from a plane of latest times (µs, negative where no event): the
    means of the x and y time differences of neighbouring on pixels (s/px) and the tracker's
    confidence; `None` below `MIN_FIT_PAIRS` pairs on either axis or without a gradient."""
    on = latest_us >= 0
    dx = ((latest_us[:, 1:] - latest_us[:, :-1]) * 1e-6)[on[:, 1:] & on[:, :-1]]
    dy = ((latest_us[1:, :] - latest_us[:-1, :]) * 1e-6)[on[1:, :] & on[:-1, :]]
    if len(dx) < MIN_FIT_PAIRS or len(dy) < MIN_FIT_PAIRS:
        return None
    a, b = float(dx.mean()), float(dy.mean())
    total = float((dx**2).sum() + (dy**2).sum())
    if total <= 0.0 or np.hypot(a, b) <= 1e-12:
        return None
    explained = (len(dx) * a * a + len(dy) * b * b) / total
    support = min((len(dx) + len(dy)) / MIN_CONFIDENT_PAIRS, 1.0)
    return a, b, min(max(explained, 0.0), 1.0) * support


def packets(suite: Path, hz: float) -> List[Tuple[float, float, float, str]]:
    """`(displacement px, confidence, error degrees, background)` per packet with a fit."""
    import pyfsft

    manifest = json.loads((suite / "manifest.json").read_text())
    step = round(1e6 / hz)
    out = []
    for seq in manifest["sequences"]:
        name = seq["name"]
        (x, y, t, _), _ = pyfsft.read_columns(str(suite / seq.get("events", f"{name}.raw")))
        gt = np.loadtxt(suite / f"{name}.gt.csv", delimiter=",", skiprows=1, ndmin=2)
        background = seq["summary"]["scenario"]["background"]

        def box(t_us: int) -> np.ndarray:
            return gt[min(int(np.searchsorted(gt[:, 0], t_us)), len(gt) - 1), 1:]

        for end in range(6 * step, int(t[-1]) if len(t) else 0, step):
            cx, cy, w, h = box(end)
            motion = np.array([cx, cy]) - box(end - step)[:2]
            displacement = float(np.hypot(*motion))
            if displacement <= 1e-6:
                continue
            reach = 0.5 * max(w, h) + RADIUS_PX
            x0, y0 = int(cx - reach), int(cy - reach)
            x1, y1 = int(cx + reach) + 1, int(cy + reach) + 1
            lo, hi = np.searchsorted(t, end - WINDOW_US), np.searchsorted(t, end)
            xs, ys, ts = x[lo:hi].astype(np.int64), y[lo:hi].astype(np.int64), t[lo:hi]
            keep = (xs >= x0) & (xs < x1) & (ys >= y0) & (ys < y1)
            latest = np.full((y1 - y0, x1 - x0), -1, dtype=np.int64)
            np.maximum.at(latest, (ys[keep] - y0, xs[keep] - x0), ts[keep])
            fit = local_gradient(latest)
            if fit is None:
                continue
            a, b, confidence = fit
            cos = (a * motion[0] + b * motion[1]) / (np.hypot(a, b) * displacement)
            error = float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
            out.append((displacement, confidence, error, background))
    return out


def main(argv: List[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("suite", type=Path)
    parser.add_argument("--hz", type=float, default=60.0)
    parser.add_argument("--min-confidence", type=float, default=0.3)
    args = parser.parse_args(argv)
    try:
        rows = packets(args.suite, args.hz)
    except (OSError, KeyError, ValueError) as e:
        print(f"direction_accuracy: {e}", file=sys.stderr)
        return 2
    for background in ("sky", "urban", None):
        for lo, hi in BINS:
            sel = [
                r for r in rows if lo <= r[0] < hi and background in (None, r[3])
            ]
            confident = [r[2] for r in sel if r[1] >= args.min_confidence]
            if not sel:
                continue
            within = 100 * np.mean(np.array(confident) < 45) if confident else float("nan")
            median = np.median(confident) if confident else float("nan")
            print(
                f"{background or 'all':5s} {lo:4.1f}–{hi:<4.1f} px/packet: {len(sel):6d} packets, "
                f"confident {100 * len(confident) / len(sel):5.1f} %, of those within 45° "
                f"{within:5.1f} %, median error {median:5.1f}°"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
