#!/usr/bin/env python3
"""How often a tracker is captured by a distractor, over a suite rendered with
`aeuav-cli sim suite --distractors N`.

    python3 scripts/distractor_captures.py SUITE PRED_DIR [--json OUT]

`SUITE` holds `manifest.json`, each sequence's `.gt.csv` and `.distractors.csv`; `PRED_DIR`
one `<sequence>.csv` track per sequence (`aeuav-cli track` or `bench`'s `pred/<variant>/`).

A pass counts when the tracker is on the target 0.4 s before the closest approach (centre
within one box side `sqrt(w h)` of the truth's). It is a capture when, between 0.3 s before
and 1.5 s after the closest approach, the tracker spends at least `CAPTURE_FRAMES` estimates
in a row off the target (farther than one box side) and on the distractor (within half the
distractor's box side, at least 6 px). Otherwise, a tracker off the target 1.5 s after the
pass is counted as lost for another reason. Standard library only.
"""

from __future__ import annotations

import argparse
import bisect
import csv
import json
import math
import sys
from collections import defaultdict
from pathlib import Path
from typing import Dict, List, Tuple

Box = Tuple[float, float, float, float]

#: Estimates in a row on the distractor that make a capture.
CAPTURE_FRAMES = 6
#: Before the closest approach, s: when the tracker must be on the target.
ON_TARGET_BEFORE_S = 0.4
#: The window examined around the closest approach, s.
WINDOW_S = (0.3, 1.5)
#: Nearest a tracker must be to a distractor's centre to be on it, px.
MIN_ON_DISTRACTOR_PX = 6.0


def _boxes(path: Path) -> Dict[int, Box]:
    with path.open() as f:
        return {
            int(r["t_us"]): (float(r["cx"]), float(r["cy"]), float(r["w"]), float(r["h"]))
            for r in csv.DictReader(f)
        }


def _distractor_boxes(path: Path) -> Dict[int, Dict[int, Box]]:
    out: Dict[int, Dict[int, Box]] = defaultdict(dict)
    with path.open() as f:
        for r in csv.DictReader(f):
            out[int(r["id"])][int(r["t_us"])] = (
                float(r["cx"]),
                float(r["cy"]),
                float(r["w"]),
                float(r["h"]),
            )
    return out


def _step(boxes: Dict[int, Box], t_us: int, step_us: int) -> Box | None:
    """The box of the render step holding `t_us` (steps end at multiples of `step_us`)."""
    return boxes.get(max(step_us, -(-t_us // step_us) * step_us))


def _side(b: Box) -> float:
    return math.sqrt(max(b[2], 0.0) * max(b[3], 0.0))


def classify_passes(suite: Path, pred: Path) -> List[dict]:
    """One record per distractor pass of every sequence: kind, time, and the outcome
    (`"skipped"`: the tracker was already off the target, `"captured"`, `"lost"`, `"kept"`)."""
    manifest = json.loads((suite / "manifest.json").read_text())
    records = []
    for seq in manifest["sequences"]:
        name = seq["name"]
        summary = seq["summary"]
        step = int(summary.get("step_micros", 1000))
        passes = summary.get("distractors", [])
        if not passes:
            continue
        truth = _boxes(suite / f"{name}.gt.csv")
        distractors = _distractor_boxes(suite / f"{name}.distractors.csv")
        last_truth = truth[max(truth)]
        with (pred / f"{name}.csv").open() as f:
            track = [(int(r["t_us"]), float(r["cx"]), float(r["cy"])) for r in csv.DictReader(f)]
        times = [t for t, _, _ in track]

        def estimate_at(t_us: int) -> Tuple[float, float]:
            i = min(bisect.bisect_left(times, t_us), len(track) - 1)
            return track[i][1], track[i][2]

        def off_target(t_us: int, at: Tuple[float, float]) -> bool:
            b = _step(truth, t_us, step) or last_truth
            return math.hypot(at[0] - b[0], at[1] - b[1]) > _side(b)

        for pid, p in enumerate(passes):
            closest = round(p["time_s"] * 1e6)
            record = {"sequence": name, "kind": p["kind"], "time_s": p["time_s"]}
            before = closest - round(ON_TARGET_BEFORE_S * 1e6)
            if off_target(before, estimate_at(before)):
                records.append({**record, "outcome": "skipped"})
                continue
            run = longest = 0
            lo, hi = closest - round(WINDOW_S[0] * 1e6), closest + round(WINDOW_S[1] * 1e6)
            for t, x, y in track:
                if t < lo or t > hi:
                    continue
                d = _step(distractors[pid], t, step)
                on_d = d is not None and math.hypot(x - d[0], y - d[1]) < max(
                    0.5 * _side(d), MIN_ON_DISTRACTOR_PX
                )
                run = run + 1 if (on_d and off_target(t, (x, y))) else 0
                longest = max(longest, run)
            if longest >= CAPTURE_FRAMES:
                outcome = "captured"
            elif off_target(hi, estimate_at(hi)):
                outcome = "lost"
            else:
                outcome = "kept"
            records.append({**record, "outcome": outcome})
    return records


def summarise(records: List[dict]) -> Dict[str, Dict[str, int]]:
    """Counts of outcomes by kind, and over all kinds (`"all"`)."""
    out: Dict[str, Dict[str, int]] = defaultdict(lambda: defaultdict(int))
    for r in records:
        for key in (r["kind"], "all"):
            out[key][r["outcome"]] += 1
    return {k: dict(v) for k, v in out.items()}


def main(argv: List[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("suite", type=Path)
    parser.add_argument("pred", type=Path)
    parser.add_argument("--json", type=Path, help="also write every pass's record here")
    args = parser.parse_args(argv)
    try:
        records = classify_passes(args.suite, args.pred)
    except (OSError, KeyError, ValueError) as e:
        print(f"distractor_captures: {e}", file=sys.stderr)
        return 2
    if not records:
        print(f"distractor_captures: {args.suite} has no distractor passes", file=sys.stderr)
        return 2
    for kind, counts in sorted(summarise(records).items(), key=lambda kv: (kv[0] == "all", kv[0])):
        examined = sum(v for k, v in counts.items() if k != "skipped")
        captured = counts.get("captured", 0)
        print(
            f"{kind:7s} passes with the tracker on the target: {examined:4d}   "
            f"captured: {captured:3d} ({100 * captured / max(examined, 1):.0f} %)   "
            f"lost otherwise: {counts.get('lost', 0):3d}"
        )
    if args.json:
        args.json.write_text(json.dumps(records, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
