"""Right-hand side of the whole closed loop: plant + observer + controller + adaptation.

State layout, for n joints: x = [q (n), q̇ (n), ê1 (n), ê2 (n), estimate (1)], size 4n + 1.
The plant is the switched model (4), M_σ(q) q̈ + C_σ(q, q̇) q̇ + G_σ(q) + F_σ(q̇) = τ + ω(t).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from robtrack import layout as L  # noqa: N812
from robtrack import segments
from robtrack._jit import jit
from robtrack.controllers import control_law
from robtrack.dynamics import coriolis, friction, gravity, inertia, solve_spd
from robtrack.observer import TRUE_VELOCITY, observer_rhs, velocity_estimate
from robtrack.signals import desired_into, disturbance_into


class Plant(NamedTuple):
    """The switched plant: one row of θ and α per load (load σ is row σ − 1)."""

    model_id: int
    n_theta: int
    theta: np.ndarray  # (N, m)
    alpha: np.ndarray  # (N, 3n)


def state_size(n: int) -> int:
    """Length of the closed-loop state for n joints (robtrack.segments.STATE)."""
    return segments.state_size(n)


@jit
def closed_loop_rhs(t, load_index, lay, w, n, m, model, obs_kind, ctrl_kind):
    """dx/dt of the closed loop at time t [s] with load row ``load_index`` active.

    ``lay`` and ``w`` are the packed run (see :mod:`robtrack.layout`); the state x is
    read from w[lay[X]] and dx/dt written to w[lay[DX]]. Also leaves the applied torque τ [N·m]
    and the disturbance ω [N·m] at (t, x) in w[lay[TAU]], w[lay[OMEGA]].
    Returns False if M(q) is not positive definite (a broken model), True otherwise.
    """
    o = L.scratch_offsets(n, m)
    q, dq, e_hat1, e_hat2 = o.Q, o.DQ, o.E_HAT1, o.E_HAT2
    qd, dqd, ddqd, e, de = o.QD, o.DQD, o.DDQD, o.E, o.DE
    theta, alpha = o.THETA, o.ALPHA
    x, dx = o.X, o.DX
    for j in range(n):
        w[q + j] = w[x + j]
        w[dq + j] = w[x + n + j]
        w[e_hat1 + j] = w[x + 2 * n + j]
        w[e_hat2 + j] = w[x + 3 * n + j]
    estimate = w[x + 4 * n]
    if w[o.LOAD_ROW] != load_index:
        for k in range(m):
            w[theta + k] = w[lay[L.THETA_TABLE] + load_index * m + k]
        for k in range(3 * n):
            w[alpha + k] = w[lay[L.ALPHA_TABLE] + load_index * 3 * n + k]
        w[o.LOAD_ROW] = load_index

    if w[o.SIGNAL_TIME] != t:
        desired_into(
            n,
            lay[L.N_TRAJ_TERMS],
            w,
            lay[L.TRAJ_OFFSET],
            lay[L.TRAJ_AMPLITUDE],
            lay[L.TRAJ_FREQUENCY],
            lay[L.TRAJ_PHASE],
            t,
            w,
            qd,
            dqd,
            ddqd,
        )
        disturbance_into(
            n, lay[L.N_DIST_TERMS], w, lay[L.DIST_TERMS], lay[L.DIST_MASK], t, w, o.OMEGA
        )
        w[o.SIGNAL_TIME] = t
    for j in range(n):
        w[e + j] = w[q + j] - w[qd + j]
        w[de + j] = w[dq + j] - w[dqd + j]
    velocity_estimate(obs_kind, w, lay[L.OBS_PARAMS], w, e_hat2, de, o.S_HAT, n)
    d_estimate = control_law(lay, t, w, estimate, n, m, model, ctrl_kind, load_index)

    mass, cor, gravity_, friction_, rhs, ddq = (
        o.MASS, o.CORIOLIS, o.GRAVITY, o.FRICTION, o.RHS, o.DDQ,
    )  # fmt: skip
    tau, omega = o.TAU, o.OMEGA
    aux = o.MODEL_AUX
    inertia(model, w, q, theta, mass, n, aux)
    coriolis(model, w, q, dq, theta, cor, n, aux)
    gravity(model, w, q, theta, gravity_, n, aux)
    friction(w, dq, alpha, friction_, n)
    for i in range(n):
        acc = w[tau + i] + w[omega + i] - w[gravity_ + i] - w[friction_ + i]
        for j in range(n):
            acc -= w[cor + i * n + j] * w[dq + j]
        w[rhs + i] = acc
    ok = solve_spd(w, mass, rhs, ddq, n)

    for j in range(n):
        w[dx + j] = w[dq + j]
        w[dx + n + j] = w[ddq + j]
    if obs_kind == TRUE_VELOCITY:
        # The reference "observer" copies the true error so its recorded states are exact.
        for j in range(n):
            w[dx + 2 * n + j] = w[de + j]
            w[dx + 3 * n + j] = w[ddq + j] - w[ddqd + j]
    else:
        d1, d2 = o.D_E_HAT1, o.D_E_HAT2
        observer_rhs(w, lay[L.OBS_PARAMS], w, e, e_hat1, e_hat2, d1, d2, n)
        for j in range(n):
            w[dx + 2 * n + j] = w[d1 + j]
            w[dx + 3 * n + j] = w[d2 + j]
    w[dx + 4 * n] = d_estimate
    return ok
