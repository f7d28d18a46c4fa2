#!/usr/bin/env python3
"""Per attribute, one tracker's SR-AUC minus another's, paired by sequence, pooled over reports.

    python3 benches/peers/attribute_pairs.py REPORT [REPORT ...] [--a FSFT] [--b CSRT]

Each `REPORT` is a directory `aeuav-cli eval` wrote (`opencv_trackers.py -o OUT` leaves one in
`OUT/report`); its `sequences.csv` gives every tracker's SR-AUC (percent) and the attributes of
every sequence. A sequence counts under each of its attributes, under `all`, and under `open
sky` when it is not tagged `complex background`. For each attribute the table gives the number
of sequences, the mean difference `a − b` with a 95 % bootstrap interval (5,000 resamples of
the sequences, seeded by the attribute's name, percentile bounds) and the wins and losses of `a`. Pooling reports from
several suites gives each attribute more sequences than one suite has. Standard library only.
"""

from __future__ import annotations

import argparse
import csv
import math
import random
from collections import defaultdict
from pathlib import Path

RESAMPLES = 5000
REQUIRED_COLUMNS = {"tracker", "sequence", "sr_auc", "attributes"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("reports", type=Path, nargs="+")
    parser.add_argument("--a", default="FSFT")
    parser.add_argument("--b", default="CSRT")
    args = parser.parse_args()
    scores: dict[tuple[str, str], dict[str, float]] = defaultdict(dict)
    attributes: dict[tuple[str, str], list[str]] = {}
    for report in args.reports:
        path = report / "sequences.csv"
        if not path.is_file():
            parser.error(f"{path}: no such file (is {report} a directory `aeuav-cli eval -o` wrote?)")
        with path.open(newline="") as f:
            reader = csv.DictReader(f)
            missing = REQUIRED_COLUMNS - set(reader.fieldnames or [])
            if missing:
                parser.error(f"{path}: no column {', '.join(sorted(missing))} (a `sequences.csv` of `aeuav-cli eval`)")
            rows = 0
            for line, row in enumerate(reader, start=2):
                try:
                    score = float(row["sr_auc"])
                except (TypeError, ValueError):
                    parser.error(f"{path}:{line}: sr_auc {row['sr_auc']!r} is not a number")
                if not math.isfinite(score):
                    parser.error(f"{path}:{line}: sr_auc {row['sr_auc']!r} is not finite")
                key = (str(report), row["sequence"])
                scores[key][row["tracker"]] = score
                attributes[key] = [a for a in (row["attributes"] or "").split(";") if a]
                rows += 1
            if rows == 0:
                parser.error(f"{path}: no sequences in it")
    differences: dict[str, list[float]] = defaultdict(list)
    for key, by_tracker in scores.items():
        if args.a not in by_tracker or args.b not in by_tracker:
            continue
        tags = attributes[key] + ["all"]
        if "complex background" not in tags:
            tags.append("open sky")
        for tag in tags:
            differences[tag].append(by_tracker[args.a] - by_tracker[args.b])
    if not differences:
        parser.error(f"no sequence has both {args.a} and {args.b}")
    print(f"| attribute | sequences | {args.a} − {args.b}, SR-AUC [95 % interval] | wins / losses |")
    print("|---|---:|---|---|")
    for tag in sorted(differences):
        x = differences[tag]
        n = len(x)
        # One generator per attribute, seeded by its name: a report added for other attributes
        # leaves this one's interval as it was.
        rng = random.Random(f"0:{tag}")
        means = sorted(sum(rng.choice(x) for _ in range(n)) / n for _ in range(RESAMPLES))
        lo, hi = means[int(0.025 * RESAMPLES)], means[int(0.975 * RESAMPLES) - 1]
        wins = sum(1 for d in x if d > 0)
        losses = sum(1 for d in x if d < 0)
        print(f"| {tag} | {n} | {sum(x) / n:+.1f} [{lo:+.1f}, {hi:+.1f}] | {wins} / {losses} |")


if __name__ == "__main__":
    main()
