"""Compiled rigid-body and friction dynamics, dispatched on the model id.

The friction model is the paper's eq. (2) for every joint j,

    F_j = sgn(q̇_j) (α0_j − α1_j |q̇_j|^½ + α2_j |q̇_j|),   sgn(0) = 0,

in regressor form F = f(q̇) α (eq. 3). The full regressor is W = [Y, f] with W φ = M q̈ + C q̇ + G + F
and φ = [θ; α] (eq. 6).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from robtrack.models import planar2, point_masses

# Model ids, as registered in robtrack.models.MODELS.
PLANAR2 = 0
POINT_MASSES = 1


@nb.njit(cache=True)
def inertia(model_id, q, theta, out):
    """M(q) [kg·m²] of the model, written into ``out`` (n, n)."""
    if model_id == PLANAR2:
        planar2.inertia(q, theta, out)
    else:
        point_masses.inertia(q, theta, out)


@nb.njit(cache=True)
def coriolis(model_id, q, dq, theta, out):
    """C(q, q̇) [kg·m²/s], written into ``out`` (n, n)."""
    if model_id == PLANAR2:
        planar2.coriolis(q, dq, theta, out)
    else:
        point_masses.coriolis(q, dq, theta, out)


@nb.njit(cache=True)
def gravity(model_id, q, theta, out):
    """G(q) [N·m], written into ``out`` (n,)."""
    if model_id == PLANAR2:
        planar2.gravity(q, theta, out)
    else:
        point_masses.gravity(q, theta, out)


@nb.njit(cache=True)
def rigid_regressor(model_id, q, dq, ddq, out):
    """Y(q, q̇, q̈) (n, m) with Y θ = M q̈ + C q̇ + G."""
    if model_id == PLANAR2:
        planar2.regressor(q, dq, ddq, out)
    else:
        point_masses.regressor(q, dq, ddq, out)


@nb.njit(cache=True)
def _sign(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@nb.njit(cache=True)
def friction(dq, alpha, out):
    """Friction torque F(q̇) [N·m] of eq. (2); α = [α0_1, α1_1, α2_1, α0_2, …]."""
    for j in range(dq.shape[0]):
        a = abs(dq[j])
        out[j] = _sign(dq[j]) * (
            alpha[3 * j] - alpha[3 * j + 1] * math.sqrt(a) + alpha[3 * j + 2] * a
        )


@nb.njit(cache=True)
def friction_regressor(dq, out):
    """f(q̇) (n, 3n) of eq. (3): blockdiag_j sgn(q̇_j) [1, −|q̇_j|^½, |q̇_j|]."""
    n = dq.shape[0]
    for i in range(n):
        for k in range(3 * n):
            out[i, k] = 0.0
        a = abs(dq[i])
        s = _sign(dq[i])
        out[i, 3 * i] = s
        out[i, 3 * i + 1] = -s * math.sqrt(a)
        out[i, 3 * i + 2] = s * a


@nb.njit(cache=True)
def full_regressor(model_id, q, dq, ddq, n_theta, out):
    """W = [Y(q, q̇, q̈), f(q̇)] (n, m + 3n), written into ``out``."""
    rigid_regressor(model_id, q, dq, ddq, out[:, :n_theta])
    friction_regressor(dq, out[:, n_theta:])


@nb.njit(cache=True)
def solve_spd(A, b, out):
    """Solve A x = b for symmetric positive definite A (n, n) by Cholesky, in place.

    ``A`` is overwritten with its Cholesky factor; returns False if A is not positive definite.
    Written out by hand so that the kernel calls no LAPACK per step.
    """
    n = A.shape[0]
    for j in range(n):
        d = A[j, j]
        for k in range(j):
            d -= A[j, k] * A[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * out[k]
        out[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = out[i]
        for k in range(i + 1, n):
            s -= A[k, i] * out[k]
        out[i] = s / A[i, i]
    return True


def mass_matrix(model_id: int, q: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """M(q) as a new array: a convenience for Python callers and tests."""
    out = np.empty((q.shape[0], q.shape[0]))
    inertia(
        model_id,
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(theta, dtype=float),
        out,
    )
    return out


def coriolis_matrix(model_id: int, q: np.ndarray, dq: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """C(q, q̇) as a new array."""
    out = np.empty((q.shape[0], q.shape[0]))
    coriolis(
        model_id,
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(dq, dtype=float),
        np.ascontiguousarray(theta, dtype=float),
        out,
    )
    return out


def regressor_matrix(
    model_id: int, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, n_theta: int
) -> np.ndarray:
    """W(q, q̇, q̈) = [Y, f] as a new (n, m + 3n) array."""
    n = q.shape[0]
    out = np.empty((n, n_theta + 3 * n))
    full_regressor(
        model_id,
        np.ascontiguousarray(q, dtype=float),
        np.ascontiguousarray(dq, dtype=float),
        np.ascontiguousarray(ddq, dtype=float),
        n_theta,
        out,
    )
    return out


def friction_torque(dq: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """F(q̇) as a new array."""
    out = np.empty(dq.shape[0])
    friction(np.ascontiguousarray(dq, dtype=float), np.ascontiguousarray(alpha, dtype=float), out)
    return out
