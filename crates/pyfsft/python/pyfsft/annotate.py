"""Continuous-time annotation (the AE-UAV paper's cubic B-spline ground truth).

``fit(keyframes)`` fits one cubic B-spline to each of ``cx, cy, w, h`` by the regularised
least squares ``sum w_i (a(t_i) - a_i)^2 + lam * integral a''(t)^2 dt`` with **t in seconds**
(``lam = 0.001`` s^3 by default, as AE-UAV). With a breakpoint at every keyframe (the default)
this is the problem ``scipy.interpolate.make_smoothing_spline(t_s, a, lam=lam)`` solves.
``linear(keyframes)`` is EV-UAV's piecewise-constant extension, the baseline.
``load_pickle(path, trust_pickle=True)`` opens an AE-UAV ``<record>_interpolation_functions.pkl``
(never by default: unpickling runs whatever code the file names) and ``.compare(annotation)``
measures it against our fit.

Both return an ``Annotation``: call it with times in µs (an integer or an integer array) for
``(cx, cy, w, h)`` rows; ``.labels(events)`` gives per-event labels; ``.frames(hz)`` the
frame-level ground truth.
"""

from __future__ import annotations

import os
import pickle
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from ._pyfsft import (
    Annotation,
    AnnotationError,
    annotate_fit,
    annotate_linear,
)
from ._pyfsft import read_keyframes as _read_keyframes

__all__ = [
    "DEFAULT_LAMBDA",
    "Annotation",
    "AnnotationError",
    "fit",
    "PickledSpline",
    "UntrustedPickleError",
    "linear",
    "load_pickle",
    "read_keyframes",
]

#: AE-UAV's curvature penalty, s^3 (time in seconds).
DEFAULT_LAMBDA = 0.001

Keyframes = Union[str, "os.PathLike[str]", npt.ArrayLike]


