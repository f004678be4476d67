"""The simulation kernel: one compiled fixed-step classical RK4 loop over the closed loop.

The active load is constant over each step; switches happen at grid instants (right-continuous
σ). Samples are recorded every ``stride`` steps, with the torque and disturbance evaluated at the
recorded state (the first RK4 stage, so recording costs nothing extra).

Divergence is judged at every step, on the first stage's evaluation (so it costs a few
comparisons): the run stops at the first instant whose state is non-finite, whose mass matrix is
not positive definite, or where |q_j|, |e_j|, |τ_j| or the estimate passes its bound. That
instant is recorded as the trace's last sample (unless the state is non-finite), so the partial
trace shows the violation, and its reason code (:data:`DIVERGENCE_REASONS`) is returned.
"""

from __future__ import annotations

import math

import numpy as np
from numba import literally

from robtrack import layout as L  # noqa: N812
from robtrack._jit import jit
from robtrack._numba_compat import cached_on_disk, literal_entry_point
from robtrack.closed_loop import closed_loop_rhs

#: classical RK4: stage times c_s and weights b_s
_RK4_C = (0.0, 0.5, 0.5, 1.0)
_RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)

#: the kernel's divergence codes (0: none), by what stopped the run
NO_DIVERGENCE, NON_FINITE, MASS_NOT_PD, POSITION, ERROR, TORQUE, ESTIMATE = range(7)
DIVERGENCE_REASONS = {
    NON_FINITE: "non_finite",
    MASS_NOT_PD: "mass_not_pd",
    POSITION: "position",
    ERROR: "error",
    TORQUE: "torque",
    ESTIMATE: "estimate",
}
#: order of the ``bounds`` array the kernel takes
BOUND_NAMES = ("position", "error", "torque", "estimate")


