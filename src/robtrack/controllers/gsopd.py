"""A saturated output-feedback PD with a nonlinear filter and model feedforward (GSOPD).

"Globally asymptotic output feedback tracking of robot manipulators with actuator constraints",
IFAC-PapersOnLine 53(2), 2020, doi:10.1016/j.ifacol.2020.12.2707. The paper's text was not
available to this project; the law is read from the public simulation of its example
(repository AliiPmD/GSOPD_Simulation, ``GSOPD.m``), with e = q − q_d as there:

    r = q_c − K0 e,   q_c' = −α K0 tanh(e) − (α K0 + K1) r        (the filter, state q_c),
    τ = M̂(q) q̈_d + Ĉ(q, q̇_d) q̇_d + Ĝ(q) + K_D r − K_P tanh(e),

K0, K1 scalars (× I), K_P = ``kp`` and K_D = ``kv`` torque gains [N·m] and [N·m·s/rad] here
(not the 1/s² and 1/s of the laws that scale them by a model; the source's are diagonal, a full
matrix acts as K_P tanh(e) with tanh per joint), M̂, Ĉ, Ĝ the nominal load's.

One reading taken: that simulation's feedforward uses C(q, q̇) q̇_d with the simulated true
velocity, which a law from positions alone cannot have; robtrack takes Ĉ(q, q̇_d) q̇_d
(docs/control-law.md gives what the difference does on the example).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import coriolis, gravity, inertia
from robtrack.controllers.common import nominal_law_params, saturate
from robtrack.controllers.nominal import load_nominal_theta

K0, K1, ALPHA, NOMINAL_ROW, TORQUE_LIMIT = range(5)


def build_params(controller: Any, n: int) -> np.ndarray:
    """[K0 [1/s], K1 [1/s], α, the nominal load's row (−1: the active load's), the torque limit
    [N·m]]."""
    c = controller
    return nominal_law_params(c, c.gsopd_k0, c.gsopd_k1, c.gsopd_alpha)


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any,
    *, qd0: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """q_c(0) = K0 (q(0) − q_d(0)), so that r(0) = 0, as the source's simulation starts its
    filter."""
    return controller.gsopd_k0 * (np.asarray(q0, dtype=float) - qd0)


@inline_jit
def gsopd(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ of the saturated output-feedback PD and q_c'; its state is the filter q_c (n)."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    k0, k1, alpha = par[prm + K0], par[prm + K1], par[prm + ALPHA]
    theta = load_nominal_theta(lay, par, w, n, m, load_index, int(par[prm + NOMINAL_ROW]))
    inertia(model, w, o.Q, theta, o.MASS, n, o.MODEL_AUX)
    coriolis(model, w, o.Q, o.DQD, theta, o.CORIOLIS, n, o.MODEL_AUX)
    gravity(model, w, o.Q, theta, o.GRAVITY, n, o.MODEL_AUX)
    kp, kv = lay[L.KP], lay[L.KV]
    r, squashed = o.FILTERED_SUM, o.SQUASHED_ERROR
    for i in range(n):
        w[squashed + i] = math.tanh(w[o.E + i])
        w[r + i] = w[x + i] - k0 * w[o.E + i]
    for i in range(n):
        acc = w[o.GRAVITY + i]
        for j in range(n):
            acc += w[o.MASS + i * n + j] * w[o.DDQD + j] + w[o.CORIOLIS + i * n + j] * w[o.DQD + j]
        for j in range(n):
            acc += par[kv + i * n + j] * w[r + j] - par[kp + i * n + j] * w[squashed + j]
        w[o.TAU + i] = saturate(acc, par[prm + TORQUE_LIMIT])
        w[dx + i] = -alpha * k0 * w[squashed + i] - (alpha * k0 + k1) * w[r + i]
