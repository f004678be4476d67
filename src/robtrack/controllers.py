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

import numpy as np

from robtrack import layout as L  # noqa: N812
from robtrack._jit import inline_jit
from robtrack.baselines import COMPUTED_TORQUE, HINF, nominal_model_law
from robtrack.dynamics import full_regressor

#: controller kinds: the compiled law's branches (control_law below, robtrack.baselines)
PD = 0
THEOREM1 = 1
THEOREM2 = 2


class ControllerSpec(NamedTuple):
    """What the Python side needs to know about one control law."""

    kind: int  # the compiled law's branch
    adaptive: bool  # carries the adaptive scalar estimate (φ̂ or Ŷ) and needs P
    inequality: str | None  # the inequality its P must satisfy: "13", "24" or None (no P)
    nominal_model: bool  # built on a nominal model (robtrack.baselines): nominal_load applies
    summary: str


#: controller type (a scenario's ``controller.type``) → its definition; the registry
CONTROLLERS: dict[str, ControllerSpec] = {
    "theorem1": ControllerSpec(THEOREM1, True, "13", False, "Theorem 1: adaptive H∞ (eqs. 11–12)"),
    "theorem2": ControllerSpec(THEOREM2, True, "24", False, "Theorem 2: adaptive bound (22–23)"),
    "pd": ControllerSpec(PD, False, None, False, "PD ablation τ = M0 v, no robust term"),
    "hinf": ControllerSpec(HINF, False, None, True, "Chen–Lee–Feng 1994 H∞ tracking (ref 25)"),
    "computed_torque": ControllerSpec(
        COMPUTED_TORQUE, False, None, True, "computed torque on a nominal model"
    ),
}
#: derived views of the registry
CONTROLLER_KINDS = {name: spec.kind for name, spec in CONTROLLERS.items()}
NOMINAL_MODEL = frozenset(name for name, spec in CONTROLLERS.items() if spec.nominal_model)
ADAPTIVE = frozenset(name for name, spec in CONTROLLERS.items() if spec.adaptive)

# Indices into ControllerArrays.params.
(GAMMA, DELTA, UPSILON, LINEAR_GAIN, DELTA0, LEAKAGE, ESTIMATE_MAX, TORQUE_LIMIT,
 BETA, NOMINAL_ROW, HINF_RATE) = range(11)  # fmt: skip
N_PARAMS = 11


class ControllerArrays(NamedTuple):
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


