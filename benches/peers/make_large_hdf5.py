"""A large Prophesee-layout HDF5 file for the bounded-memory check (docs/BENCHMARKS.md): the
300,000 events of ``../shared/data/derived/hdf5/evk4_gzip.hdf5`` tiled ``--copies`` times, each
copy shifted by the span of the events (so time keeps moving forward), written with h5py into
``/CD/events`` (deflate level 4, 16,384-event chunks, as the fixture; or no filter with
``--no-compression``) in slices, so this script's own memory stays at one copy.

    python benches/peers/make_large_hdf5.py OUT.h5 [--copies 134] [--no-compression]

134 copies are 40.2 M events: 643 MB as h5py's 16-byte records, 523 MB as our reader's 13-byte
columns. The output goes wherever you say (a temporary folder), never into the repository.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import h5py
import numpy as np

FIXTURE = Path(__file__).resolve().parents[3] / "shared" / "data" / "derived" / "hdf5" / "evk4_gzip.hdf5"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("out", type=Path)
    parser.add_argument("--copies", type=int, default=134)
    parser.add_argument("--no-compression", action="store_true", help="no filter on /CD/events")
    args = parser.parse_args()
    with h5py.File(FIXTURE, "r") as f:
        events = f["CD/events"][:]
        attributes = dict(f.attrs)
    span = int(events["t"][-1]) - int(events["t"][0]) + 1
    n = len(events)
    with h5py.File(args.out, "x") as f:
        for key, value in attributes.items():
            f.attrs[key] = value
        out = f.create_dataset(
            "CD/events", shape=(n * args.copies,), dtype=events.dtype, chunks=(16384,),
            **({} if args.no_compression else {"compression": "gzip", "compression_opts": 4}),
        )
        for k in range(args.copies):
            copy = events.copy()
            copy["t"] += k * span
            out[k * n : (k + 1) * n] = copy
    print(f"{args.out}: {n * args.copies:,} events, {args.out.stat().st_size:,} bytes")


if __name__ == "__main__":
    main()
