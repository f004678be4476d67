"""Slotine–Li adaptive tracking, with the high-gain observer's velocity in place of q̇.

Slotine & Li (1987), "On the adaptive control of robot manipulators" (IJRR 6(3)), with
q̇ ≈ q̇̂ = q̇_d + ŝ:

    q̇_r = q̇_d − Λ e,   q̈_r = q̈_d − Λ ŝ,   s = q̇̂ − q̇_r = ŝ + Λ e,
    τ = W_r θ̂ − K_D s,   θ̂' = −Γ W_rᵀ s,

with W_r = [Y(q, q̇̂, q̇_r, q̈_r), f(q̇̂)] the regressor of M(q) q̈_r + C(q, q̇̂) q̇_r + G(q) + F(q̇̂)
and θ̂ the estimate of φ = [θ; α] (rigid-body and friction parameters), starting at the nominal
load's (``controller.nominal_load``). No switching robust term and no projection: it isolates
what Theorems 1 and 2 add over classic adaptation. Λ, K_D and Γ are scalars (× I).

The models give Y(q, q̇, q̈) with Y θ = M q̈ + C(q, q̇) q̇ + G only. With C from the Christoffel
symbols (every shipped model's, the one for which Ṁ − 2C is skew), c(a, b) = C(q, a) b is
symmetric and bilinear, so C(q, q̇̂) q̇_r = [c(q̇̂ + q̇_r, ·) − c(q̇̂ − q̇_r, ·)]/4 by polarization:

    Y(q, q̇̂, q̇_r, q̈_r) = Y(q, 0, q̈_r) + [Y(q, q̇̂ + q̇_r, 0) − Y(q, q̇̂ − q̇_r, 0)] / 4

(the gravity columns cancel in the difference).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import friction_regressor, full_regressor
from robtrack.controllers.common import saturate, torque_limit

LAMBDA, KD, GAMMA, TORQUE_LIMIT = range(4)


def build_params(controller: Any, n: int) -> np.ndarray:
    """[Λ [1/s], K_D [N·m·s/rad], Γ, the torque limit [N·m]]."""
    c = controller
    return np.array([c.slotine_lambda, c.slotine_kd, c.slotine_gamma, torque_limit(c)])


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """θ̂(0) = [θ; α] of the nominal load (of the initial load for ``nominal_load: switched``)."""
    row = 0 if controller.nominal_load == "switched" else controller.nominal_load - 1
    return np.concatenate([plant.theta[row], plant.alpha[row]]).astype(float)


@inline_jit
def slotine_li(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ of Slotine–Li and θ̂'; its state is θ̂ (m + 3n)."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    lam, kd, gamma = par[prm + LAMBDA], par[prm + KD], par[prm + GAMMA]
    limit = par[prm + TORQUE_LIMIT]
    p = m + 3 * n
    W, spare = o.W, o.W_SPARE
    for j in range(n):
        w[o.DQ_HAT + j] = w[o.DQD + j] + w[o.S_HAT + j]
        w[o.REF_VELOCITY + j] = w[o.DQD + j] - lam * w[o.E + j]
        w[o.REF_ACCELERATION + j] = w[o.DDQD + j] - lam * w[o.S_HAT + j]
        w[o.SLIDING + j] = w[o.S_HAT + j] + lam * w[o.E + j]
        w[o.VELOCITY_SUM + j] = w[o.DQ_HAT + j] + w[o.REF_VELOCITY + j]
        w[o.VELOCITY_DIFFERENCE + j] = w[o.DQ_HAT + j] - w[o.REF_VELOCITY + j]
        w[o.ZERO + j] = 0.0
    full_regressor(model, w, o.Q, o.VELOCITY_SUM, o.ZERO, W, n, m, o.MODEL_AUX)
    full_regressor(model, w, o.Q, o.VELOCITY_DIFFERENCE, o.ZERO, spare, n, m, o.MODEL_AUX)
    for i in range(n):
        for k in range(m):
            w[W + i * p + k] = 0.25 * (w[W + i * p + k] - w[spare + i * p + k])
    full_regressor(model, w, o.Q, o.ZERO, o.REF_ACCELERATION, spare, n, m, o.MODEL_AUX)
    for i in range(n):
        for k in range(m):
            w[W + i * p + k] += w[spare + i * p + k]
    friction_regressor(w, o.DQ_HAT, W, n, m)
    for i in range(n):
        acc = -kd * w[o.SLIDING + i]
        for k in range(p):
            acc += w[W + i * p + k] * w[x + k]
        w[o.TAU + i] = saturate(acc, limit)
    for k in range(p):
        acc = 0.0
        for i in range(n):
            acc += w[W + i * p + k] * w[o.SLIDING + i]
        w[dx + k] = -gamma * acc
