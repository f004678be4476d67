"""The example plug-in's compiled law (imported by the kernel's dispatch, not by validation)."""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.controllers.common import nominal_input_torque, tracking_signals

KI, TORQUE_LIMIT = range(2)


def build_params(controller: Any, n: int) -> np.ndarray:
    limit = np.inf if controller.torque_limit is None else controller.torque_limit
    return np.array([controller.ki, limit])


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    return np.zeros(n)  # ∫e dt starts at 0


@inline_jit
def pi_velocity(lay, par, w, t, n, m, model, load_index, x, dx):
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    tracking_signals(lay, par, w, n, m)
    for j in range(n):
        w[o.V + j] -= par[prm + KI] * w[x + j]
        w[dx + j] = w[o.E + j]  # d/dt ∫e dt = e
    nominal_input_torque(lay, par, w, n, m, par[prm + TORQUE_LIMIT])
