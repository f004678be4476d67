"""Evaluate a compiled law at one instant from Python (for tests and exploration)."""

from __future__ import annotations

import numpy as np
from numba import literally

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._controller_dispatch import control_law
from robtrack.compiled._jit import jit
from robtrack.controllers import CONTROLLERS, ControllerArrays

__all__ = ["control_law", "evaluate_control_law"]


@jit
def _law_once(kind, lay, par, w, t, n, m, model, load_index, x, dx):
    """The law of ``kind`` once, compiled for this law, model and size only: with the kind and
    the model id compile-time constants the dispatch keeps the one model's code (from Python,
    with both run-time integers, every law compiled every registered model, the serial chain's
    Newton–Euler passes included)."""
    literally(kind)
    literally(model)
    literally(n)
    literally(m)
    control_law(kind, lay, par, w, t, n, m, model, load_index, x, dx)


def evaluate_control_law(
    plant,
    ctrl: ControllerArrays,
    t: float,
    q: np.ndarray,
    e: np.ndarray,
    s_hat: np.ndarray,
    qd: np.ndarray,
    dqd: np.ndarray,
    ddqd: np.ndarray,
    state: float | np.ndarray = 0.0,
    load: int = 1,
    backend: str = "numba",
) -> tuple[np.ndarray, np.ndarray]:
    """τ [N·m] and the time derivative of the law's states at one instant, by the compiled law.

    ``plant`` (a :class:`robtrack.compiled.closed_loop.Plant`) supplies the model for the regressor
    and the nominal model; ``state`` holds the law's states (a number fills all of them, e.g. the
    estimate φ̂); ``load`` (1-based) is the active load, for ``nominal_load: switched``;
    ``backend``: the numba law or its generated-C twin (``"c"``, :mod:`robtrack.compiled.c_kernel`).
    """
    from robtrack.compiled.packing import pack
    from robtrack.compiled.state_layout import controller_state_size
    from robtrack.observers import HIGH_GAIN, ObserverArrays
    from robtrack.signals import ROW_SIZE, DisturbanceArrays, TrajectoryArrays

    n = len(q)
    m = plant.n_theta
    spec = next(s for s in CONTROLLERS.values() if s.kind == ctrl.kind)
    size = controller_state_size(spec, n, m)
    traj = TrajectoryArrays(np.zeros(n), *(np.zeros((n, 1)) for _ in range(5)))
    dist = DisturbanceArrays(np.zeros((1, ROW_SIZE)), np.zeros((1, n)))
    obs = ObserverArrays(HIGH_GAIN, np.array([2.0, 1.0, 0.005, np.inf]))
    lay, par, w = pack(plant, traj, dist, obs, ctrl, state_size=size)
    o = L.scratch_offsets(n, m)
    for offset, value in (
        (o.Q, q),
        (o.E, e),
        (o.S_HAT, s_hat),
        (o.QD, qd),
        (o.DQD, dqd),
        (o.DDQD, ddqd),
    ):
        w[offset : offset + n] = value
    x, dx = o.END, o.END + size
    w[x:dx] = state
    if backend == "c":
        from robtrack.compiled import c_kernel
        from robtrack.sensing import IDEAL

        variant = (n, m, plant.model_id, HIGH_GAIN, ctrl.kind, IDEAL)
        c_kernel.call_law(variant, lay, par, w, float(t), load - 1, x, dx)
    else:
        _law_once(ctrl.kind, lay, par, w, float(t), n, m, plant.model_id, load - 1, x, dx)
    return w[o.TAU : o.TAU + n].copy(), w[dx : dx + size].copy()
