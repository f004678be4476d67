"""Control laws: the realizable Theorem 1 and Theorem 2 laws, and the PD ablation.

With ŝ the velocity-error estimate, B = [0; I] and P from (13) or (24):

    z  = Bᵀ P [e; ŝ]                    v = q̈_d − kp e − kv ŝ
    q̇̂ = q̇_d + ŝ                        Ψ = M0⁻¹ W(q, q̇̂, v)
    τ  = sat_τmax(M0 v + τ_r)           b(t) = max(δ e^{−υt}, δ0)

- ``theorem1`` (eqs. 11–12 corrected): τ_r = −M0 [ g z + φ̂² Ψ Ψᵀ z / (φ̂ ‖Ψᵀz‖ + b) ],
  φ̂' = γ (‖Ψᵀ z‖ − σ_l φ̂), with g = 1/(2ρ²) (or 1/(2r) as an option);
- ``theorem2`` (eqs. 22–23 with Ψ_a = [Ψ, I]): τ_r = −M0 Ŷ² Ψ_a Ψ_aᵀ z / (Ŷ ‖Ψ_aᵀz‖ + b),
  Ŷ' = γ (‖Ψ_aᵀ z‖ − σ_l Ŷ);
- ``pd``: τ = M0 v (the ablation without the robust term).

An optional projection stops the estimate at φ_max. See ``docs/control-law.md``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from robtrack.dynamics import full_regressor

#: controller kinds
PD = 0
THEOREM1 = 1
THEOREM2 = 2
CONTROLLER_KINDS = {"pd": PD, "theorem1": THEOREM1, "theorem2": THEOREM2}
#: controllers that carry an adaptive scalar estimate
ADAPTIVE = frozenset({"theorem1", "theorem2"})

# Indices into Controller.params.
GAMMA, DELTA, UPSILON, LINEAR_GAIN, DELTA0, LEAKAGE, ESTIMATE_MAX, TORQUE_LIMIT = range(8)
N_PARAMS = 8


class Controller(NamedTuple):
    """Compiled-side controller settings (all arrays float64, C-contiguous)."""

    kind: int
    regressor_on_desired: int  # 1: Ψ = M0⁻¹ W(q_d, q̇_d, q̈_d)
    params: np.ndarray  # (N_PARAMS,), see the index constants
    kp: np.ndarray  # (n, n)
    kv: np.ndarray  # (n, n)
    M0: np.ndarray  # (n, n)
    M0_inv: np.ndarray  # (n, n)
    P21: np.ndarray  # (n, n), the lower-left block of P: z = P21 e + P22 ŝ
    P22: np.ndarray  # (n, n)


class ControlWork(NamedTuple):
    """Scratch buffers of the control law, allocated once per run."""

    z: np.ndarray  # (n,)
    v: np.ndarray  # (n,)
    dq_hat: np.ndarray  # (n,)
    robust: np.ndarray  # (n,)
    W: np.ndarray  # (n, p)
    Psi: np.ndarray  # (n, p)
    Psi_T_z: np.ndarray  # (p,)


def make_control_work(n: int, n_theta: int) -> ControlWork:
    """Allocate the control law's scratch buffers for n joints and m = ``n_theta``."""
    p = n_theta + 3 * n
    return ControlWork(
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros(n),
        np.zeros((n, p)),
        np.zeros((n, p)),
        np.zeros(p),
    )


@nb.njit(cache=True)
def control_law(ctrl, model_id, n_theta, t, q, e, s_hat, qd, dqd, ddqd, estimate, work, tau):
    """Evaluate τ [N·m] into ``tau`` and return the estimate's time derivative [1/s].

    Parameters
    ----------
    ctrl : Controller
    model_id, n_theta : int
        The robot model (for the regressor W) and its number of rigid-body parameters m.
    t : float
        Time [s].
    q, e, s_hat : ndarray (n,)
        Measured position [rad], tracking error q − q_d [rad], velocity-error estimate [rad/s].
    qd, dqd, ddqd : ndarray (n,)
        Desired position, velocity, acceleration.
    estimate : float
        φ̂ (Theorem 1) or Ŷ (Theorem 2).
    work : ControlWork
    tau : ndarray (n,)
        Output.
    """
    n = q.shape[0]
    z = work.z
    v = work.v
    for i in range(n):
        zi = 0.0
        vi = ddqd[i]
        for j in range(n):
            zi += ctrl.P21[i, j] * e[j] + ctrl.P22[i, j] * s_hat[j]
            vi -= ctrl.kp[i, j] * e[j] + ctrl.kv[i, j] * s_hat[j]
        z[i] = zi
        v[i] = vi
        work.dq_hat[i] = dqd[i] + s_hat[i]

    robust = work.robust
    robust[:] = 0.0
    d_estimate = 0.0
    if ctrl.kind != PD:
        if ctrl.regressor_on_desired == 1:
            full_regressor(model_id, qd, dqd, ddqd, n_theta, work.W)
        else:
            full_regressor(model_id, q, work.dq_hat, v, n_theta, work.W)
        p = work.W.shape[1]
        Psi = work.Psi
        for i in range(n):
            for k in range(p):
                acc = 0.0
                for j in range(n):
                    acc += ctrl.M0_inv[i, j] * work.W[j, k]
                Psi[i, k] = acc
        norm2 = 0.0
        for k in range(p):
            acc = 0.0
            for i in range(n):
                acc += Psi[i, k] * z[i]
            work.Psi_T_z[k] = acc
            norm2 += acc * acc
        if ctrl.kind == THEOREM2:
            # Ψ_a = [Ψ, I]: Ψ_aᵀ z = [Ψᵀ z; z] and Ψ_a Ψ_aᵀ z = Ψ Ψᵀ z + z.
            for i in range(n):
                norm2 += z[i] * z[i]
        norm = math.sqrt(norm2)
        boundary = max(
            ctrl.params[DELTA] * math.exp(-ctrl.params[UPSILON] * t), ctrl.params[DELTA0]
        )
        denominator = estimate * norm + boundary
        gain = estimate * estimate / denominator if denominator > 0.0 else 0.0
        for i in range(n):
            acc = 0.0
            for k in range(p):
                acc += Psi[i, k] * work.Psi_T_z[k]
            if ctrl.kind == THEOREM2:
                acc += z[i]
            robust[i] = gain * acc
            if ctrl.kind == THEOREM1:
                robust[i] += ctrl.params[LINEAR_GAIN] * z[i]
        d_estimate = ctrl.params[GAMMA] * (norm - ctrl.params[LEAKAGE] * estimate)
        if estimate >= ctrl.params[ESTIMATE_MAX] and d_estimate > 0.0:
            d_estimate = 0.0

    limit = ctrl.params[TORQUE_LIMIT]
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += ctrl.M0[i, j] * (v[j] - robust[j])
        if acc > limit:
            acc = limit
        elif acc < -limit:
            acc = -limit
        tau[i] = acc
    return d_estimate
