"""Decoupled point masses: M = diag(m), C = 0, G = 0, for any number of joints.

Not a robot of the paper: it makes the closed loop linear (with the ``pd`` controller and no
friction), so the simulator can be checked against closed-form solutions, and it exercises the
model interface for n ≠ 2. θ = [m_1, …, m_n] [kg].
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from robtrack.compiled._jit import jit
from robtrack.models import MODELS

#: the fields of one load (robtrack.models.MODELS declares them, so that validation imports
#: no compiled module)
LOAD_FIELDS = MODELS["point_masses"].load_fields
AUX_SIZE = 0


def theta_from_load(load: Mapping[str, object]) -> np.ndarray:
    """θ = the joint masses [kg]."""
    return np.asarray(load["masses"], dtype=float).copy()


@jit
def inertia(w, q, theta, out, n, aux):
    """M = diag(θ) [kg]."""
    for i in range(n):
        for j in range(n):
            w[out + i * n + j] = 0.0
        w[out + i * n + i] = w[theta + i]


@jit
def coriolis(w, q, dq, theta, out, n, aux):
    """C = 0."""
    for k in range(n * n):
        w[out + k] = 0.0


@jit
def gravity(w, q, theta, out, n, aux):
    """G = 0."""
    for k in range(n):
        w[out + k] = 0.0


@jit
def regressor(w, q, dq, ddq, out, n, row_stride, aux):
    """Y = diag(q̈), so that Y θ = M q̈."""
    for i in range(n):
        for j in range(n):
            w[out + i * row_stride + j] = 0.0
        w[out + i * row_stride + i] = w[ddq + i]
