"""pyfsft: the FSFT event-camera UAV tracker, the AE-UAV readers and annotator, from a Rust
core (``pyfsft.annotate``: the continuous-time B-spline ground truth; ``pyfsft.eval``: the
benchmark evaluator).

Events travel as numpy arrays. ``read`` and ``iter_packets`` give structured arrays in
Prophesee's ``EventCD`` layout (``EVENTS_DTYPE``: x ``<u2``, y ``<u2``, p ``<i2``, t ``<i8``,
16 bytes); ``Tracker.process`` takes four contiguous columns and borrows them without copying.
``columns`` turns any structured layout in use (tonic, faery, dv-processing, Metavision) into
those columns. What ``read`` returns is an ``Events`` array: the same structured array, with the
file's ``geometry`` and ``triggers`` beside it; ``info`` reports a file as ``aeuav-cli info --json``
does, without keeping its events. ``render`` draws a recording with its track into a GIF, PNG frames, an MP4 or a
Foxglove MCAP, byte for byte as ``aeuav-cli render``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import json
from typing import Any, Dict, Iterator, List, Optional, Tuple

import numpy as np

from ._pyfsft import (
    EVK4_HD,
    AnnotationError,
    STATUSES,
    ConfigError,
    DtypeError,
    Estimate,
    FormatError,
    MissingFileError,
    PacketReader,
    PyfsftError,
    ReadError,
    Tracker,
    TrackerConfig,
    __version__,
    canny,
    read_columns,
    read_events as _read_events,
    info_json as _info_json,
    write_columns as _write_columns,
    read_hdf5 as _read_hdf5,
    write_hdf5 as _write_hdf5,
    scharr,
    skeletonize,
)

__all__ = [
    "EVENTS_DTYPE",
    "adapter",
    "AnnotationError",
    "EVK4_HD",
    "STATUSES",
    "TRIGGERS_DTYPE",
    "ConfigError",
    "DtypeError",
    "Estimate",
    "Events",
    "FormatError",
    "Info",
    "MissingFileError",
    "PyfsftError",
    "ReadError",
    "Tracker",
    "TrackerConfig",
    "__version__",
    "canny",
    "columns",
    "info",
    "iter_packets",
    "read",
    "read_hdf5",
    "render",
    "scharr",
    "skeletonize",
    "track",
    "write",
    "write_hdf5",
]

#: Prophesee's ``EventCD`` record: 16 bytes, little-endian.
EVENTS_DTYPE = np.dtype(
    {
        "names": ["x", "y", "p", "t"],
        "formats": ["<u2", "<u2", "<i2", "<i8"],
        "offsets": [0, 2, 4, 8],
        "itemsize": 16,
    }
)

#: An external trigger: time (µs), channel, edge (1 rising, 0 falling).
TRIGGERS_DTYPE = np.dtype([("t", "<i8"), ("channel", "u1"), ("value", "u1")])


class Events(np.ndarray):
    """What ``read`` returns: an ``EVENTS_DTYPE`` array (an ``np.ndarray`` subclass, so every
    use of the plain array works as before) with what the file says beside its events:

    - ``geometry``: the sensor ``(width, height)``, or ``None`` when the file does not state it;
    - ``triggers``: the file's external trigger events, a ``TRIGGERS_DTYPE`` array (empty when
      there are none), in file order.

    Views and slices keep both (they describe the recording, not the slice); ``np.asarray``
    gives the plain array. ``Events(array, geometry=..., triggers=...)`` wraps an array."""

    geometry: Optional[Tuple[int, int]]
    triggers: np.ndarray

    def __new__(
        cls,
        events: np.ndarray,
        geometry: Optional[Tuple[int, int]] = None,
        triggers: Optional[np.ndarray] = None,
    ) -> "Events":
        obj = np.asarray(events).view(cls)
        obj.geometry = None if geometry is None else (int(geometry[0]), int(geometry[1]))
        obj.triggers = np.empty(0, dtype=TRIGGERS_DTYPE) if triggers is None else triggers
        return obj

    def __array_finalize__(self, obj: Optional[np.ndarray]) -> None:
        self.geometry = getattr(obj, "geometry", None)
        triggers = getattr(obj, "triggers", None)
        self.triggers = np.empty(0, dtype=TRIGGERS_DTYPE) if triggers is None else triggers


@dataclass(frozen=True)
class Info:
    """What ``info`` reports of an event file: the fields of ``aeuav-cli info --json`` (its
    event report; the IMU and HDF5 listings are the CLI's alone), ``geometry`` as a ``(width,
    height)`` tuple instead of ``"WxH"``. ``to_dict()`` gives the CLI's JSON object back."""

    #: The file, as given.
    path: Optional[str]
    #: The format read (``evt3``, ``evt2``, ``dat``, ``mcap``, ``aedat4``, ``csv``, ``npy``, …).
    format: str
    #: The sensor ``(width, height)``, or ``None`` when the file does not state it.
    geometry: Optional[Tuple[int, int]]
    #: Events read.
    events: int
    #: ON events.
    on_events: int
    #: OFF events.
    off_events: int
    #: External trigger events.
    triggers: int
    #: Time of the first event, µs (``None`` without events).
    first_micros: Optional[int]
    #: Time of the last event, µs.
    last_micros: Optional[int]
    #: Latest minus earliest event time, µs.
    duration_micros: int
    #: Events per second over the duration.
    mean_rate_events_per_sec: float
    #: Events per second in the busiest window.
    peak_rate_events_per_sec: float
    #: The window the peak rate is measured over, µs.
    peak_rate_window_micros: int
    #: Events earlier than the one before them.
    backward_time_steps: int
    #: Largest x seen (``None`` without events).
    x_max: Optional[int]
    #: Largest y seen.
    y_max: Optional[int]
    #: The topic the events came from (MCAP, ROS bags).
    event_topic: Optional[str]
    #: Every topic of the file: ``topic``, ``schema``, ``messages``, ``events`` (MCAP, ROS bags).
    topics: List[Dict[str, Any]]
    #: The header's ``key value`` lines, in file order.
    header: List[Tuple[str, str]]

    def to_dict(self) -> Dict[str, Any]:
        """The report as ``aeuav-cli info --json`` prints it (``geometry`` as ``"WxH"``)."""
        out = asdict(self)
        if self.geometry is not None:
            out["geometry"] = f"{self.geometry[0]}x{self.geometry[1]}"
        out["header"] = [list(kv) for kv in self.header]
        return out


