"""Baseline controllers built on a nominal model: the Chen–Lee–Feng H∞ law and computed torque.

- ``hinf`` stands in for the paper's unprinted ref 25 (see ``docs/baseline-hinf.md``): the
  simplified nonlinear H∞ tracking law of Chen, Lee & Feng (1994),

      τ = M̂(q)(q̈_d − λė) + Ĉ(q, q̇)(q̇_d − λe) + Ĝ(q) − (1/β)(ė + λe),   β < γ_h²,

  where λ = 1 is the simplified form (Q1 = Q2, Q12 = 0) and λ = q2/q1 the general form's
  T11⁻¹T12 for Q1 = q1·I, Q2 = q2·I (with the exact model, r = ė + λe decays and then e at rate λ);

- ``computed_torque``: τ = M̂(q) v + Ĉ(q, q̇̂) q̇̂ + Ĝ(q), v = q̈_d − kp e − kv ŝ, no adaptation.

M̂, Ĉ, Ĝ are the model with one fixed load's parameters (``controller.nominal_load``), or with the
active load's (``nominal_load: switched``, the switched-system reading: the controller is told σ).
No friction compensation. ė and q̇ come from the same observer as the other laws: ė ≈ ŝ,
q̇ ≈ q̇_d + ŝ.
"""

from __future__ import annotations

from robtrack import layout as L  # noqa: N812
from robtrack._jit import jit
from robtrack.dynamics import coriolis, gravity, inertia

HINF = 3
COMPUTED_TORQUE = 4


@jit
def nominal_model_law(lay, w, n, n_theta, model, kind, load_index, beta, rate, nominal_row, limit):
    """τ [N·m] of ``hinf`` or ``computed_torque`` into the scratch τ.

    Expects e, ŝ, q, q_d, q̇_d, q̈_d, v and q̇̂ in the scratch (see
    :func:`robtrack.controllers.control_law`); ``nominal_row`` < 0 means the active load's row.
    Uses the plant's M, C and G scratch, which the plant overwrites after the controller.
    """
    o = L.scratch_offsets(n, n_theta)
    row = load_index if nominal_row < 0 else nominal_row
    theta = lay[L.THETA_TABLE] + row * n_theta
    inertia(model, w, o.Q, theta, o.MASS, n, o.MODEL_AUX)
    coriolis(model, w, o.Q, o.DQ_HAT, theta, o.CORIOLIS, n, o.MODEL_AUX)
    gravity(model, w, o.Q, theta, o.GRAVITY, n, o.MODEL_AUX)
    for i in range(n):
        acc = w[o.GRAVITY + i]
        for j in range(n):
            Mij = w[o.MASS + i * n + j]
            Cij = w[o.CORIOLIS + i * n + j]
            if kind == HINF:
                acc += Mij * (w[o.DDQD + j] - rate * w[o.S_HAT + j])
                acc += Cij * (w[o.DQD + j] - rate * w[o.E + j])
            else:
                acc += Mij * w[o.V + j] + Cij * w[o.DQ_HAT + j]
        if kind == HINF:
            acc -= (w[o.S_HAT + i] + rate * w[o.E + i]) / beta
        if acc > limit:
            acc = limit
        elif acc < -limit:
            acc = -limit
        w[o.TAU + i] = acc
