"""The point-mass 2-link arm of Chen, Lee & Feng (1994), with gravity.

Absolute angles, point masses m1, m2 at the ends of links l1, l2 [m], gravity g [m/s²]:

    M = [[(m1+m2) l1², a cos(q1−q2)], [a cos(q1−q2), m2 l2²]],   a = m2 l1 l2
    C = a sin(q1−q2) [[0, q̇2], [−q̇1, 0]]
    G = [−(m1+m2) l1 g sin q1, −m2 l2 g sin q2]

θ = [(m1+m2) l1², m2 l2², a, (m1+m2) l1 g, m2 l2 g]. The example of ``docs/baseline-hinf.md``
(``configs/chen1994.yaml``) drops the load m2 from 10 to 5 kg.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from robtrack.compiled._jit import jit
from robtrack.models import MODELS
from robtrack.models._shared import cos_sin_cached, symmetric_2x2

#: the fields of one load (robtrack.models.MODELS declares them, so that validation imports
#: no compiled module)
LOAD_FIELDS = MODELS["chen1994"].load_fields
#: scratch at ``aux``: the angle q1 − q2, its cos and sin
AUX_SIZE = 3


def theta_from_load(load: Mapping[str, float]) -> np.ndarray:
    """θ from the point masses [kg], link lengths [m] and gravity [m/s²]."""
    m1, m2, l1, l2, g = (float(load[k]) for k in LOAD_FIELDS)
    return np.array([(m1 + m2) * l1**2, m2 * l2**2, m2 * l1 * l2, (m1 + m2) * l1 * g, m2 * l2 * g])


@jit
def inertia(w, q, theta, out, n, aux):
    """M(q) [kg·m²] into w[out : out + 4]."""
    cos_sin_cached(w, w[q] - w[q + 1], aux)
    symmetric_2x2(w, out, w[theta], w[theta + 1], w[theta + 2] * w[aux + 1])


@jit
def coriolis(w, q, dq, theta, out, n, aux):
    """C(q, q̇) [kg·m²/s] = a sin(q1−q2) [[0, q̇2], [−q̇1, 0]] into w[out : out + 4]."""
    cos_sin_cached(w, w[q] - w[q + 1], aux)
    s = w[theta + 2] * w[aux + 2]
    w[out] = 0.0
    w[out + 1] = s * w[dq + 1]
    w[out + 2] = -s * w[dq]
    w[out + 3] = 0.0


@jit
def gravity(w, q, theta, out, n, aux):
    """G(q) [N·m] = [−(m1+m2) l1 g sin q1, −m2 l2 g sin q2]."""
    w[out] = -w[theta + 3] * math.sin(w[q])
    w[out + 1] = -w[theta + 4] * math.sin(w[q + 1])


@jit
def regressor(w, q, dq, ddq, out, n, row_stride, aux):
    """Y(q, q̇, q̈) (2 × 5) with Y θ = M q̈ + C q̇ + G, rows of length ``row_stride``."""
    cos_sin_cached(w, w[q] - w[q + 1], aux)
    c = w[aux + 1]
    s = w[aux + 2]
    w[out] = w[ddq]
    w[out + 1] = 0.0
    w[out + 2] = c * w[ddq + 1] + s * w[dq + 1] * w[dq + 1]
    w[out + 3] = -math.sin(w[q])
    w[out + 4] = 0.0
    r = out + row_stride
    w[r] = 0.0
    w[r + 1] = w[ddq + 1]
    w[r + 2] = c * w[ddq] - s * w[dq] * w[dq]
    w[r + 3] = 0.0
    w[r + 4] = -math.sin(w[q + 1])
