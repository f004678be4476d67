"""Baselines built on a nominal model: the Chen–Lee–Feng H∞ law and computed torque.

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

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import inline_jit, jit
from robtrack.compiled.dynamics import coriolis, gravity, inertia
from robtrack.controllers.common import nominal_law_params, saturate, tracking_signals

# Indices into the params array (build_params).
BETA, RATE, NOMINAL_ROW, TORQUE_LIMIT = range(4)
#: which law nominal_model_law computes
_HINF, _COMPUTED_TORQUE = 0, 1


def build_params(controller: Any, n: int) -> np.ndarray:
    """[β, λ, the nominal load's row (−1: the active load's), the torque limit [N·m]]."""
    return nominal_law_params(controller, controller.beta, controller.hinf_rate)


def initial_state(
    controller: Any, n: int, m: int, q0: np.ndarray, dq0: np.ndarray, plant: Any
) -> np.ndarray:
    """The nominal-model laws have no states."""
    return np.zeros(0)


@inline_jit
def hinf(lay, par, w, t, n, m, model, load_index, x, dx):
    """The Chen–Lee–Feng H∞ law on the nominal model."""
    tracking_signals(lay, par, w, n, m)
    nominal_model_law(lay, par, w, n, m, model, load_index, _HINF)


@inline_jit
def computed_torque(lay, par, w, t, n, m, model, load_index, x, dx):
    """Computed torque on the nominal model."""
    tracking_signals(lay, par, w, n, m)
    nominal_model_law(lay, par, w, n, m, model, load_index, _COMPUTED_TORQUE)


@inline_jit
def load_nominal_theta(lay, par, w, n, m, load_index, nominal_row):
    """Copy the nominal load's θ into the scratch's NOMINAL_THETA (the models read θ from the
    scratch) and return its offset; ``nominal_row`` < 0 means the active load's row."""
    o = L.scratch_offsets(n, m)
    row = load_index if nominal_row < 0 else nominal_row
    for k in range(m):
        w[o.NOMINAL_THETA + k] = par[lay[L.THETA_TABLE] + row * m + k]
    return o.NOMINAL_THETA


@jit
def nominal_model_law(lay, par, w, n, m, model, load_index, law):
    """τ [N·m] of ``hinf`` or ``computed_torque`` (``law``) into the scratch τ.

    Expects e, ŝ, q, q_d, q̇_d, q̈_d, v and q̇̂ in the scratch. Uses the plant's M, C and G
    scratch, which the plant overwrites after the controller.
    """
    o = L.scratch_offsets(n, m)
    prm = lay[L.CTRL_PARAMS]
    beta, rate = par[prm + BETA], par[prm + RATE]
    theta = load_nominal_theta(lay, par, w, n, m, load_index, int(par[prm + NOMINAL_ROW]))
    inertia(model, w, o.Q, theta, o.MASS, n, o.MODEL_AUX)
    coriolis(model, w, o.Q, o.DQ_HAT, theta, o.CORIOLIS, n, o.MODEL_AUX)
    gravity(model, w, o.Q, theta, o.GRAVITY, n, o.MODEL_AUX)
    for i in range(n):
        acc = w[o.GRAVITY + i]
        for j in range(n):
            Mij = w[o.MASS + i * n + j]
            Cij = w[o.CORIOLIS + i * n + j]
            if law == _HINF:
                acc += Mij * (w[o.DDQD + j] - rate * w[o.S_HAT + j])
                acc += Cij * (w[o.DQD + j] - rate * w[o.E + j])
            else:
                acc += Mij * w[o.V + j] + Cij * w[o.DQ_HAT + j]
        if law == _HINF:
            acc -= (w[o.S_HAT + i] + rate * w[o.E + i]) / beta
        w[o.TAU + i] = saturate(acc, par[prm + TORQUE_LIMIT])
