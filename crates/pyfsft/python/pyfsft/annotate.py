"""Continuous-time annotation (the AE-UAV paper's cubic B-spline ground truth).

``fit(keyframes)`` fits one cubic B-spline to each of ``cx, cy, w, h`` by the regularised
least squares ``sum w_i (a(t_i) - a_i)^2 + lam * integral a''(t)^2 dt`` with **t in seconds**
(``lam = 0.001`` s^3 by default, as AE-UAV). With a breakpoint at every keyframe (the default)
this is the problem ``scipy.interpolate.make_smoothing_spline(t_s, a, lam=lam)`` solves.
``linear(keyframes)`` is EV-UAV's piecewise-constant extension, the baseline.

Both return an ``Annotation``: call it with times in µs (an integer or an integer array) for
``(cx, cy, w, h)`` rows; ``.labels(events)`` gives per-event labels; ``.frames(hz)`` the
frame-level ground truth.
"""

from __future__ import annotations

import os
from typing import Optional, Tuple, Union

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
    "linear",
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
