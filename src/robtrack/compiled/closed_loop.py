"""Right-hand side of the whole closed loop: plant + observer + controller.

The closed-loop state is x = [q (n), q̇ (n), the observer's states, the controller's states]
(:mod:`robtrack.compiled.abi`; each observer and controller declares its own). The plant is the
switched model (4), M_σ(q) q̈ + C_σ(q, q̇) q̇ + G_σ(q) + F_σ(q̇) = τ + ω(t).
"""

from __future__ import annotations

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._controller_dispatch import control_law
from robtrack.compiled._jit import borrowing_jit
from robtrack.compiled._observer_dispatch import observer_rhs, observer_sample, velocity_estimate
from robtrack.compiled._state import state_offsets
from robtrack.compiled.dynamics import (
    coriolis_subtract,
    friction,
    gravity,
    inertia,
    solve_spd,
)
from robtrack.sensing import (
    INPUTS_ONLY,
    SAMPLED,
    SENSED,
    actuate_sample,
    measure_into,
    measurement_offset_into,
    saturate_torque,
)
from robtrack.signals import desired_into, disturbance_into


@borrowing_jit
def closed_loop_rhs(t, load_index, lay, par, w, n, m, model, obs_kind, ctrl_kind, io_mode):
    """dx/dt of the closed loop at time t [s] with load row ``load_index`` active.

    ``lay``, ``par`` and ``w`` are the packed run (see :mod:`robtrack.compiled.layout`); the state
    x is read from the scratch's stage state and dx/dt written after it
    (:func:`robtrack.compiled._state.state_offsets`). Also leaves the applied torque τ [N·m] and the
    disturbance ω [N·m] at (t, x) in the scratch's TAU and OMEGA.

    ``io_mode`` (:mod:`robtrack.sensing`, a compile-time constant): IDEAL, the law sees q;
    SENSED, it sees the measurement y (the scratch's MEASUREMENT_OFFSET holds this step's b + ν)
    and the actuator saturates τ; SAMPLED, only the plant moves (q, q̇), under the τ the last
    sample left in TAU (the observer's and the law's states change at samples only);
    INPUTS_ONLY, only the scratch's inputs (q, q̇, θ, α, q_d and its derivatives, ω; the
    sampled law's first step). The inputs and the plant are written out here, not in
    functions of their own: inlined by numba, such functions made case 1 3–10 % slower.
    Returns False if M(q) is not positive definite (a broken model), True otherwise.
    """
    o = L.scratch_offsets(n, m)
    s = state_offsets(n, m, obs_kind, ctrl_kind)
    q, dq, qd, dqd, e, de = o.Q, o.DQ, o.QD, o.DQD, o.E, o.DE
    x, dx = s.X, s.DX
    theta, alpha, ddqd = o.THETA, o.ALPHA, o.DDQD
    for j in range(n):
        w[q + j] = w[x + j]
        w[dq + j] = w[x + n + j]
    if w[o.LOAD_ROW] != load_index:
        for k in range(m):
            w[theta + k] = par[lay[L.THETA_TABLE] + load_index * m + k]
        for k in range(3 * n):
            w[alpha + k] = par[lay[L.ALPHA_TABLE] + load_index * 3 * n + k]
        w[o.LOAD_ROW] = load_index

    if w[o.SIGNAL_TIME] != t:
        desired_into(
            n,
            lay[L.N_TRAJ_TERMS],
            par,
            lay[L.TRAJ_OFFSET],
            lay[L.TRAJ_AMPLITUDE],
            lay[L.TRAJ_FREQUENCY],
            lay[L.TRAJ_PHASE],
            lay[L.TRAJ_ONSET_RATE],
            lay[L.TRAJ_ONSET_POWER],
            t,
            w,
            qd,
            dqd,
            ddqd,
        )
        disturbance_into(
            n, lay[L.N_DIST_TERMS], par, lay[L.DIST_TERMS], lay[L.DIST_MASK], t, w, o.OMEGA
        )
        w[o.SIGNAL_TIME] = t
    if io_mode == INPUTS_ONLY:
        return True
    if io_mode != SAMPLED:  # the law, on y = q or the measured y
        if io_mode == SENSED:
            measure_into(lay, par, w, n, m)
        for j in range(n):
            w[e + j] = w[q + j] - w[qd + j]
            w[de + j] = w[dq + j] - w[dqd + j]
        velocity_estimate(obs_kind, par, lay[L.OBS_PARAMS], w, x + s.OBSERVER, n, m)
        control_law(ctrl_kind, lay, par, w, t, n, m, model, load_index, x + s.CONTROLLER,
                    dx + s.CONTROLLER)  # fmt: skip
        if io_mode == SENSED:
            saturate_torque(lay, par, w, n, m)
            for j in range(n):
                w[q + j] = w[x + j]  # the plant moves with the true q
    mass, cor, gravity_, friction_, rhs, ddq = (
        o.MASS, o.CORIOLIS, o.GRAVITY, o.FRICTION, o.RHS, o.DDQ,
    )  # fmt: skip
    tau, omega = o.TAU, o.OMEGA
    aux = o.MODEL_AUX
    inertia(model, w, q, theta, mass, n, aux)
    gravity(model, w, q, theta, gravity_, n, aux)
    friction(w, dq, alpha, friction_, n)
    for i in range(n):
        w[rhs + i] = w[tau + i] + w[omega + i] - w[gravity_ + i] - w[friction_ + i]
    coriolis_subtract(model, w, q, dq, theta, cor, rhs, n, aux)
    ok = solve_spd(w, mass, rhs, ddq, n)

    for j in range(n):
        w[dx + j] = w[dq + j]
        w[dx + n + j] = w[ddq + j]
    if io_mode != SAMPLED:
        observer_rhs(obs_kind, par, lay[L.OBS_PARAMS], w, x + s.OBSERVER, dx + s.OBSERVER, n, m)
    return ok