@inline_jit
def control_law(lay, t, w, estimate, n, n_theta, model, kind, load_index):
    """Evaluate τ [N·m] into w[lay[TAU]] and return the estimate's time derivative [1/s].

    Reads e, ŝ, q, q_d, q̇_d, q̈_d from the scratch ``w`` and the controller's settings from
    ``w`` too, at the offsets in ``lay`` (see :mod:`robtrack.layout`); ``t`` [s] is the time and
    ``estimate`` the current φ̂ (Theorem 1) or Ŷ (Theorem 2); ``load_index`` is the active
    load's row, which only the ``switched`` nominal model of the baselines may use.
    """
    o = L.scratch_offsets(n, n_theta)
    prm = lay[L.CTRL_PARAMS]
    kp, kv, M0, M0_inv = lay[L.KP], lay[L.KV], lay[L.M0], lay[L.M0_INV]
    P21, P22 = lay[L.P21], lay[L.P22]
    e, s_hat, q = o.E, o.S_HAT, o.Q
    qd, dqd, ddqd = o.QD, o.DQD, o.DDQD
    z, v, dq_hat, robust = o.Z, o.V, o.DQ_HAT, o.ROBUST
    for i in range(n):
        zi = 0.0
        vi = w[ddqd + i]
        for j in range(n):
            ij = i * n + j
            zi += w[P21 + ij] * w[e + j] + w[P22 + ij] * w[s_hat + j]
            vi -= w[kp + ij] * w[e + j] + w[kv + ij] * w[s_hat + j]
        w[z + i] = zi
        w[v + i] = vi
        w[dq_hat + i] = w[dqd + i] + w[s_hat + i]
        w[robust + i] = 0.0

    if kind == HINF or kind == COMPUTED_TORQUE:
        nominal_model_law(
            lay, w, n, n_theta, model, kind, load_index, w[prm + BETA], w[prm + HINF_RATE],
            int(w[prm + NOMINAL_ROW]), w[prm + TORQUE_LIMIT],
        )  # fmt: skip
        return 0.0

    d_estimate = 0.0
    if kind != PD:
        p = n_theta + 3 * n
        W, y, u, g = o.W, o.Y, o.U, o.PSI_T_Z
        if lay[L.REG_DESIRED] == 1:
            full_regressor(model, w, qd, dqd, ddqd, W, n, n_theta, o.MODEL_AUX)
        else:
            full_regressor(model, w, q, dq_hat, v, W, n, n_theta, o.MODEL_AUX)
        # Ψ = M0⁻¹ W is never formed: Ψᵀz = Wᵀ (M0⁻ᵀ z) and Ψ Ψᵀz = M0⁻¹ (W Ψᵀz), which
        # costs 2n² + 2np multiplications instead of n²p + 2np.
        for j in range(n):
            acc = 0.0
            for i in range(n):
                acc += w[M0_inv + i * n + j] * w[z + i]
            w[y + j] = acc
        norm2 = 0.0
        for k in range(p):
            acc = 0.0
            for j in range(n):
                acc += w[W + j * p + k] * w[y + j]
            w[g + k] = acc
            norm2 += acc * acc
        for j in range(n):
            acc = 0.0
            for k in range(p):
                acc += w[W + j * p + k] * w[g + k]
            w[u + j] = acc
        if kind == THEOREM2:
            # Ψ_a = [Ψ, I]: Ψ_aᵀ z = [Ψᵀ z; z] and Ψ_a Ψ_aᵀ z = Ψ Ψᵀ z + z.
            for i in range(n):
                norm2 += w[z + i] * w[z + i]
        norm = math.sqrt(norm2)
        if w[o.BOUNDARY_TIME] != t:
            w[o.BOUNDARY] = max(w[prm + DELTA] * math.exp(-w[prm + UPSILON] * t), w[prm + DELTA0])
            w[o.BOUNDARY_TIME] = t
        boundary = w[o.BOUNDARY]
        denominator = estimate * norm + boundary
        gain = estimate * estimate / denominator if denominator > 0.0 else 0.0
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += w[M0_inv + i * n + j] * w[u + j]
            if kind == THEOREM2:
                acc += w[z + i]
            r = gain * acc
            if kind == THEOREM1:
                r += w[prm + LINEAR_GAIN] * w[z + i]
            w[robust + i] = r
        d_estimate = w[prm + GAMMA] * (norm - w[prm + LEAKAGE] * estimate)
        if estimate >= w[prm + ESTIMATE_MAX] and d_estimate > 0.0:
            d_estimate = 0.0

    limit = w[prm + TORQUE_LIMIT]
    tau = o.TAU
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += w[M0 + i * n + j] * (w[v + j] - w[robust + j])
        if acc > limit:
            acc = limit
        elif acc < -limit:
            acc = -limit
        w[tau + i] = acc
    return d_estimate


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
    estimate: float,
    load: int = 1,
) -> tuple[np.ndarray, float]:
    """τ [N·m] and the estimate's derivative at one instant, by the compiled law.

    ``plant`` (a :class:`robtrack.closed_loop.Plant`) supplies the model for the regressor and
    the nominal model; ``load`` (1-based) is the active load, for ``nominal_load: switched``.
    """
    from robtrack.observer import HIGH_GAIN, ObserverArrays
    from robtrack.signals import ROW_SIZE, DisturbanceArrays, TrajectoryArrays

    n = len(q)
    traj = TrajectoryArrays(np.zeros(n), np.zeros((n, 1)), np.zeros((n, 1)), np.zeros((n, 1)))
    dist = DisturbanceArrays(np.zeros((1, ROW_SIZE)), np.zeros((1, n)))
    obs = ObserverArrays(HIGH_GAIN, np.array([2.0, 1.0, 0.005, np.inf]))
    lay, w = L.pack(plant, traj, dist, obs, ctrl)
    o = L.scratch_offsets(n, plant.n_theta)
    for offset, value in (
        (o.Q, q),
        (o.E, e),
        (o.S_HAT, s_hat),
        (o.QD, qd),
        (o.DQD, dqd),
        (o.DDQD, ddqd),
    ):
        w[offset : offset + n] = value
    d_estimate = control_law(
        lay, float(t), w, float(estimate), n, plant.n_theta, plant.model_id, ctrl.kind, load - 1
    )
    return w[o.TAU : o.TAU + n].copy(), float(d_estimate)
