"""Compiled helpers shared by the hand-written models and the generated model dispatch."""

from __future__ import annotations

import math

from robtrack.compiled._jit import inline_jit, jit


@jit
def cos_sin_cached(w, angle, aux):
    """cos and sin of ``angle`` at w[aux + 1], w[aux + 2], recomputed only when it changes.

    One right-hand side needs them several times at the same q (M, C and the controller's W);
    w[aux] holds the angle they belong to (NaN at first).
    """
    if w[aux] != angle:
        w[aux] = angle
        w[aux + 1] = math.cos(angle)
        w[aux + 2] = math.sin(angle)


@jit
def symmetric_2x2(w, out, diagonal_1, diagonal_2, off_diagonal):
    """[[d1, o], [o, d2]] into w[out : out + 4], row-major."""
    w[out] = diagonal_1
    w[out + 1] = off_diagonal
    w[out + 2] = off_diagonal
    w[out + 3] = diagonal_2


@jit
def relative_coriolis(w, dq, coupling, sine, out):
    """C(q, q̇) = −coupling · sin q2 [[q̇2, q̇1 + q̇2], [−q̇1, 0]] into w[out : out + 4]: the
    Christoffel matrix of a 2-link arm in relative angles whose M depends on q2 through
    coupling · cos q2 (robtrack.models.relative2, relative2_gravity)."""
    h = -coupling * sine
    w[out] = h * w[dq + 1]
    w[out + 1] = h * (w[dq] + w[dq + 1])
    w[out + 2] = -h * w[dq]
    w[out + 3] = 0.0


def theta_in_order(load, fields):
    """θ as the load gives it, field by field (a model stated in its constant groups)."""
    import numpy as np

    return np.array([float(load[k]) for k in fields])


@jit
def subtract_product(w, matrix, vector, out, n):
    """w[out : out + n] −= A v for the n × n row-major A at w[matrix] and v at w[vector], term
    by term (the order the kernel always subtracted C q̇ in, so results stay bit-identical)."""
    for i in range(n):
        acc = w[out + i]
        for j in range(n):
            acc -= w[matrix + i * n + j] * w[vector + j]
        w[out + i] = acc


@jit
def sign(x):
    """sgn(x) with sgn(0) = 0 (the friction law's)."""
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@jit
def friction_regressor(w, dq, out, n, n_theta):
    """f(q̇) into columns m … m + 3n − 1 of the n × (m + 3n) row-major W at w[out]."""
    p = n_theta + 3 * n
    for i in range(n):
        row = out + i * p + n_theta
        for k in range(3 * n):
            w[row + k] = 0.0
        a = abs(w[dq + i])
        s = sign(w[dq + i])
        w[row + 3 * i] = s
        w[row + 3 * i + 1] = -s * math.sqrt(a)
        w[row + 3 * i + 2] = s * a


@inline_jit
def project_through(w, W, y, g, u, n, m):
    """g = Wᵀ y (p = m + 3n entries) and u = W g for the n × p row-major W at w[W], summed in
    the order the adaptive laws always used (so results stay bit-identical)."""
    p = m + 3 * n
    for k in range(p):
        acc = 0.0
        for j in range(n):
            acc += w[W + j * p + k] * w[y + j]
        w[g + k] = acc
    for j in range(n):
        acc = 0.0
        for k in range(p):
            acc += w[W + j * p + k] * w[g + k]
        w[u + j] = acc
