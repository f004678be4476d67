"""Linear active disturbance rejection control (ADRC), one extended state observer per joint.

Following Gao (2003), "Scaling and bandwidth-parameterization based controller tuning" (ACC),
each joint is treated as q̈_j = f_j + b0_j τ_j, with f_j the lumped rest (coupling, gravity,
friction, load changes, ω) and b0_j = 1/M̂_jj(q) from the nominal model's inertia
(``controller.nominal_load``). The extended state observer on the measured q_j,

    z1' = z2 + 3ω_o (q − z1),   z2' = z3 + 3ω_o² (q − z1) + b0 τ,   z3' = ω_o³ (q − z1),

places its three poles at −ω_o and estimates q, q̇ and f; the law cancels f and tracks with the
controller bandwidth ω_c (both closed-loop poles at −ω_c):

    τ = (ω_c² (q_d − z1) + 2ω_c (q̇_d − z2) + q̈_d − z3) / b0,   saturated at the torque limit.

The ESO is the law's own velocity estimate: ADRC does not use the high-gain observer's ŝ.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import inertia
from robtrack.controllers.common import nominal_law_params, saturate
from robtrack.controllers.nominal import load_nominal_theta

OMEGA_O, OMEGA_C, NOMINAL_ROW, TORQUE_LIMIT = range(4)


def build_params(controller: Any, n: int) -> np.ndarray:
    """[ω_o, ω_c [rad/s], the nominal load's row, the torque limit]."""
    return nominal_law_params(controller, controller.omega_o, controller.omega_c)


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """z1(0) = q(0) (measured), z2(0) = z3(0) = 0."""
    return np.concatenate([q0, np.zeros(2 * n)])


@inline_jit
def adrc(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ of ADRC and the ESO's derivative; its states are [z1 (n), z2 (n), z3 (n)]."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    omega_o, omega_c = par[prm + OMEGA_O], par[prm + OMEGA_C]
    limit = par[prm + TORQUE_LIMIT]
    theta = load_nominal_theta(lay, par, w, n, m, load_index, int(par[prm + NOMINAL_ROW]))
    inertia(model, w, o.Q, theta, o.MASS, n, o.MODEL_AUX)
    for j in range(n):
        z1, z2, z3 = w[x + j], w[x + n + j], w[x + 2 * n + j]
        b0 = 1.0 / w[o.MASS + j * n + j]
        u = omega_c * omega_c * (w[o.QD + j] - z1) + 2.0 * omega_c * (w[o.DQD + j] - z2)
        tau = (u + w[o.DDQD + j] - z3) / b0
        w[o.TAU + j] = saturate(tau, limit)
        innovation = w[o.Q + j] - z1
        w[dx + j] = z2 + 3.0 * omega_o * innovation
        w[dx + n + j] = z3 + 3.0 * omega_o * omega_o * innovation + b0 * tau
        w[dx + 2 * n + j] = omega_o * omega_o * omega_o * innovation
