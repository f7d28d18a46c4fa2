"""OpenCV's KCF, CSRT and MOSSE on accumulated event frames, side by side with FSFT on the same
synthetic suite, scored by the same evaluator.

For each sequence the events are cut into packets at ``--hz`` (the same windows FSFT gets, from
the truth's start), each packet is rendered into a 1280 x 720 event frame (grey background, ON
events white, OFF black), and each OpenCV tracker, started from the first keyframe, updates on
every frame. Per frame we record the box it returns (also when it reports failure), the tracker's
own time (Test FPS) and the time of reading, rendering and tracking together (Actual FPS, the
paper's definition for frame-based trackers). FSFT runs through ``aeuav-cli bench`` at the same
rate. Finally ``aeuav-cli eval`` scores every tracker's results against the same truth.

Run (a virtual environment with ``opencv-contrib-python-headless``, numpy and the ``pyfsft``
wheel that ``scripts/test-all`` builds):

    python benches/peers/opencv_trackers.py SUITE_DIR --hz 60 -o target/peers

``--only`` and ``--seconds`` cut the suite down for a quick look (CSRT runs at a few frames/s
on full HD-wide frames).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import time
from pathlib import Path

import cv2
import numpy as np

import pyfsft

ROOT = Path(__file__).resolve().parents[2]
CLI = ROOT / "target" / "release" / "aeuav-cli"

TRACKERS = {
    "KCF": lambda: cv2.TrackerKCF_create(),
    "CSRT": lambda: cv2.TrackerCSRT_create(),
    "MOSSE": lambda: cv2.legacy.TrackerMOSSE_create(),
}
# The new API takes integer boxes; the legacy one floats.
INTEGER_BOXES = {"KCF": True, "CSRT": True, "MOSSE": False}


def first_keyframe(path: Path) -> tuple[float, float, float, float]:
    row = path.read_text().splitlines()[1].split(",")
    cx, cy, w, h = (float(v) for v in row[1:5])
    return cx, cy, w, h


def render(frame: np.ndarray, events: np.ndarray) -> None:
    frame[:] = 127
    on = events["p"] > 0
    frame[events["y"][on], events["x"][on]] = 255
    frame[events["y"][~on], events["x"][~on]] = 0


def run_sequence(raw: Path, keyframes: Path, start_us: int, hz: float, seconds: float | None,
                 names: list[str], out: Path, name: str) -> dict[str, dict[str, float]]:
    cx, cy, w, h = first_keyframe(keyframes)
    corner = (cx - w / 2, cy - h / 2, w, h)
    trackers, rows, busy = {}, {n: [] for n in names}, {n: 0.0 for n in names}
    gray = np.empty((720, 1280), np.uint8)
    io_seconds = 0.0
    failures = {n: 0 for n in names}
    clock = time.perf_counter()
    packets = pyfsft.iter_packets(raw, hz=hz)
    first = True
    for events, _, end in packets:
        if seconds is not None and end - start_us > seconds * 1e6:
            break
        render(gray, events)
        frame = cv2.cvtColor(gray, cv2.COLOR_GRAY2BGR)
        now = time.perf_counter()
        io_seconds += now - clock
        for n in names:
            t0 = time.perf_counter()
            if first:
                box = tuple(int(round(v)) for v in corner) if INTEGER_BOXES[n] else corner
                trackers[n] = TRACKERS[n]()
                trackers[n].init(frame, box)
                ok, result = True, corner
            else:
                ok, result = trackers[n].update(frame)
            busy[n] += time.perf_counter() - t0
            # A tracker that reports failure still returns a box; score it as returned (a zero-size
            # box fails under the protocol), as a benchmark scores any tracker's output.
            x, y, bw, bh = (float(v) for v in result)
            failures[n] += not ok
            rows[n].append((end, x + bw / 2, y + bh / 2, bw, bh, (time.perf_counter() - t0) * 1e6))
        first = False
        clock = time.perf_counter()
    speeds = {}
    for n in names:
        d = out / n
        d.mkdir(parents=True, exist_ok=True)
        with open(d / f"{name}.csv", "w") as f:
            f.write("t_us,cx,cy,w,h,latency_us\n")
            for r in rows[n]:
                f.write(",".join(f"{v:.3f}" if i else str(int(v)) for i, v in enumerate(r)) + "\n")
        frames = len(rows[n])
        speed = {"test_fps": frames / max(busy[n], 1e-9), "actual_fps": frames / max(busy[n] + io_seconds, 1e-9),
                 "reported_failures": failures[n]}
        (d / f"{name}.speed.json").write_text(json.dumps(speed))
        speeds[n] = speed
    return speeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("suite", type=Path)
    parser.add_argument("--hz", type=float, default=60.0)
    parser.add_argument("--trackers", default="KCF,CSRT,MOSSE")
    parser.add_argument("--only", default="", help="comma-separated sequence names")
    parser.add_argument("--seconds", type=float, default=None, help="track only the first seconds")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args()
    names = [n for n in args.trackers.split(",") if n]
    manifest = json.loads((args.suite / "manifest.json").read_text())
    sequences = [s for s in manifest["sequences"] if not args.only or s["name"] in args.only.split(",")]
    pred = args.output / "pred"
    for s in sequences:
        truth = np.loadtxt(args.suite / s["truth"], delimiter=",", skiprows=1, max_rows=1)
        speeds = run_sequence(args.suite / s["events"], args.suite / s["keyframes"], int(truth[0]),
                              args.hz, args.seconds, names, pred, s["name"])
        print(s["name"], {n: (round(v["test_fps"]), v["reported_failures"]) for n, v in speeds.items()}, flush=True)
    only = ["--only", ",".join(s["name"] for s in sequences)]
    subprocess.run([str(CLI), "bench", str(args.suite), "--hz", str(args.hz), *only, "-o", str(args.output / "fsft")],
                   check=True, capture_output=True)
    fsft = args.output / "fsft" / "pred" / f"full-{args.hz:g}hz"
    (pred / "FSFT").mkdir(parents=True, exist_ok=True)
    for f in fsft.iterdir():
        (pred / "FSFT" / f.name).write_bytes(f.read_bytes())
    # The truth of the sequences run, cut to --seconds: every tracker is scored on the same frames.
    gt = args.output / "gt"
    gt.mkdir(parents=True, exist_ok=True)
    for s in sequences:
        lines = (args.suite / s["truth"]).read_text().splitlines()
        t0 = int(lines[1].split(",")[0])
        keep = [l for l in lines[1:] if args.seconds is None or int(l.split(",")[0]) - t0 <= args.seconds * 1e6]
        (gt / f"{s['name']}.gt.csv").write_text("\n".join([lines[0], *keep]) + "\n")
    (gt / "manifest.json").write_text(json.dumps({"sequences": sequences}))
    report = subprocess.run(
        [str(CLI), "eval", "--gt", str(gt), "--pred", str(pred), "--hz", str(args.hz), "-o", str(args.output / "report")],
        check=True, capture_output=True, text=True,
    )
    print(report.stdout)


if __name__ == "__main__":
    main()