def info(
    path,
    *,
    format: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
    topic: Optional[str] = None,
) -> Info:
    """What ``aeuav-cli info --json PATH`` reports of ``path``'s events, as an ``Info``: format,
    geometry, event and trigger counts, time span and rates, topics, header. One pass in
    constant memory (the events are not kept), the GIL released. Raises as ``read`` does."""
    report = json.loads(_info_json(str(path), format=format, geometry=geometry, topic=topic))
    stated = report.pop("geometry")
    width_height: Optional[Tuple[int, int]] = None
    if stated is not None:
        width, height = stated.split("x")
        width_height = (int(width), int(height))
    report["header"] = [(k, v) for k, v in report["header"]]
    return Info(geometry=width_height, **report)  # a key the CLI adds fails here, in the tests


# Field names each column goes by in the layouts in use.
_ALIASES = {
    "x": ("x",),
    "y": ("y",),
    "t": ("t", "timestamp", "ts"),
    "p": ("p", "on", "polarity", "pol"),
}


def _structured(x: np.ndarray, y: np.ndarray, t: np.ndarray, p: np.ndarray) -> np.ndarray:
    events = np.empty(len(x), dtype=EVENTS_DTYPE)
    events["x"], events["y"], events["t"], events["p"] = x, y, t, p
    return events


