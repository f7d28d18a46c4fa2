"""The benchmark evaluator: SR-AUC, PR@20, NPR@0.2 and the NP AUC as the reference toolkits
compute them (``compat``: ``"aeuav"`` (default: pytracking's truth rules, NaN and zero-size
predictions fail), ``"got10k"``, ``"pytracking"``, ``"pysot"``).

``scores(pred, gt, hz=120)`` scores one sequence. Boxes are ``(n, 4)`` arrays, ``cx, cy, w, h``
(``box_format="xywh"`` for top-left corner boxes). Without times, row ``k`` is frame ``k`` at
``floor(k * 1e6 / hz)`` µs; with ``pred_t_us`` the predictions meet the truth by timestamp and are
scored against the truth at their own time. ``gt`` may be an ``Annotation``
(``pyfsft.annotate.fit``): the continuous B-spline ground truth. ``write_report`` writes the
reports and plots of several trackers, as ``aeuav-cli eval`` does.
"""

from __future__ import annotations

import os
from typing import Dict, List, Mapping, Optional, Union

import numpy as np
import numpy.typing as npt

from ._pyfsft import Annotation, Scores, eval_scores, eval_write_report

__all__ = ["COMPATS", "Scores", "scores", "overall", "write_report"]

#: The toolkit conventions ``compat`` accepts.
COMPATS = ("aeuav", "got10k", "pytracking", "pysot")


def _boxes(values: npt.ArrayLike) -> npt.NDArray[np.float64]:
    return np.ascontiguousarray(values, dtype=np.float64).reshape(-1, 4)


def _times(values: Optional[npt.ArrayLike]) -> Optional[npt.NDArray[np.int64]]:
    return None if values is None else np.ascontiguousarray(values, dtype=np.int64)


def scores(
    pred: npt.ArrayLike,
    gt: Union[npt.ArrayLike, Annotation],
    *,
    hz: Optional[float] = None,
    pred_t_us: Optional[npt.ArrayLike] = None,
    gt_t_us: Optional[npt.ArrayLike] = None,
    compat: str = "aeuav",
    box_format: str = "cxcywh",
    latency_aware: bool = False,
    latency_us: Optional[npt.ArrayLike] = None,
    default_latency_us: float = 0.0,
    tolerance_us: Optional[int] = None,
) -> Scores:
    """Scores one sequence (see the module docs). ``latency_aware`` scores, at each frame, the
    last box out by then (each prediction out at ``t + latency_us``)."""
    truth = gt if isinstance(gt, Annotation) else _boxes(gt)
    latency = None if latency_us is None else np.ascontiguousarray(latency_us, dtype=np.float64)
    return eval_scores(
        _boxes(pred), truth, hz=hz, pred_t_us=_times(pred_t_us), gt_t_us=_times(gt_t_us),
        compat=compat, box_format=box_format, latency_aware=latency_aware,
        latency_us=latency, default_latency_us=default_latency_us, tolerance_us=tolerance_us,
    )


def overall(sequence_scores: List[Scores]) -> Dict[str, float]:
    """Every sequence weighing the same: the mean curves and the scores read off them, in %."""
    if not sequence_scores:
        raise ValueError("no sequences to average")
    success = np.mean([s.success_curve for s in sequence_scores], axis=0)
    precision = np.mean([s.precision_curve for s in sequence_scores], axis=0)
    norm = np.mean([s.norm_precision_curve for s in sequence_scores], axis=0)
    return {
        "success_auc": float(success.mean() * 100),
        "precision_20": float(precision[20] * 100),
        "norm_precision_02": float(norm[20] * 100),
        "norm_precision_auc": float(norm.mean() * 100),
        "success_rate_50": float(success[10] * 100),
    }


def write_report(
    results: Mapping[str, Mapping[str, Scores]],
    out_dir: Union[str, "os.PathLike[str]"],
    *,
    hz: float,
    compat: str = "aeuav",
    attributes: Optional[Mapping[str, List[str]]] = None,
    test_fps: Optional[Mapping[str, float]] = None,
) -> None:
    """Writes ``report.json``, got10k's ``performance.json``, ``summary.csv``,
    ``sequences.csv``, ``report.md`` and the success, precision, normalized precision and
    IoU-over-time plots (PNG and SVG) of ``{tracker: {sequence: Scores}}`` into ``out_dir``;
    ``hz`` is the frame rate the scores were taken at."""
    eval_write_report(
        {k: dict(v) for k, v in results.items()}, os.fspath(out_dir), compat=compat, hz=hz,
        attributes=None if attributes is None else dict(attributes),
        test_fps=None if test_fps is None else dict(test_fps),
    )
