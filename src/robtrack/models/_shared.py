"""Compiled helpers shared by the hand-written models and the generated model dispatch."""

from __future__ import annotations

import math

from robtrack._jit import jit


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
def subtract_product(w, matrix, vector, out, n):
    """w[out : out + n] −= A v for the n × n row-major A at w[matrix] and v at w[vector], term
    by term (the order the kernel always subtracted C q̇ in, so results stay bit-identical)."""
    for i in range(n):
        acc = w[out + i]
        for j in range(n):
            acc -= w[matrix + i * n + j] * w[vector + j]
        w[out + i] = acc
