"""PD plus gravity compensation with a dirty-derivative velocity: the usual floor.

The velocity comes from a first-order filter of the measured position instead of an observer,
ϑ = a s/(s + a) q, realised as χ' = a (q − χ), ϑ = a (q − χ) with χ(0) = q(0) (so ϑ(0) = 0),
and the law is

    τ = M0 (−kp e − kv (ϑ − q̇_d)) + Ĝ(q),   saturated at the torque limit,

with Ĝ the nominal model's gravity (``controller.nominal_load``). No feedforward of q̈_d and no
friction compensation: it does not track a moving q_d exactly, and is not meant to.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import gravity
from robtrack.controllers.common import nominal_law_params, saturate
from robtrack.controllers.nominal import load_nominal_theta

POLE, NOMINAL_ROW, TORQUE_LIMIT = range(3)


def build_params(controller: Any, n: int) -> np.ndarray:
    """[a [rad/s], the nominal load's row (−1: the active load's), the torque limit [N·m]]."""
    return nominal_law_params(controller, controller.dirty_pole)


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """χ(0) = q(0): the filter starts at rest."""
    return np.asarray(q0, dtype=float).copy()


@inline_jit
def pd_gravity_dirty(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ of PD + gravity with the dirty derivative; its state is χ (n) [rad]."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    kp, kv, M0 = lay[L.KP], lay[L.KV], lay[L.M0]
    pole, limit = par[prm + POLE], par[prm + TORQUE_LIMIT]
    theta = load_nominal_theta(lay, par, w, n, m, load_index, int(par[prm + NOMINAL_ROW]))
    gravity(model, w, o.Q, theta, o.GRAVITY, n, o.MODEL_AUX)
    for j in range(n):
        rate = pole * (w[o.Q + j] - w[x + j])  # ϑ_j
        w[dx + j] = rate
        w[o.DQ_HAT + j] = rate  # the law's velocity estimate, for a debug view
    for i in range(n):
        acc = 0.0
        for j in range(n):
            ij = i * n + j
            acc -= par[kp + ij] * w[o.E + j] + par[kv + ij] * (w[o.DQ_HAT + j] - w[o.DQD + j])
        w[o.V + i] = acc
    for i in range(n):
        tau = w[o.GRAVITY + i]
        for j in range(n):
            tau += par[M0 + i * n + j] * w[o.V + j]
        w[o.TAU + i] = saturate(tau, limit)
