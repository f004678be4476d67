"""The paper's 2-link planar arm (eqs. 30–33, corrected as in the errata).

Absolute link angles, horizontal plane (no gravity), uniform links whose centres of mass sit at
r_i (half the link length). Parameters θ = [J1, J2, a] with

    J1 = 4/3 m1 r1² + m2 l1²,   J2 = 4/3 m2 r2²,   a = m2 r2 l1.

All functions write into preallocated outputs so the simulation kernel allocates nothing per step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numba as nb
import numpy as np

#: number of joints
N_JOINTS = 2
#: number of rigid-body parameters θ
N_THETA = 3
#: names of the per-load fields in a scenario (Table 1's columns)
LOAD_FIELDS = ("m1", "r1", "l1", "m2", "r2")


def theta_from_load(load: Mapping[str, float]) -> np.ndarray:
    """Rigid-body parameters θ = [J1, J2, a] from Table 1's masses [kg] and lengths [m]."""
    m1, r1, l1, m2, r2 = (float(load[k]) for k in LOAD_FIELDS)
    return np.array([4.0 / 3.0 * m1 * r1**2 + m2 * l1**2, 4.0 / 3.0 * m2 * r2**2, m2 * r2 * l1])


@nb.njit(cache=True)
def inertia(q, theta, out):
    """Inertia matrix M(q) [kg·m²]: [[J1, a cos(q2−q1)], [a cos(q2−q1), J2]]."""
    c = theta[2] * math.cos(q[1] - q[0])
    out[0, 0] = theta[0]
    out[0, 1] = c
    out[1, 0] = c
    out[1, 1] = theta[1]


@nb.njit(cache=True)
def coriolis(q, dq, theta, out):
    """Coriolis/centrifugal matrix C(q, q̇) [kg·m²/s] = a sin(q2−q1) [[0, −q̇2], [q̇1, 0]]."""
    s = theta[2] * math.sin(q[1] - q[0])
    out[0, 0] = 0.0
    out[0, 1] = -s * dq[1]
    out[1, 0] = s * dq[0]
    out[1, 1] = 0.0


@nb.njit(cache=True)
def gravity(q, theta, out):
    """Gravity torque G(q) [N·m]: zero, the arm moves in a horizontal plane."""
    out[0] = 0.0
    out[1] = 0.0


@nb.njit(cache=True)
def regressor(q, dq, ddq, out):
    """Y(q, q̇, q̈) with Y θ = M q̈ + C q̇ (row 2's sign corrected, see errata (33))."""
    c = math.cos(q[1] - q[0])
    s = math.sin(q[1] - q[0])
    out[0, 0] = ddq[0]
    out[0, 1] = 0.0
    out[0, 2] = c * ddq[1] - s * dq[1] * dq[1]
    out[1, 0] = 0.0
    out[1, 1] = ddq[1]
    out[1, 2] = c * ddq[0] + s * dq[0] * dq[0]
