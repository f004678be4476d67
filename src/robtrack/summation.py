"""Sums taken in order, left to right, as compiled code takes them.

numpy's ``sum`` and ``einsum`` add pairwise or in SIMD lanes, which a C loop does not; the run
summaries sum with these instead, so the batch evaluation's compiled summaries
(``robtrack/compiled/csrc/summary.c``) equal :func:`robtrack.metrics.summarize`'s bit for bit.
"""

from __future__ import annotations

import numpy as np


def sequential_sum(rows: np.ndarray) -> np.ndarray:
    """Each row's sum taken in order, left to right (``np.add.accumulate``'s last column), not
    pairwise as ``np.sum`` does: the order compiled code sums in, so the batch evaluation's
    summaries (:mod:`robtrack.evaluation`) equal these bit for bit."""
    if rows.shape[-1] == 0:
        return np.zeros(rows.shape[:-1])
    return np.add.accumulate(rows, axis=-1)[..., -1]


def least_squares_slope(x: np.ndarray, y: np.ndarray) -> float:
    """The slope of the least-squares line through (x, y), in closed form from sums taken in
    order (:func:`sequential_sum`; NaN for fewer than two points or one x)."""
    if x.size < 2:
        return float("nan")
    dx = x - sequential_sum(x) / x.size
    dy = y - sequential_sum(y) / y.size
    sxx = float(sequential_sum(dx * dx))
    return float(sequential_sum(dx * dy)) / sxx if sxx > 0.0 else float("nan")