def read_keyframes(
    path: Union[str, "os.PathLike[str]"],
    *,
    layout: Optional[str] = None,
    corner: bool = False,
    columns: str = "frame,x,y,w,h",
    fps: float = 15.0,
    origin_us: int = 0,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Keyframes of a file as an ``(n, 5)`` array ``t_us, cx, cy, w, h`` and their weights.

    ``layout`` is ``"csv"`` (header ``t_us,cx,cy,w,h`` or ``t_us,x,y,w,h``, optional
    ``weight``; ``corner`` for headerless corner boxes) or ``"aeuav"`` (a ``<record>.txt`` of
    frame indices at ``fps``, columns as ``columns`` says: the order is not published, the
    default is an assumption); by default ``.txt`` files are ``"aeuav"``. Raises
    ``FormatError`` naming the line of a bad row."""
    text = os.fspath(path)
    if layout is None:
        layout = "aeuav" if text.lower().endswith(".txt") else "csv"
    return _read_keyframes(
        text, layout=layout, corner=corner, columns=columns, fps=fps, origin_us=origin_us
    )


def _rows(keyframes: Keyframes) -> Tuple[npt.NDArray[np.float64], Optional[npt.NDArray[np.float64]]]:
    if isinstance(keyframes, (str, os.PathLike)):
        rows, weights = read_keyframes(keyframes)
        return rows, weights
    return np.ascontiguousarray(keyframes, dtype=np.float64), None


def fit(
    keyframes: Keyframes,
    *,
    weights: Optional[npt.ArrayLike] = None,
    lam: float = DEFAULT_LAMBDA,
    knots: str = "keyframes",
    knot_spacing_s: Optional[float] = None,
    clamp: bool = False,
) -> Annotation:
    """The cubic B-spline trajectory of ``keyframes`` (an ``(n, 5)`` array ``t_us, cx, cy, w,
    h`` or a keyframe file). ``knots``: ``"keyframes"`` (a breakpoint at each), ``"not-a-knot"``
    (with ``lam=0`` the interpolating spline) or ``"spacing"`` with ``knot_spacing_s``.
    ``clamp`` holds the end boxes outside the keyframe span instead of raising."""
    rows, file_weights = _rows(keyframes)
    w = file_weights if weights is None else np.ascontiguousarray(weights, dtype=np.float64)
    return annotate_fit(
        rows, weights=w, lam=lam, knots=knots, knot_spacing_s=knot_spacing_s, clamp=clamp
    )


def linear(keyframes: Keyframes, *, clamp: bool = False) -> Annotation:
    """EV-UAV's "linear temporal extension": the box of keyframe ``i`` on ``[t_i, t_i+1)``."""
    rows, _ = _rows(keyframes)
    return annotate_linear(rows, clamp=clamp)


#: The names each coordinate may go by in a pickled mapping of per-coordinate splines.
_PICKLE_KEYS = {
    "cx": ("cx", "center_x", "centre_x", "xc"),
    "cy": ("cy", "center_y", "centre_y", "yc"),
    "w": ("w", "width"),
    "h": ("h", "height"),
}


class UntrustedPickleError(PermissionError):
    """``load_pickle`` without ``trust_pickle=True``: the file was not opened, since
    unpickling runs whatever code the file names."""


class PickledSpline:
    """A trajectory loaded from a pickle: ``B(t) = (cx, cy, w, h)`` at times in µs of the event
    clock, mapped to the pickle's own time by ``(t_us - time_origin_us) / time_scale_us``.

    Made by ``load_pickle``; ``functions`` are four callables (one per coordinate) or one
    callable giving the four at once."""

    def __init__(
        self,
        functions: Union[Callable[[Any], Any], Sequence[Callable[[Any], Any]]],
        *,
        time_scale_us: float,
        time_origin_us: int,
    ) -> None:
        self.functions = functions
        self.time_scale_us = float(time_scale_us)
        self.time_origin_us = int(time_origin_us)

    def __call__(self, t_us: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """``(n, 4)`` rows ``cx, cy, w, h`` at ``t_us``."""
        t = (np.asarray(t_us, dtype=np.float64).reshape(-1) - self.time_origin_us) / self.time_scale_us
        if callable(self.functions):
            rows = np.asarray(self.functions(t), dtype=np.float64)
            if rows.shape == (4, len(t)) and len(t) != 4:
                rows = rows.T
        else:
            rows = np.column_stack([np.asarray(f(t), dtype=np.float64) for f in self.functions])
        if rows.shape != (len(t), 4):
            raise ValueError(
                f"the pickled spline gave shape {rows.shape} for {len(t)} times, not ({len(t)}, 4)"
            )
        return rows

    def compare(self, annotation: Annotation, *, hz: float = 120.0) -> Dict[str, Any]:
        """This spline against ``annotation`` (our fit of the same keyframes) on frames at
        ``hz`` over the annotation's span: the largest and mean absolute difference of each of
        ``cx, cy, w, h`` (px) and the mean IoU of the boxes."""
        t, ours = annotation.frames(hz)
        theirs = self(t)
        diff = np.abs(theirs - ours)
        return {
            "frames": int(len(t)),
            "max_abs_px": diff.max(axis=0).tolist(),
            "mean_abs_px": diff.mean(axis=0).tolist(),
            "mean_iou": float(_iou(theirs, ours).mean()),
        }


def _iou(a: npt.NDArray[np.float64], b: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """IoU of centre boxes, row by row."""
    lo = np.maximum(a[:, :2] - a[:, 2:] / 2, b[:, :2] - b[:, 2:] / 2)
    hi = np.minimum(a[:, :2] + a[:, 2:] / 2, b[:, :2] + b[:, 2:] / 2)
    inter = np.clip(hi - lo, 0, None).prod(axis=1)
    union = a[:, 2] * a[:, 3] + b[:, 2] * b[:, 3] - inter
    return np.where(union > 0, inter / np.where(union > 0, union, 1), 0.0)


def _functions(obj: Any, path: str) -> Union[Callable[[Any], Any], List[Callable[[Any], Any]]]:
    """The callables of an unpickled object: a mapping naming cx, cy, w, h, a sequence of four,
    or one callable."""
    if isinstance(obj, Mapping):
        lowered = {str(k).lower(): v for k, v in obj.items()}
        found = []
        for coordinate, names in _PICKLE_KEYS.items():
            match = next((lowered[n] for n in names if n in lowered), None)
            if match is None or not callable(match):
                raise ValueError(
                    f"{path}: no callable {coordinate} among the keys {sorted(lowered)}"
                )
            found.append(match)
        return found
    if isinstance(obj, (list, tuple)):
        if len(obj) == 4 and all(callable(f) for f in obj):
            return list(obj)
        raise ValueError(f"{path}: a sequence of {len(obj)} items, not four callables (cx, cy, w, h)")
    if callable(obj):
        return obj
    name = type(obj).__name__
    article = "an" if name[:1].lower() in "aeiou" else "a"
    raise ValueError(f"{path}: {article} {name}, not splines of cx, cy, w, h")


def load_pickle(
    path: Union[str, "os.PathLike[str]"],
    *,
    trust_pickle: bool = False,
    time_scale_us: float = 1e6,
    time_origin_us: int = 0,
) -> PickledSpline:
    """Loads an AE-UAV ``<record>_interpolation_functions.pkl`` (the dataset's fitted
    splines) **only when** ``trust_pickle=True``: unpickling runs whatever code the file names,
    so load only files you trust; without it this raises ``UntrustedPickleError`` (a
    ``PermissionError``) before opening the file. Our truth never needs the pickle (``fit`` re-fits the ``.txt`` keyframes); this is
    for comparing the two (``PickledSpline.compare``).

    The pickle's content is not published; accepted are a mapping of one callable per
    coordinate (keys ``cx``, ``cy``, ``w``, ``h``), a sequence of four, or one callable giving
    the four (SciPy ``BSpline`` objects are such callables). Its time is assumed to be seconds
    from the event clock's 0 (``time_scale_us=1e6``, ``time_origin_us=0``): give the scale
    (µs per unit of the pickle's time, e.g. ``1e6 / 15`` for frame indices) and origin when
    it is not."""
    text = os.fspath(path)
    # Only the literal True: a truthy string such as "no" must not open the file.
    if trust_pickle is not True:
        raise UntrustedPickleError(
            f"{text}: not unpickled; unpickling runs code the file names. Pass "
            "trust_pickle=True for a file you trust, or use annotate.fit on the .txt keyframes."
        )
    if not (np.isfinite(time_scale_us) and time_scale_us > 0):
        raise ValueError(f"time_scale_us must be positive, not {time_scale_us}")
    with open(text, "rb") as f:
        obj = pickle.load(f)  # noqa: S301  (explicitly trusted by the caller)
    return PickledSpline(
        _functions(obj, text), time_scale_us=time_scale_us, time_origin_us=time_origin_us
    )
