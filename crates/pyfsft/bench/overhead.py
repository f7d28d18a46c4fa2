"""Python-side overhead per packet of ``Tracker.process`` over the Rust call.

Takes an event file (default: the real EVK4 recording faery/evt3.raw), cuts it into packets at
120 Hz in numpy beforehand, then calls ``Tracker.process`` per packet from Python and compares
the loop's wall time with ``Tracker.core_seconds``, the time spent inside the Rust tracker's
``process``: the difference per packet is the cost of crossing into Python (argument extraction,
borrowing the arrays, building the ``Estimate``, the loop itself). Median of 7 repeats.

    python crates/pyfsft/bench/overhead.py [FILE] [--hz 120] [--init cx,cy,w,h]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import numpy as np

import pyfsft

ROOT = Path(__file__).resolve().parents[3]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("file", nargs="?", default=str(ROOT.parent / "shared/data/real/faery/evt3.raw"))
    parser.add_argument("--hz", type=float, default=120.0)
    parser.add_argument("--init", default="660,330,40,40")
    args = parser.parse_args()
    init = tuple(float(v) for v in args.init.split(","))
    x, y, t, p = pyfsft.columns(pyfsft.read(args.file))
    t0 = int(t[0])
    edges = t0 + np.floor(np.arange(0, (t[-1] - t0) * args.hz / 1e6 + 2) * 1e6 / args.hz).astype(np.int64)
    cuts = np.searchsorted(t, edges)
    packets = [
        (x[a:b], y[a:b], t[a:b], p[a:b], int(s), int(e))
        for a, b, s, e in zip(cuts[:-1], cuts[1:], edges[:-1], edges[1:])
        if s <= t[-1]
    ]
    overheads, cores = [], []
    for _ in range(7):
        tracker = pyfsft.Tracker(init_box=init)
        start = time.perf_counter()
        for px, py_, pt, pp, s, e in packets:
            tracker.process(px, py_, pt, pp, start_us=s, end_us=e)
        wall = time.perf_counter() - start
        overheads.append((wall - tracker.core_seconds) / len(packets))
        cores.append(tracker.core_seconds / len(packets))
    print(
        f"{args.file}: {len(packets)} packets at {args.hz:g} Hz; Rust process "
        f"{statistics.median(cores) * 1e6:.1f} µs/packet; Python-side overhead "
        f"{statistics.median(overheads) * 1e6:.2f} µs/packet (median of 7)"
    )


if __name__ == "__main__":
    main()
