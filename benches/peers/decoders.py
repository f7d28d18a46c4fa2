"""Decoding the same real recordings with faery and expelliarmus (PyPI) and with our reader
through ``pyfsft.read``, side by side in one process: events/s (median of ``--runs``) and the
ratio ours / theirs. Every decoder must return the same number of events, or the row says so.

    python benches/peers/decoders.py [--runs 7]

(in a virtual environment with faery, expelliarmus, numpy and the ``pyfsft`` wheel; the
recordings are read from ``../shared/data/real``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Callable, Optional

import faery
from expelliarmus import Wizard

import pyfsft

REAL = Path(__file__).resolve().parents[3] / "shared" / "data" / "real"

FILES = [
    ("faery/evt3.raw", "evt3"),
    ("expelliarmus/evt3_sample.raw", "evt3"),
    ("expelliarmus/evt2_sample.raw", "evt2"),
    ("faery/gen4.dat", "dat"),
]


def faery_count(path: Path) -> int:
    return sum(len(events) for events in faery.events_stream_from_file(path))


def expelliarmus_count(path: Path, encoding: str) -> int:
    return len(Wizard(encoding=encoding, fpath=path).read())


def ours_count(path: Path) -> int:
    """Our reader into numpy columns (x, y, t, p)."""
    (x, _, _, _), _ = pyfsft.read_columns(str(path))
    return len(x)


def ours_structured_count(path: Path) -> int:
    """Our reader into one ``EVENTS_DTYPE`` structured array, as faery returns them."""
    return len(pyfsft.read(path))


def timed(f: Callable[[], int], runs: int) -> tuple[float, int]:
    seconds, count = [], 0
    for _ in range(runs):
        start = time.perf_counter()
        count = f()
        seconds.append(time.perf_counter() - start)
    return statistics.median(seconds), count


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    print("| file | events | ours, columns Mev/s | ours, structured Mev/s | faery Mev/s | expelliarmus Mev/s | ours / faery | ours / expelliarmus |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for relative, encoding in FILES:
        path = REAL / relative
        ours_s, n = timed(lambda: ours_count(path), args.runs)
        structured_s, _ = timed(lambda: ours_structured_count(path), args.runs)
        peers: dict[str, Optional[tuple[float, int]]] = {}
        for name, f in [("faery", lambda: faery_count(path)), ("expelliarmus", lambda: expelliarmus_count(path, encoding))]:
            try:
                peers[name] = timed(f, args.runs)
            except Exception as error:  # a peer that cannot read a file is a finding, not a crash
                print(f"<!-- {name} on {relative}: {error} -->")
                peers[name] = None

        def rate(entry: Optional[tuple[float, int]]) -> str:
            if entry is None:
                return "–"
            s, count = entry
            mark = "" if count == n else f" ({count} events!)"
            return f"{count / s / 1e6:.1f}{mark}"

        def ratio(entry: Optional[tuple[float, int]]) -> str:
            return "–" if entry is None else f"{entry[0] / ours_s:.1f}"

        print(f"| {relative} | {n:,} | {n / ours_s / 1e6:.1f} | {n / structured_s / 1e6:.1f} | {rate(peers['faery'])} | {rate(peers['expelliarmus'])} "
              f"| {ratio(peers['faery'])} | {ratio(peers['expelliarmus'])} |")


if __name__ == "__main__":
    main()
