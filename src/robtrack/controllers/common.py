"""Pieces several laws share: the error signals z, v, q̇̂, the torque output, and the
parameters their builders read the same way."""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit, jit


def torque_limit(controller: Any) -> float:
    """``controller.torque_limit`` [N·m] as the laws read it (inf: none)."""
    return np.inf if controller.torque_limit is None else float(controller.torque_limit)


def nominal_row(controller: Any) -> float:
    """The nominal load's row of the parameter tables, −1 for ``nominal_load: switched`` (the
    active load's row, an oracle)."""
    return -1.0 if controller.nominal_load == "switched" else controller.nominal_load - 1.0


def nominal_law_params(controller: Any, *gains: float) -> np.ndarray:
    """[the law's gains …, the nominal load's row, the torque limit]: the params of a law on a
    nominal model."""
    return np.array([*gains, nominal_row(controller), torque_limit(controller)], dtype=float)


@jit
def saturate(value, limit):
    """value clipped to [−limit, limit]."""
    if value > limit:
        return limit
    if value < -limit:
        return -limit
    return value


@inline_jit
def tracking_signals(lay, par, w, n, m):
    """z = P21 e + P22 ŝ (= Bᵀ P [e; ŝ]), v = q̈_d − kp e − kv ŝ [rad/s²] and q̇̂ = q̇_d + ŝ
    [rad/s] into the scratch, and the robust term r cleared."""
    o = L.scratch_offsets(n, m)
    kp, kv, P21, P22 = lay[L.KP], lay[L.KV], lay[L.P21], lay[L.P22]
    e, s_hat = o.E, o.S_HAT
    for i in range(n):
        zi = 0.0
        vi = w[o.DDQD + i]
        for j in range(n):
            ij = i * n + j
            zi += par[P21 + ij] * w[e + j] + par[P22 + ij] * w[s_hat + j]
            vi -= par[kp + ij] * w[e + j] + par[kv + ij] * w[s_hat + j]
        w[o.Z + i] = zi
        w[o.V + i] = vi
        w[o.DQ_HAT + i] = w[o.DQD + i] + w[s_hat + i]
        w[o.ROBUST + i] = 0.0


@inline_jit
def nominal_input_torque(lay, par, w, n, m, limit):
    """τ = sat_limit(M0 (v − r)) [N·m] into the scratch's TAU."""
    o = L.scratch_offsets(n, m)
    M0 = lay[L.M0]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += par[M0 + i * n + j] * (w[o.V + j] - w[o.ROBUST + j])
        if acc > limit:
            acc = limit
        elif acc < -limit:
            acc = -limit
        w[o.TAU + i] = acc