@borrowing_jit
def control_sample(t, load_index, lay, par, w, x, period, sample, n, m, model, obs_kind,
                   ctrl_kind):  # fmt: skip
    """Sampled control at t = sample · ``period`` [s]: the torque the plant gets until the next
    sample into the scratch's TAU, and the observer's and the law's states in ``x`` advanced.

    First the states move from the previous sample to this one: the observer by its exact
    discretisation (:func:`observer_sample`) on the error measured then (still in E), the law's
    states by an Euler step of the derivative the law gave then. Then y = Q_Δ(q) + b + ν is
    measured, the law evaluated on it (so the recorded states at a sample are those its τ used)
    and its command passed through the actuator (delay, rate and torque limits).
    """
    o = L.scratch_offsets(n, m)
    s = state_offsets(n, m, obs_kind, ctrl_kind)
    xs, dx = s.X, s.DX
    if sample > 0:
        for i in range(s.OBSERVER, s.CONTROLLER):
            w[xs + i] = x[i]
        observer_sample(obs_kind, par, lay[L.OBS_SAMPLED], w, xs + s.OBSERVER, n, m)
        for i in range(s.OBSERVER, s.CONTROLLER):
            x[i] = w[xs + i]
        for i in range(s.CONTROLLER, s.DIM):
            x[i] += period * w[dx + i]
    for i in range(s.DIM):
        w[xs + i] = x[i]
    closed_loop_rhs(t, load_index, lay, par, w, n, m, model, obs_kind, ctrl_kind, INPUTS_ONLY)
    measurement_offset_into(lay, par, w, n, m, sample)
    measure_into(lay, par, w, n, m)
    for j in range(n):
        w[o.E + j] = w[o.Q + j] - w[o.QD + j]
        w[o.DE + j] = w[o.DQ + j] - w[o.DQD + j]
    velocity_estimate(obs_kind, par, lay[L.OBS_PARAMS], w, xs + s.OBSERVER, n, m)
    control_law(ctrl_kind, lay, par, w, t, n, m, model, load_index, xs + s.CONTROLLER,
                dx + s.CONTROLLER)  # fmt: skip
    actuate_sample(lay, par, w, n, m, sample)
