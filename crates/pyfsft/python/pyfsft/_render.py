"""``pyfsft.render``: pictures of a track, drawn by the same Rust renderer as ``aeuav-cli
render`` (``aeuav_viz``), so the same inputs give the same bytes."""

from __future__ import annotations

import os
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._pyfsft import read_track, render_video

_Path = Union[str, "os.PathLike[str]"]
#: ``(t_us, boxes, confidence, statuses)``: times (µs), ``(n, 4)`` boxes ``cx, cy, w, h``,
#: confidences and status names.
_TrackColumns = Tuple[npt.NDArray[np.int64], npt.NDArray[np.float64], npt.NDArray[np.float64], list]


def _track(track) -> Optional[_TrackColumns]:
    if track is None:
        return None
    if isinstance(track, (str, os.PathLike)):
        # The CLI's track file, read by the Rust reader `aeuav-cli render --track` uses.
        t, boxes, confidence, statuses = read_track(os.fspath(track))
        return t, boxes, confidence, list(statuses)
    if isinstance(track, tuple) and len(track) == 2:
        # What Tracker.track and pyfsft.track return: ((n, 6) rows, statuses).
        rows, statuses = track
        rows = np.ascontiguousarray(rows, dtype=np.float64).reshape(-1, 6)
        return (
            np.ascontiguousarray(rows[:, 0], dtype=np.int64),
            np.ascontiguousarray(rows[:, 1:5]),
            np.ascontiguousarray(rows[:, 5]),
            [str(s) for s in statuses],
        )
    rows = np.ascontiguousarray(track, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] not in (5, 6):
        raise ValueError("track must be a CSV path, (rows, statuses), or an (n, 5) or (n, 6) array")
    confidence = rows[:, 5] if rows.shape[1] == 6 else np.full(len(rows), np.nan)
    return (
        np.ascontiguousarray(rows[:, 0], dtype=np.int64),
        np.ascontiguousarray(rows[:, 1:5]),
        np.ascontiguousarray(confidence),
        ["tracking"] * len(rows),
    )


def _truth(truth):
    if truth is None or isinstance(truth, (str, os.PathLike)):
        return None if truth is None else os.fspath(truth)
    rows = np.ascontiguousarray(truth, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != 5:
        raise ValueError("truth must be a CSV path or an (n, 5) array of t_us, cx, cy, w, h")
    return np.ascontiguousarray(rows[:, 0], dtype=np.int64), np.ascontiguousarray(rows[:, 1:])


def render(
    events,
    output: _Path,
    *,
    track=None,
    truth=None,
    hz: float = 60.0,
    scale: Optional[float] = None,
    surface_ms: Optional[float] = None,
    start_s: float = 0.0,
    end_s: Optional[float] = None,
    sensor: Optional[Tuple[int, int]] = None,
    format: Optional[str] = None,
    topic: Optional[str] = None,
) -> int:
    """Draws a recording with its track (and truth) into ``output``: a ``.gif``, an ``.mp4``
    (needs ffmpeg), a Foxglove ``.mcap``, or a directory of PNG frames (``000000.png``, …), one
    frame per ``1/hz`` s of events, exactly as ``aeuav-cli render`` draws them. Returns the
    number of frames.

    ``events``: a path (any format ``read`` takes), a structured event array, or columns
    ``(x, y, t, p)`` in time order. ``track``: the CLI's track CSV (path), what ``track``
    returns (``(rows, statuses)``), or an ``(n, 6)`` / ``(n, 5)`` array of ``t_us, cx, cy, w, h[,
    confidence]`` (status ``tracking``). ``truth``: a CSV ``t_us,cx,cy,w,h`` (path) or an
    ``(n, 5)`` array. ``scale`` defaults to 0.5 for GIF and 1 otherwise; ``surface_ms`` draws a
    time surface with that decay; ``start_s``/``end_s`` choose the span (seconds from the first
    packet). ``sensor`` is the geometry of columns (default EVK4 HD) or overrides a file's."""
    source: Union[str, Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
    if isinstance(events, (str, os.PathLike)):
        source = os.fspath(events)
    elif isinstance(events, tuple):
        x, y, t, p = events
        source = (
            np.ascontiguousarray(x, dtype=np.uint16),
            np.ascontiguousarray(y, dtype=np.uint16),
            np.ascontiguousarray(t, dtype=np.int64),
            np.ascontiguousarray(np.asarray(p) > 0, dtype=np.uint8),
        )
    else:
        from . import columns

        source = columns(events)
    return render_video(
        os.fspath(output),
        source,
        track=_track(track),
        truth=_truth(truth),
        hz=hz,
        scale=scale,
        surface_ms=surface_ms,
        start_s=start_s,
        end_s=end_s,
        sensor=sensor,
        format=format,
        topic=topic,
    )


__all__: Sequence[str] = ["render"]
