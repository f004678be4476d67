"""The high-gain observer of the paper's Remark 1 (eq. 10), in Khalil's form.

On the measured tracking error e = q − q_d:

    ê1' = ê2 + (κ1/ε) (e − ê1)
    ê2' = (κ2/ε²) (e − ê1)

so that ê2 estimates ė with an error of order ε once the peaking transient (time of order ε) has
passed. The estimate handed to the controller may be saturated, ŝ = sat_L(ê2), against peaking.
``observer.type: none`` replaces ŝ by the true ė: a non-realizable reference.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from robtrack._jit import jit

#: observer kinds
TRUE_VELOCITY = 0  # non-realizable reference: ŝ = ė
HIGH_GAIN = 1

KAPPA1, KAPPA2, EPS, SATURATION = range(4)


class ObserverArrays(NamedTuple):
    """Compiled-side observer settings: ``params = [κ1, κ2, ε [s], L [rad/s] (inf: none)]``."""

    kind: int
    params: np.ndarray


@jit
def velocity_estimate(kind, par, params, w, e_hat2, true_de, out, n):
    """ŝ into w[out]: sat_L(ê2) for the high-gain observer, the true ė for the reference.

    ``params`` is the offset in ``par`` of an :class:`ObserverArrays`'s params; the others are
    offsets into the scratch ``w``.
    """
    if kind == TRUE_VELOCITY:
        for j in range(n):
            w[out + j] = w[true_de + j]
        return
    limit = par[params + SATURATION]
    for j in range(n):
        s = w[e_hat2 + j]
        if s > limit:
            s = limit
        elif s < -limit:
            s = -limit
        w[out + j] = s


@jit
def observer_rhs(par, params, w, e, e_hat1, e_hat2, d_e_hat1, d_e_hat2, n):
    """Time derivatives of the observer states (eq. 10) into w[d_e_hat1], w[d_e_hat2]."""
    eps = par[params + EPS]
    g1 = par[params + KAPPA1] / eps
    g2 = par[params + KAPPA2] / (eps * eps)
    for j in range(n):
        innovation = w[e + j] - w[e_hat1 + j]
        w[d_e_hat1 + j] = w[e_hat2 + j] + g1 * innovation
        w[d_e_hat2 + j] = g2 * innovation


def estimate_velocity(obs: ObserverArrays, e_hat2: np.ndarray, true_de: np.ndarray) -> np.ndarray:
    """ŝ for given ê2 and ė [rad/s] (a convenience for Python callers)."""
    n = len(e_hat2)
    w = np.concatenate([e_hat2, true_de, np.zeros(n)]).astype(float)
    velocity_estimate(obs.kind, obs.params.astype(float), 0, w, 0, n, 2 * n, n)
    return w[2 * n :].copy()
