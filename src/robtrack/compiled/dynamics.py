"""Compiled rigid-body and friction dynamics, dispatched on the model id.

The friction model is the paper's eq. (2) for every joint j,

    F_j = sgn(q̇_j) (α0_j − α1_j |q̇_j|^½ + α2_j |q̇_j|),   sgn(0) = 0,

in regressor form F = f(q̇) α (eq. 3). The full regressor is W = [Y, f] with W φ = M q̈ + C q̇ + G + F
and φ = [θ; α] (eq. 6). Compiled functions work on the flat scratch array ``w`` at integer
offsets (see :mod:`robtrack.compiled.layout`); the functions at the end wrap them for Python
callers. ``inertia``, ``coriolis`` and ``gravity`` (model id first) are the generated dispatch of
:mod:`robtrack.compiled._model_dispatch`, re-exported here.
"""

from __future__ import annotations

import math

import numpy as np

from robtrack.compiled._jit import jit
from robtrack.compiled._model_dispatch import (
    COMPILED_IDS,
    coriolis,
    coriolis_subtract,
    gravity,
    inertia,
    regressor,
    regressor_projection,
)
from robtrack.models import serial_chain
from robtrack.models._shared import friction_regressor, sign

#: the registered model ids the compiled dispatch knows (robtrack.compiled._model_dispatch,
#: generated
#: from robtrack.models.MODELS): an id that is not here stops with an error instead of falling
#: through to another model's physics
COMPILED_MODELS = COMPILED_IDS


@jit
def friction(w, dq, alpha, out, n):
    """Friction torque F(q̇) [N·m] of eq. (2); α = [α0_1, α1_1, α2_1, α0_2, …]."""
    for j in range(n):
        a = abs(w[dq + j])
        w[out + j] = sign(w[dq + j]) * (
            w[alpha + 3 * j] - w[alpha + 3 * j + 1] * math.sqrt(a) + w[alpha + 3 * j + 2] * a
        )


@jit
def full_regressor(model_id, w, q, dq, ddq, out, n, n_theta, aux):
    """W = [Y(q, q̇, q̈), f(q̇)] (n × (m + 3n), row-major) into w[out …].

    f(q̇) = blockdiag_j sgn(q̇_j) [1, −|q̇_j|^½, |q̇_j|] fills columns m … m + 3n − 1.
    """
    regressor(model_id, w, q, dq, ddq, out, n, n_theta + 3 * n, aux)
    friction_regressor(w, dq, out, n, n_theta)


@jit
def solve_spd(w, a, b, out, n):
    """Solve A x = b for symmetric positive definite A (n × n at w[a]) by LDLᵀ, in place.

    A's strict lower triangle is overwritten with the unit factor L and its diagonal with D;
    returns False if A is not positive definite. LDLᵀ rather than Cholesky: no square roots on
    the hot loop's critical path (and no LAPACK call per step).
    """
    for j in range(n):
        d = w[a + j * n + j]
        for k in range(j):
            ljk = w[a + j * n + k]
            d -= ljk * ljk * w[a + k * n + k]
        if not d > 0.0:
            return False
        w[a + j * n + j] = d
        inv_d = 1.0 / d
        for i in range(j + 1, n):
            s = w[a + i * n + j]
            for k in range(j):
                s -= w[a + i * n + k] * w[a + j * n + k] * w[a + k * n + k]
            w[a + i * n + j] = s * inv_d
    # Forward (unit L), diagonal (D), backward (unit Lᵀ).
    for i in range(n):
        s = w[b + i]
        for k in range(i):
            s -= w[a + i * n + k] * w[out + k]
        w[out + i] = s
    for i in range(n):
        w[out + i] /= w[a + i * n + i]
    for i in range(n - 1, -1, -1):
        s = w[out + i]
        for k in range(i + 1, n):
            s -= w[a + k * n + i] * w[out + k]
        w[out + i] = s
    return True


# --- Python conveniences: new arrays in, new arrays out ---------------------------------------


def _model_aux_size() -> int:
    """The fixed room for a model's own scratch at ``aux``: the largest ``AUX_SIZE`` any
    registered model declares (a serial chain's fixed part included), so a model that needs
    more gets more instead of overwriting the next segment."""
    from robtrack.models import MODELS

    declared = [serial_chain.AUX_FIXED]
    for spec in MODELS.values():
        if not spec.described:
            declared.append(int(spec.module.AUX_SIZE))
    return max(declared)


#: the fixed part of the scratch a model may keep at ``aux`` (see robtrack.models), and the
#: part per joint (a serial chain keeps its kinematics and Newton–Euler work space there)
MODEL_AUX_SIZE = _model_aux_size()
MODEL_AUX_PER_JOINT = serial_chain.AUX_PER_JOINT


