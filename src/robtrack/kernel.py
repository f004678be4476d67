"""The simulation kernel: one compiled fixed-step classical RK4 loop over the closed loop.

The active load is constant over each step; switches happen at grid instants (right-continuous
σ). Samples are recorded every ``stride`` steps, with the torque and disturbance evaluated at the
recorded state (the first RK4 stage, so recording costs nothing extra). The run stops at the first
step whose state is non-finite or has |q_j| beyond ``position_bound``, keeping what was recorded.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from robtrack.closed_loop import closed_loop_rhs


@nb.njit(cache=True)
def integrate(
    x0,
    dt,
    n_steps,
    stride,
    initial_load,
    switch_steps,
    switch_loads,
    plant,
    traj,
    dist,
    obs,
    ctrl,
    position_bound,
    work,
):
    """Run the closed loop from x0 for ``n_steps`` RK4 steps of ``dt`` [s].

    Returns
    -------
    times : (R,) recording instants [s]
    states : (R, 4n + 1) closed-loop states
    desired : (R, n) q_d
    torques, disturbances : (R, n) τ and ω [N·m]
    loads : (R,) σ, 1-based
    steps_done : int
    diverged : bool
    """
    dim = x0.shape[0]
    n = plant.alpha.shape[1] // 3
    n_rec = n_steps // stride + 1
    times = np.empty(n_rec)
    states = np.empty((n_rec, dim))
    desired_rec = np.empty((n_rec, n))
    torques = np.empty((n_rec, n))
    disturbances = np.empty((n_rec, n))
    loads = np.empty(n_rec, dtype=np.int64)

    x = x0.copy()
    xs = np.empty(dim)
    k1 = np.empty(dim)
    k2 = np.empty(dim)
    k3 = np.empty(dim)
    k4 = np.empty(dim)
    tau = np.empty(n)
    omega = np.empty(n)

    load = initial_load
    next_switch = 0
    n_switches = switch_steps.shape[0]
    i_rec = 0
    steps_done = 0
    diverged = False
    half = 0.5 * dt
    for k in range(n_steps + 1):
        t = k * dt
        while next_switch < n_switches and switch_steps[next_switch] <= k:
            load = switch_loads[next_switch]
            next_switch += 1
        row = load - 1
        closed_loop_rhs(t, x, row, plant, traj, dist, obs, ctrl, work, k1, tau, omega)
        if k % stride == 0:
            times[i_rec] = t
            states[i_rec] = x
            desired_rec[i_rec] = work.qd
            torques[i_rec] = tau
            disturbances[i_rec] = omega
            loads[i_rec] = load
            i_rec += 1
        if k == n_steps:
            break
        for i in range(dim):
            xs[i] = x[i] + half * k1[i]
        closed_loop_rhs(t + half, xs, row, plant, traj, dist, obs, ctrl, work, k2, tau, omega)
        for i in range(dim):
            xs[i] = x[i] + half * k2[i]
        closed_loop_rhs(t + half, xs, row, plant, traj, dist, obs, ctrl, work, k3, tau, omega)
        for i in range(dim):
            xs[i] = x[i] + dt * k3[i]
        closed_loop_rhs(t + dt, xs, row, plant, traj, dist, obs, ctrl, work, k4, tau, omega)
        bad = False
        for i in range(dim):
            x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if not math.isfinite(x[i]):
                bad = True
        for j in range(n):
            if abs(x[j]) > position_bound:
                bad = True
        steps_done = k + 1
        if bad:
            diverged = True
            break
    return (
        times[:i_rec],
        states[:i_rec],
        desired_rec[:i_rec],
        torques[:i_rec],
        disturbances[:i_rec],
        loads[:i_rec],
        steps_done,
        diverged,
    )


def is_compiled_on_disk() -> bool:
    """Whether numba's on-disk cache already holds a compiled kernel (best effort)."""
    try:
        import os

        index_path = integrate._cache._cache_file._index_path  # numba internals
        return os.path.exists(index_path)
    except Exception:
        return False
