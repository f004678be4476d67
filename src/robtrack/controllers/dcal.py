"""The desired-compensation adaptation law (DCAL) without velocity measurements.

Burg, Dawson & Vedagarbha (1997), "A redesigned DCAL controller without velocity measurements:
theory and demonstration", Robotica 15(3): 337–346. The paper's text was not available to this
project; the law below is read from the public implementation of its example in ADiGator
(M. J. Weinstein & A. V. Rao, GPL-3.0: ``getDCALcontrol.m``, ``TwoLinkSys.m``), with the
source's tracking error ẽ = q_d − q (robtrack's e = q − q_d, so ẽ = −e):

    p' = −(K + 1) p + (K² + 1) ẽ,           e_f = −K ẽ + p          (the filter),
    θ̂ = Γ (z + Y_dᵀ ẽ),   z' = Y_dᵀ (ẽ + e_f) − Ẏ_dᵀ ẽ                (the estimate),
    τ = Y_d θ̂ − K e_f + ẽ,

with Y_d = W(q_d, q̇_d, q̈_d) the regressor [Y, f] of M q̈ + C q̇ + G + F at the desired motion
(friction's columns at q̇_d) and Γ diagonal. No velocity enters: the filter's e_f stands in for
the filtered tracking error, and the integration by parts in z moves ẽ' onto Ẏ_d.

The law's states are p and ζ = Γ z (so that a column with Γ_k = 0 keeps its initial estimate),
ζ' = Γ (Y_dᵀ (ẽ + e_f) − Ẏ_dᵀ ẽ) and θ̂ = ζ + Γ Y_dᵀ ẽ. θ̂(0) is the nominal load's [θ; α]
(``controller.nominal_load``). Ẏ_d is the one choice of this project's: a central difference of
Y_d over t ± h (h = :data:`RATE_STEP`) on the analytic reference, which serves every model; its
error is about h² |Y⃛_d| / 6 (tests/test_dcal.py holds it to the analytic Ẏ_d).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import full_regressor
from robtrack.controllers.common import saturate, torque_limit
from robtrack.signals import desired_into

#: h [s] of Ẏ_d ≈ (Y_d(t + h) − Y_d(t − h)) / 2h: truncation ~h² and rounding ~ε/h balance near
#: 1e-5 s for references of up to ~10 rad/s
RATE_STEP = 1e-5
K, TORQUE_LIMIT, STEP, GAMMA_COUNT, GAMMA = range(5)


def build_params(controller: Any, n: int) -> np.ndarray:
    """[K, the torque limit [N·m], h [s], the count of Γ's values (1: one for every column),
    Γ …]."""
    gamma = controller.dcal_gamma
    values = [float(gamma)] if not isinstance(gamma, list) else [float(g) for g in gamma]
    return np.array([controller.dcal_k, torque_limit(controller), RATE_STEP, len(values),
                     *values])  # fmt: skip


def _gamma(controller: Any, p: int) -> np.ndarray:
    gamma = controller.dcal_gamma
    if isinstance(gamma, list):
        return np.asarray(gamma, float)
    n = (p - 1) // 3  # p = m + 3n with m ≥ 1 for every model that has a regressor
    m = p - 3 * n
    return np.array([float(gamma) if smooth_column(c, m) else 0.0 for c in range(p)])


@inline_jit
def smooth_column(c, m):
    """Whether column c of [Y, f] (m rigid-body columns, then [sgn q̇, −sgn q̇ |q̇|^½, q̇] per
    joint) is smooth in q̇: θ's and the viscous ones. A single Γ adapts only these: Ẏ_d of the
    Coulomb and Stribeck columns holds an impulse (or a pole) where q̇_d reverses, which the
    central difference cannot take."""
    return c < m or (c - m) % 3 == 2


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """p(0) = 0 and ζ(0) = θ̂(0) − Γ Y_d(0)ᵀ ẽ(0) with θ̂(0) the nominal load's [θ; α]; the
    source starts on the reference (ẽ(0) = 0), where ζ(0) = θ̂(0). Off it, ζ(0) needs Y_d(0),
    which the law's first evaluation has; this start takes ζ(0) = θ̂(0), so θ̂(0) then differs
    from the nominal by Γ Y_d(0)ᵀ ẽ(0)."""
    row = 0 if controller.nominal_load == "switched" else controller.nominal_load - 1
    estimate = np.concatenate([plant.theta[row], plant.alpha[row]]).astype(float)
    return np.concatenate([np.zeros(n), estimate])


@inline_jit
def dcal(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ of the DCAL law and its states' derivatives; states: the filter p (n), then ζ = Γ z
    (m + 3n)."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    k, limit, step = par[prm + K], par[prm + TORQUE_LIMIT], par[prm + STEP]
    per_column = par[prm + GAMMA_COUNT] > 1.0
    p = m + 3 * n
    W, spare, shifted, rate = o.W, o.W_SPARE, o.DESIRED_SHIFTED, o.REGRESSOR_RATE
    estimate = o.PARAMETER_ESTIMATE
    # Ẏ_dᵀ ẽ by a central difference; ẽ = −e, and the step is the one the clock can represent
    later, earlier = t + step, t - step
    for side in range(2):
        desired_into(n, lay[L.N_TRAJ_TERMS], par, lay[L.TRAJ_OFFSET], lay[L.TRAJ_AMPLITUDE],
                     lay[L.TRAJ_FREQUENCY], lay[L.TRAJ_PHASE], lay[L.TRAJ_ONSET_RATE],
                     lay[L.TRAJ_ONSET_POWER], later if side == 0 else earlier, w, shifted,
                     shifted + n, shifted + 2 * n)  # fmt: skip
        full_regressor(model, w, shifted, shifted + n, shifted + 2 * n, spare, n, m, o.MODEL_AUX)
        for c in range(p):
            acc = 0.0
            for i in range(n):
                acc -= w[spare + i * p + c] * w[o.E + i]
            if side == 0:
                w[rate + c] = acc
            else:
                w[rate + c] = (w[rate + c] - acc) / (later - earlier)
    full_regressor(model, w, o.QD, o.DQD, o.DDQD, W, n, m, o.MODEL_AUX)
    for c in range(p):
        acc = 0.0
        for i in range(n):
            acc -= w[W + i * p + c] * w[o.E + i]
        gamma = (
            par[prm + GAMMA + c]
            if per_column
            else (par[prm + GAMMA] if smooth_column(c, m) else 0.0)
        )
        w[estimate + c] = w[x + n + c] + gamma * acc
    for i in range(n):
        filtered = k * w[o.E + i] + w[x + i]  # e_f = −K ẽ + p
        acc = 0.0
        for c in range(p):
            acc += w[W + i * p + c] * w[estimate + c]
        w[o.TAU + i] = saturate(acc - k * filtered - w[o.E + i], limit)
        w[dx + i] = -(k + 1.0) * w[x + i] - (k * k + 1.0) * w[o.E + i]
        w[o.FILTERED_SUM + i] = filtered - w[o.E + i]  # ẽ + e_f
    for c in range(p):
        acc = 0.0
        for i in range(n):
            acc += w[W + i * p + c] * w[o.FILTERED_SUM + i]
        gamma = (
            par[prm + GAMMA + c]
            if per_column
            else (par[prm + GAMMA] if smooth_column(c, m) else 0.0)
        )
        w[dx + n + c] = gamma * (acc - w[rate + c])
