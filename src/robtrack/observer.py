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

import numba as nb
import numpy as np

#: observer kinds
TRUE_VELOCITY = 0  # non-realizable reference: ŝ = ė
HIGH_GAIN = 1

KAPPA1, KAPPA2, EPS, SATURATION = range(4)


class Observer(NamedTuple):
    """Compiled-side observer settings: ``params = [κ1, κ2, ε [s], L [rad/s] (inf: none)]``."""

    kind: int
    params: np.ndarray


@nb.njit(cache=True)
def velocity_estimate(obs, e_hat2, true_de, out):
    """ŝ: sat_L(ê2) for the high-gain observer, the true ė for the reference."""
    if obs.kind == TRUE_VELOCITY:
        out[:] = true_de
        return
    limit = obs.params[SATURATION]
    for j in range(out.shape[0]):
        s = e_hat2[j]
        if s > limit:
            s = limit
        elif s < -limit:
            s = -limit
        out[j] = s


@nb.njit(cache=True)
def observer_rhs(obs, e, e_hat1, e_hat2, d_e_hat1, d_e_hat2):
    """Time derivatives of the high-gain observer's states (eq. 10)."""
    eps = obs.params[EPS]
    g1 = obs.params[KAPPA1] / eps
    g2 = obs.params[KAPPA2] / (eps * eps)
    for j in range(e.shape[0]):
        innovation = e[j] - e_hat1[j]
        d_e_hat1[j] = e_hat2[j] + g1 * innovation
        d_e_hat2[j] = g2 * innovation
