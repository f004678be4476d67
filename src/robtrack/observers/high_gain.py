"""The high-gain observer of the paper's Remark 1 (eq. 10), in Khalil's form.

On the measured tracking error e = q − q_d:

    ê1' = ê2 + (κ1/ε) (e − ê1)
    ê2' = (κ2/ε²) (e − ê1)

so that ê2 estimates ė with an error of order ε once the peaking transient (time of order ε) has
passed. The estimate handed to the controller may be saturated, ŝ = sat_L(ê2), against peaking.

Sampled at period T with the measurement held between samples (zero-order hold), the observer
is linear time-invariant in (ê1, ê2) with input e, so it is discretised exactly:

    ê[k+1] = Φ ê[k] + Γ e[k],   Φ = exp(A T),   Γ = ∫₀ᵀ exp(A s) ds B,
    A = [[−κ1/ε, 1], [−κ2/ε², 0]],   B = [κ1/ε, κ2/ε²]ᵀ

(Φ and Γ from one matrix exponential of [[A, B], [0, 0]] T, Van Loan's construction).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robtrack.compiled import layout as L  # noqa: N812
from robtrack.compiled._jit import jit

KAPPA1, KAPPA2, EPS, SATURATION = range(4)


def build_params(observer: Any, n: int) -> np.ndarray:
    """[κ1, κ2, ε [s], L [rad/s] (inf: no saturation)]."""
    limit = np.inf if observer.saturation is None else observer.saturation
    return np.array([observer.kappa1, observer.kappa2, observer.eps, limit], dtype=float)


def initial_state(observer: Any, n: int, e0: np.ndarray, de0: np.ndarray) -> np.ndarray:
    """ê1(0) = e(0) (measured) or 0, and ê2(0) = 0."""
    e_hat = e0 if observer.initial == "measured" else np.zeros(n)
    return np.concatenate([e_hat, np.zeros(n)])


def sampled_params(observer: Any, n: int, period: float) -> np.ndarray:
    """[Φ11, Φ12, Φ21, Φ22, Γ1, Γ2]: the exact discretisation at ``period`` [s] (every joint)."""
    from scipy.linalg import expm

    g1, g2 = observer.kappa1 / observer.eps, observer.kappa2 / observer.eps**2
    augmented = np.zeros((3, 3))
    augmented[:2, :2] = [[-g1, 1.0], [-g2, 0.0]]
    augmented[:2, 2] = [g1, g2]
    exponential = expm(augmented * period)
    return np.concatenate([exponential[:2, :2].ravel(), exponential[:2, 2]])


@jit
def velocity(par, prm, w, x, n, m):
    """ŝ = sat_L(ê2)."""
    o = L.scratch_offsets(n, m)
    limit = par[prm + SATURATION]
    for j in range(n):
        s = w[x + n + j]
        if s > limit:
            s = limit
        elif s < -limit:
            s = -limit
        w[o.S_HAT + j] = s


@jit
def rhs(par, prm, w, x, dx, n, m):
    """Eq. (10): dê1/dt, dê2/dt."""
    o = L.scratch_offsets(n, m)
    eps = par[prm + EPS]
    g1 = par[prm + KAPPA1] / eps
    g2 = par[prm + KAPPA2] / (eps * eps)
    for j in range(n):
        innovation = w[o.E + j] - w[x + j]
        w[dx + j] = w[x + n + j] + g1 * innovation
        w[dx + n + j] = g2 * innovation


@jit
def sample(par, prm, w, x, n, m):
    """ê[k+1] = Φ ê[k] + Γ e[k] in place, e[k] the measured error in the scratch's E."""
    o = L.scratch_offsets(n, m)
    f11, f12, f21, f22 = par[prm], par[prm + 1], par[prm + 2], par[prm + 3]
    g1, g2 = par[prm + 4], par[prm + 5]
    for j in range(n):
        e1, e2, measured = w[x + j], w[x + n + j], w[o.E + j]
        w[x + j] = f11 * e1 + f12 * e2 + g1 * measured
        w[x + n + j] = f21 * e1 + f22 * e2 + g2 * measured
