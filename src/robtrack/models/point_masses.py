"""Decoupled unit-free point masses: M = diag(m), C = 0, G = 0, for any number of joints.

Not a robot of the paper: it makes the closed loop linear (with the `pd` controller and no
friction), so the simulator can be checked against closed-form solutions, and it exercises the
model interface for n ≠ 2. θ = [m_1, …, m_n] [kg].
"""

from __future__ import annotations

from collections.abc import Mapping

import numba as nb
import numpy as np

LOAD_FIELDS = ("masses",)


def theta_from_load(load: Mapping[str, object]) -> np.ndarray:
    """θ = the joint masses [kg]."""
    return np.asarray(load["masses"], dtype=float).copy()


@nb.njit(cache=True)
def inertia(q, theta, out):
    """M = diag(θ) [kg]."""
    n = q.shape[0]
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.0
        out[i, i] = theta[i]


@nb.njit(cache=True)
def coriolis(q, dq, theta, out):
    """C = 0."""
    out[:, :] = 0.0


@nb.njit(cache=True)
def gravity(q, theta, out):
    """G = 0."""
    out[:] = 0.0


@nb.njit(cache=True)
def regressor(q, dq, ddq, out):
    """Y = diag(q̈), so that Y θ = M q̈."""
    n = q.shape[0]
    for i in range(n):
        for j in range(n):
            out[i, j] = 0.0
        out[i, i] = ddq[i]
