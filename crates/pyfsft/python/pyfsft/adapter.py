"""``init``/``update`` over event packets, the interface frame-based toolkits drive a tracker
through (got10k's ``Tracker``, pytracking's and pysot's loops): ``init(frame, box)`` on the
first frame, then ``update(frame) -> box`` on each next one.

A *frame* here is the events of one frame interval, in any of the shapes pyfsft hands out:
``(events, start_us, end_us)`` as ``iter_packets`` yields it, a structured event array (any
layout ``columns`` reads), or the four columns ``(x, y, t, p)``. Boxes are the toolkits'
``[x, y, w, h]`` with ``x, y`` the top-left corner, in sensor pixels (FSFT's own boxes are
centred: the adapter converts both ways).

    tracker = pyfsft.adapter.PacketTracker()
    frames = list(pyfsft.iter_packets("seq.raw", hz=30))
    boxes, times = tracker.track(frames, first_box)   # got10k's ExperimentOTB calls this
"""

from __future__ import annotations

import time
from typing import Any, Iterable, Optional, Sequence, Tuple

import numpy as np

from . import EVK4_HD, Tracker, TrackerConfig, columns

__all__ = ["PacketTracker"]


def _packet(frame: Any) -> Tuple[Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], Optional[int], Optional[int]]:
    """The columns of a frame and its window, when it carries one."""
    if isinstance(frame, tuple) and len(frame) == 3 and isinstance(frame[0], np.ndarray):
        events, start, end = frame
        return columns(events), int(start), int(end)
    if isinstance(frame, tuple) and len(frame) == 4:
        x, y, t, p = frame
        return (
            (
                np.ascontiguousarray(x, dtype=np.uint16),
                np.ascontiguousarray(y, dtype=np.uint16),
                np.ascontiguousarray(t, dtype=np.int64),
                np.ascontiguousarray(np.asarray(p) > 0, dtype=np.uint8),
            ),
            None,
            None,
        )
    if isinstance(frame, np.ndarray) and frame.dtype.names:
        return columns(frame), None, None
    raise TypeError(
        "a frame is (events, start_us, end_us), a structured event array or (x, y, t, p); "
        f"got {type(frame).__name__}"
    )


class PacketTracker:
    """FSFT behind ``init``/``update``. ``name`` and ``is_deterministic`` are the attributes
    got10k's experiments read; ``track`` is got10k's ``Tracker.track`` over frames instead of
    image files."""

    def __init__(
        self,
        config: Optional[TrackerConfig] = None,
        *,
        sensor: Tuple[int, int] = EVK4_HD,
        name: str = "FSFT",
    ) -> None:
        self.name = name
        self.is_deterministic = True
        self._config = config
        self._sensor = sensor
        self._tracker: Optional[Tracker] = None
        self.status = "initializing"
        self.confidence = 0.0

    def init(self, frame: Any, box: Sequence[float]) -> None:
        """Starts on ``frame`` with the corner box ``[x, y, w, h]``; the frame's events make
        the first template."""
        x, y, w, h = (float(v) for v in box)
        self._tracker = Tracker(
            self._config, sensor=self._sensor, init_box=(x + w / 2, y + h / 2, w, h)
        )
        self._process(frame)

    def update(self, frame: Any) -> np.ndarray:
        """The corner box ``[x, y, w, h]`` after ``frame``; ``status`` and ``confidence`` say
        how much to believe it."""
        if self._tracker is None:
            raise RuntimeError("update before init: call init(frame, box) on the first frame")
        cx, cy, w, h = self._process(frame)
        return np.array([cx - w / 2, cy - h / 2, w, h], dtype=np.float64)

    def track(self, frames: Iterable[Any], box: Sequence[float]) -> Tuple[np.ndarray, np.ndarray]:
        """got10k's loop: ``init`` on the first frame with ``box``, ``update`` on the others.
        Returns the ``(n, 4)`` corner boxes (the first is ``box``) and each frame's seconds."""
        boxes, times = [], []
        for f, frame in enumerate(frames):
            start = time.perf_counter()
            if f == 0:
                self.init(frame, box)
                boxes.append(np.asarray(box, dtype=np.float64))
            else:
                boxes.append(self.update(frame))
            times.append(time.perf_counter() - start)
        return np.array(boxes).reshape(-1, 4), np.array(times)

    def _process(self, frame: Any) -> Tuple[float, float, float, float]:
        assert self._tracker is not None
        (x, y, t, p), start, end = _packet(frame)
        estimate = self._tracker.process(x, y, t, p, start_us=start, end_us=end)
        self.status = estimate.status
        self.confidence = estimate.confidence
        return estimate.box
