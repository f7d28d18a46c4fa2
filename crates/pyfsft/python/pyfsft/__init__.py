"""pyfsft: the FSFT event-camera UAV tracker, the AE-UAV readers and annotator, from a Rust
core (``pyfsft.annotate``: the continuous-time B-spline ground truth; ``pyfsft.eval``: the
benchmark evaluator).

Events travel as numpy arrays. ``read`` and ``iter_packets`` give structured arrays in
Prophesee's ``EventCD`` layout (``EVENTS_DTYPE``: x ``<u2``, y ``<u2``, p ``<i2``, t ``<i8``,
16 bytes); ``Tracker.process`` takes four contiguous columns and borrows them without copying.
``columns`` turns any structured layout in use (tonic, faery, dv-processing, Metavision) into
those columns. ``render`` draws a recording with its track into a GIF, PNG frames, an MP4 or a
Foxglove MCAP, byte for byte as ``aeuav-cli render``.
"""

from __future__ import annotations

from typing import Iterator, Optional, Tuple

import numpy as np

from ._pyfsft import (
    EVK4_HD,
    AnnotationError,
    STATUSES,
    ConfigError,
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
    "ConfigError",
    "Estimate",
    "FormatError",
    "MissingFileError",
    "PyfsftError",
    "ReadError",
    "Tracker",
    "TrackerConfig",
    "__version__",
    "canny",
    "columns",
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
) -> np.ndarray:
    """Every event of ``path`` (EVT 3.0, EVT 2.0, DAT, MCAP, a ROS 2 bag folder, AEDAT 4, CSV,
    NPY, HDF5) as an ``EVENTS_DTYPE`` array. ``hdf5_layout`` names where an HDF5 file's events
    are when its layout is not guessed (see ``read_hdf5``). Raises ``FormatError`` for unknown,
    truncated or corrupt files."""
    if hdf5_layout is not None:
        return read_hdf5(path, layout=hdf5_layout, geometry=geometry)[0]
    (x, y, t, p), _ = read_columns(str(path), format=format, geometry=geometry, topic=topic)
    return _structured(x, y, t, p)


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
    sensor: Tuple[int, int] = EVK4_HD,
    format: Optional[str] = None,
) -> int:
    """Writes ``events`` (a structured array in any layout ``columns`` reads, time-ordered) to
    ``path`` as ``aeuav-cli convert`` writes it: the format from ``format`` or the extension
    (``.raw`` EVT 3.0, ``.mcap``, ``.csv``, ``.npy``, ``.h5``), the file appearing only when
    complete. Returns the number of events written; raises ``FormatError`` for an unknown
    format and ``ValueError`` for events out of time order."""
    x, y, t, p = columns(events)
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
    structured array are interleaved."""
    names = events.dtype.names or ()

    def field(key: str) -> np.ndarray:
        for name in _ALIASES[key]:
            if name in names:
                return events[name]
        raise ValueError(f"events have no {key!r} field (fields: {', '.join(names) or 'none'})")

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