@jit
def integrate(
    x0,
    dt,
    n_steps,
    stride,
    initial_load,
    switch_steps,
    switch_loads,
    lay,
    w,
    bounds,
    n,
    m,
    model,
    obs_kind,
    ctrl_kind,
):
    """Run the closed loop from x0 for ``n_steps`` RK4 steps of ``dt`` [s].

    ``lay``, ``w`` are the packed run (:func:`robtrack.layout.pack`); σ starts at
    ``initial_load`` and becomes ``switch_loads[i]`` at step ``switch_steps[i]``. ``bounds`` are
    the divergence bounds on |q_j| [rad], |e_j| [rad], |τ_j| [N·m] and |estimate| (in the order
    of :data:`BOUND_NAMES`). The number of
    joints ``n``, of rigid-body parameters ``m``, the ``model`` id and the observer's and
    controller's kinds are compile-time constants: numba compiles one kernel per combination
    (cached on disk), every small loop is unrolled and unused branches vanish.

    Returns
    -------
    times : (R,) recording instants [s]
    states : (R, 4n + 1) closed-loop states
    desired : (R, n) q_d
    torques, disturbances : (R, n) τ and ω [N·m]
    loads : (R,) σ, 1-based
    steps_done : int
        steps completed; the run ended at ``steps_done * dt``
    reason : int
        0, or the divergence code (:data:`DIVERGENCE_REASONS`) of the instant that ended it
    """
    o = L.scratch_offsets(n, m)
    literally(n)
    literally(m)
    literally(model)
    literally(obs_kind)
    literally(ctrl_kind)
    dim = x0.shape[0]
    tau, omega, qd, e = o.TAU, o.OMEGA, o.QD, o.E
    position_bound, error_bound = bounds[0], bounds[1]
    torque_bound, estimate_bound = bounds[2], bounds[3]
    # one more than the regular samples: a divergence between two of them is recorded too
    n_rec = n_steps // stride + 2
    times = np.empty(n_rec)
    states = np.empty((n_rec, dim))
    desired_rec = np.empty((n_rec, n))
    torques = np.empty((n_rec, n))
    disturbances = np.empty((n_rec, n))
    loads = np.empty(n_rec, dtype=np.int64)

    x = x0.copy()
    increment = np.empty(dim)
    xs, dx = o.X, o.DX  # the stage state and its derivative live in w

    load = initial_load
    next_switch = 0
    n_switches = switch_steps.shape[0]
    i_rec = 0
    steps_done = 0
    reason = NO_DIVERGENCE
    for k in range(n_steps + 1):
        t = k * dt
        while next_switch < n_switches and switch_steps[next_switch] <= k:
            load = switch_loads[next_switch]
            next_switch += 1
        row = load - 1
        for i in range(dim):
            w[xs + i] = x[i]
            increment[i] = 0.0
        for stage in range(4):
            # Stage 4's time is computed as the next step's, so the time-signal cache hits.
            t_stage = (k + 1) * dt if stage == 3 else t + _RK4_C[stage] * dt
            mass_ok = closed_loop_rhs(t_stage, row, lay, w, n, m, model, obs_kind, ctrl_kind)
            if not mass_ok:
                reason = MASS_NOT_PD
                break
            if stage == 0:
                # The first stage is evaluated at the state x(t): judge it, then record τ and ω.
                for i in range(dim):
                    if not math.isfinite(x[i]):
                        reason = NON_FINITE
                if reason == NO_DIVERGENCE:
                    for j in range(n):
                        if abs(x[j]) > position_bound:
                            reason = POSITION
                        elif abs(w[e + j]) > error_bound:
                            reason = ERROR
                        elif abs(w[tau + j]) > torque_bound:
                            reason = TORQUE
                    if reason == NO_DIVERGENCE and abs(x[4 * n]) > estimate_bound:
                        reason = ESTIMATE
                if (k % stride == 0 or reason != NO_DIVERGENCE) and reason != NON_FINITE:
                    times[i_rec] = t
                    for i in range(dim):
                        states[i_rec, i] = x[i]
                    for j in range(n):
                        desired_rec[i_rec, j] = w[qd + j]
                        torques[i_rec, j] = w[tau + j]
                        disturbances[i_rec, j] = w[omega + j]
                    loads[i_rec] = load
                    i_rec += 1
                if k == n_steps or reason != NO_DIVERGENCE:
                    break
            weight = _RK4_B[stage]
            if stage < 3:
                advance = _RK4_C[stage + 1] * dt
                for i in range(dim):
                    increment[i] += weight * w[dx + i]
                    w[xs + i] = x[i] + advance * w[dx + i]
            else:
                for i in range(dim):
                    increment[i] += weight * w[dx + i]
        if k == n_steps or reason != NO_DIVERGENCE:
            break
        for i in range(dim):
            x[i] += dt * increment[i]
        steps_done = k + 1
    return (
        times[:i_rec],
        states[:i_rec],
        desired_rec[:i_rec],
        torques[:i_rec],
        disturbances[:i_rec],
        loads[:i_rec],
        steps_done,
        reason,
    )


_ENTRY_POINTS: dict[tuple[int, ...], object] = {}


def entry_point(args: tuple, variant: tuple[int, int, int, int, int]):
    """The compiled kernel for one (n, m, model, observer kind, controller kind), callable.

    numba resolves ``literally`` arguments anew on every call through the dispatcher, which
    costs about 50 ms; the compiled overload's own entry point does not
    (:mod:`robtrack._numba_compat`). ``args`` are the kernel's arguments before the variant,
    used once to compile (or load) the overload.
    """
    if variant not in _ENTRY_POINTS:
        x0, dt, _, _, *rest = args
        # a zero-step run on copies: the scratch's caches stay as pack() left them
        copies = [a.copy() if isinstance(a, np.ndarray) else a for a in rest]
        integrate(x0, dt, 0, 1, *copies, *variant)
        compiled = literal_entry_point(integrate, variant)
        if compiled is None:  # pragma: no cover - numba always records the literal overload
            return integrate
        _ENTRY_POINTS[variant] = compiled
    return _ENTRY_POINTS[variant]


def is_compiled_on_disk(variant: tuple[int, ...]) -> bool:
    """Whether numba's on-disk cache already holds the kernel for this variant (best effort)."""
    return variant in _ENTRY_POINTS or cached_on_disk(integrate, variant)
