"""Right-hand side of the whole closed loop: plant + observer + controller + adaptation.

State layout, for n joints: x = [q (n), q̇ (n), ê1 (n), ê2 (n), estimate (1)], size 4n + 1.
The plant is the switched model (4), M_σ(q) q̈ + C_σ(q, q̇) q̇ + G_σ(q) + F_σ(q̇) = τ + ω(t).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from robtrack.controllers import ControlWork, control_law, make_control_work
from robtrack.dynamics import coriolis, friction, gravity, inertia, solve_spd
from robtrack.observer import TRUE_VELOCITY, observer_rhs, velocity_estimate
from robtrack.signals import desired, disturbance


class Plant(NamedTuple):
    """The switched plant: one row of θ and α per load (load σ is row σ − 1)."""

    model_id: int
    n_theta: int
    theta: np.ndarray  # (N, m)
    alpha: np.ndarray  # (N, 3n)


class Work(NamedTuple):
    """Scratch buffers of the right-hand side, allocated once per run."""

    qd: np.ndarray
    dqd: np.ndarray
    ddqd: np.ndarray
    e: np.ndarray
    de: np.ndarray
    s_hat: np.ndarray
    ddq: np.ndarray
    force: np.ndarray
    bias: np.ndarray
    M: np.ndarray
    C: np.ndarray
    control: ControlWork


def state_size(n: int) -> int:
    """Length of the closed-loop state for n joints."""
    return 4 * n + 1


def make_work(n: int, n_theta: int) -> Work:
    """Allocate the right-hand side's scratch buffers."""
    vectors = [np.zeros(n) for _ in range(9)]
    return Work(*vectors, np.zeros((n, n)), np.zeros((n, n)), make_control_work(n, n_theta))


@nb.njit(cache=True)
def closed_loop_rhs(t, x, load_index, plant, traj, dist, obs, ctrl, work, dx, tau, omega):
    """dx/dt of the closed loop at time t [s] with load row ``load_index`` active.

    Also writes the applied torque τ [N·m] and the disturbance ω [N·m] at (t, x). Returns False
    if M(q) is not positive definite (a broken model), True otherwise.
    """
    n = tau.shape[0]
    q = x[0:n]
    dq = x[n : 2 * n]
    e_hat1 = x[2 * n : 3 * n]
    e_hat2 = x[3 * n : 4 * n]
    estimate = x[4 * n]
    theta = plant.theta[load_index]

    desired(traj, t, work.qd, work.dqd, work.ddqd)
    for j in range(n):
        work.e[j] = q[j] - work.qd[j]
        work.de[j] = dq[j] - work.dqd[j]
    velocity_estimate(obs, e_hat2, work.de, work.s_hat)
    d_estimate = control_law(
        ctrl,
        plant.model_id,
        plant.n_theta,
        t,
        q,
        work.e,
        work.s_hat,
        work.qd,
        work.dqd,
        work.ddqd,
        estimate,
        work.control,
        tau,
    )
    disturbance(dist, t, omega)

    inertia(plant.model_id, q, theta, work.M)
    coriolis(plant.model_id, q, dq, theta, work.C)
    gravity(plant.model_id, q, theta, work.bias)
    friction(dq, plant.alpha[load_index], work.force)
    for i in range(n):
        acc = tau[i] + omega[i] - work.bias[i] - work.force[i]
        for j in range(n):
            acc -= work.C[i, j] * dq[j]
        work.force[i] = acc
    ok = solve_spd(work.M, work.force, work.ddq)

    for j in range(n):
        dx[j] = dq[j]
        dx[n + j] = work.ddq[j]
    if obs.kind == TRUE_VELOCITY:
        # The reference "observer" copies the true error so its recorded states are exact.
        for j in range(n):
            dx[2 * n + j] = work.de[j]
            dx[3 * n + j] = work.ddq[j] - work.ddqd[j]
    else:
        observer_rhs(obs, work.e, e_hat1, e_hat2, dx[2 * n : 3 * n], dx[3 * n : 4 * n])
    dx[4 * n] = d_estimate
    return ok
