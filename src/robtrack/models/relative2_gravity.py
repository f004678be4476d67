"""A 2-link arm in relative joint angles with gravity, in six constant groups.

The arm of the public simulation of "Globally asymptotic output feedback tracking of robot
manipulators with actuator constraints" (IFAC-PapersOnLine 53(2), 2020,
doi:10.1016/j.ifacol.2020.12.2707; repository AliiPmD/GSOPD_Simulation, ``dynamic_terms.m``).
q1 from the vertical, q2 from link 1, θ = [p1 … p6]:

    M = [[p1 + 2 p2 c2, p3 + p2 c2], [p3 + p2 c2, p4]],
    C = −p2 s2 [[q̇2, q̇1 + q̇2], [−q̇1, 0]],
    G = [p5 sin q1 + p6 sin(q1 + q2), p6 sin(q1 + q2)].

The groups are free (that source has p3 = 0.76 ≠ p4 = 0.62, which no pair of rigid links
gives); C is M's Christoffel matrix either way, so Ṁ − 2C is skew.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from robtrack.compiled._jit import jit
from robtrack.models import MODELS
from robtrack.models._shared import (
    cos_sin_cached,
    relative_coriolis,
    symmetric_2x2,
    theta_in_order,
)

#: the fields of one load (robtrack.models.MODELS declares them, so that validation imports
#: no compiled module)
LOAD_FIELDS = MODELS["relative2_gravity"].load_fields
#: scratch at ``aux``: the angle q2, its cos and sin
AUX_SIZE = 3


def theta_from_load(load: Mapping[str, float]) -> np.ndarray:
    """θ = [p1, p2, p3, p4] [kg·m²] and [p5, p6] [N·m], as the load gives them."""
    return theta_in_order(load, LOAD_FIELDS)


@jit
def inertia(w, q, theta, out, n, aux):
    """M(q) [kg·m²] into w[out : out + 4]."""
    cos_sin_cached(w, w[q + 1], aux)
    coupling = w[theta + 1] * w[aux + 1]
    symmetric_2x2(w, out, w[theta] + 2.0 * coupling, w[theta + 3], w[theta + 2] + coupling)


@jit
def coriolis(w, q, dq, theta, out, n, aux):
    """C(q, q̇) [kg·m²/s] = −p2 s2 [[q̇2, q̇1 + q̇2], [−q̇1, 0]] into w[out : out + 4]."""
    cos_sin_cached(w, w[q + 1], aux)
    relative_coriolis(w, dq, w[theta + 1], w[aux + 2], out)


@jit
def gravity(w, q, theta, out, n, aux):
    """G(q) [N·m] = [p5 sin q1 + p6 sin(q1 + q2), p6 sin(q1 + q2)]."""
    outer = w[theta + 5] * math.sin(w[q] + w[q + 1])
    w[out] = w[theta + 4] * math.sin(w[q]) + outer
    w[out + 1] = outer


@jit
def regressor(w, q, dq, ddq, out, n, row_stride, aux):
    """Y(q, q̇, q̈) (2 × 6) with Y θ = M q̈ + C q̇ + G, rows of length ``row_stride``."""
    cos_sin_cached(w, w[q + 1], aux)
    c = w[aux + 1]
    s = w[aux + 2]
    outer = math.sin(w[q] + w[q + 1])
    w[out] = w[ddq]
    w[out + 1] = c * (2.0 * w[ddq] + w[ddq + 1]) - s * (2.0 * w[dq] + w[dq + 1]) * w[dq + 1]
    w[out + 2] = w[ddq + 1]
    w[out + 3] = 0.0
    w[out + 4] = math.sin(w[q])
    w[out + 5] = outer
    r = out + row_stride
    w[r] = 0.0
    w[r + 1] = c * w[ddq] + s * w[dq] * w[dq]
    w[r + 2] = w[ddq]
    w[r + 3] = w[ddq + 1]
    w[r + 4] = 0.0
    w[r + 5] = outer
