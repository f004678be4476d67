"""The paper's 2-link planar arm (eqs. 30–33, corrected as in the errata).

Absolute link angles, horizontal plane (no gravity), uniform links whose centres of mass sit at
r_i (half the link length). Parameters θ = [J1, J2, a] with

    J1 = 4/3 m1 r1² + m2 l1²,   J2 = 4/3 m2 r2²,   a = m2 r2 l1.

The compiled functions follow robtrack's model interface (see :mod:`robtrack.models`): they read
and write the flat scratch array ``w`` at the given offsets, matrices row-major.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from robtrack.compiled._jit import jit
from robtrack.models import MODELS
from robtrack.models._shared import cos_sin_cached, symmetric_2x2

#: names of the per-load fields in a scenario (Table 1's columns)
#: the fields of one load (robtrack.models.MODELS declares them, so that validation imports
#: no compiled module)
LOAD_FIELDS = MODELS["planar2"].load_fields
#: scratch the compiled functions may use at ``aux`` (the angle q2 − q1, its cos and sin)
AUX_SIZE = 3


def theta_from_load(load: Mapping[str, float]) -> np.ndarray:
    """Rigid-body parameters θ = [J1, J2, a] from Table 1's masses [kg] and lengths [m]."""
    m1, r1, l1, m2, r2 = (float(load[k]) for k in LOAD_FIELDS)
    return np.array([4.0 / 3.0 * m1 * r1**2 + m2 * l1**2, 4.0 / 3.0 * m2 * r2**2, m2 * r2 * l1])


@jit
def inertia(w, q, theta, out, n, aux):
    """M(q) [kg·m²] = [[J1, a cos(q2−q1)], [a cos(q2−q1), J2]] into w[out : out + 4]."""
    cos_sin_cached(w, w[q + 1] - w[q], aux)
    symmetric_2x2(w, out, w[theta], w[theta + 1], w[theta + 2] * w[aux + 1])


@jit
def coriolis(w, q, dq, theta, out, n, aux):
    """C(q, q̇) [kg·m²/s] = a sin(q2−q1) [[0, −q̇2], [q̇1, 0]] into w[out : out + 4]."""
    cos_sin_cached(w, w[q + 1] - w[q], aux)
    s = w[theta + 2] * w[aux + 2]
    w[out] = 0.0
    w[out + 1] = -s * w[dq + 1]
    w[out + 2] = s * w[dq]
    w[out + 3] = 0.0


@jit
def gravity(w, q, theta, out, n, aux):
    """G(q) [N·m]: zero, the arm moves in a horizontal plane."""
    w[out] = 0.0
    w[out + 1] = 0.0


@jit
def regressor(w, q, dq, ddq, out, n, row_stride, aux):
    """Y(q, q̇, q̈) with Y θ = M q̈ + C q̇ (row 2's sign corrected, errata (33)).

    Writes the 3 columns of Y into rows of length ``row_stride`` starting at w[out].
    """
    cos_sin_cached(w, w[q + 1] - w[q], aux)
    c = w[aux + 1]
    s = w[aux + 2]
    w[out] = w[ddq]
    w[out + 1] = 0.0
    w[out + 2] = c * w[ddq + 1] - s * w[dq + 1] * w[dq + 1]
    r = out + row_stride
    w[r] = 0.0
    w[r + 1] = w[ddq + 1]
    w[r + 2] = c * w[ddq] + s * w[dq] * w[dq]
