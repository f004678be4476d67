"""The paper's laws, realizable: Theorem 1, Theorem 2 and the PD ablation.

With ŝ the velocity-error estimate, B = [0; I] and P from (13) or (24):

    z  = Bᵀ P [e; ŝ]                    v = q̈_d − kp e − kv ŝ
    q̇̂ = q̇_d + ŝ                        Ψ = M0⁻¹ W(q, q̇̂, v)
    τ  = sat_τmax(M0 v + τ_r)           b(t) = max(δ e^{−υt}, δ0)

- ``theorem1`` (eqs. 11–12 corrected): τ_r = −M0 [ g z + φ̂² Ψ Ψᵀ z / (φ̂ ‖Ψᵀz‖ + b) ],
  φ̂' = γ (‖Ψᵀ z‖ − (σ_l + σ_e ‖z‖) φ̂), with g = 1/(2ρ²) (or 1/(2r) as an option);
- ``theorem2`` (eqs. 22–23 with Ψ_a = [Ψ, I]): τ_r = −M0 Ŷ² Ψ_a Ψ_aᵀ z / (Ŷ ‖Ψ_aᵀz‖ + b),
  Ŷ' = γ (‖Ψ_aᵀ z‖ − σ_l Ŷ);
- ``pd``: τ = M0 v (the ablation without the robust term).

The robustness modifications, each off by default: σ-modification σ_l (``leakage``),
e-modification σ_e (``e_modification``), a dead zone (``dead_zone``: φ̂' = 0 while ‖z‖ is below
it) and a projection that stops the estimate at φ_max. See ``docs/control-law.md``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit
from robtrack.compiled.dynamics import regressor_projection
from robtrack.controllers.common import nominal_input_torque, torque_limit, tracking_signals

# Indices into the params array (build_params).
(GAMMA, DELTA, UPSILON, LINEAR_GAIN, DELTA0, LEAKAGE, ESTIMATE_MAX, TORQUE_LIMIT,
 REGRESSOR_ON_DESIRED, E_MODIFICATION, DEAD_ZONE) = range(11)  # fmt: skip

#: which robust term adaptive_law computes
_THEOREM1, _THEOREM2 = 1, 2


def build_params(controller: Any, n: int) -> np.ndarray:
    """The laws' constants from the scenario's ``controller`` section."""
    c = controller
    params = np.zeros(11)
    params[GAMMA] = c.gamma
    params[DELTA] = c.delta
    params[UPSILON] = c.upsilon
    params[LINEAR_GAIN] = 1.0 / (2.0 * (c.rho**2 if c.linear_gain == "rho" else c.r))
    params[DELTA0] = c.boundary_floor
    params[LEAKAGE] = c.leakage
    params[ESTIMATE_MAX] = np.inf if c.projection is None else c.projection
    params[TORQUE_LIMIT] = torque_limit(c)
    params[REGRESSOR_ON_DESIRED] = 1.0 if c.regressor == "desired" else 0.0
    params[E_MODIFICATION] = c.e_modification
    params[DEAD_ZONE] = c.dead_zone
    return params


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """[φ̂(0)] or [Ŷ(0)] (the PD ablation has no states, so it is never asked)."""
    return np.array([controller.estimate0], dtype=float)


@inline_jit
def pd(lay, par, w, t, n, m, model, load_index, x, dx):
    """τ = sat(M0 v): the ablation without the robust term."""
    tracking_signals(lay, par, w, n, m)
    nominal_input_torque(lay, par, w, n, m, par[lay[L.CTRL_PARAMS] + TORQUE_LIMIT])


@inline_jit
def theorem1(lay, par, w, t, n, m, model, load_index, x, dx):
    """Theorem 1's law; its state w[x] is φ̂."""
    adaptive_law(lay, par, w, t, n, m, model, x, dx, _THEOREM1)


@inline_jit
def theorem2(lay, par, w, t, n, m, model, load_index, x, dx):
    """Theorem 2's law; its state w[x] is Ŷ."""
    adaptive_law(lay, par, w, t, n, m, model, x, dx, _THEOREM2)


@inline_jit
def adaptive_law(lay, par, w, t, n, m, model, x, dx, theorem):
    """τ and the estimate's derivative of Theorem 1 or 2 (``theorem``, a constant)."""
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    M0_inv = lay[L.M0_INV]
    z = o.Z
    estimate = w[x]
    tracking_signals(lay, par, w, n, m)
    p = m + 3 * n
    W, y, u, g = o.W, o.Y, o.U, o.PSI_T_Z
    # Ψ = M0⁻¹ W is never formed: Ψᵀz = Wᵀ (M0⁻ᵀ z) and Ψ Ψᵀz = M0⁻¹ (W Ψᵀz), which
    # costs 2n² + 2np multiplications instead of n²p + 2np (and a serial chain applies W
    # without forming it, robtrack.models.serial_chain.regressor_projection).
    for j in range(n):
        acc = 0.0
        for i in range(n):
            acc += par[M0_inv + i * n + j] * w[z + i]
        w[y + j] = acc
    if par[prm + REGRESSOR_ON_DESIRED] == 1.0:
        regressor_projection(model, w, o.QD, o.DQD, o.DDQD, y, g, u, W, n, m, o.MODEL_AUX)
    else:
        regressor_projection(model, w, o.Q, o.DQ_HAT, o.V, y, g, u, W, n, m, o.MODEL_AUX)
    norm2 = 0.0
    for k in range(p):
        norm2 += w[g + k] * w[g + k]
    if theorem == _THEOREM2:
        # Ψ_a = [Ψ, I]: Ψ_aᵀ z = [Ψᵀ z; z] and Ψ_a Ψ_aᵀ z = Ψ Ψᵀ z + z.
        for i in range(n):
            norm2 += w[z + i] * w[z + i]
    norm = math.sqrt(norm2)
    if w[o.BOUNDARY_TIME] != t:
        w[o.BOUNDARY] = max(par[prm + DELTA] * math.exp(-par[prm + UPSILON] * t),
                            par[prm + DELTA0])  # fmt: skip
        w[o.BOUNDARY_TIME] = t
    boundary = w[o.BOUNDARY]
    denominator = estimate * norm + boundary
    gain = estimate * estimate / denominator if denominator > 0.0 else 0.0
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += par[M0_inv + i * n + j] * w[u + j]
        if theorem == _THEOREM2:
            acc += w[z + i]
        r = gain * acc
        if theorem == _THEOREM1:
            r += par[prm + LINEAR_GAIN] * w[z + i]
        w[o.ROBUST + i] = r
    z_norm2 = 0.0
    for i in range(n):
        z_norm2 += w[z + i] * w[z + i]
    z_norm = math.sqrt(z_norm2)
    # σ-modification (leakage), e-modification (leakage scaled by ‖z‖) and a dead zone
    # (no adaptation while ‖z‖ is below it), each off at 0
    leak = par[prm + LEAKAGE] + par[prm + E_MODIFICATION] * z_norm
    d_estimate = par[prm + GAMMA] * (norm - leak * estimate)
    if z_norm < par[prm + DEAD_ZONE]:
        d_estimate = 0.0
    if estimate >= par[prm + ESTIMATE_MAX] and d_estimate > 0.0:
        d_estimate = 0.0
    w[dx] = d_estimate
    nominal_input_torque(lay, par, w, n, m, par[prm + TORQUE_LIMIT])
