"""Evaluate a compiled observer at one instant from Python (for tests and exploration)."""

from __future__ import annotations

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._observer_dispatch import observer_rhs, velocity_estimate
from robtrack.observers import ObserverArrays


def evaluate_observer(
    obs: ObserverArrays,
    state: np.ndarray,
    e: np.ndarray,
    de: np.ndarray,
    ddq: np.ndarray | None = None,
    ddqd: np.ndarray | None = None,
    backend: str = "numba",
) -> tuple[np.ndarray, np.ndarray]:
    """ŝ [rad/s] and the observer states' time derivative, by the compiled observer.

    ``state`` is the observer's states (for the shipped ones [ê1, ê2]); e [rad] and ė [rad/s]
    the true error and its rate (only the true-velocity reference reads ė), q̈ and q̈_d [rad/s²]
    what the reference's second state follows (zero when not given); ``backend``: the numba
    observer or its generated-C twin (``"c"``, :mod:`robtrack.compiled.c_kernel`).
    """
    n = len(e)
    m = 1  # the scratch's rigid-body part is not used by an observer
    o = L.scratch_offsets(n, m)
    state = np.asarray(state, dtype=float)
    w = np.zeros(o.END + 2 * state.size)
    for offset, value in ((o.E, e), (o.DE, de), (o.DDQ, ddq), (o.DDQD, ddqd)):
        if value is not None:
            w[offset : offset + n] = value
    x, dx = o.END, o.END + state.size
    w[x:dx] = state
    par = np.concatenate([np.asarray(obs.params, dtype=float), [0.0]])
    if backend == "c":
        from robtrack.compiled import c_kernel
        from robtrack.controllers import CONTROLLERS
        from robtrack.models import MODELS
        from robtrack.sensing import IDEAL

        # any law and model: the observer reads only the scratch's errors
        variant = (n, m, MODELS["point_masses"].model_id, obs.kind, CONTROLLERS["pd"].kind, IDEAL)
        c_kernel.call_observer(variant, par, 0, w, x, dx)
    else:
        velocity_estimate(obs.kind, par, 0, w, x, n, m)
        observer_rhs(obs.kind, par, 0, w, x, dx, n, m)
    return w[o.S_HAT : o.S_HAT + n].copy(), w[dx : dx + state.size].copy()