def _flat(
    *vectors: np.ndarray, extra: int, model_data: np.ndarray | None
) -> tuple[np.ndarray, list[int], int]:
    """Vectors and ``extra`` zeros in one array, their offsets, and the model's aux offset
    (where ``model_data`` goes; NaN when None)."""
    parts = [np.ascontiguousarray(v, dtype=float).ravel() for v in vectors]
    offsets = list(np.cumsum([0] + [p.size for p in parts]))
    aux = offsets[-1] + extra
    data = np.full(MODEL_AUX_SIZE, np.nan) if model_data is None else np.asarray(model_data)
    w = np.concatenate([*parts, np.zeros(extra), data])
    return w, [int(o) for o in offsets], int(aux)


def mass_matrix(
    model_id: int, q: np.ndarray, theta: np.ndarray, model_data: np.ndarray | None = None
) -> np.ndarray:
    """M(q) as a new (n, n) array; ``model_data`` is a chain's
    (:meth:`robtrack.chain.Chain.model_data`), None for the hand-written models."""
    n = len(q)
    w, (oq, ot, out), aux = _flat(q, theta, extra=n * n, model_data=model_data)
    inertia(model_id, w, oq, ot, out, n, aux)
    return w[out:aux].reshape(n, n).copy()


def coriolis_matrix(
    model_id: int, q: np.ndarray, dq: np.ndarray, theta: np.ndarray,
    model_data: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """C(q, q̇) as a new (n, n) array."""
    n = len(q)
    w, (oq, odq, ot, out), aux = _flat(q, dq, theta, extra=n * n, model_data=model_data)
    coriolis(model_id, w, oq, odq, ot, out, n, aux)
    return w[out:aux].reshape(n, n).copy()


def velocity_torque(
    model_id: int, q: np.ndarray, dq: np.ndarray, theta: np.ndarray,
    model_data: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """C(q, q̇) q̇ as a new (n,) array, as the plant computes it."""
    n = len(q)
    w, (oq, odq, ot, cor, rhs), aux = _flat(
        q, dq, theta, np.zeros(n * n), extra=n, model_data=model_data
    )
    coriolis_subtract(model_id, w, oq, odq, ot, cor, rhs, n, aux)
    return -w[rhs:aux].copy()


def gravity_vector(
    model_id: int, q: np.ndarray, theta: np.ndarray, model_data: np.ndarray | None = None
) -> np.ndarray:
    """G(q) as a new (n,) array."""
    n = len(q)
    w, (oq, ot, out), aux = _flat(q, theta, extra=n, model_data=model_data)
    gravity(model_id, w, oq, ot, out, n, aux)
    return w[out:aux].copy()


def regressor_matrix(
    model_id: int, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, n_theta: int,
    model_data: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """W(q, q̇, q̈) = [Y, f] as a new (n, m + 3n) array."""
    n = len(q)
    p = n_theta + 3 * n
    w, (oq, odq, oddq, out), aux = _flat(q, dq, ddq, extra=n * p, model_data=model_data)
    # full_regressor's two steps, each the model's own function: called from Python with a
    # run-time id, the compiled full_regressor would compile every registered model's branch
    regressor(model_id, w, oq, odq, oddq, out, n, p, aux)
    friction_regressor(w, odq, out, n, n_theta)
    return w[out:aux].reshape(n, p).copy()


def friction_torque(dq: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """F(q̇) as a new (n,) array."""
    n = len(dq)
    w, (odq, oa, out), aux = _flat(dq, alpha, extra=n, model_data=None)
    friction(w, odq, oa, out, n)
    return w[out:aux].copy()


def regressor_products(
    model_id: int, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, y: np.ndarray, n_theta: int,
    model_data: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(Wᵀ y, W Wᵀ y) for W = W(q, q̇, q̈), as the adaptive laws compute them (new arrays)."""
    n = len(q)
    p = n_theta + 3 * n
    w, (oq, odq, oddq, oy, og, ou, oW, _), aux = _flat(
        q, dq, ddq, y, np.zeros(p), np.zeros(n), np.zeros(n * p), extra=0, model_data=model_data
    )
    regressor_projection(model_id, w, oq, odq, oddq, oy, og, ou, oW, n, n_theta, aux)
    return w[og : og + p].copy(), w[ou : ou + n].copy()


def solve_spd_system(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """x with A x = b for SPD A, by the kernel's Cholesky (ValueError if A is not SPD)."""
    n = len(b)
    w, (oa, ob, out), aux = _flat(A, b, extra=n, model_data=None)
    if not solve_spd(w, oa, ob, out, n):
        raise ValueError("matrix is not positive definite")
    return w[out:aux].copy()
