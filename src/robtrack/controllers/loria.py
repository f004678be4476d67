"""Loría's output-feedback tracking controller: a PD+ on a dirty derivative, no observer.

Loría (2016), "Observers are unnecessary for output-feedback control of Lagrangian systems",
IEEE Transactions on Automatic Control 61(4): 905–920. The paper's text was not available to
this project; the law is read from its implementation in a public comparison study (J. Ferguson
& N. Sakata's MATLAB code, "Loria 2015"), with q̃ = e = q − q_d:

    q_c' = −a (q_c + b e),   ϑ = q_c + b e                     (the dirty derivative),
    τ = −K_P e − K_D ϑ + M̂(q) q̈_d + Ĉ(q, q̇_d) q̇_d + Ĝ(q),

a, b scalars, K_P = ``kp`` and K_D = ``kv`` torque gains [N·m/rad] and [N·m·s/rad] (matrices
allowed: the study's scalar gains in its absolute link angles become K TᵀT in the relative
angles of ``configs/loria2016.yaml``), M̂, Ĉ, Ĝ the nominal load's, q_c(0) = 0. Ĉ is taken at
q̇_d, so nothing of q̇ enters.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import coriolis, gravity, inertia
from robtrack.controllers.common import nominal_law_params, saturate
from robtrack.controllers.nominal import load_nominal_theta

POLE, LEAD, NOMINAL_ROW, TORQUE_LIMIT = range(4)


def build_params(controller: Any, n: int) -> np.ndarray:
    """[a [1/s], b [1/s], the nominal load's row (−1: the active load's), the torque limit
    [N·m]]."""
    return nominal_law_params(controller, controller.loria_a, controller.loria_b)


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """q_c(0) = 0, as the study starts the filter."""
    return np.zeros(n)


@inline_jit
def loria(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ of Loría's controller and q_c'; its state is the filter q_c (n)."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    a, b = par[prm + POLE], par[prm + LEAD]
    theta = load_nominal_theta(lay, par, w, n, m, load_index, int(par[prm + NOMINAL_ROW]))
    inertia(model, w, o.Q, theta, o.MASS, n, o.MODEL_AUX)
    coriolis(model, w, o.Q, o.DQD, theta, o.CORIOLIS, n, o.MODEL_AUX)
    gravity(model, w, o.Q, theta, o.GRAVITY, n, o.MODEL_AUX)
    kp, kv = lay[L.KP], lay[L.KV]
    rate = o.FILTERED_SUM
    for i in range(n):
        w[rate + i] = w[x + i] + b * w[o.E + i]  # ϑ
    for i in range(n):
        acc = w[o.GRAVITY + i]
        for j in range(n):
            acc += w[o.MASS + i * n + j] * w[o.DDQD + j] + w[o.CORIOLIS + i * n + j] * w[o.DQD + j]
        for j in range(n):
            acc -= par[kp + i * n + j] * w[o.E + j] + par[kv + i * n + j] * w[rate + j]
        w[o.TAU + i] = saturate(acc, par[prm + TORQUE_LIMIT])
        w[dx + i] = -a * w[rate + i]
