"""Decoding the same real recordings with faery and expelliarmus (PyPI) and with our reader
through ``pyfsft.read``, side by side in one process: events/s (median of ``--runs``) and the
ratio ours / theirs. Every decoder must return the same number of events, or the row says so.
Then the HDF5 files of ``../shared/data/derived/hdf5`` through h5py (with ``hdf5plugin``
imported, as the Python route to compressed event files is usually written) beside ours.
hdf5plugin ships no ECF filter (36559), so h5py reads the gzip, DSEC and plain files only; the
ECF row has our figure alone (the ECF plugin, prophesee-ai/hdf5_ecf, is built from source).

    python benches/peers/decoders.py [--runs 7] [--hdf5-only]

(in a virtual environment with faery, expelliarmus, h5py, hdf5plugin, numpy and the ``pyfsft``
wheel; the recordings are read from ``../shared/data/real``).
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path
from typing import Callable, Optional

import h5py
import hdf5plugin  # noqa: F401  (registers its filters with h5py)
import numpy as np

import pyfsft

REAL = Path(__file__).resolve().parents[3] / "shared" / "data" / "real"
HDF5 = REAL.parent / "derived" / "hdf5"

HDF5_FILES = [
    ("evk4_ecf.hdf5", "Prophesee, ECF"),
    ("evk4_gzip.hdf5", "Prophesee, deflate 4"),
    ("evk4_plain.hdf5", "Prophesee, no filter"),
    ("evk4_dsec.h5", "DSEC, deflate 4"),
]

FILES = [
    ("faery/evt3.raw", "evt3"),
    ("expelliarmus/evt3_sample.raw", "evt3"),
    ("expelliarmus/evt2_sample.raw", "evt2"),
    ("faery/gen4.dat", "dat"),
]


def h5py_count(path: Path) -> int:
    """Every event into numpy through h5py: the Prophesee compound ``/CD/events`` as one structured
    array, or the DSEC columns ``/events/{x,y,t,p}`` (with ``t_offset`` added, as our reader
    does)."""
    with h5py.File(path, "r") as f:
        if "CD/events" in f:
            return len(f["CD/events"][:])
        g = f["events"]
        x, y, p = g["x"][:], g["y"][:], g["p"][:]
        t = g["t"][:].astype(np.int64) + int(f["t_offset"][()])
        assert len(x) == len(y) == len(p) == len(t)
        return len(t)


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
    parser.add_argument("--hdf5-only", action="store_true", help="only the HDF5 table (no faery or expelliarmus needed)")
    args = parser.parse_args()
    if not args.hdf5_only:
        raw_table(args.runs)
    hdf5_table(args.runs)


def raw_table(runs: int) -> None:
    import faery
    from expelliarmus import Wizard

    print("| file | events | ours, columns Mev/s | ours, structured Mev/s | faery Mev/s | expelliarmus Mev/s | ours / faery | ours / expelliarmus |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for relative, encoding in FILES:
        path = REAL / relative
        ours_s, n = timed(lambda: ours_count(path), runs)
        structured_s, _ = timed(lambda: ours_structured_count(path), runs)
        peers: dict[str, Optional[tuple[float, int]]] = {}
        for name, f in [("faery", lambda: sum(len(e) for e in faery.events_stream_from_file(path))),
                        ("expelliarmus", lambda: len(Wizard(encoding=encoding, fpath=path).read()))]:
            try:
                peers[name] = timed(f, runs)
            except Exception as error:  # a peer that cannot read a file is a finding, not a crash
                print(f"<!-- {name} on {relative}: {error} -->")
                peers[name] = None
        print(f"| {relative} | {n:,} | {n / ours_s / 1e6:.1f} | {n / structured_s / 1e6:.1f} | {rate(peers['faery'], n)} "
              f"| {rate(peers['expelliarmus'], n)} | {ratio(peers['faery'], ours_s)} | {ratio(peers['expelliarmus'], ours_s)} |")


def hdf5_table(runs: int) -> None:
    print(f"\nh5py {h5py.__version__} (HDF5 {h5py.version.hdf5_version}), hdf5plugin {hdf5plugin.version}\n")
    print("| file | layout, filter | events | ours, columns Mev/s | ours, structured Mev/s | h5py Mev/s | ours / h5py |")
    print("|---|---|---:|---:|---:|---:|---:|")
    for name, layout in HDF5_FILES:
        path = HDF5 / name
        ours_s, n = timed(lambda: ours_count(path), runs)
        structured_s, _ = timed(lambda: ours_structured_count(path), runs)
        try:
            peer: Optional[tuple[float, int]] = timed(lambda: h5py_count(path), runs)
        except Exception as error:  # an unavailable filter: the row says so
            print(f"<!-- h5py on {name}: {str(error).splitlines()[0]} -->")
            peer = None
        print(f"| {name} | {layout} | {n:,} | {n / ours_s / 1e6:.1f} | {n / structured_s / 1e6:.1f} | {rate(peer, n)} | {ratio(peer, ours_s)} |")


def rate(entry: Optional[tuple[float, int]], n: int) -> str:
    if entry is None:
        return "–"
    s, count = entry
    mark = "" if count == n else f" ({count} events!)"
    return f"{count / s / 1e6:.1f}{mark}"


def ratio(entry: Optional[tuple[float, int]], ours_s: float) -> str:
    return "–" if entry is None else f"{entry[0] / ours_s:.1f}"


if __name__ == "__main__":
    main()