def read(
    path,
    *,
    format: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
    topic: Optional[str] = None,
    hdf5_layout: Optional[str] = None,
) -> Events:
    """Every event of ``path`` (EVT 3.0, EVT 2.0, DAT, MCAP, a ROS 2 bag folder, AEDAT 4, CSV,
    NPY, HDF5) as an ``Events`` array: ``EVENTS_DTYPE`` records with the file's ``geometry``
    (``(width, height)`` or ``None``) and ``triggers`` (``TRIGGERS_DTYPE``) as attributes.
    ``hdf5_layout`` names where an HDF5 file's events are when its layout is not guessed (see
    ``read_hdf5``). Raises ``FormatError`` for unknown, truncated or corrupt files,
    ``MissingFileError`` (a ``FileNotFoundError``) for a missing one."""
    if hdf5_layout is not None:
        (x, y, t, p), sensor, _ = _read_hdf5(str(path), layout=hdf5_layout, geometry=geometry)
        return Events(_structured(x, y, t, p), geometry=sensor)
    (x, y, t, p), sensor, (trigger_t, channel, value) = _read_events(
        str(path), format=format, geometry=geometry, topic=topic
    )
    triggers = np.empty(len(trigger_t), dtype=TRIGGERS_DTYPE)
    triggers["t"], triggers["channel"], triggers["value"] = trigger_t, channel, value
    return Events(_structured(x, y, t, p), geometry=sensor, triggers=triggers)


def read_hdf5(
    path,
    *,
    layout: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
) -> Tuple[np.ndarray, Optional[np.ndarray]]:
    """The events of an HDF5 file as an ``EVENTS_DTYPE`` array, and its per-event labels
    (``uint8``, 1 on the target, as ``aeuav-cli annotate`` writes them) or ``None`` when it
    carries none. ``layout``: ``prophesee``, ``dsec``, ``events=/PATH[,labels=/PATH]`` (a
    compound dataset) or ``x=/P,y=/P,t=/P,p=/P[,labels=/P][,t_offset=/P][,unit=us|ns|ms|s]``;
    ``None`` guesses it (``aeuav-cli info x.h5`` lists what a file holds)."""
    (x, y, t, p), _, labels = _read_hdf5(str(path), layout=layout, geometry=geometry)
    return _structured(x, y, t, p), labels


def write_hdf5(
    path,
    events: np.ndarray,
    *,
    sensor: Tuple[int, int] = EVK4_HD,
    compression: str = "ecf",
    labels: Optional[np.ndarray] = None,
    attributes: Optional[dict] = None,
) -> int:
    """Writes ``events`` (a structured array in any layout ``columns`` reads, time-ordered) to
    ``path`` in Prophesee's HDF5 layout, as Metavision writes it: ``/CD/events`` with the ECF
    codec (``compression="ecf"``; other HDF5 tools need Prophesee's ECF plugin), ``"gzip"`` or
    ``"none"``, ``/CD/indexes``, and ``labels`` (one ``uint8`` per event) in ``/CD/labels``.
    ``attributes`` (str to str) go on the root group. Returns the number of events written."""
    x, y, t, p = columns(events)
    label_column = None if labels is None else np.ascontiguousarray(labels, dtype=np.uint8)
    items = None if attributes is None else [(str(k), str(v)) for k, v in attributes.items()]
    return _write_hdf5(
        str(path), x, y, t, p, sensor=sensor, compression=compression,
        labels=label_column, attributes=items,
    )


