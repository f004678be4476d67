"""The non-realizable reference ``observer.type: none``: ŝ is the true ė.

Its states copy the true error and its rate (ê1 = e, ê2 = ė), so the recorded observer states
read like an ideal observer's.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import jit


def build_params(observer: Any, n: int) -> np.ndarray:
    """No constants."""
    return np.zeros(0)


def initial_state(observer: Any, n: int, e0: np.ndarray, de0: np.ndarray) -> np.ndarray:
    """[e(0), ė(0)]: exact from the start."""
    return np.concatenate([e0, de0])


def sampled_params(observer: Any, n: int, period: float) -> np.ndarray:
    """No constants: sampled, the states are the error and its rate at the sample."""
    return np.zeros(0)


@jit
def velocity(par, prm, w, x, n, m):
    """ŝ = ė."""
    o = L.scratch_offsets(n, m)
    for j in range(n):
        w[o.S_HAT + j] = w[o.DE + j]


@jit
def rhs(par, prm, w, x, dx, n, m):
    """ê1' = ė, ê2' = q̈ − q̈_d."""
    o = L.scratch_offsets(n, m)
    for j in range(n):
        w[dx + j] = w[o.DE + j]
        w[dx + n + j] = w[o.DDQ + j] - w[o.DDQD + j]


@jit
def sample(par, prm, w, x, n, m):
    """ê1 = e, ê2 = ė at the sample (the measured e, the true ė)."""
    o = L.scratch_offsets(n, m)
    for j in range(n):
        w[x + j] = w[o.E + j]
        w[x + n + j] = w[o.DE + j]
