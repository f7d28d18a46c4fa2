"""The Python route's whole-process read of a Prophesee-layout HDF5 file, beside
``aeuav-cli info FILE`` (docs/BENCHMARKS.md, "HDF5"): h5py opens ``/CD/events``, reads it in
slices of 64 chunks (1,048,576 events) and sums each of ``x``, ``y``, ``p``, ``t``, so that every
event is decoded and touched and memory stays at one slice.

    python benches/peers/h5py_read.py FILE.h5

Prints the four sums (the README of the HDF5 data folder gives them for its files).
"""

from __future__ import annotations

import sys

import h5py
import numpy as np

SLICE = 16384 * 64


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sums = dict.fromkeys("xypt", 0)
    with h5py.File(sys.argv[1], "r") as f:
        events = f["CD/events"]
        for start in range(0, events.shape[0], SLICE):
            block = events[start : start + SLICE]
            for name in sums:
                sums[name] += int(block[name].astype(np.int64).sum())
    print(" ".join(f"{name}={total}" for name, total in sums.items()))


if __name__ == "__main__":
    main()