def write(
    path,
    events: np.ndarray,
    *,
    sensor: Optional[Tuple[int, int]] = None,
    format: Optional[str] = None,
) -> int:
    """Writes ``events`` (a structured array in any layout ``columns`` reads, time-ordered) to
    ``path`` as ``aeuav-cli convert`` writes it: the format from ``format`` or the extension
    (``.raw`` EVT 3.0, ``.mcap``, ``.csv``, ``.npy``, ``.h5``), the file appearing only when
    complete. ``sensor`` defaults to the ``geometry`` of ``Events`` that carry one, else
    ``EVK4_HD``. Returns the number of events written; raises ``FormatError`` for an unknown
    format, ``ValueError`` for events out of time order and ``DtypeError`` (a ``TypeError``)
    for an array that is not events."""
    x, y, t, p = columns(events)
    if sensor is None:
        sensor = getattr(events, "geometry", None) or EVK4_HD
    return _write_columns(str(path), x, y, t, p, sensor=sensor, format=format)


def iter_packets(
    path,
    *,
    hz: Optional[float] = None,
    n_events: Optional[int] = None,
    format: Optional[str] = None,
    geometry: Optional[Tuple[int, int]] = None,
    topic: Optional[str] = None,
) -> Iterator[Tuple[np.ndarray, int, int]]:
    """Packets of ``path`` at ``hz`` (default 120) or of ``n_events`` events, read as needed
    (constant memory): yields ``(events, start_us, end_us)`` with ``EVENTS_DTYPE`` events."""
    reader = PacketReader(
        str(path), hz=hz, n_events=n_events, format=format, geometry=geometry, topic=topic
    )
    for (x, y, t, p), start, end in reader:
        yield _structured(x, y, t, p), start, end


def columns(events: np.ndarray) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Contiguous ``x, y`` (``uint16``), ``t`` (``int64`` µs) and ``p`` (``uint8``, 1 for ON)
    of a structured event array in any layout in use (field names ``t``/``timestamp``,
    ``p``/``on``/``polarity``; polarity 0/1, -1/+1 or bool). Copies: the fields of a
    structured array are interleaved. Raises ``DtypeError`` (a ``TypeError``) for anything else:
    not a structured array, a field missing, or a field that does not hold integers (``p`` may
    be bool); floats are refused rather than truncated."""
    dtype = getattr(events, "dtype", None)
    names = (dtype.names if dtype is not None else None) or ()
    if not names:
        what = f"an array of {dtype}" if dtype is not None else f"a {type(events).__name__}"
        raise DtypeError(
            f"events must be a structured array with fields x, y, t, p (EVENTS_DTYPE or "
            f"another layout in use), not {what}"
        )

    def field(key: str) -> np.ndarray:
        for name in _ALIASES[key]:
            if name in names:
                values = events[name]
                kinds = "iub" if key == "p" else "iu"
                if values.dtype.kind not in kinds:
                    raise DtypeError(
                        f"events field {name!r} must hold integers"
                        f"{' or bools' if key == 'p' else ''}, not {values.dtype}"
                    )
                return values
        raise DtypeError(
            f"events have no {key!r} field (fields: {', '.join(names)}; "
            f"{key!r} goes by {', '.join(_ALIASES[key])})"
        )

    x = np.ascontiguousarray(field("x"), dtype=np.uint16)
    y = np.ascontiguousarray(field("y"), dtype=np.uint16)
    t = np.ascontiguousarray(field("t"), dtype=np.int64)
    p = np.ascontiguousarray(field("p") > 0, dtype=np.uint8)
    return x, y, t, p


def track(
    events: np.ndarray,
    init_box: Tuple[float, float, float, float],
    *,
    hz: float = 120.0,
    config: Optional[TrackerConfig] = None,
    sensor: Tuple[int, int] = EVK4_HD,
):
    """Tracks a structured event array from ``init_box`` in packets at ``hz``: returns an
    ``(n, 6)`` array of ``t_us, cx, cy, w, h, confidence`` and the statuses."""
    tracker = Tracker(config, sensor=sensor, init_box=init_box)
    return tracker.track(events, hz=hz)


from ._render import render  # noqa: E402  (it needs `columns`)
from . import adapter  # noqa: E402  (it needs `Tracker` and `columns`)
from . import annotate, eval  # noqa: E402,A004  (the submodules need the names above)
