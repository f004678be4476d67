"""The direct-drive 2-link planar arm in relative joint angles, as Dawson's group models it.

Burg, Dawson & Vedagarbha (1997), "A redesigned DCAL controller without velocity measurements:
theory and demonstration", Robotica 15(3): 337–346, experiment on the IMI direct-drive arm; the
parameters below are those of the public implementation of that example in ADiGator (M. J.
Weinstein & A. V. Rao, GPL-3.0, "ROBOT Model from Burg 97"). Horizontal plane (no gravity),
q2 measured from link 1, θ = [p1, p2, p3] [kg·m²]:

    M = [[p1 + 2 p3 c2, p2 + p3 c2], [p2 + p3 c2, p2]],
    C = −p3 s2 [[q̇2, q̇1 + q̇2], [−q̇1, 0]]   (Christoffel: Ṁ − 2C is skew).
"""

from __future__ import annotations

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
LOAD_FIELDS = MODELS["relative2"].load_fields
#: scratch at ``aux``: the angle q2, its cos and sin
AUX_SIZE = 3


def theta_from_load(load: Mapping[str, float]) -> np.ndarray:
    """θ = [p1, p2, p3] [kg·m²], as the load gives them."""
    return theta_in_order(load, LOAD_FIELDS)


@jit
def inertia(w, q, theta, out, n, aux):
    """M(q) [kg·m²] into w[out : out + 4]."""
    cos_sin_cached(w, w[q + 1], aux)
    coupling = w[theta + 2] * w[aux + 1]
    symmetric_2x2(w, out, w[theta] + 2.0 * coupling, w[theta + 1], w[theta + 1] + coupling)


@jit
def coriolis(w, q, dq, theta, out, n, aux):
    """C(q, q̇) [kg·m²/s] = −p3 s2 [[q̇2, q̇1 + q̇2], [−q̇1, 0]] into w[out : out + 4]."""
    cos_sin_cached(w, w[q + 1], aux)
    relative_coriolis(w, dq, w[theta + 2], w[aux + 2], out)


@jit
def gravity(w, q, theta, out, n, aux):
    """G(q) [N·m]: zero, the arm moves in a horizontal plane."""
    w[out] = 0.0
    w[out + 1] = 0.0


@jit
def regressor(w, q, dq, ddq, out, n, row_stride, aux):
    """Y(q, q̇, q̈) (2 × 3) with Y θ = M q̈ + C q̇, rows of length ``row_stride``."""
    cos_sin_cached(w, w[q + 1], aux)
    c = w[aux + 1]
    s = w[aux + 2]
    w[out] = w[ddq]
    w[out + 1] = w[ddq + 1]
    w[out + 2] = c * (2.0 * w[ddq] + w[ddq + 1]) - s * (2.0 * w[dq] + w[dq + 1]) * w[dq + 1]
    r = out + row_stride
    w[r] = 0.0
    w[r + 1] = w[ddq] + w[ddq + 1]
    w[r + 2] = c * w[ddq] + s * w[dq] * w[dq]
